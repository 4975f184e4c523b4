//! Bit-for-bit tests of the fast path's kernel: the polynomial sine and cosine against the
//! formulation it replaced (the quadrant chosen by floating-point arithmetic), and the AVX2 path
//! against the portable one (sines, cosines, scaled Gram matrices, eigenvalues, evaluations) on
//! random inputs of every length up to 70, angles past the polynomial's range included.

use super::*;
use crate::objective::{Evaluation, Objective};
use rand::{Rng, SeedableRng};

/// The polynomial sine and cosine as first written: the same reduction and polynomials, the
/// quadrant k mod 4 turned into signs and a swap by exact floating-point operations.
fn sin_cos_by_float_quadrant(x: f64) -> (f64, f64) {
    let k = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let r = (x - k * P1) - k * P1T;
    let r2 = r * r;
    let poly = |c: &[f64]| c.iter().rev().fold(0.0, |acc, &ck| ck + r2 * acc);
    // The innermost step c_last + r2·0 = c_last exactly, as Horner's rule starting from c_last.
    let (sn, cs) = (r * poly(&SIN_TAYLOR), poly(&COS_TAYLOR));
    let m = ((k - 1.5) * 0.25 + ROUND) - ROUND;
    let q = k - 4.0 * m;
    let half = ((q - 0.5) * 0.5 + ROUND) - ROUND;
    let swap = q - 2.0 * half;
    let g = ((q + 0.5) * 0.5 + ROUND) - ROUND;
    let flip_c = g - 2.0 * (((g - 0.5) * 0.5 + ROUND) - ROUND);
    let (sign_s, sign_c) = (1.0 - 2.0 * half, 1.0 - 2.0 * flip_c);
    (
        sign_s * (sn * (1.0 - swap) + cs * swap),
        sign_c * (cs * (1.0 - swap) + sn * swap),
    )
}

/// The scaled Gram matrix as first written: blocks of 16 (the standard library's sine and cosine
/// for a block with a large angle), the products summed in module order.
fn gram_as_first_written(x: &[f64], y: &[f64], theta: &[f64]) -> Sym3 {
    let mut g = [0.0; 6];
    for ((tb, xb), yb) in theta.chunks(16).zip(x.chunks(16)).zip(y.chunks(16)) {
        let small = tb.iter().all(|t| t.abs() < SIN_COS_RANGE);
        for ((&t, &x), &y) in tb.iter().zip(xb).zip(yb) {
            let (s, c) = if small {
                sin_cos_by_float_quadrant(t)
            } else {
                t.sin_cos()
            };
            sym3_add_outer(&mut g, kinematics::unit_row([x, y], s, c));
        }
    }
    g
}

pub(super) fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// An angle of random magnitude (10⁻³⁰⁰ to 10⁵ rad), sign and position in its quadrant, or an
/// exact quadrant edge kπ/4 moved by a few ulp.
pub(super) fn angle(rng: &mut rand::rngs::StdRng) -> f64 {
    let x = match rng.random_range(0..4) {
        0 => (rng.random::<f64>() * 2.0 - 1.0) * 4.0,
        1 => 10f64.powf(rng.random_range(-300.0..5.0)),
        2 => {
            let k = rng.random_range(-127_000i64..127_000) as f64;
            let mut x = k * std::f64::consts::FRAC_PI_4;
            for _ in 0..rng.random_range(0..4) {
                x = x.next_up();
            }
            x
        }
        _ => rng.random_range(-SIN_COS_RANGE..SIN_COS_RANGE),
    };
    let x = if rng.random::<bool>() { -x } else { x };
    if x.abs() < SIN_COS_RANGE {
        x
    } else {
        x * 0.5
    }
}

#[test]
fn the_bitwise_quadrant_gives_the_float_quadrants_bits() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(25);
    for x in [0.0, -0.0, 1e-310, -1e-310, 99_999.999, -99_999.999]
        .into_iter()
        .chain((0..1_000_000).map(|_| angle(&mut rng)))
    {
        let (s, c) = sin_cos(x);
        let (s0, c0) = sin_cos_by_float_quadrant(x);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (s0.to_bits(), c0.to_bits()),
            "x = {x:e}"
        );
    }
}

