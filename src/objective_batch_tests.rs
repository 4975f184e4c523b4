//! Bit-for-bit tests of the batch: the lane-wise eigen-solve against the scalar solver (one f64
//! lane and four AVX2 lanes) on matrices of every kind the branches separate, and batches of
//! evaluations against one evaluation at a time (random, near-singular, rank-deficient,
//! NaN and out-of-range headings; n = 1 to 200; the portable path too).

use super::super::tests::{angle, bits, evaluation_bits, formation};
use super::*;
use crate::linalg::tests::with_spectrum;
use crate::linalg::{sym3_add_outer, sym3_eigenvalues, Sym3};
use crate::objective::{Objective, RANK_PENALTY};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A symmetric matrix of kind `kind % 8`: uniform entries, a Gram matrix of 1 to 7 random rows
/// (rank deficient below 3) at a random scale, a formation's scaled Gram matrix (nearly parallel
/// headings for some), double and triple spectra, diagonal and zero matrices, exact zeros, and
/// non-finite or extreme entries.
fn matrix(rng: &mut StdRng, kind: usize) -> Sym3 {
    let u = |rng: &mut StdRng| rng.random::<f64>() * 2.0 - 1.0;
    match kind % 8 {
        0 => std::array::from_fn(|_| u(rng)),
        1 => {
            let scale = 10f64.powf(rng.random_range(-5.0..5.0));
            let mut g = [0.0; 6];
            for _ in 0..rng.random_range(1..8) {
                sym3_add_outer(&mut g, [u(rng) * scale, u(rng) * scale, u(rng)]);
            }
            g
        }
        2 => {
            let n = rng.random_range(3..40);
            let (x, y, mut theta) = formation(rng, n, false);
            if rng.random::<bool>() {
                let base = theta[0];
                let spread = 10f64.powf(rng.random_range(-12.0..-2.0));
                for t in theta.iter_mut() {
                    *t = base + spread * (rng.random::<f64>() - 0.5);
                }
            }
            crate::objective::kernel::scaled_gram_portable(&x, &y, &theta)
        }
        3 => {
            let top = 10f64.powf(rng.random_range(-3.0..4.0));
            let split = [0.0, 1e-15, 1e-9, 1e-3][rng.random_range(0..4)] * top;
            let low = top * rng.random::<f64>();
            let lam = match rng.random_range(0..3) {
                0 => [top, top - split, low],
                1 => [top, low + split, low],
                _ => [top, top, top],
            };
            with_spectrum(rng, lam)
        }
        4 => {
            let d = [1.0, 2.0, 0.5][rng.random_range(0..3)];
            match rng.random_range(0..4) {
                0 => [d, 0.0, 0.0, d, 0.0, d],
                1 => [d, 0.0, 0.0, d, 0.0, 0.1],
                2 => [0.1, 0.0, 0.0, d, 0.0, d],
                _ => [0.0; 6],
            }
        }
        5 => {
            let mut a: Sym3 = std::array::from_fn(|_| u(rng));
            a[rng.random_range(0..6)] = 0.0;
            a[rng.random_range(0..6)] = 0.0;
            a
        }
        6 => {
            let mut a = with_spectrum(rng, [3.0, 2.0, 1.0]);
            a[rng.random_range(0..6)] =
                [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e300, 1e-300, -0.0]
                    [rng.random_range(0..6)];
            a
        }
        _ => {
            let scale = 10f64.powf(rng.random_range(-150.0..150.0));
            std::array::from_fn(|_| u(rng) * scale)
        }
    }
}

/// The bits of `v`, every NaN as the one quiet NaN: Rust leaves the sign and payload of a NaN
/// that an operation makes unspecified (the compiler may swap the operands of an addition), and
/// no NaN eigenvalue leaves the fast path (the evaluation takes the SVD then).
fn canonical(v: f64) -> u64 {
    if v.is_nan() {
        f64::NAN.to_bits()
    } else {
        v.to_bits()
    }
}

/// (λ₁, λ₃) of the scalar solver.
fn scalar_extremes(a: Sym3) -> [u64; 2] {
    let e = sym3_eigenvalues(a);
    [canonical(e[0]), canonical(e[2])]
}

#[test]
fn one_lane_eigenvalues_are_the_scalar_solvers_bits() {
    let mut rng = StdRng::seed_from_u64(31);
    for k in 0..400_000 {
        let a = matrix(&mut rng, k);
        let (e1, e3) = extreme_eigenvalues::<f64>(a);
        assert_eq!([canonical(e1), canonical(e3)], scalar_extremes(a), "{a:?}");
    }
}

