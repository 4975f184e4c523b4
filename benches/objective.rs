//! Criterion benchmarks of one objective evaluation: the fast Gram path (`evaluate`, on AVX2 where
//! the CPU has it, with the portable path's bits) and the one-sided Jacobi SVD (`evaluate_svd`),
//! for the 2×3 rectangle (n = 6) and a compact 50-module disc; and 64 evaluations as one batch
//! (`values`, four vectors per AVX2 lane set) against 64 single evaluations in a loop.

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use omniform::formation::families::{compact_disc, grid};
use omniform::objective::Method;
use omniform::{Formation, Objective};

/// A compact 50-module disc (hexdisc(3) plus 13 sites of the next ring).
fn disc50() -> Formation {
    compact_disc(50).expect("the 50 nearest sites form a valid formation")
}

/// Deterministic headings in general position (golden-ratio sequence over [0, π)).
fn headings(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| ((i as f64 + 1.0) * 0.618_033_988_749_895).fract() * PI)
        .collect()
}

/// Heading vectors per iteration of the batch benchmarks.
const BATCH: usize = 64;

/// [`headings`] shifted by 0.01·k rad (every one on the fast path).
fn headings_shifted(n: usize, k: usize) -> Vec<f64> {
    headings(n).iter().map(|t| t + 0.01 * k as f64).collect()
}

fn objective_benches(c: &mut Criterion) {
    let cases = [
        ("n6", grid(2, 3).expect("grid(2, 3) is valid")),
        ("n50", disc50()),
    ];
    for (label, formation) in &cases {
        let obj = Objective::new(&formation.positions(), formation.wheel_radius);
        let theta = headings(formation.len());
        let e = obj.evaluate(&theta);
        assert_eq!(
            e.method,
            Method::Gram,
            "{label}: benchmark headings must take the fast path ({e:?})"
        );

        let mut fast = c.benchmark_group("objective/fast");
        fast.bench_function(*label, |b| {
            b.iter(|| black_box(&obj).evaluate(black_box(&theta)))
        });
        fast.finish();

        // Throughput: 64 heading vectors per iteration (criterion reports the time per 64; the
        // per-evaluation figure is that over 64), next to 64 single evaluations in a loop.
        let batch: Vec<Vec<f64>> = (0..BATCH)
            .map(|k| headings_shifted(formation.len(), k))
            .collect();
        assert!(
            batch.iter().all(|t| obj.evaluate(t).method == Method::Gram),
            "{label}: batch headings must take the fast path"
        );
        let mut out = vec![0.0; BATCH];
        let mut many = c.benchmark_group("objective/batch64");
        many.bench_function(*label, |b| {
            b.iter(|| black_box(&obj).values(black_box(&batch), &mut out))
        });
        many.finish();
        let mut looped = c.benchmark_group("objective/loop64");
        looped.bench_function(*label, |b| {
            b.iter(|| {
                for (o, t) in out.iter_mut().zip(black_box(&batch)) {
                    *o = black_box(&obj).value(t);
                }
            })
        });
        looped.finish();

        let mut svd = c.benchmark_group("objective/svd");
        svd.bench_function(*label, |b| {
            b.iter(|| black_box(&obj).evaluate_svd(black_box(&theta)))
        });
        svd.finish();
    }
}

criterion_group!(benches, objective_benches);
criterion_main!(benches);
