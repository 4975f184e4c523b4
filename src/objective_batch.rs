//! The fast path for several heading vectors at once, one per lane ([`super::Lanes`]): the Gram
//! sums and the closed-form eigen-solve of [`crate::linalg::sym3_eigenvalues`], its branches
//! turned into lane-wise selects.
//!
//! Each lane does the scalar path's IEEE-754 operations in its order (no fused multiply-add), and
//! a select keeps the value the scalar branch would have computed, so every lane gives the scalar
//! evaluation's bits; the work of a branch not taken is computed and dropped. One evaluation's
//! latency is a long chain of divisions and square roots; four lanes run four such chains in the
//! time of about one.

use super::{sin_cos_lanes, Lanes};

/// λ₁ and λ₃ of [`crate::linalg::sym3_eigenvalues`] for the packed symmetric matrices
/// [a00, a01, a02, a11, a12, a22] of every lane, with its bits.
#[inline(always)]
pub(super) fn extreme_eigenvalues<L: Lanes>(a: [L; 6]) -> (L, L) {
    let s = L::splat;
    let [a00, a01, a02, a11, a12, a22] = a;
    let q = a00.add(a11).add(a22).div(s(3.0));
    let (b00, b11, b22) = (a00.sub(q), a11.sub(q), a22.sub(q));
    let off = a01.mul(a01).add(a02.mul(a02)).add(a12.mul(a12));
    let p2 = b00
        .mul(b00)
        .add(b11.mul(b11))
        .add(b22.mul(b22))
        .add(s(2.0).mul(off));
    let eq = s(f64::EPSILON).mul(q);
    let triple = p2.le(eq.mul(eq));
    let p = p2.div(s(6.0)).sqrt();
    let det_b = b00
        .mul(b11.mul(b22).sub(a12.mul(a12)))
        .sub(a01.mul(a01.mul(b22).sub(a12.mul(a02))))
        .add(a02.mul(a01.mul(a12).sub(b11.mul(a02))));
    let r = det_b.div(s(2.0).mul(p).mul(p).mul(p));
    // f64::clamp(−1, 1): NaN stays NaN.
    let r = L::select(r.lt(s(-1.0)), s(-1.0), r);
    let r = L::select(r.gt(s(1.0)), s(1.0), r);
    let top_isolated = r.ge(s(0.0));
    let c = isolated_cosine(r.abs());
    let twice_pc = s(2.0).mul(p).mul(c);
    let lam = L::select(top_isolated, q.add(twice_pc), q.sub(twice_pc));
    let (hi, lo) = remaining_pair(&a, q, lam);
    let e1 = L::select(top_isolated, lam, hi);
    let e3 = L::select(top_isolated, lo, lam);
    (L::select(triple, q, e1), L::select(triple, q, e3))
}

/// The isolated root's cosine of [`crate::linalg`]'s solver (fit and one Halley step), lane-wise.
#[inline(always)]
fn isolated_cosine<L: Lanes>(ar: L) -> L {
    let s = L::splat;
    let fit = [
        0.866_025_975_118_050_2,
        0.166_622_688_717_669_1,
        -0.047_554_202_376_050_105,
        0.021_978_823_880_043_387,
        -0.009_054_930_881_651_118,
        0.001_982_080_980_308_356_4,
    ];
    let c = super::horner(ar, &fit);
    let f = c.mul(s(4.0).mul(c).mul(c).sub(s(3.0))).sub(ar);
    let fp = s(12.0).mul(c).mul(c).sub(s(3.0));
    let num = s(2.0).mul(f).mul(fp);
    let den = s(2.0).mul(fp).mul(fp).sub(f.mul(s(24.0)).mul(c));
    c.sub(num.div(den))
}

/// a · b over three lanes' vectors, summed left to right.
#[inline(always)]
fn dot<L: Lanes>(a: [L; 3], b: [L; 3]) -> L {
    a[0].mul(b[0]).add(a[1].mul(b[1])).add(a[2].mul(b[2]))
}

/// a × b, lane-wise.
#[inline(always)]
fn cross<L: Lanes>(a: [L; 3], b: [L; 3]) -> [L; 3] {
    [
        a[1].mul(b[2]).sub(a[2].mul(b[1])),
        a[2].mul(b[0]).sub(a[0].mul(b[2])),
        a[0].mul(b[1]).sub(a[1].mul(b[0])),
    ]
}

