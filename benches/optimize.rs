//! Criterion benchmarks of the full default optimization: the 2×3 rectangle, a compact
//! 50-module disc, compact discs of 1,000 and 10,000 modules (the large-formation budget), and a
//! sweep over every free polyhex of 3..=6 modules.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use omniform::formation::families::{compact_disc, grid};
use omniform::optimize::{optimize, OptimizeSettings};
use omniform::sweep::enumerate::{centers, free_shapes, Lattice};
use omniform::{Formation, Objective};

/// A compact 50-module disc (hexdisc(3) plus 13 sites of the next ring).
fn disc50() -> Formation {
    compact_disc(50).expect("the 50 nearest sites form a valid formation")
}

fn objective_of(f: &Formation) -> Objective {
    Objective::new(&f.positions(), f.wheel_radius)
}

fn optimize_benches(c: &mut Criterion) {
    let options = OptimizeSettings::default();

    let mut group = c.benchmark_group("optimize");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    let rect = objective_of(&grid(2, 3).expect("grid(2, 3) is valid"));
    group.bench_function("grid-2x3", |b| {
        b.iter(|| optimize(black_box(&rect), &options))
    });
    // Slow cases use flat sampling: the same iteration count in every sample (linear sampling
    // would run 1 + 2 + … + 10 = 55 iterations at least).
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .measurement_time(Duration::from_secs(5));
    let disc = objective_of(&disc50());
    group.bench_function("disc-50", |b| {
        b.iter(|| optimize(black_box(&disc), &options))
    });
    // Large formations: a few seconds per optimization, so the fewest samples criterion takes.
    group.measurement_time(Duration::from_secs(20));
    for n in [1_000, 10_000] {
        let disc = objective_of(&compact_disc(n).expect("a compact disc is a valid formation"));
        group.bench_function(format!("disc-{n}"), |b| {
            b.iter(|| optimize(black_box(&disc), &options))
        });
    }
    group.finish();

    // Formations are built once; the timed loop optimizes all of them in order.
    let shapes: Vec<Objective> = (3..=6)
        .flat_map(|n| free_shapes(Lattice::Triangular, n))
        .map(|cells| {
            let f = Formation::from_centers("polyhex", &centers(Lattice::Triangular, &cells, 0.1))
                .expect("every polyhex is a valid formation");
            objective_of(&f)
        })
        .collect();
    eprintln!("sweep/polyhex-n3..6: {} free polyhexes", shapes.len());
    let mut sweep = c.benchmark_group("sweep");
    sweep
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        // One sweep (~2 s) per sample; criterion may note that 10 samples need a little more.
        .measurement_time(Duration::from_secs(10));
    sweep.bench_function("polyhex-n3..6", |b| {
        b.iter(|| {
            shapes
                .iter()
                .map(|o| optimize(black_box(o), &options).objective)
                .sum::<f64>()
        })
    });
    sweep.finish();
}

criterion_group!(benches, optimize_benches);
criterion_main!(benches);