#[cfg(target_arch = "x86_64")]
#[test]
fn four_lane_eigenvalues_are_the_scalar_solvers_bits() {
    use super::super::avx2::Avx2;
    use std::arch::x86_64::*;

    /// (λ₁, λ₃) of four matrices, one per AVX2 lane.
    #[target_feature(enable = "avx2")]
    unsafe fn four(m: [Sym3; 4]) -> [[u64; 2]; 4] {
        let a = std::array::from_fn(|e| Avx2(_mm256_set_pd(m[3][e], m[2][e], m[1][e], m[0][e])));
        let (e1, e3) = extreme_eigenvalues(a);
        let (mut l1, mut l3) = ([0.0; 4], [0.0; 4]);
        _mm256_storeu_pd(l1.as_mut_ptr(), e1.0);
        _mm256_storeu_pd(l3.as_mut_ptr(), e3.0);
        std::array::from_fn(|k| [canonical(l1[k]), canonical(l3[k])])
    }

    if !crate::objective::kernel::avx2_available() {
        eprintln!("this CPU has no AVX2: only the portable path runs here");
        return;
    }
    let mut rng = StdRng::seed_from_u64(32);
    for k in 0..100_000 {
        // Lanes of mixed kinds, so that every branch is taken by some lanes and not others.
        let m: [Sym3; 4] = std::array::from_fn(|j| matrix(&mut rng, k + 3 * j));
        // SAFETY: the CPU has AVX2, checked above.
        let got = unsafe { four(m) };
        for j in 0..4 {
            assert_eq!(got[j], scalar_extremes(m[j]), "{:?}", m[j]);
        }
    }
}

/// Heading vectors for a batch over `n` modules: random angles, nearly parallel ones (M nearly
/// rank 2: the SVD's side of the fast path's test), exactly parallel ones (rank 2), and with
/// `odd`, a NaN or an angle past the polynomial's range.
fn headings(rng: &mut StdRng, n: usize, odd: bool) -> Vec<f64> {
    let mut theta: Vec<f64> = (0..n).map(|_| angle(rng)).collect();
    match rng.random_range(0..6) {
        0 => {
            let base = angle(rng);
            let spread = 10f64.powf(rng.random_range(-12.0..-1.0));
            theta
                .iter_mut()
                .for_each(|t| *t = base + spread * (rng.random::<f64>() - 0.5));
        }
        1 => theta.iter_mut().for_each(|t| *t = 0.7),
        2 => theta
            .iter_mut()
            .for_each(|t| *t = rng.random::<f64>() * std::f64::consts::PI),
        _ => {}
    }
    if odd {
        let i = rng.random_range(0..n);
        theta[i] = [f64::NAN, 2.5e5, -1e5, f64::INFINITY][rng.random_range(0..4)];
    }
    theta
}

#[test]
fn a_batch_gives_every_vector_its_own_evaluations_bits() {
    let mut rng = StdRng::seed_from_u64(33);
    let sizes = (1..=70).chain([100, 200]);
    let mut lanes_used = 0;
    for n in sizes {
        let (x, y, _) = formation(&mut rng, n, false);
        let mut positions: Vec<[f64; 2]> = x.iter().zip(&y).map(|(&x, &y)| [x, y]).collect();
        if n % 9 == 0 {
            // A line of modules: rank M ≤ 2 at tangential-free headings along it.
            positions.iter_mut().for_each(|p| p[1] = 0.0);
        }
        let fast = Objective::new(&positions, 0.028)
            .with_sigma_weight([1.0, 0.37][n % 2])
            .unwrap();
        let mut portable = fast.clone();
        portable.avx2 = false;
        for b in 0..=9 {
            let thetas: Vec<Vec<f64>> = (0..b)
                .map(|_| {
                    let odd = rng.random_range(0..7) == 0;
                    headings(&mut rng, n, odd)
                })
                .collect();
            for obj in [&fast, &portable] {
                let mut seen = Vec::new();
                obj.evaluate_each(&thetas, |k, e| seen.push((k, e)));
                assert_eq!(seen.len(), b);
                for (j, (k, e)) in seen.iter().enumerate() {
                    let want = obj.evaluate(&thetas[*k]);
                    assert_eq!(*k, j, "in index order");
                    assert_eq!(
                        evaluation_bits(e),
                        evaluation_bits(&want),
                        "n {n}: {:?}",
                        thetas[j]
                    );
                    assert_eq!(e.method, want.method);
                }
                let (mut v, mut p) = (vec![0.0; b], vec![0.0; b]);
                obj.values(&thetas, &mut v);
                obj.penalized_values(&thetas, &mut p);
                let v0: Vec<f64> = thetas.iter().map(|t| obj.value(t)).collect();
                let p0: Vec<f64> = thetas.iter().map(|t| obj.penalized(t)).collect();
                assert_eq!(bits(&v), bits(&v0));
                assert_eq!(bits(&p), bits(&p0));
                assert!(p.iter().all(|&p| p <= RANK_PENALTY));
            }
            // The lanes really ran (where the CPU has them) for batches of in-range vectors.
            let quad: [&[f64]; 4] =
                std::array::from_fn(|k| thetas.get(k).map_or(&[][..], |t| &t[..]));
            if let Some(e) =
                crate::objective::kernel::extreme_eigenvalues_x4(fast.avx2, &fast.x, &fast.y, quad)
            {
                lanes_used += 1;
                for k in 0..4 {
                    let [e1, _, e3] = crate::objective::kernel::gram_eigenvalues(
                        false, &fast.x, &fast.y, quad[k],
                    );
                    assert_eq!(e[k].map(canonical), [e1, e3].map(canonical));
                }
            }
        }
    }
    if fast_available() {
        assert!(lanes_used > 100, "{lanes_used}");
    }
}

fn fast_available() -> bool {
    crate::objective::kernel::avx2_available()
}
