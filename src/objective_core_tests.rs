//! Tests of the objective's remaining parts against closed forms and independent computations:
//! the σ-weight, reordering, the lower-bound pieces, the scaled Gram matrix, the SVD values, the
//! gradient's degenerate cases and the block sine/cosine dispatch.

use super::*;
use crate::formation::families;
use std::f64::consts::FRAC_PI_2;

const R: f64 = 0.028;

/// An irregular five-module formation (points of a spiral, off the origin) and generic headings (rad).
fn irregular() -> (Vec<[f64; 2]>, Vec<f64>) {
    let pos = (0..5)
        .map(|i| {
            let (r, a) = (0.04 + 0.025 * i as f64, 2.4 * i as f64);
            [r * a.cos() - 0.01, r * a.sin() + 0.02]
        })
        .collect();
    (pos, vec![0.35, -1.05, 1.45, 0.65, -0.2])
}

#[test]
fn the_sigma_weight_must_be_finite_and_positive_and_weights_sigma_max_squared() {
    let (pos, th) = irregular();
    for bad in [0.0, -0.5, f64::NAN, f64::INFINITY] {
        let err = Objective::new(&pos, R).with_sigma_weight(bad).unwrap_err();
        assert!(matches!(err, ObjectiveError::SigmaWeight(w) if w.to_bits() == bad.to_bits()));
    }
    let w = 0.37;
    let obj = Objective::new(&pos, R).with_sigma_weight(w).unwrap();
    assert_eq!(obj.sigma_weight(), w);
    let e = obj.evaluate_svd(&th);
    assert_eq!(e.objective, e.cond + w * (e.sigma_max * e.sigma_max));
    assert_eq!(obj.value(&th), obj.evaluate(&th).objective);
    assert_eq!(obj.penalized(&th), obj.value(&th));
    let lb = cond_floor(&pos) + w * energy_floor(pos.len(), R);
    assert_eq!(obj.lower_bound(), lb);
}

#[test]
fn reordering_permutes_the_modules_and_keeps_the_weight() {
    let (pos, th) = irregular();
    let order = [3, 0, 4, 1, 2];
    for w in [1.0, 2.5] {
        let obj = Objective::new(&pos, R).with_sigma_weight(w).unwrap();
        let re = obj.reordered(&order);
        let picked: Vec<[f64; 2]> = order.iter().map(|&i| pos[i]).collect();
        assert_eq!(re.positions(), picked);
        assert_eq!((re.sigma_weight(), re.wheel_radius()), (w, R));
        assert_eq!(re.lower_bound(), weighted_lower_bound(&picked, R, w));
        let th_re: Vec<f64> = order.iter().map(|&i| th[i]).collect();
        let (a, b) = (obj.evaluate_svd(&th), re.evaluate_svd(&th_re));
        assert!(
            (a.objective - b.objective).abs() < 1e-9 * a.objective,
            "w {w}"
        );
    }
}

#[test]
fn the_lower_bound_pieces_are_their_closed_forms() {
    // Small formation: the cond floor √(n / (2Σ|r|²)) is above 1.
    let (pos, _) = irregular();
    let rho2: f64 = pos.iter().map(|p| p[0].hypot(p[1]).powi(2)).sum();
    let cf = (5.0 / (2.0 * rho2)).sqrt();
    assert!(cf > 1.0 && (cond_floor(&pos) - cf).abs() < 1e-12 * cf);
    // Wide formation: the floor is 1.
    assert_eq!(cond_floor(&[[3.0, 0.0], [0.0, -3.0], [-2.0, 2.0]]), 1.0);
    // Every module on the origin (or none at all): ∞.
    assert_eq!(cond_floor(&[[0.0, 0.0]; 4]), f64::INFINITY);
    assert_eq!(cond_floor(&[]), f64::INFINITY);
    let ef = energy_floor(5, R);
    assert!((ef - 2.5 / (R * R)).abs() < 1e-12 * ef);
    assert!((lower_bound(&pos, R) - (cf + ef)).abs() < 1e-12 * ef);
    let w = 3.5;
    assert!((weighted_lower_bound(&pos, R, w) - (cf + w * ef)).abs() < 1e-12 * ef);
}

