//! Tests that pin the rank rule of [`super::numerical_rank`] and the hand-over between the fast
//! Gram path and the SVD at the rank boundary.

use super::*;

const R: f64 = 0.028;

/// n modules on the y axis, d = 0.1 m apart and centred on the origin, with headings δ·q_i where
/// q_i = 3(2i − n + 1)² − (n² − 1) is orthogonal to 1 and to the y coordinates. For δ·|q_i| < 1e-8,
/// cos θ_i = 1 and sin θ_i = θ_i exactly, so M = (1/R)[1, δq, −y] has orthogonal columns and
/// singular values (1/R)·{√n, δ‖q‖, ‖y‖}. Returns positions, headings and those three values.
fn orthogonal_column(n: usize, delta: f64) -> (Vec<[f64; 2]>, Vec<f64>, [f64; 3]) {
    let k = |i: usize| 2.0 * i as f64 - n as f64 + 1.0;
    let positions: Vec<[f64; 2]> = (0..n).map(|i| [0.0, 0.05 * k(i)]).collect();
    let q: Vec<f64> = (0..n)
        .map(|i| 3.0 * k(i) * k(i) - (n * n - 1) as f64)
        .collect();
    let headings = q.iter().map(|&q| delta * q).collect();
    let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
    let sigmas = [
        (n as f64).sqrt() / R,
        delta * norm(&mut q.iter().copied()) / R,
        norm(&mut positions.iter().map(|p| p[1])) / R,
    ];
    (positions, headings, sigmas)
}

/// The module counts the boundary tests cover.
const COUNTS: [usize; 6] = [3, 4, 5, 6, 12, 24];

/// Headings of [`orthogonal_column`] for n modules with σ_min/σ_max = `ratio` (ratio < 1e-9).
fn with_ratio(n: usize, ratio: f64) -> (Objective, Vec<f64>, [f64; 3]) {
    let (_, _, unit) = orthogonal_column(n, 1.0);
    let delta = ratio * unit[0].max(unit[2]) / unit[1];
    let (positions, headings, sigmas) = orthogonal_column(n, delta);
    (Objective::new(&positions, R), headings, sigmas)
}

#[test]
fn the_tolerance_is_max_n_3_epsilon_sigma_max() {
    // Powers of two keep n·ε·σ exact, so equality is the right test.
    let eps = 2f64.powi(-52);
    for (n, sigma) in [(3, 1.0), (4, 0.5), (7, 64.0), (24, 2.0), (100, 0.25)] {
        assert_eq!(rank_tolerance(n, sigma), n as f64 * eps * sigma, "n = {n}");
    }
    // Fewer rows than columns: max(n, 3) = 3 (the LAPACK rule takes the larger dimension).
    assert_eq!(rank_tolerance(1, 8.0), 3.0 * eps * 8.0);
    assert_eq!(rank_tolerance(2, 1.0), 3.0 * eps);
    assert_eq!(rank_tolerance(6, 0.0), 0.0);
}

#[test]
fn a_singular_value_at_the_tolerance_is_zero_and_one_ulp_above_is_not() {
    for n in [1, 2, 3, 4, 6, 12, 24, 50] {
        for sigma_max in [1.0, 61.858, 3.5e-3] {
            let tol = (n.max(3) as f64) * 2.220_446_049_250_313e-16 * sigma_max;
            let rank = |s2: f64, s3: f64| numerical_rank([sigma_max, s2, s3], n);
            assert_eq!(rank(0.5 * sigma_max, tol), 2, "n {n}: σ_min = tol");
            assert_eq!(
                rank(0.5 * sigma_max, tol.next_up()),
                3,
                "n {n}: one ulp above"
            );
            assert_eq!(
                rank(0.5 * sigma_max, tol.next_down()),
                2,
                "n {n}: one ulp below"
            );
            assert_eq!(
                rank(0.5 * sigma_max, 2.0 * tol),
                3,
                "n {n}: twice the tolerance"
            );
            assert_eq!(rank(0.5 * sigma_max, 0.5 * tol), 2, "n {n}: half of it");
            assert_eq!(rank(tol.next_up(), tol.next_up()), 3, "n {n}");
            assert_eq!(rank(tol, 0.0), 1, "n {n}: two zero singular values");
            // cond 1e7 and 1e12 are far from the tolerance: full rank.
            assert_eq!(
                rank(0.5 * sigma_max, 1e-7 * sigma_max),
                3,
                "n {n}: cond 1e7"
            );
            assert_eq!(
                rank(0.5 * sigma_max, 1e-12 * sigma_max),
                3,
                "n {n}: cond 1e12"
            );
        }
    }
    assert_eq!(numerical_rank([0.0; 3], 3), 0, "the zero matrix");
    assert_eq!(numerical_rank([f64::NAN; 3], 3), 0, "a failed SVD");
}

