//! Criterion benchmarks of the dynamic plant: 60 s of the 2×3 rectangle driven by Ω = M V(t) of a
//! figure-eight-like twist at 100 Hz (6,000 control periods, 30,000 physics steps at 500 Hz), and
//! 160 s of a hexagon ring of six modules carrying a cylinder (80,000 physics steps with contacts).

use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, TAU};
use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use omniform::kinematics;
use omniform::physics::{DynamicStructure, ObjectShape, ObjectSpec, PhysicsSettings};

const R: f64 = 0.028;
const DT: f64 = 0.01;

/// A figure-eight-like structure-frame twist (m/s, m/s, rad/s) at time `t` s.
fn figure_eight(t: f64) -> [f64; 3] {
    let w = TAU / 20.0;
    [
        0.04 * (w * t).cos(),
        0.03 * (2.0 * w * t).cos(),
        0.15 * (w * t).sin(),
    ]
}

/// Runs `periods` control periods of `plant` with setpoints M·twist(t); returns the electrical energy, J.
fn run(
    mut plant: DynamicStructure,
    p: &[[f64; 2]],
    th: &[f64],
    periods: usize,
    twist: impl Fn(f64) -> [f64; 3],
) -> f64 {
    let mut w = vec![0.0; p.len()];
    let mut energy = 0.0;
    for k in 0..periods {
        kinematics::wheel_speeds(p, th, R, twist(k as f64 * DT), &mut w);
        energy += plant
            .advance(&w, DT)
            .expect("valid setpoints")
            .figures
            .electrical_energy;
    }
    energy
}

fn physics_benches(c: &mut Criterion) {
    let settings = PhysicsSettings::default();
    let mut rect = Vec::new();
    for y in [-0.05, 0.05] {
        for x in [-0.1, 0.0, 0.1] {
            rect.push([x, y]);
        }
    }
    // Headings near the rectangle's optimum (degrees 120, 0, 60, 60, 180, 120).
    let rect_headings: Vec<f64> = [120.0f64, 0.0, 60.0, 60.0, 180.0, 120.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let ring: Vec<[f64; 2]> = (0..6)
        .map(|k| {
            let a = k as f64 * FRAC_PI_3;
            [0.1 * a.cos(), 0.1 * a.sin()]
        })
        .collect();
    let ring_headings: Vec<f64> = (0..6).map(|k| k as f64 * FRAC_PI_3 + FRAC_PI_2).collect();
    let cylinder = ObjectSpec {
        shape: ObjectShape::Cylinder { radius: 0.04 },
        mass: 0.3,
        ground_friction: 0.4,
        pose: [0.0; 3],
    };
    let mut group = c.benchmark_group("physics");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    group.bench_function("rectangle_60s_figure_eight", |b| {
        b.iter(|| {
            let plant =
                DynamicStructure::new(&rect, &rect_headings, R, &settings, [0.0; 3], 0.0, None)
                    .expect("valid structure");
            black_box(run(plant, &rect, &rect_headings, 6000, figure_eight))
        })
    });
    group.bench_function("ring_cylinder_160s", |b| {
        b.iter(|| {
            let plant = DynamicStructure::new(
                &ring,
                &ring_headings,
                R,
                &settings,
                [0.0; 3],
                0.0,
                Some(cylinder.clone()),
            )
            .expect("valid structure");
            black_box(run(plant, &ring, &ring_headings, 16000, |t| {
                [
                    0.04 * (TAU * t / 80.0).cos(),
                    0.04 * (TAU * t / 80.0).sin(),
                    0.0,
                ]
            }))
        })
    });
    group.finish();
}

criterion_group!(benches, physics_benches);
criterion_main!(benches);