#[test]
fn the_scaled_gram_is_r_squared_m_transpose_m_and_feeds_the_fast_path() {
    let (pos, th) = irregular();
    let obj = Objective::new(&pos, R);
    let want = kinematics::gram(&pos, &th, R);
    let g = obj.scaled_gram(&th);
    for k in 0..6 {
        let w = R * R * want[k];
        assert!(
            (g[k] - w).abs() < 1e-14 * w.abs().max(1.0),
            "g[{k}] {} vs {w}",
            g[k]
        );
    }
    // More than one block of angles.
    let f = families::hexdisc(2).unwrap();
    let th: Vec<f64> = (0..f.len()).map(|i| 0.3 + 0.77 * i as f64).collect();
    let (g, want) = (
        Objective::new(&f.positions(), f.wheel_radius).scaled_gram(&th),
        kinematics::gram(&f.positions(), &th, f.wheel_radius),
    );
    let rr = f.wheel_radius * f.wheel_radius;
    for k in 0..6 {
        assert!((g[k] - rr * want[k]).abs() < 1e-13 * (rr * want[k]).abs().max(1.0));
    }
    let e = obj.evaluate(&th_of(&obj));
    assert_eq!(e.method, Method::Gram, "{e:?}");
}

/// Tangential headings of the objective's modules (well conditioned for `irregular`).
fn th_of(obj: &Objective) -> Vec<f64> {
    obj.positions()
        .iter()
        .map(|p| p[1].atan2(p[0]) + FRAC_PI_2)
        .collect()
}

#[test]
fn singular_values_are_the_square_roots_of_the_gram_eigenvalues() {
    let (pos, th) = irregular();
    let obj = Objective::new(&pos, R);
    let s = obj.singular_values(&th);
    let l = crate::linalg::sym3_eigenvalues(kinematics::gram(&pos, &th, R));
    for k in 0..3 {
        assert!(
            (s[k] - l[k].sqrt()).abs() < 1e-9 * s[0],
            "σ{k} {s:?} vs {l:?}"
        );
    }
    // Fewer than three rows: no three singular values, so NaN and rank 0.
    let two = Objective::new(&pos[..2], R);
    assert!(two.singular_values(&th[..2]).iter().all(|s| s.is_nan()));
    let e = two.evaluate_svd(&th[..2]);
    assert_eq!((e.rank, e.objective), (0, f64::INFINITY));
}

#[test]
fn the_gradient_with_a_weight_matches_a_directional_difference() {
    // g·d against (f(θ + hd) − f(θ − hd)) / 2h along a direction d that moves every heading.
    let (pos, th) = irregular();
    let obj = Objective::new(&pos, R).with_sigma_weight(0.37).unwrap();
    let g = obj.gradient(&th).unwrap();
    assert_eq!(g.len(), th.len());
    let d = [0.6, -0.3, 0.45, 0.2, -0.55];
    let h = 1e-6;
    let at = |s: f64| -> Vec<f64> { th.iter().zip(d).map(|(t, d)| t + s * d).collect() };
    let f = |t: &[f64]| obj.evaluate_svd(t).objective;
    let fd = (f(&at(h)) - f(&at(-h))) / (2.0 * h);
    let gd: f64 = g.iter().zip(d).map(|(g, d)| g * d).sum();
    assert!(
        (fd - gd).abs() < 1e-5 * (1.0 + fd.abs()),
        "fd {fd} vs g·d {gd}"
    );
    // The weight enters: the unweighted gradient is another vector.
    let g1 = Objective::new(&pos, R).gradient(&th).unwrap();
    assert!(g
        .iter()
        .zip(&g1)
        .any(|(a, b)| (a - b).abs() > 1e-3 * b.abs()));
}

