//! The optimizer's quality bar: closed-form optima are reached exactly, and on irregular
//! formations the default run matches a much longer search (10× the starts, other seeds) to 1e-6.

use omniform::formation::{families, Formation};
use omniform::optimize::floor::FloorProblem;
use omniform::optimize::sqp::Sqp;
use omniform::optimize::{kink, optimize, OptimizeSettings};
use omniform::Objective;

/// A connected polyhex of n modules grown from `seed` by a fixed linear congruential sequence.
fn grown_polyhex(n: usize, seed: u64) -> Formation {
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = |m: usize| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) as usize) % m
    };
    let dirs = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1)];
    let mut cells: Vec<(i64, i64)> = vec![(0, 0)];
    while cells.len() < n {
        let c = cells[next(cells.len())];
        let d = dirs[next(6)];
        let nc = (c.0 + d.0, c.1 + d.1);
        if !cells.contains(&nc) {
            cells.push(nc);
        }
    }
    let centers: Vec<[f64; 2]> = cells
        .iter()
        .map(|&(q, r)| families::axial_to_xy(q, r))
        .collect();
    Formation::from_centers(&format!("polyhex-{n}-{seed}"), &centers).unwrap()
}

fn objective_of(f: &Formation) -> Objective {
    Objective::new(&f.positions(), f.wheel_radius)
}

#[test]
fn closed_form_optima_reach_the_lower_bound() {
    for f in [
        families::ring(6).unwrap(),
        families::ring(12).unwrap(),
        families::ring(3).unwrap(),
        families::ring(24).unwrap(),
    ] {
        let s = optimize(&objective_of(&f), &OptimizeSettings::default());
        assert!(s.gap.abs() < 1e-9, "{}: gap {}", f.name, s.gap);
        assert_eq!(s.evaluation.rank, 3);
    }
}

#[test]
fn wide_rings_become_isotropic() {
    // Σ|r|² > n/2 m²: MᵀM = n/(2R²)·I is reachable, cond = 1 and f = LB.
    let f = families::ring(50).unwrap();
    let s = optimize(&objective_of(&f), &OptimizeSettings::default());
    assert!(s.gap.abs() < 1e-9, "gap {}", s.gap);
    assert!(
        (s.evaluation.cond - 1.0).abs() < 1e-9,
        "cond {}",
        s.evaluation.cond
    );
}

#[test]
fn irregular_formations_match_a_much_longer_search() {
    let mut forms = vec![
        families::grid(2, 3).unwrap(),
        families::grid(3, 4).unwrap(),
        families::hexdisc(1).unwrap(),
        families::line(4).unwrap(),
    ];
    for (n, seed) in [
        (5, 7),
        (6, 8),
        (7, 9),
        (8, 1),
        (9, 2),
        (12, 3),
        (16, 4),
        (20, 5),
        (35, 6),
    ] {
        forms.push(grown_polyhex(n, seed));
    }
    // Small shapes whose optimum sits on a kink above the energy floor (λ₁ = λ₂ > n/(2R²)).
    let s3 = 0.1 * 3f64.sqrt() / 2.0;
    for (name, c) in [
        (
            "pentomino-a",
            vec![[0.0, 0.0], [0.1, 0.0], [-0.1, 0.0], [0.0, 0.1], [0.1, -0.1]],
        ),
        (
            "pentomino-b",
            vec![[0.0, 0.0], [0.0, 0.1], [0.0, -0.1], [0.0, 0.2], [-0.1, 0.2]],
        ),
        (
            "pentomino-u",
            vec![
                [0.0, 0.0],
                [0.1, 0.0],
                [-0.1, 0.0],
                [0.1, -0.1],
                [-0.1, -0.1],
            ],
        ),
        (
            "hexomino-e6",
            vec![
                [0.0, 0.0],
                [-0.1, 0.0],
                [-0.2, 0.0],
                [-0.25, -s3],
                [-0.3, 0.0],
                [-0.35, s3],
            ],
        ),
        ("line-3", vec![[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]]),
    ] {
        forms.push(Formation::from_centers(name, &c).unwrap());
    }
    for f in &forms {
        let obj = objective_of(f);
        let default = optimize(&obj, &OptimizeSettings::default());
        let mut long = f64::INFINITY;
        for seed in [11, 12, 13] {
            let s = optimize(
                &obj,
                &OptimizeSettings {
                    starts: 80,
                    seed,
                    threads: 2,
                    ..OptimizeSettings::default()
                },
            );
            long = long.min(s.objective);
        }
        // A second search of another design: plain random multi-start of the two local polishes
        // (no Nelder-Mead, no swarm, no dual), from a fixed pseudo-random sequence.
        let floor = FloorProblem::new(&f.positions());
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..150 {
            let theta: Vec<f64> = (0..f.len())
                .map(|_| uniform() * std::f64::consts::PI)
                .collect();
            if let Some((_, v)) = kink::polish(&obj, &theta) {
                long = long.min(v);
            }
            let u: Vec<f64> = theta.iter().map(|t| 2.0 * t).collect();
            let r = Sqp::default().minimize(&floor, &u);
            if r.violation < 1e-12 {
                let t: Vec<f64> = r.u.iter().map(|u| u / 2.0).collect();
                long = long.min(obj.evaluate_svd(&t).objective);
                if let Some((_, v)) = kink::polish(&obj, &t) {
                    long = long.min(v);
                }
            }
        }
        assert!(
            default.objective <= long + 1e-6,
            "{}: default {} vs long search {} (diff {:e})",
            f.name,
            default.objective,
            long,
            default.objective - long
        );
        assert!(default.objective >= default.lower_bound);
    }
}
