//! The lower bound of f = cond + W·σ_max² on one box of headings (see the parent module for the
//! argument), and the coordinate to split next.

use nalgebra::SymmetricEigen;

use super::bound::{Form, Modules};
use crate::kinematics::{unit_row, unit_row_derivative};
use crate::linalg::{dot3, sym3_mul, sym3_to_matrix, Sym3};
use crate::objective::Objective;

/// Unit round-off of f64.
const EPS: f64 = f64::EPSILON;

/// Smallest angle step (radians) of the search over the top-pair density matrix.
const MIN_PHASE_STEP: f64 = 1e-4;

/// The level test runs only on boxes whose bound is within this fraction of the target
/// (relative): farther boxes almost never close by it, and it costs as much as the other bounds.
const LEVEL_GATE: f64 = 1e-8;

/// Most evaluations of the box bound spent choosing the density matrix on one box.
const MAX_DENSITY_EVALUATIONS: usize = 16;

/// What the box bound needs from the objective.
#[derive(Debug, Clone)]
pub(crate) struct Bounder {
    /// Module positions.
    pub(crate) modules: Modules,
    /// W/R² (1/m² · m²): f = √(λ̂₁/λ̂₃) + c·λ̂₁ with λ̂ the eigenvalues of R²MᵀM.
    pub(crate) c: f64,
    /// n/2: λ̂₁ ≥ n/2 for every heading vector (the translation block has trace n).
    pub(crate) half_n: f64,
    /// The closed-form lower bound LB, valid everywhere.
    pub(crate) global: f64,
}

/// The bound of one box, the best heading seen at its centre and the split coordinate.
#[derive(Debug, Clone)]
pub(crate) struct BoxResult {
    /// Rigorous lower bound of f on the box.
    pub(crate) bound: f64,
    /// The coordinate whose interval costs the bound most.
    pub(crate) split: usize,
}

/// The eigen-pairs of R²MᵀM at a box centre, descending.
pub(super) struct Centre {
    gram: Sym3,
    pub(super) vectors: [[f64; 3]; 3],
    pub(super) values: [f64; 3],
}

impl Centre {
    pub(super) fn new(gram: Sym3) -> Centre {
        let e = SymmetricEigen::new(sym3_to_matrix(&gram));
        let mut idx = [0, 1, 2];
        idx.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
        let col = |k: usize| {
            let c = e.eigenvectors.column(idx[k]);
            [c[0], c[1], c[2]]
        };
        Centre {
            gram,
            vectors: [col(0), col(1), col(2)],
            values: idx.map(|k| e.eigenvalues[k]),
        }
    }

    /// ⟨Λ, Ĝ⟩ at the centre (not rigorous: a linearization point only).
    pub(super) fn value(&self, terms: &[(f64, [f64; 3])]) -> f64 {
        terms
            .iter()
            .map(|(g, v)| g * dot3(*v, sym3_mul(&self.gram, *v)))
            .sum()
    }
}

/// The density matrix ½(1+r)·v₊v₊ᵀ + ½(1−r)·v₋v₋ᵀ on the centre's top pair (v± rotated by φ/2
/// from e₁, e₂), scaled so that Σγ|v|² ≤ 1 holds exactly: then ⟨ρ, Ĝ⟩ ≤ λ̂₁.
pub(super) fn top_density(c: &Centre, r: f64, phi: f64) -> ([(f64, [f64; 3]); 2], Form) {
    let (s, co) = (0.5 * phi).sin_cos();
    let [e1, e2, _] = c.vectors;
    let vp = [0, 1, 2].map(|k| co * e1[k] + s * e2[k]);
    let vm = [0, 1, 2].map(|k| co * e2[k] - s * e1[k]);
    let (wp, wm) = (0.5 * (1.0 + r), 0.5 * (1.0 - r));
    let t = (wp * dot3(vp, vp) + wm * dot3(vm, vm)) * (1.0 + 16.0 * EPS);
    let terms = [(wp / t, vp), (wm / t, vm)];
    (terms, Form::single(terms[0].0, vp).plus(terms[1].0, vm))
}

