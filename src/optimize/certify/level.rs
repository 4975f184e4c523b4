//! The level test: a proof that f ≥ τ on a whole box by one separating line (parent module,
//! "level test").
//!
//! φ(a, b) = √(a/b) + c·a has convex sublevel sets: φ < τ ⟺ b > g(a) = a/(τ − c·a)² with
//! c·a < τ, and g is convex and increasing, so {φ < τ} lies above every tangent
//! b = g(a*) + g'(a*)(a − a*). If B(θ) − s·A(θ) < g(a*) − s·a* (s = g'(a*)) on the whole box, then
//! no (A, B) the box reaches is in {φ < τ}, and f ≥ φ(A, B) ≥ τ there. The left side is a
//! separable form maximized module by module; the choice of a* and of the top-pair density ρ only
//! tightens the test. Rounding: c is taken rounded down (f only grows with c), and the tangent's
//! computed slope and offset are off from the exact ones at (a*, τ) by at most e·(g + s·a*), with
//! e from the cancellation in τ − c·a*; the test requires that much margin on a ∈ [0, A_U].

use super::bound::{Arcs, Form};
use super::node::{compass3, top_density, Bounder, Centre};

/// Unit round-off of f64.
const EPS: f64 = f64::EPSILON;

/// Most margin evaluations spent on one box.
const MAX_EVALUATIONS: usize = 24;

impl Bounder {
    /// Whether f ≥ τ is proven on the box with these `arcs` by a tangent line of {φ < τ}.
    pub(super) fn level_test(
        &self,
        c: &Centre,
        centre: &[f64],
        arcs: &Arcs,
        rho_b: &Form,
        tau: f64,
    ) -> bool {
        let cl = self.c * (1.0 - 4.0 * EPS);
        let margin = |r: f64, phi: f64, astar: f64| -> f64 {
            let d = tau - cl * astar;
            if !(astar > 0.0 && d > 0.0) {
                return f64::NEG_INFINITY;
            }
            let (_, rho_a) = top_density(c, r, phi);
            let g = astar / (d * d);
            let s = (tau + cl * astar) / (d * d * d);
            let au = self.modules.upper_sum(&rho_a, arcs);
            let e = 4.0 * EPS * (tau + cl * astar) / d + 16.0 * EPS;
            let delta = 2.0 * e * (s * au.abs() + g + s * astar);
            let k0 = g - s * astar;
            let mx = self.modules.upper_sum(&rho_b.sum(&rho_a.scaled(-s)), arcs);
            (k0 - delta) - mx - 4.0 * EPS * (k0.abs() + mx.abs())
        };
        // Start: the tangent point above the centre's A, the density stationary for its normal.
        let (a0, b0) = (c.values[0], c.values[2]);
        let astar = if cl * a0 < tau { a0 } else { 0.999 * tau / cl };
        let d = tau - cl * astar;
        let bstar = astar / (d * d);
        if !(bstar > 0.0 && b0 > 0.0) {
            return false;
        }
        let phi_a = 0.5 / (astar * bstar).sqrt() + self.c;
        let phi_b = -0.5 * (astar / bstar).sqrt() / bstar;
        let (r0, p0) = self.stationary_density_for(c, centre, phi_a, phi_b);
        let eval = |(r, phi, a): (f64, f64, f64)| margin(r, phi, a);
        // Any positive margin proves the box: search until one is found (or the budget is spent).
        let (_, best) = compass3(
            &[(r0, p0, astar)],
            eval,
            f64::MIN_POSITIVE,
            1e-2,
            MAX_EVALUATIONS,
            2e-5,
        );
        best > 0.0
    }
}
