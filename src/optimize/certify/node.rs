//! The lower bound of f = cond + W·σ_max² on one box of headings (see the parent module for the
//! argument), and the coordinate to split next.

use std::f64::consts::TAU;

use nalgebra::SymmetricEigen;

use super::bound::{Arcs, Form, Modules};
use super::dual::GlobalDual;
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

/// Phases scanned by the separating-phase search (then refined by golden section).
const PHASE_SCAN: usize = 12;

/// Golden-section steps of the separating-phase search (the bracket shrinks by 0.618 each).
const PHASE_GOLDEN_STEPS: usize = 14;

/// Most evaluations of the floor bound ([`Bounder::floor_bound`]) on one box.
const MAX_FLOOR_EVALUATIONS: usize = 32;

/// Most evaluations of the tilted floor bound ([`Bounder::tilt_search`]) on one search. Chosen
/// before the re-linearization, with the moves in a fixed order: every polyhex and polyomino of
/// up to 7 modules was proven at the sweep's limit with 600; with 200, 7 polyhexes of 7 stayed
/// open (every one closed with 600).
const MAX_TILT_EVALUATIONS: usize = 600;

/// The tilt search's first steps in (r, φ, t, τ₊, τ₋): r and φ as the floor search's halved
/// twice, t by the factor 1 ± 0.01, the tilts by 1e-3 (the coupling Ĝ_{v,3}/(λ̂₁ − λ̂₃) across
/// a box near the optimum is 1e-4 to 1e-2).
const TILT_STEPS: Tilted = [1.0 / 64.0, 1.0 / 32.0, 0.01, 1e-3, 1e-3];

/// The tilt search stops when its tilt step falls below this.
const MIN_TILT_STEP: f64 = 1e-6;

/// Most evaluations of the box bound spent choosing the density matrix on one box.
const MAX_DENSITY_EVALUATIONS: usize = 64;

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
    /// An upper bound of λ̂₁ for every heading vector: tr Ĝ ≤ n + Σ|p_i|² (rounded up).
    pub(crate) top: f64,
    /// The global dual forms (`dual.rs`): a near-optimal point and its symmetric images.
    pub(crate) duals: Vec<GlobalDual>,
}

/// The bound of one box, the best heading seen at its centre and the split coordinate.
#[derive(Debug, Clone)]
pub(crate) struct BoxResult {
    /// Rigorous lower bound of f on the box.
    pub(crate) bound: f64,
    /// The coordinate whose interval costs the bound most.
    pub(crate) split: usize,
    /// The best top-pair density found, a start for the sub-boxes.
    pub(crate) hint: Hint,
}

/// A top-pair density in absolute terms (the weight r ∈ [0, 1] and the unit axis v₊ of the
/// heavier term), handed from a box to its sub-boxes, whose centres have other eigenvectors.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Hint {
    r: f64,
    axis: [f64; 3],
}

impl Hint {
    /// The (r, φ) of this density on the centre's top pair (the axis projected onto it).
    fn on(&self, c: &Centre) -> (f64, f64) {
        let [e1, e2, _] = c.vectors;
        (self.r, 2.0 * dot3(self.axis, e2).atan2(dot3(self.axis, e1)))
    }

    /// The density (r, φ) on the centre's top pair in absolute terms.
    fn of(c: &Centre, r: f64, phi: f64) -> Hint {
        let (s, co) = (0.5 * phi).sin_cos();
        let [e1, e2, _] = c.vectors;
        Hint {
            r,
            axis: [0, 1, 2].map(|k| co * e1[k] + s * e2[k]),
        }
    }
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
    let (vp, vm) = top_axes(c, phi);
    density(r, vp, vm)
}

/// The axes v₊ and v₋ of [`top_density`]: e₁ and e₂ of the centre rotated by φ/2.
fn top_axes(c: &Centre, phi: f64) -> ([f64; 3], [f64; 3]) {
    let (s, co) = (0.5 * phi).sin_cos();
    let [e1, e2, _] = c.vectors;
    (
        [0, 1, 2].map(|k| co * e1[k] + s * e2[k]),
        [0, 1, 2].map(|k| co * e2[k] - s * e1[k]),
    )
}

/// ½(1+r)·v₊v₊ᵀ + ½(1−r)·v₋v₋ᵀ for any axes v± (not necessarily unit or orthogonal), scaled so
/// that Σγ|v|² ≤ 1 holds exactly: ρ is then positive semidefinite with trace ≤ 1, so
/// ⟨ρ, Ĝ⟩ = Σγ vᵀĜv ≤ λ̂₁·Σγ|v|² ≤ λ̂₁.
fn density(r: f64, vp: [f64; 3], vm: [f64; 3]) -> ([(f64, [f64; 3]); 2], Form) {
    let (wp, wm) = (0.5 * (1.0 + r), 0.5 * (1.0 - r));
    let t = (wp * dot3(vp, vp) + wm * dot3(vm, vm)) * (1.0 + 16.0 * EPS);
    let terms = [(wp / t, vp), (wm / t, vm)];
    (terms, Form::single(terms[0].0, vp).plus(terms[1].0, vm))
}

/// Rounds of [`Bounder::recentred_search`] on one box: in the experiment that chose it, 1 round
/// proved 17 of the 26 polyhexes of 8 modules the tilt search left open at the sweep's limit,
/// 2 rounds 19 and 4 rounds 20 (the final code 19). CPU time on those 34 shapes and the 3×4 grid
/// (one run each, 2 threads): 34 % more than without it in the experiment, 70 % with the final code.
const MAX_RECENTRE_ROUNDS: usize = 4;