impl Bounder {
    /// Prepares the bounds for `objective`.
    pub(crate) fn new(objective: &Objective) -> Bounder {
        let pos = objective.positions();
        let r = objective.wheel_radius();
        Bounder {
            modules: Modules {
                x: pos.iter().map(|p| p[0]).collect(),
                y: pos.iter().map(|p| p[1]).collect(),
            },
            c: objective.sigma_weight() / (r * r),
            half_n: 0.5 * pos.len() as f64,
            global: objective.lower_bound(),
        }
    }

    /// The bound on the box [lo, hi] (radians) with Ĝ at its centre `gram`; at least `target`
    /// when the level test (tried on boxes within [`LEVEL_GATE`] of `target`) proves f ≥ target.
    pub(crate) fn bound(
        &self,
        lo: &[f64],
        hi: &[f64],
        centre: &[f64],
        gram: Sym3,
        target: f64,
    ) -> BoxResult {
        let c = Centre::new(gram);
        let e3 = c.vectors[2];
        // λ̂₃ ≤ v₃ᵀĜv₃/|v₃|² ≤ B: γ rounded so that γ|v₃|² ≥ 1.
        let rho_b = Form::single(1.0 / (dot3(e3, e3) * (1.0 - 16.0 * EPS)), e3);
        let b_range = (
            self.modules.lower_sum(&rho_b, lo, hi, None),
            self.modules.upper_sum(&rho_b, lo, hi),
        );
        let b0 = c.values[2];
        let simple = self.simple(&c, b_range.1, lo, hi);
        let eval = |r: f64, phi: f64| {
            let (terms, rho_a) = top_density(&c, r, phi);
            self.joint(&rho_a, c.value(&terms), &rho_b, b_range, b0, lo, hi, None)
                .0
        };
        let start = self.stationary_density(&c, centre);
        let (r, phi, best) = if self.global.max(simple) >= target {
            (1.0, 0.0, f64::NEG_INFINITY)
        } else {
            search_density(start, eval, target)
        };
        let mut per_module = vec![0.0; lo.len()];
        let mut split = widest(lo, hi);
        if best.is_finite() && best < target {
            let (terms, rho_a) = top_density(&c, r, phi);
            let a0 = c.value(&terms);
            let pm = Some(per_module.as_mut_slice());
            let (_, lin) = self.joint(&rho_a, a0, &rho_b, b_range, b0, lo, hi, pm);
            split = self
                .costliest(&lin, lo, hi, centre, &per_module)
                .unwrap_or(split);
        }
        let mut bound = self.global.max(simple).max(best);
        let near = target - bound <= LEVEL_GATE * target.abs();
        if bound < target && near && self.level_test(&c, centre, lo, hi, &rho_b, target) {
            bound = target;
        }
        BoxResult { bound, split }
    }

    /// The top-pair density (r, φ) that makes the joint form stationary at the centre (least
    /// squares over its two parameters): at an optimum the bound is then second order in the box.
    fn stationary_density(&self, c: &Centre, centre: &[f64]) -> (f64, f64) {
        let (a0, b0) = (c.values[0], c.values[2]);
        if !(a0 > 0.0 && b0 > 0.0) {
            return (1.0, 0.0);
        }
        let (_, ha, hb) = Self::tangent(a0, b0);
        self.stationary_density_for(c, centre, ha + self.c, hb)
    }

