//! Small dense linear algebra, written out for the sizes this crate meets (3×3 symmetric Gram
//! matrices, systems of at most a handful of unknowns, a QR of a tall matrix with three columns).
//!
//! - [`sym3_eigenvalues`]: all three eigenvalues of a packed symmetric 3×3 matrix ([`Sym3`]) in
//!   closed form, accurate for the (near-)double eigenvalues the heading optimum produces;
//! - [`Complex`]: the few complex operations the floor problem needs;
//! - [`solve`]: Gaussian elimination with partial pivoting, Cholesky factorizations (shifted, or
//!   with a floored pivot) and their triangular solves;
//! - [`householder`]: the Householder QR of a dim × K matrix and products with Q and Qᵀ;
//! - [`svd3`]: the singular values of an n × 3 matrix by one-sided Jacobi (the result files').
//!
//! Every routine fixes its order of floating-point operations: the optimizer's results are
//! reproducible bit for bit, and changing an order here changes them. faer's SVD and nalgebra
//! remain the references (the tests compare against nalgebra on random matrices).

// Small dense linear algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

pub mod complex;
pub mod householder;
pub mod solve;
pub mod svd3;

pub use complex::Complex;
pub use householder::Householder;
pub use solve::{
    cholesky, cholesky_or_column, cholesky_solve, failed_pivot_rayleigh, gauss_solve,
    spd_solve_ridged, Pivot,
};

/// A symmetric 3×3 matrix packed as its upper triangle [a00, a01, a02, a11, a12, a22].
pub type Sym3 = [f64; 6];

/// Index into a packed [`Sym3`] of entry (i, j), for i, j < 3.
pub const SYM3_INDEX: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];

/// Adds the outer product m mᵀ to the packed symmetric `g` (entries in [`Sym3`] order).
#[inline(always)]
pub fn sym3_add_outer(g: &mut Sym3, m: [f64; 3]) {
    g[0] += m[0] * m[0];
    g[1] += m[0] * m[1];
    g[2] += m[0] * m[2];
    g[3] += m[1] * m[1];
    g[4] += m[1] * m[2];
    g[5] += m[2] * m[2];
}

/// The packed symmetric matrix as a nalgebra 3×3 matrix (for inverses and decompositions).
pub fn sym3_to_matrix(a: &Sym3) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::from_fn(|i, j| a[SYM3_INDEX[i][j]])
}

/// The product A x of a packed symmetric 3×3 matrix and a 3-vector.
#[inline]
pub fn sym3_mul(a: &Sym3, x: [f64; 3]) -> [f64; 3] {
    let [a00, a01, a02, a11, a12, a22] = *a;
    [
        a00 * x[0] + a01 * x[1] + a02 * x[2],
        a01 * x[0] + a11 * x[1] + a12 * x[2],
        a02 * x[0] + a12 * x[1] + a22 * x[2],
    ]
}

/// The cross product a × b of two 3-vectors.
#[inline]
pub fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The dot product a · b of two 3-vectors, summed left to right.
#[inline]
pub fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Eigenvalues λ₁ ≥ λ₂ ≥ λ₃ of the symmetric 3×3 matrix [a00, a01, a02, a11, a12, a22].
///
/// The trigonometric (Cardano) form gives the root that is well separated — λ₁ when the
/// angle φ = acos(det(B)/2)/3 is below π/6, else λ₃ — to a few ε·‖A‖ (the acos is
/// ill-conditioned only for the coalescing pair). Its eigenvector v is the largest cross product of
/// two rows of A − λI; the other two eigenvalues are those of A compressed to v⊥, a 2×2 problem
/// whose half-difference √(h² + c01²) stays accurate when they coincide (as λ₁ and λ₂ do at the
/// optimum of f).
#[inline]
pub fn sym3_eigenvalues(a: Sym3) -> [f64; 3] {
    sym3_eigenvalues_inline(a)
}

/// [`sym3_eigenvalues`], always inlined (for a hot loop that keeps `a` in registers).
#[inline(always)]
pub fn sym3_eigenvalues_inline(a: Sym3) -> [f64; 3] {
    let [a00, a01, a02, a11, a12, a22] = a;
    let q = (a00 + a11 + a22) / 3.0;
    let (b00, b11, b22) = (a00 - q, a11 - q, a22 - q);
    let p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12);
    if p2 <= (f64::EPSILON * q).powi(2) {
        return [q, q, q];
    }
    let p = (p2 / 6.0).sqrt();
    let det_b = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02);
    let r = (det_b / (2.0 * p * p * p)).clamp(-1.0, 1.0);
    let top_isolated = r >= 0.0;
    let c = isolated_cosine(r.abs());
    let lam = if top_isolated {
        q + 2.0 * p * c
    } else {
        q - 2.0 * p * c
    };
    let (hi, lo) = remaining_pair(&a, q, lam);
    if top_isolated {
        [lam, hi, lo]
    } else {
        [hi, lo, lam]
    }
}

