//! Rigorous bounds on a box of headings: sums over modules of m̂_i(θ_i)ᵀ Λ m̂_i(θ_i) for a fixed
//! symmetric Λ, minimized (or maximized) over θ_i ∈ [lo_i, hi_i] in closed form, with every
//! floating-point error bounded and subtracted (see the parent module for how they bound f).
//!
//! With m̂ = P_i (cos θ, sin θ), P_i = [[1, 0], [0, 1], [−y_i, x_i]], the term is the quadratic form
//! of the 2×2 matrix Q_i = P_iᵀ Λ P_i in the unit vector (cos θ, sin θ):
//! q_i(θ) = k + α cos 2θ + β sin 2θ with k = (Q₁₁ + Q₂₂)/2, α = (Q₁₁ − Q₂₂)/2, β = Q₁₂. On an arc of
//! u = 2θ its minimum is k − √(α² + β²) when the arc holds the minimizer atan2(−β, −α), else the
//! smaller end value (q is unimodal on the circle).

use std::f64::consts::TAU;

use crate::kinematics::unit_row;
use crate::linalg::{sym3_add_outer, Sym3};

/// Unit round-off of f64.
const EPS: f64 = f64::EPSILON;

/// Arcs that reach the unconstrained minimizer within this angle (radians of u = 2θ) use the
/// global minimum k − √(α² + β²), which bounds every sub-arc from below: no misjudged test can
/// overestimate a minimum.
const ARC_MARGIN: f64 = 1e-9;

/// A term with √(α² + β²) at most this fraction of its scale counts as flat and gets its global
/// minimum k − √(α² + β²). Below it the direction test could misjudge the minimizer's side by
/// an angle η ≈ e/√(α² + β²) with e ≤ 40ε·scale the rounding of (α, β), and an end value would
/// then exceed the minimum by ≤ √(α² + β²)·η²/2 ≤ e²/(2·1e-12·scale) < 1e-16·scale, inside the
/// per-module allowance. (It was 1e-6, which cost up to 2e-6·scale per flat module: with
/// c = W/R² ≈ 1.3e3 in the scale, 1e-2 of f on polyhex-6-0009's global dual.)
const FLAT_TERM: f64 = 1e-12;

/// Error allowance per module, in units of ε·scale_i (the rounding of Q_i, k, α, β, the hypot
/// and the end-point sines and cosines is below 40 such units).
const MODULE_ERROR_UNITS: f64 = 64.0;

/// A symmetric 3×3 form Λ = Σ_k γ_k v_k v_kᵀ, kept as its terms (so it is exactly what it says,
/// whatever rounding a product would bring).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Form {
    terms: [(f64, [f64; 3]); 4],
    len: usize,
}

impl Form {
    /// The form γ v vᵀ (γ dimensionless, v a 3-vector).
    pub(crate) fn single(gamma: f64, v: [f64; 3]) -> Form {
        Form::default().plus(gamma, v)
    }

    /// This form plus γ v vᵀ (at most four terms).
    pub(crate) fn plus(mut self, gamma: f64, v: [f64; 3]) -> Form {
        debug_assert!(self.len < 4);
        self.terms[self.len] = (gamma, v);
        self.len += 1;
        self
    }

    /// The form scaled by s (every γ_k times s; the rounding is part of the new form).
    pub(crate) fn scaled(&self, s: f64) -> Form {
        let mut f = *self;
        for t in &mut f.terms[..f.len] {
            t.0 *= s;
        }
        f
    }

    /// This form's terms followed by `other`'s.
    pub(crate) fn sum(&self, other: &Form) -> Form {
        other.terms[..other.len]
            .iter()
            .fold(*self, |f, &(g, v)| f.plus(g, v))
    }

    /// Σ_k γ_k (v_kᵀ m)² for a unit row m (the form's value on one module, not rigorous).
    pub(crate) fn value(&self, m: [f64; 3]) -> f64 {
        self.terms[..self.len]
            .iter()
            .map(|(g, v)| {
                let d = v[0] * m[0] + v[1] * m[1] + v[2] * m[2];
                g * d * d
            })
            .sum()
    }