    /// The top-pair density (r, φ) that makes ca·⟨ρ, Ĝ⟩ + hb·⟨e₃e₃ᵀ, Ĝ⟩ stationary at the centre.
    pub(super) fn stationary_density_for(
        &self,
        c: &Centre,
        centre: &[f64],
        ca: f64,
        hb: f64,
    ) -> (f64, f64) {
        let [e1, e2, e3] = c.vectors;
        let m = &self.modules;
        let (mut s11, mut s12, mut s22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (i, &t) in centre.iter().enumerate() {
            let (s, co) = t.sin_cos();
            let r = [m.x[i], m.y[i]];
            let (row, d) = (unit_row(r, s, co), unit_row_derivative(r, s, co));
            let (p1, p2, q) = (dot3(e1, row), dot3(e2, row), dot3(e3, row));
            let (d1, d2, dq) = (dot3(e1, d), dot3(e2, d), dot3(e3, d));
            let alpha = ca * (p1 * d1 + p2 * d2) + 2.0 * hb * q * dq;
            let beta = ca * (p1 * d1 - p2 * d2);
            let gamma = ca * (p1 * d2 + p2 * d1);
            s11 += beta * beta;
            s12 += beta * gamma;
            s22 += gamma * gamma;
            r1 -= alpha * beta;
            r2 -= alpha * gamma;
        }
        let det = s11 * s22 - s12 * s12;
        if !(det > 1e-300 && det.is_finite()) {
            return (1.0, 0.0);
        }
        let (x, y) = ((r1 * s22 - r2 * s12) / det, (s11 * r2 - s12 * r1) / det);
        (x.hypot(y).min(1.0), y.atan2(x))
    }

    /// f ≥ √(L₁/U₃) + c·L₁ from λ̂₁ ≥ L₁ = max(n/2, min ⟨e₁e₁ᵀ, Ĝ⟩) and λ̂₃ ≤ U₃ (f is increasing
    /// in λ̂₁ and decreasing in λ̂₃).
    fn simple(&self, c: &Centre, u3: f64, lo: &[f64], hi: &[f64]) -> f64 {
        let e1 = c.vectors[0];
        let rho = Form::single(1.0 / (dot3(e1, e1) * (1.0 + 16.0 * EPS)), e1);
        let l1 = self.half_n.max(self.modules.lower_sum(&rho, lo, hi, None));
        if !(u3 > 0.0 && l1 > 0.0) {
            return f64::NEG_INFINITY;
        }
        ((l1 / u3).sqrt() + self.c * l1) * (1.0 - 8.0 * EPS)
    }

    /// The tangent coefficients (h_a, h_b) of h = √(a/b) at (a₀, b₀).
    fn tangent(a0: f64, b0: f64) -> (f64, f64, f64) {
        let h0 = (a0 / b0).sqrt();
        (h0, 0.5 / (a0 * b0).sqrt(), -0.5 * h0 / b0)
    }

    /// The joint bound from A = ⟨ρ_A, Ĝ⟩ ≤ λ̂₁ and B = ⟨ρ_B, Ĝ⟩ ≥ λ̂₃ (see the parent module).
    #[allow(clippy::too_many_arguments)]
    fn joint(
        &self,
        rho_a: &Form,
        a0: f64,
        rho_b: &Form,
        (bl, bu): (f64, f64),
        b0: f64,
        lo: &[f64],
        hi: &[f64],
        per_module: Option<&mut [f64]>,
    ) -> (f64, Form) {
        let m = &self.modules;
        let al = m.lower_sum(rho_a, lo, hi, None).min(a0);
        let au = m.upper_sum(rho_a, lo, hi).max(a0);
        let (bl, bu) = (bl.min(b0), bu.max(b0));
        if !(al > 0.0 && bl > 0.0 && a0.is_finite() && b0.is_finite()) {
            return (f64::NEG_INFINITY, Form::default());
        }
        let (h0, ha, hb) = Self::tangent(a0, b0);
        // h + ½κ(a − a₀)² is convex on the rectangle for κ ≥ (1/3)·a^(−3/2)·b^(−1/2).
        let kappa = (1.0 / 3.0) / (al * al.sqrt() * bl.sqrt()) * (1.0 + 1e-12);
        let (wa, wb) = ((au - a0).max(a0 - al), (bu - b0).max(b0 - bl));
        let lin = rho_a.scaled(ha + self.c).sum(&rho_b.scaled(hb));
        let sum = m.lower_sum(&lin, lo, hi, per_module);
        let curvature = 0.5 * kappa * wa * wa;
        let constant = h0 - ha * a0 - hb * b0 - curvature;
        let err = 8.0
            * EPS
            * (h0
                + (ha * a0).abs()
                + (hb * b0).abs()
                + curvature
                + (ha.abs() + self.c) * (wa + au.abs())
                + hb.abs() * (wb + bu.abs()));
        let value = constant + sum;
        (value - err - 4.0 * EPS * (constant.abs() + sum.abs()), lin)
    }

    /// The coordinate whose term loses most between the centre and its box minimum, among those
    /// at least 1/[`BALANCE`] as wide as the widest (so no interval is left unsplit while the
    /// others shrink to nothing: a term can be flat in the form yet matter to f).
    fn costliest(
        &self,
        lin: &Form,
        lo: &[f64],
        hi: &[f64],
        centre: &[f64],
        per_module: &[f64],
    ) -> Option<usize> {
        let m = &self.modules;
        let widest = hi.iter().zip(lo).map(|(h, l)| h - l).fold(0.0f64, f64::max);
        let mut best: Option<(usize, f64)> = None;
        for (i, &t) in centre.iter().enumerate() {
            if (hi[i] - lo[i]) * BALANCE < widest {
                continue;
            }
            let (s, c) = t.sin_cos();
            let loss = lin.value(unit_row([m.x[i], m.y[i]], s, c)) - per_module[i];
            if loss.is_finite() && best.is_none_or(|(_, b)| loss > b) {
                best = Some((i, loss));
            }
        }
        best.filter(|&(_, l)| l > 0.0).map(|(i, _)| i)
    }
}

/// Coordinates narrower than the widest by more than this factor are not split first.
const BALANCE: f64 = 8.0;

/// The widest coordinate of a box (the first among equals).
fn widest(lo: &[f64], hi: &[f64]) -> usize {
    let mut best = 0;
    for i in 1..lo.len() {
        if hi[i] - lo[i] > hi[best] - lo[best] {
            best = i;
        }
    }
    best
}

/// Maximizes `eval(r, φ)` over r ∈ [0, 1], φ ∈ ℝ: a few fixed starts, then a compass search;
/// stops as soon as a value reaches `stop` (the box closes: a larger bound would not matter).
fn search_density(start: (f64, f64), eval: impl Fn(f64, f64) -> f64, stop: f64) -> (f64, f64, f64) {
    use std::f64::consts::FRAC_PI_4;
    let mut best = (start.0, start.1, eval(start.0, start.1));
    let mut count = 1;
    for (r, phi) in [
        (1.0, 0.0),
        (0.0, 0.0),
        (1.0, 2.0 * FRAC_PI_4),
        (1.0, -2.0 * FRAC_PI_4),
    ] {
        if best.2 >= stop {
            return best;
        }
        let v = eval(r, phi);
        count += 1;
        if v > best.2 {
            best = (r, phi, v);
        }
    }
    let (mut dr, mut dphi) = (0.0625, 0.125);
    while dphi >= MIN_PHASE_STEP && count < MAX_DENSITY_EVALUATIONS && best.2 < stop {
        let mut improved = false;
        for (sr, sp) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            let r = (best.0 + sr * dr).clamp(0.0, 1.0);
            let phi = best.1 + sp * dphi;
            if (r, phi) == (best.0, best.1) {
                continue;
            }
            let v = eval(r, phi);
            count += 1;
            if v > best.2 {
                best = (r, phi, v);
                improved = true;
                break;
            }
        }
        if !improved {
            dr *= 0.5;
            dphi *= 0.5;
        }
    }
    best
}