/// The root c ∈ [√3/2, 1] of 4c³ − 3c = r for r ∈ [0, 1] (c = cos φ of the isolated eigenvalue).
///
/// The roots of the scaled characteristic polynomial are q + 2p·c with 4c³ − 3c = r (c = cos φ,
/// cos(φ ± 2π/3)). The isolated one is the largest when r ≥ 0 (φ < π/6), else the smallest; by
/// symmetry c(−r) = −c(r), so this solves for |r| on [√3/2, 1]: a degree-5 least-squares fit of
/// c(|r|) (error < 6e-7) and one Halley step (cubic convergence, to rounding), cheaper than acos
/// and cos.
#[inline(always)]
fn isolated_cosine(ar: f64) -> f64 {
    let mut c = 0.866_025_975_118_050_2
        + ar * (0.166_622_688_717_669_1
            + ar * (-0.047_554_202_376_050_105
                + ar * (0.021_978_823_880_043_387
                    + ar * (-0.009_054_930_881_651_118 + ar * 0.001_982_080_980_308_356_4))));
    let f = c * (4.0 * c * c - 3.0) - ar;
    let fp = 12.0 * c * c - 3.0;
    c -= 2.0 * f * fp / (2.0 * fp * fp - f * 24.0 * c);
    c
}

/// The two eigenvalues of `a` other than the isolated `lam`, larger first (q = tr a / 3).
#[inline(always)]
fn remaining_pair(a: &Sym3, q: f64, lam: f64) -> (f64, f64) {
    let v = null_vector(a, lam);
    let vv = dot3(v, v);
    if vv > 0.0 && vv.is_finite() {
        // Orthogonal basis (e, f) of v⊥, unnormalized: e = v × k̂ (k̂ a unit axis not close to v),
        // f = v × e, so |f|² = |v|²|e|². The 2×2 compression of A has entries eᵀAe/|e|²,
        // eᵀAf/(|e||f|), fᵀAf/|f|², and its eigenvalues are mid ± rad with mid = (tr A − λ)/2.
        let rad = if v[0] * v[0] < 0.36 * vv {
            compressed_half_gap::<0>(a, v, vv)
        } else {
            compressed_half_gap::<1>(a, v, vv)
        };
        let mid = 0.5 * (3.0 * q - lam);
        (mid + rad, mid - rad)
    } else {
        // A − λI has rank ≤ 1: the other two eigenvalues coincide.
        let other = 0.5 * (3.0 * q - lam);
        (other, other)
    }
}

/// An eigenvector of `a` for its isolated eigenvalue `lam` (unnormalized): the largest cross
/// product of two rows of A − λI, the first of equals.
#[inline(always)]
fn null_vector(a: &Sym3, lam: f64) -> [f64; 3] {
    let [a00, a01, a02, a11, a12, a22] = *a;
    let r0 = [a00 - lam, a01, a02];
    let r1 = [a01, a11 - lam, a12];
    let r2 = [a02, a12, a22 - lam];
    let mut v = cross3(r0, r1);
    for c in [cross3(r0, r2), cross3(r1, r2)] {
        if dot3(c, c) > dot3(v, v) {
            v = c;
        }
    }
    v
}