    /// (k, α, β) of module (x, y) and its scale Σ|γ_k|(|v₀| + |v₁| + |v₂|(|x| + |y|))², which bounds
    /// |Q_ij| and so |q_i(θ)|, and sets the size of the rounding errors.
    fn coefficients(&self, x: f64, y: f64) -> ([f64; 3], f64) {
        let (mut q11, mut q22, mut q12, mut scale) = (0.0, 0.0, 0.0, 0.0);
        let reach = x.abs() + y.abs();
        for &(g, v) in &self.terms[..self.len] {
            let p0 = v[0] - y * v[2];
            let p1 = v[1] + x * v[2];
            q11 += g * (p0 * p0);
            q22 += g * (p1 * p1);
            q12 += g * (p0 * p1);
            let s = v[0].abs() + v[1].abs() + v[2].abs() * reach;
            scale += g.abs() * (s * s);
        }
        ([0.5 * (q11 + q22), 0.5 * (q11 - q22), q12], scale)
    }
}

/// An arc [lo, hi] of u = 2θ (radians) with its end points' unit vectors, computed once per box.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Arc {
    /// (cos lo, sin lo).
    lo: [f64; 2],
    /// (cos hi, sin hi).
    hi: [f64; 2],
    /// hi − lo ≥ 2π − [`ARC_MARGIN`]: the whole circle.
    full: bool,
    /// hi − lo > π: the arc is the complement of a short one.
    wide: bool,
}

impl Arc {
    /// The arc [lo, hi] of u (radians, lo ≤ hi).
    pub(crate) fn new(lo: f64, hi: f64) -> Arc {
        let (sl, cl) = lo.sin_cos();
        let (sh, ch) = hi.sin_cos();
        Arc {
            lo: [cl, sl],
            hi: [ch, sh],
            full: hi - lo >= TAU - ARC_MARGIN,
            wide: hi - lo > std::f64::consts::PI,
        }
    }
}

impl Arc {
    /// Whether the direction `d` lies on the arc, counting directions within `margin` (the
    /// cross product's value: |d| times the sine of the angle) of an end as inside.
    fn holds(&self, d: [f64; 2], margin: f64) -> bool {
        if self.wide {
            // Outside only when strictly inside the short complementary arc (hi, lo + 2π).
            !(cross(self.hi, d) > margin && cross(d, self.lo) > margin)
        } else {
            cross(self.lo, d) >= -margin && cross(d, self.hi) >= -margin
        }
    }
}

/// The arcs of u = 2θ of a box of headings θ ∈ [lo, hi] (radians), one per module.
#[derive(Debug, Clone)]
pub(crate) struct Arcs(Vec<Arc>);

impl Arcs {
    /// The arcs [2 lo_i, 2 hi_i].
    pub(crate) fn new(lo: &[f64], hi: &[f64]) -> Arcs {
        Arcs(
            lo.iter()
                .zip(hi)
                .map(|(&l, &h)| Arc::new(2.0 * l, 2.0 * h))
                .collect(),
        )
    }
}

/// z-component of the cross product of two plane vectors.
fn cross(p: [f64; 2], q: [f64; 2]) -> f64 {
    p[0] * q[1] - p[1] * q[0]
}

/// min over u ∈ arc of k + α cos u + β sin u, to rounding. The minimizer's direction
/// d = −(α, β) is tested against the arc's ends by cross products with a margin of
/// [`ARC_MARGIN`]·|d| (the sine of the angle, times |d|): a direction within that angle of the arc
/// counts as inside, so the result is never above the true minimum.
fn arc_min([k, a, b]: [f64; 3], arc: &Arc, scale: f64) -> f64 {
    let rad = (a * a + b * b).sqrt();
    if arc.full || rad <= FLAT_TERM * scale {
        return k - rad;
    }
    if arc.holds([-a, -b], ARC_MARGIN * rad) {
        return k - rad;
    }
    let [cl, sl] = arc.lo;
    let [ch, sh] = arc.hi;
    (k + a * cl + b * sl).min(k + a * ch + b * sh)
}

