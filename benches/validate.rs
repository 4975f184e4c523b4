//! Criterion benchmark of `check` at scale: parsing and validating a 100,000-module formation file
//! (overlaps and docks inferred through the grid hash) plus the full-rank check of its headings.

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use omniform::{report, Formation};

/// A 100,000-module square-grid patch (316 columns, d = 0.1 m, docks inferred) as file text.
fn big_file() -> String {
    let modules: Vec<String> = (0..100_000)
        .map(|k| {
            format!(
                "{{\"x\":{},\"y\":{}}}",
                0.1 * (k % 316) as f64,
                0.1 * (k / 316) as f64
            )
        })
        .collect();
    format!("{{\"name\":\"big\",\"modules\":[{}]}}", modules.join(","))
}

fn validate_benches(c: &mut Criterion) {
    let text = big_file();
    let headings: Vec<f64> = (0..100_000)
        .map(|i| ((i as f64 + 1.0) * 0.618_033_988_749_895).fract() * PI)
        .collect();
    let mut group = c.benchmark_group("validate");
    group.sample_size(10);
    group.bench_function("check_100k_modules", |b| {
        b.iter(|| {
            let f = Formation::from_json_str(black_box(&text), "big.json", "big").expect("valid");
            black_box(report::check("big.json", &f, &headings, None))
        })
    });
    group.finish();
}

criterion_group!(benches, validate_benches);
criterion_main!(benches);
