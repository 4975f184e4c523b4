//! The global dual bound: one separable form, fixed for the whole search, that is stationary at
//! a near-optimal heading vector θ* (parent module, "global dual").
//!
//! The floor bound ([`Bounder::floor_bound`]) holds for any top-pair density ρ_A, any ρ_B and any
//! tangent point t. Taken at θ* with ρ_A the density that makes the form stationary there
//! (the KKT multipliers of the kink), ρ_B = e₃e₃ᵀ and t = λ̂₃ of θ*, every module's term has a
//! stationary point at θ*_i; when that is each term's minimum over its whole circle, the bound on
//! the root box [0, π]ⁿ is f(θ*) up to the loss of replacing √λ̂₁ by √(n/2) (second order: the
//! optimum sits on the energy floor λ̂₁ ≈ n/2), and the whole search space is proven at once.
//! Where some term is not minimal there (another local optimum of nearly the same value, or an
//! image under a symmetry that fixes no module), the same form still closes every box away from
//! it, at the cost of one separable sum per box. Any θ* gives a valid bound; a poor one only a
//! weak bound. θ* comes from the incumbent's headings when the caller gives them and from the
//! floor problem's dual (`optimize::floor`), each polished onto the kink
//! (`optimize::kink::polish`), and is replaced during the search by the polished box
//! centres during the search (the lowest seen and the hardest open box's), one set of forms per
//! distinct point; the forms of its images under the positions' symmetries
//! (`symmetry.rs`) are used alongside.

use super::bound::{Arcs, Form};
use super::node::{top_density, Bounder, Centre};
use crate::linalg::dot3;
use crate::objective::Objective;
use crate::optimize::{floor, kink};
use std::f64::consts::PI;

/// Unit round-off of f64.
const EPS: f64 = f64::EPSILON;

/// Most global dual forms kept (each costs one separable sum on every box it does not close).
const MAX_DUAL_FORMS: usize = 48;

/// Points closer than this in every heading (radians, mod π) are the same point.
const SAME_POINT: f64 = 1e-6;

/// The fixed form of the global dual bound.
#[derive(Debug, Clone)]
pub(crate) struct GlobalDual {
    /// The top-pair density at θ* (Σγ|v|² ≤ 1).
    rho_a: Form,
    /// e₃e₃ᵀ/|e₃|² at θ*, rounded so that γ|e₃|² ≥ 1.
    rho_b: Form,
    /// The tangent point t = λ̂₃(θ*) (dimensionless).
    t: f64,
    /// An upper bound of ⟨ρ_B, Ĝ⟩ over every heading vector (the root box's).
    b_up: f64,
    /// The point θ* (radians).
    theta: Vec<f64>,
    /// f(θ*) (the forms are tried lowest first).
    pub(crate) value: f64,
}

impl Bounder {
    /// The global dual form stationary at `theta` (radians), if its eigenvalues are usable.
    pub(crate) fn global_dual(&self, objective: &Objective, theta: &[f64]) -> Option<GlobalDual> {
        let c = Centre::new(objective.scaled_gram(theta));
        let t = c.values[2];
        if !(t > 0.0 && t.is_finite()) {
            return None;
        }
        let e3 = c.vectors[2];
        let rho_b = Form::single(1.0 / (dot3(e3, e3) * (1.0 - 16.0 * EPS)), e3);
        // The form (c + p)·ρ_A − s·ρ_B of the floor bound with s its slope at t and p its gain
        // (L₁ = n/2, U₁ the global bound of λ̂₁).
        let slope = 0.5 * self.half_n.sqrt() / (t * t.sqrt());
        let gain = super::node::floor_gain(self.half_n, self.top, t);
        let (r, phi) = self.stationary_density_for(&c, theta, self.c + gain, -slope);
        let n = theta.len();
        let root = Arcs::new(&vec![0.0; n], &vec![std::f64::consts::PI; n]);
        let b_up = self.modules.upper_sum(&rho_b, &root);
        Some(GlobalDual {
            rho_a: top_density(&c, r, phi).1,
            rho_b,
            t,
            b_up,
            theta: theta.to_vec(),
            value: objective.value(theta),
        })
    }

    /// The global dual bound of f on the box with these `arcs` (rigorous; see the module docs).
    pub(crate) fn dual_bound(&self, d: &GlobalDual, arcs: &Arcs) -> f64 {
        self.floor_bound(
            &d.rho_a,
            &d.rho_b,
            (self.half_n, self.top),
            d.t,
            d.b_up,
            arcs,
        )
    }
}