/// The minimizer (cos u, sin u) of k + α cos u + β sin u over the arc, as [`arc_min`] finds it
/// but without its margins (a linearization point, not part of any bound): the direction −(α, β)
/// where the arc holds it, else the end with the smaller value (the low end of equals).
fn arc_argmin([_, a, b]: [f64; 3], arc: &Arc) -> [f64; 2] {
    let rad = (a * a + b * b).sqrt();
    if !(rad > 0.0 && rad.is_finite()) {
        return arc.lo;
    }
    let d = [-a / rad, -b / rad];
    let [cl, sl] = arc.lo;
    let [ch, sh] = arc.hi;
    if arc.full || arc.holds(d, 0.0) {
        d
    } else if a * cl + b * sl <= a * ch + b * sh {
        arc.lo
    } else {
        arc.hi
    }
}

/// The modules' positions (metres, structure frame).
#[derive(Debug, Clone)]
pub(crate) struct Modules {
    /// x_i, metres.
    pub(crate) x: Vec<f64>,
    /// y_i, metres.
    pub(crate) y: Vec<f64>,
}

impl Modules {
    /// Number of modules.
    pub(crate) fn len(&self) -> usize {
        self.x.len()
    }

    /// A rigorous lower bound of Σ_i m̂_i(θ_i)ᵀ Λ m̂_i(θ_i) over θ_i ∈ [lo_i, hi_i] (radians;
    /// `arcs` = [`Arcs::new`] of the box), and each module's minimum (to rounding) for the
    /// branching rule when `per_module` is given.
    pub(crate) fn lower_sum(
        &self,
        form: &Form,
        arcs: &Arcs,
        mut per_module: Option<&mut [f64]>,
    ) -> f64 {
        let (mut sum, mut abs_sum, mut err) = (0.0, 0.0, 0.0);
        for i in 0..self.len() {
            let (c, scale) = form.coefficients(self.x[i], self.y[i]);
            let m = arc_min(c, &arcs.0[i], scale);
            if let Some(p) = per_module.as_deref_mut() {
                p[i] = m;
            }
            sum += m;
            abs_sum += m.abs();
            err += scale;
        }
        let n = self.len() as f64;
        let total_err = MODULE_ERROR_UNITS * EPS * err + (n + 2.0) * EPS * abs_sum;
        // The subtraction's own rounding is covered by doubling the allowance.
        sum - 2.0 * total_err
    }

    /// Ĝ = Σ_i m̂_i m̂_iᵀ at the heading vector where `form`'s sum is smallest on the box (each
    /// module at its minimizer on its arc, [`arc_argmin`]), as [g00, g01, g02, g11, g12, g22]:
    /// a point to linearize at, not a bound. θ comes from u = 2θ by the half-angle formulas
    /// (the sign of (cos θ, sin θ) does not change m̂ m̂ᵀ).
    pub(crate) fn argmin_gram(&self, form: &Form, arcs: &Arcs) -> Sym3 {
        let mut g = [0.0; 6];
        for i in 0..self.len() {
            let (coefficients, _) = form.coefficients(self.x[i], self.y[i]);
            let [cu, su] = arc_argmin(coefficients, &arcs.0[i]);
            let (c, s) = if cu >= 0.0 {
                let c = (0.5 * (1.0 + cu)).sqrt();
                (c, su / (2.0 * c))
            } else {
                let s = (0.5 * (1.0 - cu)).sqrt();
                (su / (2.0 * s), s)
            };
            sym3_add_outer(&mut g, unit_row([self.x[i], self.y[i]], s, c));
        }
        g
    }

