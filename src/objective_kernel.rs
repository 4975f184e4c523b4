//! The fast path's inner loop: the sines and cosines of the headings (a branch-free polynomial)
//! and the scaled Gram matrix R²·MᵀM, written once over a lane type — one `f64` (the portable
//! path, which every target runs, wasm32 included) or four in an AVX2 register (x86-64 CPUs that
//! have it, detected once per [`super::Objective`]).
//!
//! Both do the same IEEE-754 operations in the same order on every value — additions,
//! subtractions and multiplications, never a fused multiply-add — so they give the same bits
//! (the tests compare them on random inputs). The AVX2 path sums the Gram entries in module
//! order too: four modules' products are transposed so that each add takes one module.

use crate::kinematics;
use crate::linalg::{sym3_add_outer, sym3_eigenvalues, Sym3};

/// The polynomial [`sin_cos`] holds (a few ulp) for |x| below this, rad; larger angles take a
/// library function.
pub(crate) const SIN_COS_RANGE: f64 = 1e5;

/// Angles per block of the Gram sums: a block with an angle of |θ| ≥ [`SIN_COS_RANGE`] takes
/// the standard library's sine and cosine for all of its angles.
const BLOCK: usize = 16;

/// 1.5·2⁵²: (y + ROUND) − ROUND rounds y to an integer k, and y + ROUND holds k (mod 2⁵¹) in the
/// low bits of its significand.
const ROUND: f64 = 6_755_399_441_055_744.0;
/// π/2 to 33 bits (so k·P1 is exact for |k| < 2²⁰) and the rest of π/2.
const P1: f64 = 1.570_796_326_734_125_6;
const P1T: f64 = 6.077_100_506_506_192e-11;

/// Taylor coefficients of sin(r)/r in powers of r², the constant first (degree 15 in r).
const SIN_TAYLOR: [f64; 8] = [
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
];

/// Taylor coefficients of cos(r) in powers of r², the constant first (degree 16 in r).
const COS_TAYLOR: [f64; 9] = [
    1.0,
    -0.5,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
];

/// One or more f64 lanes with the operations of [`sin_cos_lanes`], each correctly rounded lane by
/// lane.
trait Lanes: Copy {
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lane-wise a + b.
    fn add(self, b: Self) -> Self;
    /// Lane-wise a − b.
    fn sub(self, b: Self) -> Self;
    /// Lane-wise a·b.
    fn mul(self, b: Self) -> Self;
    /// (sin x, cos x) from sin r (`sn`) and cos r (`cs`, > 0) where x = kπ/2 + r and
    /// `t` = x·2/π + ROUND holds k in its low bits: the quadrant k mod 4 swaps and negates them.
    /// A zero sine comes out as +0·(±1), as `sn·1 + cs·0` would give it.
    fn quadrant(t: Self, sn: Self, cs: Self) -> (Self, Self);
    /// Lane-wise a / b.
    fn div(self, b: Self) -> Self;
    /// Lane-wise √a.
    fn sqrt(self) -> Self;
    /// Lane-wise −a (the sign bit flipped).
    fn neg(self) -> Self;
    /// Lane-wise |a| (the sign bit cleared).
    fn abs(self) -> Self;
    /// Lane-wise a < b (false where either is NaN).
    fn lt(self, b: Self) -> Self::Mask;
    /// Lane-wise a ≤ b (false where either is NaN).
    fn le(self, b: Self) -> Self::Mask;
    /// Lane-wise a > b (false where either is NaN).
    fn gt(self, b: Self) -> Self::Mask;
    /// Lane-wise a ≥ b (false where either is NaN).
    fn ge(self, b: Self) -> Self::Mask;
    /// Lane-wise `m ? a : b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Lane-wise m₁ ∧ m₂.
    fn and(m1: Self::Mask, m2: Self::Mask) -> Self::Mask;
    /// A lane-wise truth value.
    type Mask: Copy;
}