/// The half-difference rad = √(h² + c01²) of the eigenvalues of A compressed to v⊥ (|v|² = `vv`,
/// finite and > 0), from e = v × k̂ with k̂ the unit axis `Z` (0: x̂, 1: ŷ) and f = v × e.
///
/// Entry `Z` of e is zero and the others are ±entries of v, so the products with e are written
/// without their zero terms: the same values as the full products (a zero term leaves a sum
/// unchanged, up to the sign of a zero, which no result keeps: h and c01 are squared).
#[inline(always)]
fn compressed_half_gap<const Z: usize>(a: &Sym3, v: [f64; 3], vv: f64) -> f64 {
    let (e, f) = if Z == 0 {
        let e = [0.0, v[2], -v[1]];
        (e, [v[1] * e[2] - v[2] * e[1], -(v[0] * e[2]), v[0] * e[1]])
    } else {
        let e = [-v[2], 0.0, v[0]];
        (e, [v[1] * e[2], v[2] * e[0] - v[0] * e[2], -(v[1] * e[0])])
    };
    // e · b over the two entries of e other than Z, in index order.
    let dot_e = |b: [f64; 3]| {
        let (i, j) = if Z == 0 { (1, 2) } else { (0, 2) };
        e[i] * b[i] + e[j] * b[j]
    };
    let [a00, a01, a02, a11, a12, a22] = *a;
    let ae = [
        dot_e([a00, a01, a02]),
        dot_e([a01, a11, a12]),
        dot_e([a02, a12, a22]),
    ];
    let af = sym3_mul(a, f);
    let (eae, eaf, faf) = (dot_e(ae), dot_e(af), dot3(f, af));
    // rad = √(h² + c01²) with h = (eᵀAe/|e|² − fᵀAf/|f|²)/2, c01 = eᵀAf/(|e||f|), |f|² = |v|²|e|².
    let h = 0.5 * (eae * vv - faf);
    (h * h + eaf * eaf * vv).sqrt() / (vv * dot_e(e))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// [`remaining_pair`] as first written: e and f by full cross products, A e and the dot
    /// products with every term.
    fn remaining_pair_with_full_products(a: &Sym3, q: f64, lam: f64) -> (f64, f64) {
        let v = null_vector(a, lam);
        let vv = dot3(v, v);
        if !(vv > 0.0 && vv.is_finite()) {
            let other = 0.5 * (3.0 * q - lam);
            return (other, other);
        }
        let pick = if v[0] * v[0] < 0.36 * vv {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let e = cross3(v, pick);
        let f = cross3(v, e);
        let (ae, af) = (sym3_mul(a, e), sym3_mul(a, f));
        let (eae, eaf, faf) = (dot3(e, ae), dot3(e, af), dot3(f, af));
        let h = 0.5 * (eae * vv - faf);
        let rad = (h * h + eaf * eaf * vv).sqrt() / (vv * dot3(e, e));
        let mid = 0.5 * (3.0 * q - lam);
        (mid + rad, mid - rad)
    }

    #[test]
    fn the_remaining_pair_is_the_full_products_one_bit_for_bit() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(14);
        let mut cases = 0;
        for k in 0..400_000 {
            let mut a: Sym3 = std::array::from_fn(|_| rng.random::<f64>() * 2.0 - 1.0);
            match k % 4 {
                // Gram-like: a double top pair, or entries that are exactly zero.
                0 => a = with_spectrum(&mut rng, [3000.0, 3000.0 - [0.0, 1e-9, 1.0][k % 3], 40.0]),
                1 => a[1 + k % 5] = 0.0,
                2 => a = [3.0, 0.0, 0.0, 3.0, 0.0, 0.5 + (k % 7) as f64],
                _ => {}
            }
            let q = (a[0] + a[3] + a[5]) / 3.0;
            // Both isolated roots the solver may pass, and an arbitrary shift.
            let e = sym3_eigenvalues(a);
            for lam in [e[0], e[2], q + rng.random::<f64>()] {
                let (hi, lo) = remaining_pair(&a, q, lam);
                let (hi0, lo0) = remaining_pair_with_full_products(&a, q, lam);
                assert_eq!(
                    (hi.to_bits(), lo.to_bits()),
                    (hi0.to_bits(), lo0.to_bits()),
                    "{a:?} {lam}"
                );
                cases += 1;
            }
        }
        assert_eq!(cases, 1_200_000);
    }

    /// A random symmetric matrix Q diag(λ) Qᵀ with the given spectrum and a random rotation.
    pub(crate) fn with_spectrum(rng: &mut rand::rngs::StdRng, lam: [f64; 3]) -> Sym3 {
        let axis = nalgebra::Vector3::new(
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
        );
        let q = nalgebra::Rotation3::new(axis * 6.0).into_inner();
        let m = q * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::from(lam)) * q.transpose();
        [
            m[(0, 0)],
            m[(0, 1)],
            m[(0, 2)],
            m[(1, 1)],
            m[(1, 2)],
            m[(2, 2)],
        ]
    }

    fn nalgebra_eigenvalues(a: &Sym3) -> [f64; 3] {
        let mut e: Vec<f64> = sym3_to_matrix(a)
            .symmetric_eigenvalues()
            .iter()
            .copied()
            .collect();
        e.sort_by(|x, y| y.total_cmp(x));
        [e[0], e[1], e[2]]
    }

    #[test]
    fn eigenvalues_match_nalgebra_on_random_matrices() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        for _ in 0..2000 {
            let a: Sym3 = std::array::from_fn(|_| rng.random::<f64>() * 2.0 - 1.0);
            let (e, want) = (sym3_eigenvalues(a), nalgebra_eigenvalues(&a));
            let scale = want[0].abs().max(want[2].abs());
            for k in 0..3 {
                assert!(
                    (e[k] - want[k]).abs() < 1e-13 * scale,
                    "{a:?}: {e:?} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn eigenvalues_of_gram_like_matrices_with_double_roots_match_nalgebra() {
        // Spectra like MᵀM at an optimum: a double top pair far above the third eigenvalue.
        let mut rng = rand::rngs::StdRng::seed_from_u64(12);
        for k in 0..500 {
            let top = 1000.0 + 3000.0 * rng.random::<f64>();
            let split = [0.0, 1e-9, 1e-3][k % 3] * top;
            let lam = [top, top - split, 50.0 * rng.random::<f64>() + 1.0];
            let a = with_spectrum(&mut rng, lam);
            let (e, want) = (sym3_eigenvalues(a), nalgebra_eigenvalues(&a));
            for j in 0..3 {
                assert!(
                    (e[j] - want[j]).abs() < 1e-11 * top,
                    "{lam:?}: {e:?} vs {want:?}"
                );
                assert!((e[j] - lam[j]).abs() < 1e-11 * top, "{lam:?}: {e:?}");
            }
        }
    }

    #[test]
    fn eigenvalues_are_accurate_for_rotated_double_roots() {
        // Q diag(λ) Qᵀ with a double top pair and a double bottom pair, rotated off the axes.
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let (c2, s2) = (1.1f64.cos(), 1.1f64.sin());
        let q = [[c, -s * c2, s * s2], [s, c * c2, -c * s2], [0.0, s2, c2]];
        for lam in [
            [3827.0, 3827.0, 76.5],
            [3827.0, 76.5, 76.5],
            [5.0, 5.0 - 1e-7, 1.0],
        ] {
            let m = |i: usize, j: usize| (0..3).map(|k| q[i][k] * lam[k] * q[j][k]).sum::<f64>();
            let e = sym3_eigenvalues([m(0, 0), m(0, 1), m(0, 2), m(1, 1), m(1, 2), m(2, 2)]);
            for k in 0..3 {
                assert!((e[k] - lam[k]).abs() < 1e-12 * lam[0], "{e:?} vs {lam:?}");
            }
        }
    }

    #[test]
    fn eigenvalues_of_diagonal_and_double_cases() {
        let e = sym3_eigenvalues([3.0, 0.0, 0.0, 3.0, 0.0, 0.5]);
        assert!(
            (e[0] - 3.0).abs() < 1e-14 && (e[1] - 3.0).abs() < 1e-14 && (e[2] - 0.5).abs() < 1e-14
        );
        let e = sym3_eigenvalues([2.0, 0.0, 0.0, 0.1, 0.0, 0.1]);
        assert!(
            (e[0] - 2.0).abs() < 1e-14 && (e[1] - 0.1).abs() < 1e-14 && (e[2] - 0.1).abs() < 1e-14
        );
        let e = sym3_eigenvalues([1.0, 0.0, 0.0, 1.0, 0.0, 1.0]);
        assert_eq!(e, [1.0, 1.0, 1.0]);
    }

    #[test]
    fn packed_helpers_agree_with_nalgebra() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(13);
        let mut g = [0.0; 6];
        let mut want = nalgebra::Matrix3::<f64>::zeros();
        for _ in 0..5 {
            let m: [f64; 3] = std::array::from_fn(|_| rng.random::<f64>() - 0.5);
            sym3_add_outer(&mut g, m);
            let v = nalgebra::Vector3::from(m);
            want += v * v.transpose();
        }
        assert_eq!(sym3_to_matrix(&g), want, "same products, same sums");
        let x = [0.3, -1.2, 0.7];
        let ax = sym3_mul(&g, x);
        let nx = want * nalgebra::Vector3::from(x);
        let (a, b) = ([1.0, 2.0, -0.5], [0.25, -1.0, 3.0]);
        let c = nalgebra::Vector3::from(a).cross(&nalgebra::Vector3::from(b));
        for k in 0..3 {
            assert!((ax[k] - nx[k]).abs() < 1e-15);
            assert_eq!(cross3(a, b)[k], c[k]);
        }
        assert_eq!(dot3(a, b), -3.25);
    }
}