#[test]
fn the_gradient_is_none_at_a_double_or_a_zero_singular_value() {
    // The tangential hexagon ring has σ₁ = σ₂ (isotropic translation): not differentiable.
    let f = families::ring(6).unwrap();
    let obj = Objective::new(&f.positions(), f.wheel_radius);
    let th = th_of(&obj);
    let s = obj.singular_values(&th);
    assert!(s[0] - s[1] <= 1e-12 * s[0] && s[2] > 0.1 * s[0], "{s:?}");
    assert_eq!(obj.gradient(&th), None);
    // Parallel wheels: σ₃ = 0.
    let line = families::line(4).unwrap();
    let obj = Objective::new(&line.positions(), line.wheel_radius);
    assert_eq!(obj.gradient(&[0.0; 4]), None);
}

#[test]
fn blocks_use_the_polynomial_below_1e5_and_the_standard_library_from_it() {
    // An angle where the polynomial and std differ in the last bit tells the two apart.
    let x = (1..10_000)
        .map(|k| k as f64 * 0.0123)
        .find(|x| sin_cos(*x) != x.sin_cos())
        .expect("some angle rounds differently");
    let (mut s, mut c) = ([0.0; 2], [0.0; 2]);
    let sin_cos_block =
        |t: &[f64], s: &mut [f64], c: &mut [f64]| kernel::sin_cos_block(t, s, c, |t| t.sin_cos());
    sin_cos_block(&[x], &mut s[..1], &mut c[..1]);
    assert_eq!((s[0], c[0]), sin_cos(x), "below 1e5: the polynomial");
    for big in [1e5, -1e5, 3.5e7] {
        sin_cos_block(&[x, big], &mut s, &mut c);
        assert_eq!((s[0], c[0]), x.sin_cos(), "a block with {big}: std for all");
        assert_eq!((s[1], c[1]), big.sin_cos());
    }
}

/// |a − b| in units of the spacing of doubles at b (ulp), for b ≠ 0.
fn ulps(a: f64, b: f64) -> f64 {
    (a - b).abs() / (b.abs().next_up() - b.abs())
}

#[test]
fn polynomial_sin_cos_is_within_a_few_ulp_near_zero_and_at_quadrant_edges() {
    // Near zero sin x ≈ x: the error must be relative, not only absolute.
    for k in 1..80 {
        for x in [2f64.powi(-k), -(2f64.powi(-k)), 0.7 * 2f64.powi(-k)] {
            let (s, c) = sin_cos(x);
            assert!(ulps(s, x.sin()) <= 2.0, "sin {x:e}: {s:e} vs {:e}", x.sin());
            assert!(ulps(c, x.cos()) <= 2.0, "cos {x:e}");
        }
    }
    // Every quadrant edge kπ/4 up to |x| ≈ 1e5, and points just beside it.
    let quarter = std::f64::consts::FRAC_PI_4;
    for k in (-127_000..127_000).step_by(7) {
        for d in [0.0, 1e-9, -1e-9, 3e-3, -3e-3] {
            let x = k as f64 * quarter + d;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            let tol = 4.0 * f64::EPSILON * (1.0 + 1e-5 * x.abs());
            assert!((s - s0).abs() <= tol && (c - c0).abs() <= tol, "x = {x}");
        }
    }
}

#[test]
fn sin_cos_many_is_the_scalar_rule_angle_by_angle() {
    // Blocks of small angles (vectorized), blocks with one large angle or a NaN (angle by angle):
    // every value as `optimize::sin_cos` gives it, bit for bit.
    for n in [1, 3, 4, 7, 16] {
        let base: Vec<f64> = (0..n).map(|k| 0.37 * k as f64 - 2.0).collect();
        for odd in [None, Some(2.5e5), Some(f64::NAN), Some(-1e5)] {
            let mut t = base.clone();
            if let Some(x) = odd {
                t[n - 1] = x;
            }
            let (mut s, mut c) = (vec![0.0; n], vec![0.0; n]);
            sin_cos_many(&t, &mut s, &mut c);
            for k in 0..n {
                let (s0, c0) = crate::optimize::sin_cos(t[k]);
                assert_eq!(s[k].to_bits(), s0.to_bits(), "n {n}, {odd:?}, sin {k}");
                assert_eq!(c[k].to_bits(), c0.to_bits(), "n {n}, {odd:?}, cos {k}");
            }
        }
    }
}
