//! Figures of the branch-and-bound certificate (`optimize --certify`), printed as a table: status,
//! certified gap, boxes and time for the shipped formations, and the share of free polyhexes and
//! polyominoes proven per n. Not criterion: each row is one deterministic run (the node counts are
//! exact, the times are wall clock on one thread).
//!
//! `cargo bench --bench certify` prints a small default set: the shipped formations of at most 7
//! modules and the families up to n = 5 (about a minute). `CERTIFY_FULL=1` prints the full tables:
//! every shipped formation, polyhexes n ≤ 8 and polyominoes n ≤ 7, where `CERTIFY_SAMPLE=k` (default
//! 1: every shape) keeps only every k-th shape of n ≥ 7 (a deterministic sample). `CERTIFY_NODES`
//! changes the node limit (default: the library's 200,000 boxes per formation).

use std::time::Instant;

use omniform::optimize::certify::{CertificateStatus, CertifySettings, DEFAULT_NODE_LIMIT};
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

fn shipped(nodes: u64, max_n: usize) {
    println!("| shipped formation | n | status | certified gap | boxes | time (s) |");
    println!("|---|---|---|---|---|---|");
    let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../formations");
    let mut paths: Vec<_> = std::fs::read_dir(shipped)
        .expect("the repository's formations/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    for p in paths {
        let text = std::fs::read_to_string(&p).expect("readable formation");
        let name = p.file_stem().map(|s| s.to_string_lossy().into_owned());
        let name = name.unwrap_or_default();
        let f = Formation::from_json_str(&text, &p.display().to_string(), &name)
            .expect("shipped formations are valid");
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

fn main() {
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    let full = var("CERTIFY_FULL").is_some_and(|v| v != 0);
    let nodes = var("CERTIFY_NODES").unwrap_or(DEFAULT_NODE_LIMIT);
    let sample = var("CERTIFY_SAMPLE").unwrap_or(1) as usize;
    let (max_shipped, top) = if full { (usize::MAX, 8) } else { (7, 5) };
    shipped(nodes, max_shipped);
    family(Lattice::Triangular, "polyhex", 3..=top, nodes, sample);
    family(Lattice::Square, "polyomino", 3..=top.min(7), nodes, sample);
}