/// The separable form of the floor bound at one tangent point and the parts of its line.
struct FloorForm {
    /// (c + p)·ρ_A − slope·ρ_B, rounded the safe way.
    lin: Form,
    /// The line's constant 3√L₁/(2√t) before −p·L₁.
    tangent: f64,
    /// √L₁/(2t^(3/2)), the weight of B.
    slope: f64,
    /// The floor gain p.
    p: f64,
}

/// What the floor bound ([`Bounder::floor_bound`]) of one box holds fixed while its density and
/// tangent point are searched.
#[derive(Clone, Copy)]
pub(super) struct FloorBox<'a> {
    /// The box centre's eigen-pairs.
    pub(super) centre: &'a Centre,
    /// The box's arcs of u = 2θ.
    pub(super) arcs: &'a Arcs,
    /// The λ̂₃ form ρ_B (B = ⟨ρ_B, Ĝ⟩ ≥ λ̂₃).
    pub(super) rho_b: &'a Form,
    /// (L₁, U₁): λ̂₁ ∈ [L₁, U₁] on the box.
    pub(super) l1: (f64, f64),
    /// An upper bound of B on the box.
    pub(super) b_up: f64,
}

/// A top-pair density and floor tangent point with its axes tilted toward e₃: the point
/// (r, φ, t, τ₊, τ₋) of [`Bounder::tilt_search`].
pub(super) type Tilted = [f64; 5];