    /// A rigorous upper bound of the same sum over the box.
    pub(crate) fn upper_sum(&self, form: &Form, arcs: &Arcs) -> f64 {
        -self.lower_sum(&form.scaled(-1.0), arcs, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::unit_row;
    use std::f64::consts::PI;

    fn modules() -> Modules {
        Modules {
            x: vec![0.1, -0.05, -0.05, 0.02],
            y: vec![0.0, 0.0866, -0.0866, 0.03],
        }
    }

    #[test]
    fn box_sums_enclose_every_sampled_point() {
        let m = modules();
        let form = Form::single(0.7, [0.3, -0.8, 0.5]).plus(-0.4, [0.9, 0.1, -0.2]);
        let lo = [0.1, 1.0, 2.9, 0.0];
        let hi = [0.4, 1.05, 3.1, 3.2];
        let arcs = Arcs::new(&lo, &hi);
        let (l, u) = (m.lower_sum(&form, &arcs, None), m.upper_sum(&form, &arcs));
        // The sum is separable: its extremes are the sums of each module's extremes, which a
        // fine 1-D grid per module finds (to 1e-7 here).
        let (mut grid_min, mut grid_max) = (0.0, 0.0);
        for i in 0..4 {
            let term = |k: usize| {
                let th = lo[i] + (hi[i] - lo[i]) * k as f64 / 100_000.0;
                form.value(unit_row([m.x[i], m.y[i]], th.sin(), th.cos()))
            };
            let vals: Vec<f64> = (0..=100_000).map(term).collect();
            grid_min += vals.iter().copied().fold(f64::INFINITY, f64::min);
            grid_max += vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        }
        assert!(
            l <= grid_min && grid_max <= u,
            "{l} {grid_min} {grid_max} {u}"
        );
        assert!(
            grid_min - l < 1e-7 && u - grid_max < 1e-7,
            "{l} {grid_min} {grid_max} {u}"
        );
    }

    #[test]
    fn arc_minimum_is_interior_or_an_end() {
        // q = cos u: minimum −1 at u = π inside [3, 3.5], the end value cos 2 on [1, 2].
        let c = [0.0, 1.0, 0.0];
        let m = |lo: f64, hi: f64| arc_min(c, &Arc::new(lo, hi), 1.0);
        assert!((m(3.0, 3.5) + 1.0).abs() < 1e-15);
        assert!((m(1.0, 2.0) - 2f64.cos()).abs() < 1e-15);
        // An arc past 2π wraps around: [6, 9.5] holds 3π, [6, 9.3] does not.
        assert!((m(6.0, 9.5) + 1.0).abs() < 1e-15);
        assert!((m(6.0, 9.3) - 9.3f64.cos()).abs() < 1e-15);
        // Wide arcs (> π): [0.5, 5] holds π, [3.3, 7] (the complement of (7 − 2π, 3.3)) does not.
        assert!((m(0.5, 5.0) + 1.0).abs() < 1e-15);
        assert!((m(3.3, 7.0) - 3.3f64.cos().min(7f64.cos())).abs() < 1e-15);
        // A minimizer just outside an end, within the margin, counts as inside (never too high).
        assert!((m(PI + 1e-10, 4.0) + 1.0).abs() < 1e-15);
        assert!((m(2.0, PI - 1e-10) + 1.0).abs() < 1e-15);
        assert!((m(PI + 1e-6, 4.0) - (PI + 1e-6).cos()).abs() < 1e-15);
    }

    /// The arc minimum of k + a cos u + b sin u on [lo, lo + width] (scale 1), the minimum of a
    /// 20,001-point sample of the arc, and the rounding allowed between them (a few ulp of
    /// |k| + |a| + |b|: the end values and the sample are each rounded).
    fn arc_and_sample([k, a, b]: [f64; 3], lo: f64, width: f64) -> (f64, f64, f64) {
        let arc_value = arc_min([k, a, b], &Arc::new(lo, lo + width), 1.0);
        let sampled = (0..=20_000)
            .map(|j| lo + width * j as f64 / 20_000.0)
            .map(|u| k + a * u.cos() + b * u.sin())
            .fold(f64::INFINITY, f64::min);
        (
            arc_value,
            sampled,
            8.0 * f64::EPSILON * (k.abs() + a.abs() + b.abs()),
        )
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 256, failure_persistence: None, ..Default::default()
        })]