#[test]
fn the_orthogonal_column_has_the_singular_values_it_was_built_for() {
    for n in COUNTS {
        for ratio in [1e-7, 1e-12, 1e-15] {
            let (obj, th, want) = with_ratio(n, ratio);
            let s = obj.singular_values(&th);
            let max = want[0].max(want[2]);
            assert!((s[0] / max - 1.0).abs() < 1e-14, "n {n}: {s:?} vs {want:?}");
            // faer is accurate to a small fraction of ε·σ_max on this matrix.
            assert!(
                (s[2] - want[1]).abs() < 0.25 * f64::EPSILON * max,
                "n {n} ratio {ratio}"
            );
        }
    }
}

#[test]
fn cond_1e7_and_1e12_are_full_rank_on_both_paths() {
    for n in COUNTS {
        for cond in [1e7, 1e12] {
            let (obj, th, want) = with_ratio(n, 1.0 / cond);
            let svd = obj.evaluate_svd(&th);
            assert_eq!(
                (svd.rank, svd.method),
                (3, Method::Svd),
                "n {n} cond {cond:e}"
            );
            assert!((svd.cond / cond - 1.0).abs() < 1e-3, "n {n}: {svd:?}");
            assert_eq!(svd.objective, svd.cond + svd.sigma_max * svd.sigma_max);
            assert!((svd.sigma_min / want[1] - 1.0).abs() < 1e-3);
            // The fast path sees cond ≥ 100 and hands over to the SVD: the same evaluation.
            assert_eq!(obj.evaluate(&th), svd, "n {n} cond {cond:e}");
            assert_eq!(obj.penalized(&th), svd.objective.min(RANK_PENALTY));
        }
    }
}

#[test]
fn twice_the_tolerance_is_full_rank_and_half_of_it_is_not() {
    for n in COUNTS {
        let tol = (n.max(3) as f64) * f64::EPSILON;
        let (obj, th, _) = with_ratio(n, 2.0 * tol);
        for e in [obj.evaluate_svd(&th), obj.evaluate(&th)] {
            assert_eq!(e.rank, 3, "n {n}: {e:?}");
            assert!(
                e.objective.is_finite() && e.cond > 0.4 / tol,
                "n {n}: {e:?}"
            );
        }
        let (obj, th, _) = with_ratio(n, 0.5 * tol);
        for e in [obj.evaluate_svd(&th), obj.evaluate(&th)] {
            assert_eq!(e.rank, 2, "n {n}: {e:?}");
            assert_eq!((e.objective, e.cond), (f64::INFINITY, f64::INFINITY));
            assert!(e.sigma_min > 0.0 && e.sigma_min <= rank_tolerance(n, e.sigma_max));
        }
        assert_eq!(obj.penalized(&th), RANK_PENALTY);
    }
}

#[test]
fn exactly_parallel_wheels_are_rank_two_on_both_paths() {
    for n in COUNTS {
        let (obj, th, _) = with_ratio(n, 0.0);
        assert!(th.iter().all(|&t| t == 0.0));
        for e in [obj.evaluate_svd(&th), obj.evaluate(&th)] {
            assert_eq!((e.rank, e.method), (2, Method::Svd), "n {n}: {e:?}");
            assert!(e.objective.is_infinite() && e.cond.is_infinite());
            assert!(e.sigma_max > 0.0 && e.sigma_min <= rank_tolerance(n, e.sigma_max));
        }
    }
}

#[test]
fn the_fast_path_serves_cond_below_100_and_the_svd_above() {
    // The column of [`orthogonal_column`]: cond ∝ 1/δ for small δ, falling through 100.
    for n in [3, 6, 12] {
        let mut seen = [false; 2];
        for k in 0..400 {
            let (positions, th, _) = orthogonal_column(n, 1e-9 * 1.05f64.powi(k));
            let obj = Objective::new(&positions, R);
            let (fast, svd) = (obj.evaluate(&th), obj.evaluate_svd(&th));
            if svd.rank < 3 || svd.cond >= 1e6 {
                continue;
            }
            let margin = (svd.cond / FAST_PATH_MAX_COND).ln().abs();
            if margin < 1e-6 {
                continue;
            }
            let gram = svd.cond < FAST_PATH_MAX_COND;
            seen[gram as usize] = true;
            assert_eq!(fast.method == Method::Gram, gram, "n {n} cond {}", svd.cond);
            assert_eq!(fast.rank, 3);
            for (a, b) in [
                (fast.sigma_max, svd.sigma_max),
                (fast.sigma_min, svd.sigma_min),
            ] {
                assert!((a / b - 1.0).abs() < 1e-10, "n {n}: {fast:?} {svd:?}");
            }
            assert!((fast.objective / svd.objective - 1.0).abs() < 1e-10);
        }
        assert_eq!(seen, [true, true], "n {n}: both sides of cond 100 visited");
    }
}

#[test]
fn the_accessors_return_what_was_given() {
    let (positions, _, _) = orthogonal_column(5, 0.0);
    let obj = Objective::new(&positions, R);
    assert_eq!(
        (obj.len(), obj.is_empty(), obj.wheel_radius()),
        (5, false, R)
    );
    assert_eq!(obj.positions(), positions);
    assert!(Objective::new(&[], R).is_empty());
}
