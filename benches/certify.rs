//! Figures of the branch-and-bound certificate (`optimize --certify`), printed as a table: status,
//! certified gap, boxes and time for every shipped formation, and the share of free polyhexes and
//! polyominoes proven per n. Not criterion: each row is one deterministic run (the node counts are
//! exact, the times are wall clock on one thread).
//!
//! `cargo bench --bench certify` (all rows); `-- --quick` stops at polyhexes n ≤ 5 and
//! polyominoes n ≤ 5. Set `CERTIFY_NODES` to change the node limit (default 20,000 per shape in
//! the families, the library default for the shipped formations).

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

fn shipped(nodes: u64) {
    println!("| shipped formation | n | status | certified gap | boxes | time (s) |");
    println!("|---|---|---|---|---|---|");
    let mut paths: Vec<_> = std::fs::read_dir("formations")
        .expect("run from the repository root")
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
        let (status, gap, boxes, t) = certified(&f, nodes);
        println!(
            "| {name} | {} | {} | {gap:.2e} | {boxes} | {t:.2} |",
            f.len(),
            status.name()
        );
    }
}

fn family(lattice: Lattice, label: &str, ns: std::ops::RangeInclusive<usize>, nodes: u64) {
    println!("| {label} n | shapes | proven | time (s) |");
    println!("|---|---|---|---|");
    for n in ns {
        let start = Instant::now();
        let shapes = free_shapes(lattice, n);
        let proven = shapes
            .iter()
            .filter(|cells| {
                let f = Formation::from_centers("shape", &centers(lattice, cells, 0.1))
                    .expect("lattice animals are valid formations");
                certified(&f, nodes).0 == CertificateStatus::Proven
            })
            .count();
        let t = start.elapsed().as_secs_f64();
        println!("| {n} | {} | {proven} | {t:.1} |", shapes.len());
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let env_nodes = std::env::var("CERTIFY_NODES")
        .ok()
        .and_then(|v| v.parse().ok());
    shipped(env_nodes.unwrap_or(DEFAULT_NODE_LIMIT));
    let nodes = env_nodes.unwrap_or(20_000);
    let top = if quick { 5 } else { 8 };
    family(Lattice::Triangular, "polyhex", 3..=top, nodes);
    family(Lattice::Square, "polyomino", 3..=top.min(7), nodes);
}