/// The density of [`top_density`]`(r, φ)` with its axes tilted toward the centre's e₃,
/// v± + τ±·e₃ (`tilt` = [τ₊, τ₋]), normalized the same way.
///
/// Near the energy floor the top pair's plane turns toward e₃ across a box: λ̂₁ exceeds the
/// untilted ⟨ρ, Ĝ⟩ by about |Ĝ_{v,3}|²/(λ̂₁ − λ̂₃) (the coupling of v to e₃), and a form fixed at
/// the centre's eigenvectors loses that, second order in the box but with the weight c ≈ 1,276
/// of the energy term. Tilted axes follow the eigenvector where the box's minimum sits.
pub(super) fn tilted_density(c: &Centre, r: f64, phi: f64, tilt: [f64; 2]) -> Form {
    let (vp, vm) = top_axes(c, phi);
    let e3 = c.vectors[2];
    let vp = [0, 1, 2].map(|k| vp[k] + tilt[0] * e3[k]);
    let vm = [0, 1, 2].map(|k| vm[k] + tilt[1] * e3[k]);
    density(r, vp, vm).1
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
            top: pos
                .iter()
                .fold(pos.len() as f64, |t, p| t + (p[0] * p[0] + p[1] * p[1]))
                * (1.0 + 1e-12),
            duals: Vec::new(),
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
        hint: Option<Hint>,
    ) -> BoxResult {
        let c = Centre::new(gram);
        let arcs = Arcs::new(lo, hi);
        let mut dual = f64::NEG_INFINITY;
        for d in &self.duals {
            dual = dual.max(self.dual_bound(d, &arcs));
            if dual >= target {
                break;
            }
        }
        if dual >= target {
            return BoxResult {
                bound: dual,
                split: widest(lo, hi),
                hint: Hint::of(&c, 1.0, 0.0),
            };
        }
        let e3 = c.vectors[2];
        // λ̂₃ ≤ v₃ᵀĜv₃/|v₃|² ≤ B: γ rounded so that γ|v₃|² ≥ 1.
        let rho_b = Form::single(1.0 / (dot3(e3, e3) * (1.0 - 16.0 * EPS)), e3);
        let b_range = (
            self.modules.lower_sum(&rho_b, &arcs, None),
            self.modules.upper_sum(&rho_b, &arcs),
        );
        let b0 = c.values[2];
        let hinted = hint.map(|h| h.on(&c));
        let (phase, a_low) = self.separating_phase(&c, &arcs, hinted.map(|h| h.1));
        let simple = self.simple(a_low, b_range.1);
        let eval = |r: f64, phi: f64| {
            let (terms, rho_a) = top_density(&c, r, phi);
            self.joint(&rho_a, c.value(&terms), &rho_b, b_range, b0, &arcs)
        };
        let mut starts = vec![self.stationary_density(&c, centre), (1.0, phase)];
        starts.extend(hinted);
        let (r, phi, best) = if self.global.max(simple) >= target {
            (1.0, 0.0, f64::NEG_INFINITY)
        } else {
            search_density(&starts, eval, target)
        };
        // The form the floor bound ended with: a box left open is split where it loses most.
        let mut floor_form = None;
        let mut bound = self.global.max(simple).max(best).max(dual);
        if bound < target {
            let l1 = self.half_n.max(a_low);
            let u1 = self.top_on_box(&c, lo, hi);
            let starts = [(0.0, 0.0, b_range.1), (r, phi, b_range.1), (0.0, 0.0, b0)];
            let fb = FloorBox {
                centre: &c,
                arcs: &arcs,
                rho_b: &rho_b,
                l1: (l1, u1),
                b_up: b_range.1,
            };
            let (point, floor) = self.floor_search(&fb, &starts, target);
            bound = bound.max(floor);
            if bound < target {
                let start = [point.0, point.1, point.2, 0.0, 0.0];
                let (value, form) = self.recentred_search(&fb, start, target);
                bound = bound.max(value);
                floor_form = Some(form);
            }
        }
        let near = target - bound <= LEVEL_GATE * target.abs();
        if bound < target && near && self.level_test(&c, centre, &arcs, &rho_b, target) {
            bound = target;
        }
        let split = floor_form
            .filter(|_| bound < target)
            .and_then(|form| self.costliest(&form, &arcs, lo, hi, centre))
            .unwrap_or_else(|| widest(lo, hi));
        BoxResult {
            bound,
            split,
            hint: Hint::of(&c, r, phi),
        }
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

    /// The phase φ of the pure top-pair density (r = 1) with the largest certified lower bound
    /// A_L(φ) of ⟨ρ, Ĝ⟩ ≤ λ̂₁ on the box, and that bound: a scan of [`PHASE_SCAN`] phases, then a
    /// golden-section search around the best. At a kink (λ̂₁ ≈ λ̂₂) the best phase is the
    /// direction separating the box's top-pair off-diagonal part from zero, which the centre's
    /// eigenvectors (φ = 0) miss once the box is as wide as the centre's eigenvalue split.
    fn separating_phase(&self, c: &Centre, arcs: &Arcs, around: Option<f64>) -> (f64, f64) {
        let a_low = |phi: f64| {
            self.modules
                .lower_sum(&top_density(c, 1.0, phi).1, arcs, None)
        };
        let step = TAU / PHASE_SCAN as f64;
        let mut best = (0.0, a_low(0.0));
        let scan = match around {
            Some(phi) => vec![phi],
            None => (1..PHASE_SCAN).map(|k| k as f64 * step).collect(),
        };
        for phi in scan {
            let v = a_low(phi);
            if v > best.1 {
                best = (phi, v);
            }
        }
        // Golden section on [φ − step, φ + step] (any phase is valid: this only tightens).
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut a, mut b) = (best.0 - step, best.0 + step);
        let (mut x1, mut x2) = (b - g * (b - a), a + g * (b - a));
        let (mut f1, mut f2) = (a_low(x1), a_low(x2));
        for _ in 0..PHASE_GOLDEN_STEPS {
            if f1 >= f2 {
                b = x2;
                (x2, f2) = (x1, f1);
                x1 = b - g * (b - a);
                f1 = a_low(x1);
            } else {
                a = x1;
                (x1, f1) = (x2, f2);
                x2 = a + g * (b - a);
                f2 = a_low(x2);
            }
        }
        for (x, v) in [(x1, f1), (x2, f2)] {
            if v > best.1 {
                best = (x, v);
            }
        }
        best
    }

    /// The floor bound: with A = ⟨ρ_A, Ĝ⟩ ≤ λ̂₁, B = ⟨ρ_B, Ĝ⟩ ≥ λ̂₃ and λ̂₁ ∈ [L₁, U₁]
    /// (`l1`, `u1`), f = c·λ̂₁ + √λ̂₁·λ̂₃^(−1/2) ≥ (c + p)·A + √L₁·(3/(2√t) − B/(2t^(3/2))) − p·L₁
    /// for any tangent point t > 0 and p = [`floor_gain`]`(L₁, U₁, t)`: a separable form with no
    /// curvature term, tight where the box's minimum sits on the energy floor (λ̂₁ ≈ n/2).
    /// `b_up` ≥ B on the box.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn floor_bound(
        &self,
        rho_a: &Form,
        rho_b: &Form,
        (l1, u1): (f64, f64),
        t: f64,
        b_up: f64,
        arcs: &Arcs,
    ) -> f64 {
        if !(t > 0.0 && t.is_finite() && l1 > 0.0 && b_up.is_finite()) {
            return f64::NEG_INFINITY;
        }
        let FloorForm {
            lin,
            tangent,
            slope,
            p,
        } = self.floor_form(rho_a, rho_b, (l1, u1), t);
        let sum = self.modules.lower_sum(&lin, arcs, None);
        let constant = tangent - p * l1;
        let err = 8.0 * EPS * (tangent + slope * b_up.abs() + p * l1);
        constant + sum - err - 4.0 * EPS * (constant.abs() + sum.abs())
    }

    /// The separable form (c + p)·ρ_A − slope·ρ_B of [`Self::floor_bound`] at the tangent point
    /// t, with its line's constant and slope.
    fn floor_form(&self, rho_a: &Form, rho_b: &Form, (l1, u1): (f64, f64), t: f64) -> FloorForm {
        // √L₁ rounded down and c + p rounded down (f only grows with both); the tangent's
        // constant and slope are within 8ε of the exact ones at t, which costs at most
        // 8ε·(constant + slope·B_U), and p·L₁ is rounded by at most 8ε of itself.
        let k = l1.sqrt() * (1.0 - 4.0 * EPS);
        let p = floor_gain(l1, u1, t);
        let rt = t.sqrt();
        let tangent = 1.5 * k / rt;
        let slope = 0.5 * k / (t * rt);
        let lin = rho_a
            .scaled((self.c + p) * (1.0 - 8.0 * EPS))
            .sum(&rho_b.scaled(-slope));
        FloorForm {
            lin,
            tangent,
            slope,
            p,
        }
    }

    /// An upper bound U₁ of λ̂₁ on the box [lo, hi] with centre `c`: λ̂₁ at the centre plus
    /// Σ_i (hi_i − lo_i)(1 + |p_i|²), since moving θ_i by δ changes m̂_i m̂_iᵀ by at most
    /// 2|δ|(1 + |p_i|²) in spectral norm (Weyl), with a generous allowance for the centre's
    /// rounded eigenvalue; never above the global [`Bounder::top`].
    pub(super) fn top_on_box(&self, c: &Centre, lo: &[f64], hi: &[f64]) -> f64 {
        let m = &self.modules;
        let spread: f64 = (0..lo.len())
            .map(|i| (hi[i] - lo[i]) * (1.0 + m.x[i] * m.x[i] + m.y[i] * m.y[i]))
            .sum();
        let u = (c.values[0] + spread) * (1.0 + 1e-9) + 1e-9;
        if u.is_finite() {
            u.min(self.top)
        } else {
            self.top
        }
    }

    /// The largest [`Self::floor_bound`] on `fb` a compass search over (r, φ, t) finds from
    /// `starts` (top-pair densities and tangent points), stopping once it reaches `stop`; with
    /// its point.
    fn floor_search(
        &self,
        fb: &FloorBox,
        starts: &[(f64, f64, f64)],
        stop: f64,
    ) -> ((f64, f64, f64), f64) {
        let eval = |(r, phi, t): (f64, f64, f64)| {
            let rho_a = top_density(fb.centre, r, phi).1;
            self.floor_bound(&rho_a, fb.rho_b, fb.l1, t, fb.b_up, fb.arcs)
        };
        compass3(
            starts,
            eval,
            stop,
            0.01,
            MAX_FLOOR_EVALUATIONS,
            MIN_PHASE_STEP,
        )
    }

    /// The largest [`Self::floor_bound`] on `fb` with a [`tilted_density`] that a compass
    /// search over (r, φ, t, τ₊, τ₋) finds from `start` (the untilted floor search's point),
    /// stopping once it reaches `stop` or after [`MAX_TILT_EVALUATIONS`].
    pub(super) fn tilt_search(&self, fb: &FloorBox, start: Tilted, stop: f64) -> (Tilted, f64) {
        let eval = |q: Tilted| {
            let rho_a = tilted_density(fb.centre, q[0], q[1], [q[3], q[4]]);
            self.floor_bound(&rho_a, fb.rho_b, fb.l1, q[2], fb.b_up, fb.arcs)
        };
        compass(start, eval, stop, TILT_STEPS, MAX_TILT_EVALUATIONS)
    }

    /// The [`Self::tilt_search`] on `fb` from `start`, then up to [`MAX_RECENTRE_ROUNDS`] rounds
    /// that move the linearization point from the box centre to where the best form so far has
    /// its box minimum (each module's minimizer on its arc, `Modules::argmin_gram`): the floor
    /// and tilt searches again with that point's eigenvectors, kept while they raise the bound.
    ///
    /// On a wide box the centre's eigenvectors can be far from those of the point where f is
    /// smallest, and every density built on them loses the difference; any density is valid, so
    /// the bound stays rigorous whichever point supplies it. Stops once the value reaches `stop`.
    /// Returns the value and the floor form ([`Self::floor_form`]'s `lin`) that reached it.
    pub(super) fn recentred_search(&self, fb: &FloorBox, start: Tilted, stop: f64) -> (f64, Form) {
        let form_at = |c: &Centre, q: Tilted| {
            let rho_a = tilted_density(c, q[0], q[1], [q[3], q[4]]);
            self.floor_form(&rho_a, fb.rho_b, fb.l1, q[2]).lin
        };
        let (mut point, mut value) = self.tilt_search(fb, start, stop);
        let mut form = form_at(fb.centre, point);
        for _ in 0..MAX_RECENTRE_ROUNDS {
            if value >= stop {
                break;
            }
            let next = Centre::new(self.modules.argmin_gram(&form, fb.arcs));
            let there = FloorBox {
                centre: &next,
                ..*fb
            };
            let t = point[2];
            let starts = [(0.0, 0.0, t), (1.0, 0.0, t), (0.0, 0.0, fb.b_up)];
            // The tilt search starts at the floor search's point with its value (no tilt), and
            // returns at once when that already reaches `stop`.
            let (p, _) = self.floor_search(&there, &starts, stop);
            let (q, v) = self.tilt_search(&there, [p.0, p.1, p.2, 0.0, 0.0], stop);
            if v <= value {
                break;
            }
            (point, value) = (q, v);
            form = form_at(&next, q);
        }
        (value, form)
    }

    /// f ≥ √(L₁/U₃) + c·L₁ from λ̂₁ ≥ L₁ = max(n/2, A_L) (A_L a certified lower bound of a
    /// density's ⟨ρ, Ĝ⟩) and λ̂₃ ≤ U₃ (f is increasing in λ̂₁ and decreasing in λ̂₃).
    fn simple(&self, a_low: f64, u3: f64) -> f64 {
        let l1 = self.half_n.max(a_low);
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
    fn joint(
        &self,
        rho_a: &Form,
        a0: f64,
        rho_b: &Form,
        (bl, bu): (f64, f64),
        b0: f64,
        arcs: &Arcs,
    ) -> f64 {
        let m = &self.modules;
        let al = m.lower_sum(rho_a, arcs, None).min(a0);
        let au = m.upper_sum(rho_a, arcs).max(a0);
        let (bl, bu) = (bl.min(b0), bu.max(b0));
        if !(al > 0.0 && bl > 0.0 && a0.is_finite() && b0.is_finite()) {
            return f64::NEG_INFINITY;
        }
        let (h0, ha, hb) = Self::tangent(a0, b0);
        // h + ½κ(a − a₀)² is convex on the rectangle for κ ≥ (1/3)·a^(−3/2)·b^(−1/2).
        let kappa = (1.0 / 3.0) / (al * al.sqrt() * bl.sqrt()) * (1.0 + 1e-12);
        let (wa, wb) = ((au - a0).max(a0 - al), (bu - b0).max(b0 - bl));
        let lin = rho_a.scaled(ha + self.c).sum(&rho_b.scaled(hb));
        let sum = m.lower_sum(&lin, arcs, None);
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
        value - err - 4.0 * EPS * (constant.abs() + sum.abs())
    }

    /// The coordinate whose term of `lin` loses most between the centre and its minimum on the
    /// box's arc, among those at least 1/[`BALANCE`] as wide as the widest (so no interval is
    /// left unsplit while the others shrink to nothing: a term can be flat in the form yet
    /// matter to f); `None` when no term loses.
    fn costliest(
        &self,
        lin: &Form,
        arcs: &Arcs,
        lo: &[f64],
        hi: &[f64],
        centre: &[f64],
    ) -> Option<usize> {
        let m = &self.modules;
        let mut per_module = vec![0.0; lo.len()];
        m.lower_sum(lin, arcs, Some(per_module.as_mut_slice()));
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

/// The largest gain p ≥ 0 (rounded down) with √a·b^(−1/2) ≥ √L·(3/(2√t) − b/(2t^(3/2))) + p·(a − L)
/// for every a ∈ [L, U] and b > 0 (L, U, t > 0).
///
/// The left side minus the right is concave in a, so the two ends suffice. At a = L it is the
/// convexity of b^(−1/2) (tangent at t). At a = U its minimum over b is at b = t·(U/L)^(1/3) and
/// equals (3/(2√t))·L^(1/6)·(U^(1/3) − L^(1/3)) − p·(U − L), which is ≥ 0 for
/// p ≤ (3/(2√t))·L^(1/6) / (U^(2/3) + (UL)^(1/3) + L^(2/3)) (no cancellation). As U → L this is
/// ½/√(Lt), the exact slope of √(a/t): with p the floor bound loses only a fraction of
/// (√λ̂₁ − √L)/√t where λ̂₁ sits slightly above the floor. The float result is scaled down by
/// 1e-12, far more than its rounding (a few ε).
pub(super) fn floor_gain(l: f64, u: f64, t: f64) -> f64 {
    let u = u.max(l);
    if !(l > 0.0 && t > 0.0 && u.is_finite() && t.is_finite()) {
        return 0.0;
    }
    let (cl, cu) = (l.cbrt(), u.cbrt());
    let p = 1.5 / t.sqrt() * l.powf(1.0 / 6.0) / (cu * cu + cu * cl + cl * cl);
    if p.is_finite() {
        p * (1.0 - 1e-12)
    } else {
        0.0
    }
}

/// Coordinates narrower than the widest by more than this factor are not split first. Widths
/// halve at each split, so 3 chooses among the widest and those half as wide. With the split
/// taken from the floor form, `optimize --certify` proves grid-3x4 in 11,669 boxes with any
/// factor from 2.1 to 3.5; 2 (in rounding, the widest only) takes 21,656, 4 (by rounding, at
/// times a quarter as wide too) 18,139, 5 16,653 and 8 53,838.
const BALANCE: f64 = 3.0;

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

/// Compass search over (r, φ, s): a top-pair density (r ∈ [0, 1], φ radians) and a positive
/// parameter s stepped by the factor 1 ± `ds`, from the best of `starts`. The steps (1/16, 1/8,
/// `ds`) halve when no direction improves; it stops once the best value reaches `stop`, after
/// `max_evaluations`, or when the phase step falls below `min_phase_step`. Returns the best point
/// and its value.
pub(super) fn compass3(
    starts: &[(f64, f64, f64)],
    eval: impl Fn((f64, f64, f64)) -> f64,
    stop: f64,
    ds: f64,
    max_evaluations: usize,
    min_phase_step: f64,
) -> ((f64, f64, f64), f64) {
    let mut best = (starts[0], f64::NEG_INFINITY);
    let mut count = 0;
    for &p in starts {
        let v = eval(p);
        count += 1;
        if v > best.1 {
            best = (p, v);
        }
    }
    let (mut dr, mut dphi, mut ds) = (0.0625, 0.125, ds);
    while best.1 < stop && count < max_evaluations && dphi >= min_phase_step {
        let mut improved = false;
        for k in 0..6 {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let (mut r, mut phi, mut s) = best.0;
            match k / 2 {
                0 => r = (r + sign * dr).clamp(0.0, 1.0),
                1 => phi += sign * dphi,
                _ => s *= 1.0 + sign * ds,
            }
            if (r, phi, s) == best.0 {
                continue;
            }
            let v = eval((r, phi, s));
            count += 1;
            if v > best.1 {
                best = ((r, phi, s), v);
                improved = true;
                break;
            }
        }
        if !improved {
            dr *= 0.5;
            dphi *= 0.5;
            ds *= 0.5;
        }
    }
    best
}

/// Compass search over a [`Tilted`] point (r clamped to [0, 1], t stepped by the factor
/// 1 ± its step, the others added to) from `start` with first steps `steps`. The ten moves (each
/// coordinate, + and −) are tried in turn; the first that improves is taken, its step doubled
/// and the move tried first from then on; all steps halve when none improves. (Keeping the
/// successful move in front proved 8 of the 34 polyhexes of 8 modules left open by trying the
/// moves in a fixed order, at the same 600 evaluations, and took 12 % less CPU time in one paired
/// run.) It stops
/// once the value reaches `stop`, after `max_evaluations`, or when the tilt step falls below
/// [`MIN_TILT_STEP`]. Returns the best point and its value.
fn compass(
    start: Tilted,
    eval: impl Fn(Tilted) -> f64,
    stop: f64,
    mut steps: Tilted,
    max_evaluations: usize,
) -> (Tilted, f64) {
    let mut best = (start, eval(start));
    let mut count = 1;
    let mut moves: [(usize, f64); 10] = std::array::from_fn(|k| (k / 2, [1.0, -1.0][k % 2]));
    while best.1 < stop && count < max_evaluations && steps[3] > MIN_TILT_STEP {
        let mut improved = None;
        for (k, &(d, sign)) in moves.iter().enumerate() {
            let mut q = best.0;
            if d == 2 {
                q[2] *= 1.0 + sign * steps[2];
            } else {
                q[d] += sign * steps[d];
            }
            q[0] = q[0].clamp(0.0, 1.0);
            if q == best.0 {
                continue;
            }
            let v = eval(q);
            count += 1;
            if v > best.1 {
                best = (q, v);
                improved = Some(k);
                break;
            }
        }
        match improved {
            Some(k) => {
                steps[moves[k].0] *= 2.0;
                moves[..=k].rotate_right(1);
            }
            None => steps.iter_mut().for_each(|s| *s *= 0.5),
        }
    }
    best
}

/// Maximizes `eval(r, φ)` over r ∈ [0, 1], φ ∈ ℝ: the given starts and a few fixed ones, then
/// a compass search from the best; stops as soon as a value reaches `stop` (the box closes: a
/// larger bound would not matter).
fn search_density(
    starts: &[(f64, f64)],
    eval: impl Fn(f64, f64) -> f64,
    stop: f64,
) -> (f64, f64, f64) {
    use std::f64::consts::FRAC_PI_4;
    let mut best = (1.0, 0.0, f64::NEG_INFINITY);
    let mut count = 0;
    let fixed = [
        (1.0, 0.0),
        (0.0, 0.0),
        (1.0, 2.0 * FRAC_PI_4),
        (1.0, -2.0 * FRAC_PI_4),
    ];
    for &(r, phi) in starts.iter().chain(&fixed) {
        if best.2 >= stop {
            return best;
        }
        let v = eval(r, phi);
        count += 1;
        if v > best.2 {
            best = (r, phi, v);
        }
    }
    // Compass search; a successful direction is tried first again with a doubled step.
    let (mut dr, mut dphi) = (0.0625, 0.125);
    let mut dirs = [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)];
    while dphi >= MIN_PHASE_STEP && count < MAX_DENSITY_EVALUATIONS && best.2 < stop {
        let mut improved = None;
        for (k, &(sr, sp)) in dirs.iter().enumerate() {
            let r = (best.0 + sr * dr).clamp(0.0, 1.0);
            let phi = best.1 + sp * dphi;
            if (r, phi) == (best.0, best.1) {
                continue;
            }
            let v = eval(r, phi);
            count += 1;
            if v > best.2 {
                best = (r, phi, v);
                improved = Some(k);
                break;
            }
        }
        match improved {
            Some(k) => {
                dirs.swap(0, k);
                if dirs[0].0 != 0.0 {
                    dr = (2.0 * dr).min(0.5);
                } else {
                    dphi = (2.0 * dphi).min(1.0);
                }
            }
            None => {
                dr *= 0.5;
                dphi *= 0.5;
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::Config;

    /// The smallest f over the box's corners, centre and `samples` points (a deterministic
    /// low-discrepancy walk): every one of them is at least a valid bound of the box.
    fn sampled_min(obj: &Objective, lo: &[f64], hi: &[f64], samples: usize) -> f64 {
        let n = lo.len();
        let mut best = f64::INFINITY;
        let mut theta = vec![0.0; n];
        for k in 0..samples {
            for i in 0..n {
                // Additive recurrence with irrational steps, one per coordinate.
                let frac =
                    (0.5 + (k as f64) * (2f64.sqrt() + i as f64 * 0.7548776662466927)).fract();
                theta[i] = lo[i] + (hi[i] - lo[i]) * frac;
            }
            best = best.min(obj.value(&theta));
        }
        let centre: Vec<f64> = lo.iter().zip(hi).map(|(a, b)| 0.5 * (a + b)).collect();
        best.min(obj.value(&centre))
    }

    fn shape(cells: &[(i32, i32)]) -> Vec<[f64; 2]> {
        // Triangular lattice, 0.1 m apart, centred on the centroid.
        let p: Vec<[f64; 2]> = cells
            .iter()
            .map(|&(a, b)| {
                [
                    0.1 * (a as f64 + 0.5 * b as f64),
                    0.1 * 0.75f64.sqrt() * b as f64,
                ]
            })
            .collect();
        let n = p.len() as f64;
        let (cx, cy) = p
            .iter()
            .fold((0.0, 0.0), |s, q| (s.0 + q[0] / n, s.1 + q[1] / n));
        p.iter().map(|q| [q[0] - cx, q[1] - cy]).collect()
    }

    proptest! {
        #![proptest_config(Config { cases: 48, failure_persistence: None, ..Config::default() })]

        /// The box bound (with and without a parent's density hint, and with a target just
        /// above the sampled minimum, so that the level test is tried too) never exceeds f
        /// anywhere on a dense sample of the box.
        #[test]
        fn the_box_bound_never_exceeds_a_dense_sample_of_f(
            cells in proptest::sample::subsequence(
                vec![(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (-1, 1), (0, 2), (3, 0)], 3..=6),
            centre in proptest::collection::vec(0.0..std::f64::consts::PI, 6),
            log_width in -7.0f64..0.0,
            hint_r in 0.0f64..1.0,
            hint_phi in -3.2f64..3.2,
            t_scale in 0.2f64..5.0,
            offsets in proptest::collection::vec(0.0f64..1.0, 6),
            elsewhere in proptest::collection::vec(0.0..std::f64::consts::PI, 6),
            tilt in proptest::collection::vec(-0.3f64..0.3, 2),
        ) {
            let p = shape(&cells);
            let obj = Objective::new(&p, 0.028);
            let n = p.len();
            let w = 10f64.powf(log_width);
            let lo: Vec<f64> = centre[..n].iter().map(|c| c - 0.5 * w).collect();
            let hi: Vec<f64> = centre[..n].iter().map(|c| c + 0.5 * w).collect();
            let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * (a + b)).collect();
            let fmin = sampled_min(&obj, &lo, &hi, 4000);
            let bounder = Bounder::new(&obj);
            let gram = obj.scaled_gram(&mid);
            let c = Centre::new(gram);
            let hint = Hint::of(&c, hint_r, hint_phi);
            for target in [f64::INFINITY, fmin * (1.0 + 1e-12)] {
                for h in [None, Some(hint)] {
                    let r = bounder.bound(&lo, &hi, &mid, gram, target, h);
                    prop_assert!(r.bound <= fmin, "bound {} > sampled {} (w {w}, target {target})", r.bound, fmin);
                    prop_assert!(r.split < n);
                }
            }
            // The floor bound for any density and tangent point, and the global dual forms of
            // a point inside the box and of one anywhere (with the box bound using them).
            let arcs = Arcs::new(&lo, &hi);
            let e3 = c.vectors[2];
            let rho_b = Form::single(1.0 / (dot3(e3, e3) * (1.0 - 16.0 * EPS)), e3);
            let b_up = bounder.modules.upper_sum(&rho_b, &arcs);
            let l1 = (bounder.half_n, bounder.top_on_box(&c, &lo, &hi));
            // U₁ bounds λ̂₁ on the box (corners of the sample included).
            for k in 0..500 {
                let theta: Vec<f64> = (0..n)
                    .map(|i| lo[i] + (hi[i] - lo[i]) * (0.5 + k as f64 * (0.618_033_988_7 + 0.414_213_562 * i as f64)).fract())
                    .collect();
                let lam1 = crate::linalg::sym3_eigenvalues(obj.scaled_gram(&theta))
                    .into_iter()
                    .fold(f64::MIN, f64::max);
                prop_assert!(lam1 <= l1.1, "λ̂₁ {lam1} > U₁ {} (w {w})", l1.1);
            }
            let floor = bounder.floor_bound(&top_density(&c, hint_r, hint_phi).1, &rho_b, l1, t_scale * c.values[2], b_up, &arcs);
            prop_assert!(floor <= fmin, "floor bound {floor} > sampled {fmin} (w {w})");
            // The same with the axes tilted toward e₃, and the tilt search from that point.
            let t = t_scale * c.values[2];
            let tilted = tilted_density(&c, hint_r, hint_phi, [tilt[0], tilt[1]]);
            let floor = bounder.floor_bound(&tilted, &rho_b, l1, t, b_up, &arcs);
            prop_assert!(floor <= fmin, "tilted floor bound {floor} > sampled {fmin} (w {w})");
            let start = [hint_r, hint_phi, t, tilt[0], tilt[1]];
            let fb = FloorBox { centre: &c, arcs: &arcs, rho_b: &rho_b, l1, b_up };
            let searched = bounder.tilt_search(&fb, start, f64::INFINITY).1;
            prop_assert!(searched <= fmin, "tilt search {searched} > sampled {fmin} (w {w})");
            prop_assert!(searched >= floor, "the search keeps its start: {searched} < {floor}");
            let recentred = bounder.recentred_search(&fb, start, f64::INFINITY).0;
            prop_assert!(recentred <= fmin, "re-linearized {recentred} > sampled {fmin} (w {w})");
            prop_assert!(recentred >= searched, "re-linearizing never lowers: {recentred} < {searched}");
            let inside: Vec<f64> = lo.iter().zip(&hi).zip(&offsets).map(|((a, b), o)| a + (b - a) * o).collect();
            let mut with_duals = bounder.clone();
            with_duals.install_duals(&obj, &inside);
            with_duals.install_duals(&obj, &elsewhere[..n]);
            for d in &with_duals.duals {
                let v = with_duals.dual_bound(d, &arcs);
                prop_assert!(v <= fmin, "dual bound {v} > sampled {fmin} (w {w})");
            }
            for target in [f64::INFINITY, fmin * (1.0 + 1e-12)] {
                let r = with_duals.bound(&lo, &hi, &mid, gram, target, None);
                prop_assert!(r.bound <= fmin, "bound with duals {} > sampled {fmin} (w {w})", r.bound);
            }
        }
    }

    proptest! {
        #![proptest_config(Config { cases: 256, failure_persistence: None, ..Config::default() })]

        /// The floor gain's line never exceeds √a·b^(−1/2) on a dense grid of a ∈ [L, U] and
        /// b over eight decades around t (with the minimizing b at a = U), to rounding; and
        /// for U close to L it is within 1 % of the exact slope ½/√(Lt).
        #[test]
        fn the_floor_gains_line_never_exceeds_the_condition_term(
            l in 0.5f64..10.0, spread in 0.0f64..3.0, t in 1e-3f64..10.0,
        ) {
            let u = l * (1.0 + spread);
            let p = floor_gain(l, u, t);
            prop_assert!(p >= 0.0);
            let line = |a: f64, b: f64| {
                l.sqrt() * (1.5 / t.sqrt() - 0.5 * b / (t * t.sqrt())) + p * (a - l)
            };
            let bstar = t * (u / l).cbrt();
            for ja in 0..=100 {
                let a = l + (u - l) * ja as f64 / 100.0;
                let bs = (0..=400).map(|jb| t * 10f64.powf(-4.0 + 8.0 * jb as f64 / 400.0));
                for b in bs.chain([bstar, t]) {
                    let (exact, lower) = ((a / b).sqrt(), line(a, b));
                    let rounding = 16.0 * EPS * (exact + (l / t).sqrt() * (1.5 + b / t) + p * u);
                    prop_assert!(lower <= exact + rounding, "a {a} b {b}: {lower} > {exact}");
                }
            }
            let near = floor_gain(l, l * 1.0001, t);
            prop_assert!(near >= 0.99 * 0.5 / (l * t).sqrt(), "{near}");
        }
    }

    #[test]
    fn a_hint_survives_the_round_trip_through_the_centre_basis() {
        let obj = Objective::new(&shape(&[(0, 0), (1, 0), (0, 1), (2, 0)]), 0.028);
        let c = Centre::new(obj.scaled_gram(&[0.3, 1.2, 2.0, 2.9]));
        for (r, phi) in [(1.0, 0.4), (0.3, -2.5), (0.0, 3.0)] {
            let (r2, phi2) = Hint::of(&c, r, phi).on(&c);
            let d = (phi2 - phi).rem_euclid(TAU);
            assert!(
                r2 == r && d.min(TAU - d) < 1e-12,
                "{r} {phi} -> {r2} {phi2}"
            );
        }
    }

    #[test]
    fn the_split_goes_to_the_wide_coordinate_whose_term_loses_most() {
        // The form (r × heading)²: a module's loss between the centre and its arc's minimum,
        // sampled densely, must be largest for the coordinate chosen, among those at least a
        // third as wide as the widest; a narrower coordinate is not chosen even where its term
        // loses more (the third case).
        let p = shape(&[(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (-1, 2)]);
        let obj = Objective::new(&p, 0.028);
        let b = Bounder::new(&obj);
        let form = Form::single(1.0, [0.0, 0.0, 1.0]);
        let q = |i: usize, t: f64| {
            let (s, c) = t.sin_cos();
            form.value(unit_row(p[i], s, c))
        };
        let lo = [0.1, 0.7, 1.3, 1.9, 2.5, 0.4];
        let cases = [
            [0.4, 0.4, 0.4, 0.4, 0.4, 0.4],
            [0.4, 0.2, 0.1, 0.4, 0.13, 0.3],
            [0.13, 0.13, 0.13, 0.4, 0.13, 0.13],
        ];
        for (case, &widths) in cases.iter().enumerate() {
            let hi: Vec<f64> = lo.iter().zip(&widths).map(|(l, w)| l + w).collect();
            let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * (a + b)).collect();
            let loss: Vec<f64> = (0..6)
                .map(|i| {
                    let m = (0..=4000)
                        .map(|k| q(i, lo[i] + (hi[i] - lo[i]) * k as f64 / 4000.0))
                        .fold(f64::INFINITY, f64::min);
                    q(i, mid[i]) - m
                })
                .collect();
            let eligible = |i: usize| widths[i] * 3.0 >= 0.4;
            let expect = (0..6)
                .filter(|&i| eligible(i))
                .max_by(|&i, &j| loss[i].total_cmp(&loss[j]))
                .unwrap();
            let got = b.costliest(&form, &Arcs::new(&lo, &hi), &lo, &hi, &mid);
            assert_eq!(got, Some(expect), "losses {loss:?}");
            // The choice is not a tie that sampling could flip.
            let second = (0..6)
                .filter(|&i| eligible(i) && i != expect)
                .map(|i| loss[i])
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(loss[expect] > second + 1e-6, "losses {loss:?}");
            let narrow_most = (0..6)
                .filter(|&i| !eligible(i))
                .map(|i| loss[i])
                .fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(case == 2, narrow_most > loss[expect], "losses {loss:?}");
        }
        // A term with no loss anywhere leaves the choice to the widest coordinate.
        let flat = Form::single(1.0, [0.0, 0.0, 0.0]);
        let hi: Vec<f64> = lo.iter().map(|l| l + 0.4).collect();
        let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * (a + b)).collect();
        assert_eq!(
            b.costliest(&flat, &Arcs::new(&lo, &hi), &lo, &hi, &mid),
            None
        );
    }

    #[test]
    fn the_separating_phase_beats_the_centre_eigenvectors_on_a_kink_box() {
        // A square of four at tangential headings sits on a kink (λ̂₁ = λ̂₂): on a box beside it
        // the best phase lower-bounds λ̂₁ above n/2 where the centre's e₁ (φ = 0) does not.
        let p = shape(&[(0, 0), (1, 0), (0, 1), (1, 1)]);
        let obj = Objective::new(&p, 0.028);
        let b = Bounder::new(&obj);
        let theta: Vec<f64> = p
            .iter()
            .map(|q| q[1].atan2(q[0]) + 0.5 * std::f64::consts::PI)
            .collect();
        let lo: Vec<f64> = theta
            .iter()
            .enumerate()
            .map(|(i, t)| t + 2e-3 * i as f64)
            .collect();
        let hi: Vec<f64> = lo.iter().map(|t| t + 1e-3).collect();
        let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * (a + b)).collect();
        let c = Centre::new(obj.scaled_gram(&mid));
        let arcs = Arcs::new(&lo, &hi);
        let (_, a_low) = b.separating_phase(&c, &arcs, None);
        let e1_only = b
            .modules
            .lower_sum(&top_density(&c, 1.0, 0.0).1, &arcs, None);
        assert!(a_low >= e1_only, "{a_low} < {e1_only}");
        assert!(a_low > b.half_n, "{a_low} vs n/2 = {}", b.half_n);
        // and it is still a lower bound of λ̂₁ on the box.
        let lam1 = crate::linalg::sym3_eigenvalues(obj.scaled_gram(&lo))
            .into_iter()
            .fold(f64::MIN, f64::max);
        assert!(a_low <= lam1, "{a_low} > {lam1}");
    }
}