/// Random positions (m) and headings (rad) of n modules; with `large`, one angle past the
/// polynomial's range (or a NaN) in a random module.
pub(super) fn formation(
    rng: &mut rand::rngs::StdRng,
    n: usize,
    large: bool,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * 0.6 - 0.3).collect();
    let y: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * 0.6 - 0.3).collect();
    let mut theta: Vec<f64> = (0..n).map(|_| angle(rng)).collect();
    if large && n > 0 {
        let i = rng.random_range(0..n);
        theta[i] = [2.5e5, -1e5, 3.5e7, f64::NAN][rng.random_range(0..4)];
    }
    (x, y, theta)
}

#[test]
fn the_portable_gram_is_the_first_written_one_bit_for_bit() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(26);
    for n in 0..=70 {
        for k in 0..40 {
            let (x, y, theta) = formation(&mut rng, n, k % 4 == 3);
            let (a, b) = (
                scaled_gram_portable(&x, &y, &theta),
                gram_as_first_written(&x, &y, &theta),
            );
            assert_eq!(bits(&a), bits(&b), "n {n}: {theta:?}");
        }
    }
}

#[test]
fn the_avx2_path_gives_the_portable_paths_bits() {
    if !avx2_available() {
        eprintln!("this CPU has no AVX2: only the portable path runs here");
        return;
    }
    let mut rng = rand::rngs::StdRng::seed_from_u64(27);
    for n in 0..=70 {
        for k in 0..40 {
            let (x, y, theta) = formation(&mut rng, n, k % 4 == 3);
            let portable = scaled_gram_portable(&x, &y, &theta);
            assert_eq!(
                bits(&scaled_gram(true, &x, &y, &theta)),
                bits(&portable),
                "n {n}"
            );
            assert_eq!(
                bits(&gram_eigenvalues(true, &x, &y, &theta)),
                bits(&gram_eigenvalues(false, &x, &y, &theta)),
                "n {n}"
            );
            assert_eq!(
                bits(&gram_eigenvalues(false, &x, &y, &theta)),
                bits(&sym3_eigenvalues(portable)),
                "n {n}"
            );
            let (mut s, mut c) = (vec![0.0; n], vec![0.0; n]);
            sin_cos_many(&theta, &mut s, &mut c);
            for i in 0..n {
                let (s0, c0) = crate::optimize::sin_cos(theta[i]);
                assert_eq!(
                    (s[i].to_bits(), c[i].to_bits()),
                    (s0.to_bits(), c0.to_bits())
                );
            }
        }
    }
}

pub(super) fn evaluation_bits(e: &Evaluation) -> (u64, u64, u64, u64, usize) {
    (
        e.objective.to_bits(),
        e.cond.to_bits(),
        e.sigma_max.to_bits(),
        e.sigma_min.to_bits(),
        e.rank,
    )
}

#[test]
fn evaluations_are_the_same_on_both_paths_near_rank_loss_too() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(28);
    for n in 3..=60 {
        let (x, y, mut theta) = formation(&mut rng, n, false);
        let positions: Vec<[f64; 2]> = x.iter().zip(&y).map(|(&x, &y)| [x, y]).collect();
        let fast = Objective::new(&positions, 0.028);
        let mut portable = fast.clone();
        portable.avx2 = false;
        for k in 0..200 {
            // Every 4th: all headings nearly parallel (M nearly rank 2).
            if k % 4 == 0 {
                let base = angle(&mut rng);
                for t in theta.iter_mut() {
                    *t = base + 1e-7 * (rng.random::<f64>() - 0.5);
                }
            } else {
                theta.iter_mut().for_each(|t| *t = angle(&mut rng));
            }
            let (a, b) = (fast.evaluate(&theta), portable.evaluate(&theta));
            assert_eq!(evaluation_bits(&a), evaluation_bits(&b), "n {n}: {theta:?}");
            assert_eq!(a.method, b.method);
        }
    }
}
