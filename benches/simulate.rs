//! Criterion benchmarks of the structure simulation: 60 s of the 2×3 rectangle at 100 Hz on the
//! figure-eight (with and without recording the time series, with delay, noise and saturation,
//! and on the dynamic model),
//! and `optimize`'s quick energy check (optimal + baseline).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use omniform::formation::families::grid;
use omniform::sim::energy_check::{self, EnergyCheckLevel};
use omniform::sim::{simulate, PlantModel, SimSettings, Structure};
use omniform::trajectory::Trajectory;

fn simulate_benches(c: &mut Criterion) {
    let f = grid(2, 3).expect("grid(2, 3) is valid");
    let positions = f.positions();
    // The optimal headings of the 2×3 rectangle (degrees 120, 180, 60, 60, 0, 120).
    let headings: Vec<f64> = [120.0f64, 180.0, 60.0, 60.0, 0.0, 120.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let structure = Structure::new(&positions, &headings, f.wheel_radius).expect("full rank");
    let figure8 = Trajectory::parse("figure8").expect("built-in");
    let mut group = c.benchmark_group("simulate");
    group
        .sample_size(30)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    let recorded = SimSettings {
        duration: 60.0,
        ..SimSettings::default()
    };
    group.bench_function("rectangle_60s_100hz_recorded", |b| {
        b.iter(|| simulate(black_box(&structure), &figure8, &recorded).expect("runs"))
    });
    let bare = SimSettings {
        record: false,
        ..recorded.clone()
    };
    group.bench_function("rectangle_60s_100hz_report_only", |b| {
        b.iter(|| simulate(black_box(&structure), &figure8, &bare).expect("runs"))
    });
    let noisy = SimSettings {
        noise_position: 0.001,
        noise_heading: 0.01,
        payload_mass: 1.2,
        ..recorded.clone()
    };
    group.bench_function("rectangle_60s_100hz_noise_payload", |b| {
        b.iter(|| simulate(black_box(&structure), &figure8, &noisy).expect("runs"))
    });
    let dynamic = SimSettings {
        model: PlantModel::dynamic(),
        ..recorded.clone()
    };
    group.bench_function("rectangle_60s_dynamic_recorded", |b| {
        b.iter(|| simulate(black_box(&structure), &figure8, &dynamic).expect("runs"))
    });
    group.bench_function("energy_check_quick_rectangle", |b| {
        b.iter(|| {
            energy_check::run(
                black_box(&positions),
                &headings,
                f.wheel_radius,
                &omniform::sim::StructureBody::of(&f),
                EnergyCheckLevel::Quick,
                false,
            )
            .expect("runs")
        })
    });
    group.finish();
}

criterion_group!(benches, simulate_benches);
criterion_main!(benches);