/// The solver's two eigenvalues other than the isolated `lam`, larger first, lane-wise.
#[inline(always)]
fn remaining_pair<L: Lanes>(a: &[L; 6], q: L, lam: L) -> (L, L) {
    let [a00, a01, a02, a11, a12, a22] = *a;
    let r0 = [a00.sub(lam), a01, a02];
    let r1 = [a01, a11.sub(lam), a12];
    let r2 = [a02, a12, a22.sub(lam)];
    // The largest cross product of two rows of A − λI, the first of equals.
    let mut v = cross(r0, r1);
    let mut vv = dot(v, v);
    for c in [cross(r0, r2), cross(r1, r2)] {
        let cc = dot(c, c);
        let larger = cc.gt(vv);
        v = std::array::from_fn(|k| L::select(larger, c[k], v[k]));
        vv = L::select(larger, cc, vv);
    }
    let s = L::splat;
    let regular = L::and(vv.gt(s(0.0)), vv.abs().lt(s(f64::INFINITY)));
    let use_x = v[0].mul(v[0]).lt(s(0.36).mul(vv));
    let px = compressed_products::<L, 0>(a, v);
    let py = compressed_products::<L, 1>(a, v);
    let [eae, eaf, faf, ee]: [L; 4] = std::array::from_fn(|k| L::select(use_x, px[k], py[k]));
    let h = s(0.5).mul(eae.mul(vv).sub(faf));
    let rad = h.mul(h).add(eaf.mul(eaf).mul(vv)).sqrt().div(vv.mul(ee));
    let mid = s(0.5).mul(s(3.0).mul(q).sub(lam));
    (
        L::select(regular, mid.add(rad), mid),
        L::select(regular, mid.sub(rad), mid),
    )
}

/// eᵀAe, eᵀAf, fᵀAf and eᵀe of the solver's compression to v⊥ with the unit axis `Z` (0: x̂,
/// 1: ŷ), in its order of operations.
#[inline(always)]
fn compressed_products<L: Lanes, const Z: usize>(a: &[L; 6], v: [L; 3]) -> [L; 4] {
    let zero = L::splat(0.0);
    let (e, f) = if Z == 0 {
        let e = [zero, v[2], v[1].neg()];
        let f = [
            v[1].mul(e[2]).sub(v[2].mul(e[1])),
            v[0].mul(e[2]).neg(),
            v[0].mul(e[1]),
        ];
        (e, f)
    } else {
        let e = [v[2].neg(), zero, v[0]];
        let f = [
            v[1].mul(e[2]),
            v[2].mul(e[0]).sub(v[0].mul(e[2])),
            v[1].mul(e[0]).neg(),
        ];
        (e, f)
    };
    let (i, j) = if Z == 0 { (1, 2) } else { (0, 2) };
    let dot_e = |b: [L; 3]| e[i].mul(b[i]).add(e[j].mul(b[j]));
    let [a00, a01, a02, a11, a12, a22] = *a;
    let ae = [
        dot_e([a00, a01, a02]),
        dot_e([a01, a11, a12]),
        dot_e([a02, a12, a22]),
    ];
    let af = [
        dot([a00, a01, a02], f),
        dot([a01, a11, a12], f),
        dot([a02, a12, a22], f),
    ];
    [dot_e(ae), dot_e(af), dot(f, af), dot_e(e)]
}

/// R²·MᵀM of every lane's headings (`theta(i)`: module i's heading in each lane, rad; positions
/// `x`, `y` in m, the same in every lane) as [g00, g01, g02, g11, g12, g22], summed from +0 in
/// module order with the polynomial sine and cosine (every angle below the polynomial's range).
#[inline(always)]
pub(super) fn scaled_gram<L: Lanes>(x: &[f64], y: &[f64], theta: impl Fn(usize) -> L) -> [L; 6] {
    let mut g = [L::splat(0.0); 6];
    for (i, (&xi, &yi)) in x.iter().zip(y).enumerate() {
        let (s, c) = sin_cos_lanes(theta(i));
        // kinematics::unit_row and sym3_add_outer.
        let w = L::splat(xi).mul(s).sub(L::splat(yi).mul(c));
        let p = [c.mul(c), c.mul(s), c.mul(w), s.mul(s), s.mul(w), w.mul(w)];
        for (g, p) in g.iter_mut().zip(p) {
            *g = g.add(p);
        }
    }
    g
}

/// λ₁ and λ₃ of the scaled Gram matrices of four heading vectors (rad; each as long as `x` and
/// `y`, every angle below the polynomial's range), one per AVX2 lane: each lane has the bits of
/// the single evaluation's `gram_eigenvalues`.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn extreme_eigenvalues_x4(
    x: &[f64],
    y: &[f64],
    theta: [&[f64]; 4],
) -> [[f64; 2]; 4] {
    use super::avx2::Avx2;
    use std::arch::x86_64::*;
    let g = scaled_gram(x, y, |i| {
        Avx2(_mm256_set_pd(
            theta[3][i],
            theta[2][i],
            theta[1][i],
            theta[0][i],
        ))
    });
    let (e1, e3) = extreme_eigenvalues(g);
    let (mut l1, mut l3) = ([0.0; 4], [0.0; 4]);
    _mm256_storeu_pd(l1.as_mut_ptr(), e1.0);
    _mm256_storeu_pd(l3.as_mut_ptr(), e3.0);
    std::array::from_fn(|k| [l1[k], l3[k]])
}

#[cfg(test)]
#[path = "objective_batch_tests.rs"]
mod tests;