        /// The Gram matrix at each module's arc minimizer gives the form the box's minimum: ⟨Λ,
        /// Ĝ⟩ there is never below the rigorous lower sum and within rounding of it (short, wide
        /// and wrapping arcs, forms of either sign).
        #[test]
        fn the_argmin_gram_attains_the_box_minimum(
            g in proptest::collection::vec(-1.0f64..1.0, 2),
            v in proptest::collection::vec(-1.0f64..1.0, 6),
            lo in proptest::collection::vec(-3.5f64..3.5, 4),
            width in proptest::collection::vec(0.0f64..3.3, 4),
        ) {
            let m = modules();
            let form = Form::single(g[0], [v[0], v[1], v[2]]).plus(g[1], [v[3], v[4], v[5]]);
            let hi: Vec<f64> = lo.iter().zip(&width).map(|(l, w)| l + w).collect();
            let arcs = Arcs::new(&lo, &hi);
            let gram = m.argmin_gram(&form, &arcs);
            let at_argmin: f64 = form.terms[..form.len]
                .iter()
                .map(|&(gamma, u)| gamma * crate::linalg::dot3(u, crate::linalg::sym3_mul(&gram, u)))
                .sum();
            let lower = m.lower_sum(&form, &arcs, None);
            proptest::prop_assert!(at_argmin >= lower, "{at_argmin} < {lower}");
            proptest::prop_assert!(at_argmin - lower <= 1e-12, "{at_argmin} ≫ {lower}");
        }

        /// The arc minimum is never above a dense sample of the arc and within 1e-7 of it
        /// (short, wide and wrapping arcs alike).
        #[test]
        fn the_arc_minimum_is_never_above_a_dense_sample(
            k in -1.0f64..1.0, a in -1.0f64..1.0, b in -1.0f64..1.0,
            lo in -7.0f64..7.0, width in 0.0f64..6.5,
        ) {
            let (arc_value, sampled, rounding) = arc_and_sample([k, a, b], lo, width);
            // "To rounding": the arc's end values and the sample's are each rounded (a few ulp of
            // |k| + |a| + |b|), so the comparison allows that much (the sums that use the arc
            // minimum subtract their own rounding allowance).
            proptest::prop_assert!(arc_value <= sampled + rounding, "{arc_value} > {sampled}");
            // The sample's spacing is 3.3e-4 rad: its minimum is within (spacing)²·|(a, b)| of the arc's.
            proptest::prop_assert!(sampled - arc_value <= 1e-7, "{arc_value} ≪ {sampled}");
        }

        /// Nearly flat terms (√(α² + β²) from 1e-14 to 1e-2 of the scale) keep their arc's own
        /// minimum to within the sample's spacing, not the circle's k − √(α² + β²), unless below
        /// [`FLAT_TERM`]; and the result is still never above the sample.
        #[test]
        fn a_nearly_flat_term_keeps_its_arc_minimum(
            k in -1.0f64..1.0, angle in -3.2f64..3.2, log_rad in -14.0f64..-2.0,
            lo in -7.0f64..7.0, width in 0.0f64..6.5,
        ) {
            let rad = 10f64.powf(log_rad);
            let (a, b) = (rad * angle.cos(), rad * angle.sin());
            let (arc_value, sampled, rounding) = arc_and_sample([k, a, b], lo, width);
            proptest::prop_assert!(arc_value <= sampled + rounding, "{arc_value} > {sampled}");
            // Flat terms (below 1e-12) may lose 2·√(α² + β²) ≤ 2e-12; none may lose more.
            let slack = 1e-7 * rad + 2e-12 + rounding;
            proptest::prop_assert!(sampled - arc_value <= slack, "{arc_value} ≪ {sampled} (rad {rad})");
        }
    }
}