impl Lanes for f64 {
    #[inline(always)]
    fn splat(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn add(self, b: f64) -> f64 {
        self + b
    }
    #[inline(always)]
    fn sub(self, b: f64) -> f64 {
        self - b
    }
    #[inline(always)]
    fn mul(self, b: f64) -> f64 {
        self * b
    }
    #[inline(always)]
    fn quadrant(t: f64, sn: f64, cs: f64) -> (f64, f64) {
        let q = t.to_bits();
        let (s, c) = if q & 1 == 1 { (cs, sn) } else { (sn, cs) };
        // The sine is negative in quadrants 2 and 3, the cosine in 1 and 2: bit 1 of q and of q + 1.
        let (neg_s, neg_c) = ((q & 2) << 62, (q.wrapping_add(1) & 2) << 62);
        (
            f64::from_bits((s + 0.0).to_bits() ^ neg_s),
            f64::from_bits((c + 0.0).to_bits() ^ neg_c),
        )
    }
    type Mask = bool;
    #[inline(always)]
    fn div(self, b: f64) -> f64 {
        self / b
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn neg(self) -> f64 {
        -self
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn lt(self, b: f64) -> bool {
        self < b
    }
    #[inline(always)]
    fn le(self, b: f64) -> bool {
        self <= b
    }
    #[inline(always)]
    fn gt(self, b: f64) -> bool {
        self > b
    }
    #[inline(always)]
    fn ge(self, b: f64) -> bool {
        self >= b
    }
    #[inline(always)]
    fn select(m: bool, a: f64, b: f64) -> f64 {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn and(m1: bool, m2: bool) -> bool {
        m1 & m2
    }
}

/// Horner's rule c₀ + z(c₁ + z(c₂ + …)) over `coefficients`, innermost first.
#[inline(always)]
fn horner<L: Lanes>(z: L, coefficients: &[f64]) -> L {
    let (&last, rest) = coefficients.split_last().expect("a coefficient");
    rest.iter()
        .rev()
        .fold(L::splat(last), |acc, &c| L::splat(c).add(z.mul(acc)))
}

/// (sin x, cos x) lane by lane for |x| < [`SIN_COS_RANGE`]: x = kπ/2 + r, |r| ≤ π/4 (k rounded by
/// the ROUND trick, π/2 in two parts), Taylor polynomials in r (truncation < 1e-16), the quadrant
/// k mod 4 from the bits of the rounding.
#[inline(always)]
fn sin_cos_lanes<L: Lanes>(x: L) -> (L, L) {
    let t = x
        .mul(L::splat(std::f64::consts::FRAC_2_PI))
        .add(L::splat(ROUND));
    let k = t.sub(L::splat(ROUND));
    let r = x.sub(k.mul(L::splat(P1))).sub(k.mul(L::splat(P1T)));
    let r2 = r.mul(r);
    let sn = r.mul(horner(r2, &SIN_TAYLOR));
    let cs = horner(r2, &COS_TAYLOR);
    L::quadrant(t, sn, cs)
}

/// (sin x, cos x) for |x| < [`SIN_COS_RANGE`] to within a few ulp, without branches.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    sin_cos_lanes(x)
}

/// Whether every angle of `theta` is within the polynomial's range (false for NaN).
#[inline(always)]
pub(super) fn in_range(theta: &[f64]) -> bool {
    // Without an early exit, so that the test vectorizes.
    theta
        .iter()
        .fold(true, |ok, t| ok & (t.abs() < SIN_COS_RANGE))
}

/// sin and cos of each angle in `theta` into `s` and `c`: the polynomial [`sin_cos`] where every
/// |θ| < [`SIN_COS_RANGE`], `fallback` (angle by angle) otherwise.
#[inline(always)]
pub(crate) fn sin_cos_block(
    theta: &[f64],
    s: &mut [f64],
    c: &mut [f64],
    fallback: impl Fn(f64) -> (f64, f64),
) {
    if in_range(theta) {
        fill(theta, s, c, sin_cos);
    } else {
        fill(theta, s, c, fallback);
    }
}

/// `rule` of each angle in `theta` into `s` and `c`.
#[inline(always)]
fn fill(theta: &[f64], s: &mut [f64], c: &mut [f64], rule: impl Fn(f64) -> (f64, f64)) {
    for ((t, s), c) in theta.iter().zip(s.iter_mut()).zip(c.iter_mut()) {
        (*s, *c) = rule(*t);
    }
}

/// The standard library's (sin, cos): the rule of a Gram block with a large angle.
#[inline]
fn std_sin_cos(t: f64) -> (f64, f64) {
    t.sin_cos()
}

/// Adds the outer products m̂ m̂ᵀ of one block of modules (positions `x`, `y` in m, headings
/// `theta` in rad) to `g`, in module order.
#[inline(always)]
fn add_block_portable(g: &mut Sym3, x: &[f64], y: &[f64], theta: &[f64]) {
    let (mut sb, mut cb) = ([0.0; BLOCK], [0.0; BLOCK]);
    let (sb, cb) = (&mut sb[..theta.len()], &mut cb[..theta.len()]);
    sin_cos_block(theta, sb, cb, std_sin_cos);
    for (((&s, &c), &x), &y) in sb.iter().zip(cb.iter()).zip(x).zip(y) {
        sym3_add_outer(g, kinematics::unit_row([x, y], s, c));
    }
}

/// R²·MᵀM = Σ m̂_i m̂_iᵀ as [g00, g01, g02, g11, g12, g22] for modules at (`x`, `y`) (m) with
/// headings `theta` (rad), on the portable path.
#[inline]
pub(super) fn scaled_gram_portable(x: &[f64], y: &[f64], theta: &[f64]) -> Sym3 {
    let mut g = [0.0; 6];
    for ((tb, xb), yb) in theta
        .chunks(BLOCK)
        .zip(x.chunks(BLOCK))
        .zip(y.chunks(BLOCK))
    {
        add_block_portable(&mut g, xb, yb, tb);
    }
    g
}

/// (sin x, cos x) of each `theta` into `s` and `c`, each exactly as [`crate::optimize`]'s scalar
/// rule gives it: the polynomial [`sin_cos`] where |x| < [`SIN_COS_RANGE`], [`crate::math`]'s
/// otherwise (a block of small angles takes the AVX2 path where the CPU has it, with the same bits).
#[inline]
pub(crate) fn sin_cos_many(theta: &[f64], s: &mut [f64], c: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if in_range(theta) && avx2_available() {
            // SAFETY: the CPU supports AVX2, checked just above.
            unsafe { avx2::sin_cos_many(theta, s, c) };
            return;
        }
    }
    sin_cos_block(theta, s, c, crate::optimize::sin_cos);
}

/// The eigenvalues λ₁ ≥ λ₂ ≥ λ₃ of [`scaled_gram`] (units of R²G), on the AVX2 path when `avx2`
/// is true (the same bits).
#[inline]
pub(super) fn gram_eigenvalues(avx2: bool, x: &[f64], y: &[f64], theta: &[f64]) -> [f64; 3] {
    #[cfg(target_arch = "x86_64")]
    {
        if avx2 {
            // SAFETY: `avx2` is true only where the CPU was found to support AVX2.
            return unsafe { avx2::gram_eigenvalues(x, y, theta) };
        }
    }
    let _ = avx2;
    sym3_eigenvalues(scaled_gram_portable(x, y, theta))
}

/// λ₁ and λ₃ of [`gram_eigenvalues`] for four heading vectors at once (each as long as `x` and
/// `y`, rad), one per AVX2 lane and with the bits of each vector's own evaluation; None when
/// `avx2` is false or an angle is outside the polynomial's range (NaN included).
#[inline]
pub(super) fn extreme_eigenvalues_x4(
    avx2: bool,
    x: &[f64],
    y: &[f64],
    theta: [&[f64]; 4],
) -> Option<[[f64; 2]; 4]> {
    #[cfg(target_arch = "x86_64")]
    {
        let fits = |t: &[f64]| t.len() == x.len() && x.len() == y.len() && in_range(t);
        if avx2 && theta.iter().all(|t| fits(t)) {
            // SAFETY: `avx2` is true only where the CPU was found to support AVX2.
            return Some(unsafe { batch::extreme_eigenvalues_x4(x, y, theta) });
        }
    }
    let _ = (avx2, x, y, theta);
    None
}

/// Whether this CPU runs the AVX2 path (asked once per objective).
#[inline]
pub(super) fn avx2_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// [`scaled_gram_portable`]'s value, on the AVX2 path when `avx2` is true (the same bits).
#[inline]
pub(super) fn scaled_gram(avx2: bool, x: &[f64], y: &[f64], theta: &[f64]) -> Sym3 {
    #[cfg(target_arch = "x86_64")]
    {
        if avx2 {
            // SAFETY: `avx2` is true only where the CPU was found to support AVX2.
            return unsafe { avx2::scaled_gram(x, y, theta) };
        }
    }
    let _ = avx2;
    scaled_gram_portable(x, y, theta)
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! Four lanes of [`Lanes`] in an AVX2 register; used only inside `#[target_feature(enable =
    //! "avx2")]` functions, which run only after the CPU was found to have AVX2.

    use super::{in_range, scaled_gram_portable, sin_cos_lanes, Lanes};
    use crate::linalg::{sym3_eigenvalues_inline, Sym3};
    use std::arch::x86_64::*;

    /// Four f64 lanes.
    #[derive(Clone, Copy)]
    pub(super) struct Avx2(pub(super) __m256d);

    // SAFETY (every `unsafe` block below): values of `Avx2` exist only inside functions compiled
    // with AVX2 enabled, which run only on CPUs that have it.
    impl Lanes for Avx2 {
        #[inline(always)]
        fn splat(v: f64) -> Avx2 {
            Avx2(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn add(self, b: Avx2) -> Avx2 {
            Avx2(unsafe { _mm256_add_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn sub(self, b: Avx2) -> Avx2 {
            Avx2(unsafe { _mm256_sub_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn mul(self, b: Avx2) -> Avx2 {
            Avx2(unsafe { _mm256_mul_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn quadrant(t: Avx2, sn: Avx2, cs: Avx2) -> (Avx2, Avx2) {
            unsafe {
                let q = _mm256_castpd_si256(t.0);
                let (one, two) = (_mm256_set1_epi64x(1), _mm256_set1_epi64x(2));
                let swap = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(q, one), one));
                let s = _mm256_blendv_pd(sn.0, cs.0, swap);
                let c = _mm256_blendv_pd(cs.0, sn.0, swap);
                let neg_s = _mm256_slli_epi64::<62>(_mm256_and_si256(q, two));
                let neg_c =
                    _mm256_slli_epi64::<62>(_mm256_and_si256(_mm256_add_epi64(q, one), two));
                let zero = _mm256_setzero_pd();
                (
                    Avx2(_mm256_xor_pd(
                        _mm256_add_pd(s, zero),
                        _mm256_castsi256_pd(neg_s),
                    )),
                    Avx2(_mm256_xor_pd(
                        _mm256_add_pd(c, zero),
                        _mm256_castsi256_pd(neg_c),
                    )),
                )
            }
        }
        type Mask = __m256d;
        #[inline(always)]
        fn div(self, b: Avx2) -> Avx2 {
            Avx2(unsafe { _mm256_div_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn sqrt(self) -> Avx2 {
            Avx2(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn neg(self) -> Avx2 {
            Avx2(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
        #[inline(always)]
        fn abs(self) -> Avx2 {
            Avx2(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn lt(self, b: Avx2) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, b.0) }
        }
        #[inline(always)]
        fn le(self, b: Avx2) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, b.0) }
        }
        #[inline(always)]
        fn gt(self, b: Avx2) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, b.0) }
        }
        #[inline(always)]
        fn ge(self, b: Avx2) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_GE_OQ>(self.0, b.0) }
        }
        #[inline(always)]
        fn select(m: __m256d, a: Avx2, b: Avx2) -> Avx2 {
            Avx2(unsafe { _mm256_blendv_pd(b.0, a.0, m) })
        }
        #[inline(always)]
        fn and(m1: __m256d, m2: __m256d) -> __m256d {
            unsafe { _mm256_and_pd(m1, m2) }
        }
    }

    /// The first `m` (1..=4) lanes of `v` from `at`, zeros in the others.
    #[inline(always)]
    unsafe fn load(v: &[f64], at: usize, m: usize) -> __m256d {
        if m == 4 {
            _mm256_loadu_pd(v[at..at + 4].as_ptr())
        } else {
            _mm256_maskload_pd(v[at..at + m].as_ptr(), first(m))
        }
    }

    /// The polynomial sine and cosine of every angle of `theta` (each |θ| < SIN_COS_RANGE) into
    /// `s` and `c`, four at a time.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn sin_cos_many(theta: &[f64], s: &mut [f64], c: &mut [f64]) {
        let n = theta.len().min(s.len()).min(c.len());
        for at in (0..n).step_by(4) {
            let m = (n - at).min(4);
            let (sn, cs) = sin_cos_lanes(Avx2(load(theta, at, m)));
            store(s, at, m, sn.0);
            store(c, at, m, cs.0);
        }
    }

    /// The lanes whose index is below `m` (1..=4), as a mask.
    #[inline(always)]
    unsafe fn first(m: usize) -> __m256i {
        _mm256_cmpgt_epi64(_mm256_set1_epi64x(m as i64), _mm256_set_epi64x(3, 2, 1, 0))
    }

    /// Writes the first `m` (1..=4) lanes of `value` to `v[at..at + m]`.
    #[inline(always)]
    unsafe fn store(v: &mut [f64], at: usize, m: usize, value: __m256d) {
        if m == 4 {
            _mm256_storeu_pd(v[at..at + 4].as_mut_ptr(), value);
        } else {
            _mm256_maskstore_pd(v[at..at + m].as_mut_ptr(), first(m), value);
        }
    }

    /// The scaled Gram matrix of [`super::scaled_gram_portable`], four modules at a time (the
    /// portable path itself when an angle is outside the polynomial's range).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn scaled_gram(x: &[f64], y: &[f64], theta: &[f64]) -> Sym3 {
        gram(x, y, theta)
    }

    /// [`sym3_eigenvalues`] of [`scaled_gram`], in one function (the Gram matrix stays in
    /// registers).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn gram_eigenvalues(x: &[f64], y: &[f64], theta: &[f64]) -> [f64; 3] {
        sym3_eigenvalues_inline(gram(x, y, theta))
    }

    /// The body of [`scaled_gram`].
    #[inline(always)]
    unsafe fn gram(x: &[f64], y: &[f64], theta: &[f64]) -> Sym3 {
        if !in_range(theta) {
            return scaled_gram_portable(x, y, theta);
        }
        // [g00, g01, g02, g11] and [g12, g22], summed from +0 in module order.
        let mut top = _mm256_setzero_pd();
        let mut rest = _mm_setzero_pd();
        let n = theta.len().min(x.len()).min(y.len());
        for at in (0..n).step_by(4) {
            let m = (n - at).min(4);
            let (sn, cs) = sin_cos_lanes(Avx2(load(theta, at, m)));
            // Lanes past the last module: sin 0 = +0 and its cosine masked to +0, so every product
            // there is +0, which leaves a sum (never −0: it starts at +0) unchanged.
            let (s, c) = (sn.0, _mm256_and_pd(cs.0, _mm256_castsi256_pd(first(m))));
            let (px, py) = (load(x, at, m), load(y, at, m));
            // kinematics::unit_row: [cos, sin, x·sin − y·cos].
            let w = _mm256_sub_pd(_mm256_mul_pd(px, s), _mm256_mul_pd(py, c));
            // sym3_add_outer's products, one register per entry, one lane per module.
            let p0 = _mm256_mul_pd(c, c);
            let p1 = _mm256_mul_pd(c, s);
            let p2 = _mm256_mul_pd(c, w);
            let p3 = _mm256_mul_pd(s, s);
            let p4 = _mm256_mul_pd(s, w);
            let p5 = _mm256_mul_pd(w, w);
            // Transposed: one register per module.
            let (t0, t1) = (_mm256_unpacklo_pd(p0, p1), _mm256_unpackhi_pd(p0, p1));
            let (t2, t3) = (_mm256_unpacklo_pd(p2, p3), _mm256_unpackhi_pd(p2, p3));
            let (u0, u1) = (_mm256_unpacklo_pd(p4, p5), _mm256_unpackhi_pd(p4, p5));
            top = _mm256_add_pd(top, _mm256_permute2f128_pd::<0x20>(t0, t2));
            rest = _mm_add_pd(rest, _mm256_castpd256_pd128(u0));
            top = _mm256_add_pd(top, _mm256_permute2f128_pd::<0x20>(t1, t3));
            rest = _mm_add_pd(rest, _mm256_castpd256_pd128(u1));
            if m > 2 {
                top = _mm256_add_pd(top, _mm256_permute2f128_pd::<0x31>(t0, t2));
                rest = _mm_add_pd(rest, _mm256_extractf128_pd::<1>(u0));
                top = _mm256_add_pd(top, _mm256_permute2f128_pd::<0x31>(t1, t3));
                rest = _mm_add_pd(rest, _mm256_extractf128_pd::<1>(u1));
            }
        }
        let mut g = [0.0; 6];
        _mm256_storeu_pd(g.as_mut_ptr(), top);
        _mm_storeu_pd(g[4..].as_mut_ptr(), rest);
        g
    }
}

#[path = "objective_batch.rs"]
mod batch;

#[cfg(test)]
#[path = "objective_kernel_tests.rs"]
mod tests;