impl Bounder {
    /// Adds the global dual forms of `theta` and of its symmetric images (radians), unless
    /// `theta` is already among the points (within [`SAME_POINT`] rad, mod π) or there are
    /// [`MAX_DUAL_FORMS`] forms; the forms stay ordered by their point's f, lowest first.
    pub(crate) fn install_duals(&mut self, objective: &Objective, theta: &[f64]) {
        let known = |d: &GlobalDual| {
            d.theta.iter().zip(theta).all(|(a, b)| {
                let e = (a - b).rem_euclid(PI);
                e.min(PI - e) <= SAME_POINT
            })
        };
        if self.duals.len() >= MAX_DUAL_FORMS || self.duals.iter().any(known) {
            return;
        }
        let Some(d) = self.global_dual(objective, theta) else {
            return;
        };
        let images = super::symmetry::images(&objective.positions(), theta);
        let new: Vec<GlobalDual> = std::iter::once(d)
            .chain(images.iter().filter_map(|t| self.global_dual(objective, t)))
            .collect();
        self.duals.extend(new);
        self.duals.sort_by(|a, b| a.value.total_cmp(&b.value));
        self.duals.truncate(MAX_DUAL_FORMS);
    }
}

/// A near-optimal heading vector from the positions alone: the floor problem's dual read-off
/// (u = 2θ) polished onto the kink, or None when either step fails.
pub(crate) fn floor_point(objective: &Objective) -> Option<Vec<f64>> {
    let problem = floor::FloorProblem::new(&objective.positions());
    let mut iterations = 0;
    let u = floor::dual_candidate(&problem, &mut iterations)?;
    let theta: Vec<f64> = u.iter().map(|x| 0.5 * x).collect();
    polished(objective, &theta)
}

/// `theta` polished onto the nearest kink optimum, or None when the polish does not converge.
pub(crate) fn polished(objective: &Objective, theta: &[f64]) -> Option<Vec<f64>> {
    kink::polish(objective, theta).map(|(t, _)| t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 2×3 rectangle (0.1 m docks) about its centroid.
    fn rectangle() -> Objective {
        let p: Vec<[f64; 2]> = (0..6)
            .map(|k| [0.1 * (k % 3) as f64 - 0.1, 0.1 * (k / 3) as f64 - 0.05])
            .collect();
        Objective::new(&p, 0.028)
    }

    #[test]
    fn the_floor_points_dual_proves_the_rectangle_on_the_root_box() {
        let obj = rectangle();
        let theta = floor_point(&obj).expect("the rectangle's floor dual converges");
        let mut b = Bounder::new(&obj);
        b.install_duals(&obj, &theta);
        let f = obj.value(&theta);
        let root = Arcs::new(&[0.0; 6], &[PI; 6]);
        let best = b
            .duals
            .iter()
            .map(|d| b.dual_bound(d, &root))
            .fold(f64::NEG_INFINITY, f64::max);
        // Proven to the default tolerance on the whole search space, and still below f there
        // and at every other point tried.
        assert!(best >= f * (1.0 - 1e-9), "{best} vs f {f}");
        assert!(best <= f, "{best} > f {f}");
        for k in 0..2000 {
            let t: Vec<f64> = (0..6)
                .map(|i| (0.5 + k as f64 * (2f64.sqrt() + 0.754_877_666 * i as f64)).fract() * 3.2)
                .collect();
            assert!(best <= obj.value(&t), "{best} > f at {t:?}");
        }
    }

    #[test]
    fn a_new_point_adds_its_forms_and_a_known_one_does_not() {
        let obj = rectangle();
        let good = floor_point(&obj).unwrap();
        let poor: Vec<f64> = (0..6).map(|i| 0.2 + 0.5 * i as f64).collect();
        let mut b = Bounder::new(&obj);
        b.install_duals(&obj, &poor);
        // The rectangle's symmetries (two mirrors and the half turn) give three images.
        assert_eq!(b.duals.len(), 4);
        b.install_duals(&obj, &good);
        assert_eq!(b.duals.len(), 8);
        assert_eq!(b.duals[0].value, obj.value(&good), "lowest first");
        let shifted: Vec<f64> = good.iter().map(|t| t + PI).collect();
        b.install_duals(&obj, &shifted);
        assert_eq!(b.duals.len(), 8, "θ + π is the same point");
    }
}
