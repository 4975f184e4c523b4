//! Criterion benchmarks of the branch-and-bound certificate (`optimize --certify`): a group with
//! a few shipped formations and one family sample (every 4th free polyhex of 5 modules), each at
//! the sweep's default box limit, `sample_size(10)`. The incumbents are optimized once, outside
//! the timed loop; the box counts (deterministic) are printed to stderr before the timings.
//!
//! `cargo bench -p omniform-benches --bench certify` runs the benchmarks; with `-- --table` it
//! prints the figure tables of docs/certificate.md instead (status, certified gap, boxes and time
//! for the shipped formations, and the share of free polyhexes and polyominoes proven per n; each
//! row one deterministic run, wall clock on one thread): the shipped formations of at most 7
//! modules and the families up to n = 5 by default, `CERTIFY_FULL=1` every shipped formation,
//! polyhexes n ≤ 8 and polyominoes n ≤ 7, where `CERTIFY_SAMPLE=k` (default 1: every shape) keeps
//! only every k-th shape of n ≥ 7 (a deterministic sample). `CERTIFY_NODES` changes the table's
//! node limit (default: the library's 200,000 boxes per formation).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, SamplingMode};
use omniform::optimize::certify::{
    certify, CertificateStatus, CertifySettings, DEFAULT_NODE_LIMIT, SWEEP_NODE_LIMIT,
};
use omniform::optimize::{certify_solution, optimize, OptimizeSettings};
use omniform::sweep::enumerate::{centers, free_shapes, Lattice};
use omniform::{Formation, Objective};

fn certified(f: &Formation, nodes: u64) -> (CertificateStatus, f64, u64, f64) {
    let obj = Objective::new(&f.positions(), f.wheel_radius);
    let start = Instant::now();
    let mut s = optimize(&obj, &OptimizeSettings::default());
    let settings = CertifySettings::new(1e-9, nodes).expect("valid settings");
    certify_solution(&obj, &mut s, &settings);
    let c = s
        .certificate
        .expect("certify_solution records a certificate");
    (c.status, c.gap, c.nodes, start.elapsed().as_secs_f64())
}

/// The repository's formations/ directory.
fn formations_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../formations")
}

/// A shipped formation by file stem (formations/NAME.json).
fn shipped_formation(name: &str) -> Formation {
    let p = formations_dir().join(format!("{name}.json"));
    let text = std::fs::read_to_string(&p).expect("readable formation");
    Formation::from_json_str(&text, &p.display().to_string(), name)
        .expect("shipped formations are valid")
}

fn shipped(nodes: u64, max_n: usize) {
    println!("| shipped formation | n | status | certified gap | boxes | time (s) |");
    println!("|---|---|---|---|---|---|");
    let mut names: Vec<String> = std::fs::read_dir(formations_dir())
        .expect("the repository's formations/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    names.sort();
    for name in names {
        let f = shipped_formation(&name);
        if f.len() > max_n {
            continue;
        }
        let (status, gap, boxes, t) = certified(&f, nodes);
        println!(
            "| {name} | {} | {} | {gap:.2e} | {boxes} | {t:.2} |",
            f.len(),
            status.name()
        );
    }
}

/// One family's table; for n ≥ 7 only every `sample`-th shape (from the first) is certified.
fn family(
    lattice: Lattice,
    label: &str,
    ns: std::ops::RangeInclusive<usize>,
    nodes: u64,
    sample: usize,
) {
    println!("| {label} n | shapes | certified | proven | time (s) |");
    println!("|---|---|---|---|---|");
    for n in ns {
        let start = Instant::now();
        let shapes = free_shapes(lattice, n);
        let step = if n >= 7 { sample.max(1) } else { 1 };
        let chosen: Vec<_> = shapes.iter().step_by(step).collect();
        let proven = chosen
            .iter()
            .filter(|cells| {
                let f = Formation::from_centers("shape", &centers(lattice, cells, 0.1))
                    .expect("lattice animals are valid formations");
                certified(&f, nodes).0 == CertificateStatus::Proven
            })
            .count();
        let t = start.elapsed().as_secs_f64();
        println!(
            "| {n} | {} | {} | {proven} | {t:.1} |",
            shapes.len(),
            chosen.len()
        );
    }
}

/// The objective and its optimized value (the incumbent the certificate is measured against).
fn incumbent(f: &Formation) -> (Objective, f64) {
    let obj = Objective::new(&f.positions(), f.wheel_radius);
    let value = optimize(&obj, &OptimizeSettings::default()).objective;
    (obj, value)
}

fn certify_benches(c: &mut Criterion) {
    let settings = CertifySettings::new(1e-9, SWEEP_NODE_LIMIT).expect("valid settings");
    let mut group = c.benchmark_group("certify");
    group.sample_size(10).sampling_mode(SamplingMode::Flat);
    for name in [
        "line-4",
        "chevron-faces",
        "l-pentomino-faces",
        "rectangle-2x3",
    ] {
        let (obj, value) = incumbent(&shipped_formation(name));
        let cert = certify(&obj, value, &settings).certificate;
        eprintln!(
            "certify/{name}: {} in {} boxes",
            cert.status.name(),
            cert.nodes
        );
        group.bench_function(name, |b| {
            b.iter(|| certify(black_box(&obj), value, &settings))
        });
    }
    // One family sample: every 4th free polyhex of 5 modules (6 of 22), certified in order
    // (about 1.5 s per iteration: a longer measurement time than criterion's 5 s).
    group.measurement_time(Duration::from_secs(20));
    let sample: Vec<(Objective, f64)> = free_shapes(Lattice::Triangular, 5)
        .iter()
        .step_by(4)
        .map(|cells| {
            let f = Formation::from_centers("polyhex", &centers(Lattice::Triangular, cells, 0.1))
                .expect("every polyhex is a valid formation");
            incumbent(&f)
        })
        .collect();
    let (proven, boxes) = sample.iter().fold((0, 0), |(p, b), (obj, value)| {
        let cert = certify(obj, *value, &settings).certificate;
        (
            p + usize::from(cert.status == CertificateStatus::Proven),
            b + cert.nodes,
        )
    });
    eprintln!(
        "certify/polyhex-5-every-4th: {proven} of {} proven in {boxes} boxes",
        sample.len()
    );
    group.bench_function("polyhex-5-every-4th", |b| {
        b.iter(|| {
            for (obj, value) in &sample {
                black_box(certify(obj, *value, &settings));
            }
        })
    });
    group.finish();
}

fn main() {
    if std::env::args().any(|a| a == "--table") {
        tables();
        return;
    }
    let mut c = Criterion::default().configure_from_args();
    certify_benches(&mut c);
    c.final_summary();
}

/// The figure tables (`-- --table`; see the module docs).
fn tables() {
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    let full = var("CERTIFY_FULL").is_some_and(|v| v != 0);
    let nodes = var("CERTIFY_NODES").unwrap_or(DEFAULT_NODE_LIMIT);
    let sample = var("CERTIFY_SAMPLE").unwrap_or(1) as usize;
    let (max_shipped, top) = if full { (usize::MAX, 8) } else { (7, 5) };
    shipped(nodes, max_shipped);
    family(Lattice::Triangular, "polyhex", 3..=top, nodes, sample);
    family(Lattice::Square, "polyomino", 3..=top.min(7), nodes, sample);
}
