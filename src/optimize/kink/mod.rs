//! Polish on the kink: optima where the top two eigenvalues of MᵀM coincide above the floor.
//!
//! Off the floor, f is still non-smooth where λ₁ = λ₂ = μ, and small irregular formations have their
//! optimum there. With Ĝ = R²·MᵀM = Σ m̂_i m̂_iᵀ and μ̂ = R²μ, that set is
//! {(θ, μ̂) : Ĝ(θ) − μ̂I has rank 1} (codimension 3 in (θ, μ̂)), and on it λ̂₃ = tr Ĝ − 2μ̂, so
//!
//! ```text
//! f = W·μ̂/R² + √(μ̂ / (tr Ĝ − 2μ̂))      (W the σ-weight, 1 for the paper's f)
//! ```
//!
//! is smooth. Rank 1 is written as the vanishing 2×2 Schur complement of B = Ĝ − μ̂I on a pivot
//! j (the largest |B_jj|, i.e. the largest entry of the λ₃ eigenvector): three smooth equations
//! B_kl B_jj − B_kj B_lj = 0. Everything is a function of the seven numbers h = (Ĝ, μ̂), so
//! gradients and the exact Hessian of the Lagrangian follow by the chain rule through h
//! (O(n²) to assemble); the SQP step is a null-space KKT solve (Householder QR of the constraint
//! Jacobian, Cholesky of the convexified reduced Hessian, O(n²) in reused buffers) with an ℓ₁
//! merit line search and a Gauss-Newton projection back onto the constraint set.
//!
//! [`model`] holds the hub model (values and derivatives), [`kkt`] the null-space step, this file
//! the iteration.

// Small dense linear algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

mod kkt;
mod model;

use crate::linalg::{gauss_solve, sym3_eigenvalues};
use crate::objective::Objective;
use kkt::NullSpaceKkt;
use model::{Kink, Local, Point};

/// Largest Newton step component (radians) at which a feasible iterate counts as converged.
const CONVERGED_STEP: f64 = 1e-9;

/// Largest Newton step (radians) at which a small predicted decrease counts as convergence.
const CONVERGED_STEP_DECREASE: f64 = 1e-6;

/// Predicted decrease −gᵀd of f, relative to f, below which a small step counts as converged.
const CONVERGED_DECREASE: f64 = 1e-13;

/// Constraint violation Σ|c_r| (units of ĝ²) below which an iterate counts as feasible for
/// convergence: above the rounding level of c (~1e-14·dim²), below the 1e-9 accepted at the end.
const CONVERGED_VIOLATION: f64 = 1e-10;

/// Polishes θ onto the nearest local optimum with λ₁ = λ₂; returns θ and f(θ) when it converges.
pub fn polish(objective: &Objective, theta: &[f64]) -> Option<(Vec<f64>, f64)> {
    let pos = objective.positions();
    let x: Vec<f64> = pos.iter().map(|p| p[0]).collect();
    let y: Vec<f64> = pos.iter().map(|p| p[1]).collect();
    let n = theta.len();
    let r = objective.wheel_radius();
    let mut kink = Kink {
        x: &x,
        y: &y,
        // W/R²: the weight of μ̂ in f (1/R² for the paper's f, identical rounding).
        inv_r2: objective.sigma_weight() / (r * r),
        forms: Kink::forms_for(0),
    };
    let g = kink.gram(theta);
    let [e1, e2, e3] = sym3_eigenvalues(g);
    if !(e3 > 0.0 && e2 - e3 > 1e-6 * e1) {
        return None;
    }
    let mu0 = 0.5 * (e1 + e2);
    // Pivot: largest diagonal of B = Ĝ − μ̂I ≈ (λ̂₃ − μ̂) v vᵀ.
    let diag = [g[0] - mu0, g[3] - mu0, g[5] - mu0];
    let pivot = (0..3)
        .max_by(|&a, &b| diag[a].abs().total_cmp(&diag[b].abs()))
        .unwrap_or(0);
    kink.forms = Kink::forms_for(pivot);
    let dim = n + 1;
    let mut cur = Point::with_dim(n);
    cur.z[..n].copy_from_slice(theta);
    cur.z[n] = mu0;
    kink.eval_point(&mut cur);
    let mut trial = Point::with_dim(n);
    let mut loc = Local::with_dim(n);
    let mut jac_buf = [vec![0.0; dim], vec![0.0; dim], vec![0.0; dim]];
    let mut d = vec![0.0; dim];
    let mut hcol = vec![[0.0; 7]; dim];
    let mut hess = vec![0.0; dim * dim];
    let mut kkt = NullSpaceKkt::with_dim(dim);
    let mut lam = [0.0; 3];
    let mut nu = 0.0f64;
    let mut converged = false;
    for _ in 0..60 {
        if !cur.f.is_finite() {
            return None;
        }
        kink.local(&cur, &mut loc);
        kink.hessian(&loc, &lam, &mut hcol, &mut hess);
        let new_lam = kkt.solve(&mut hess, &loc.grad, &loc.jac, &loc.c, &mut d)?;
        if !d.iter().chain(new_lam.iter()).all(|v| v.is_finite()) {
            return None;
        }
        let dmax = d[..n].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let viol: f64 = loc.c.iter().map(|c| c.abs()).sum();
        nu = nu.max(1.5 * new_lam.iter().fold(0.0f64, |a, l| a.max(l.abs())) + 1e-9);
        let merit0 = loc.f + nu * viol;
        let gd: f64 = d.iter().zip(&loc.grad).map(|(a, b)| a * b).sum();
        let slope = gd - nu * viol;
        let accept = |m: f64, t: f64| m.is_finite() && m <= merit0 + 1e-4 * t * slope.min(0.0);
        // Convergence on a feasible point: a Newton step this small, or a small step whose
        // predicted decrease −gᵀd of f is at the rounding level of f (degenerate optima converge
        // only linearly there, with line searches that chase rounding). f is then within
        // ~1e-13·|f| of the limit: take the full step if it is acceptable, and stop.
        let last = viol < CONVERGED_VIOLATION
            && (dmax < CONVERGED_STEP
                || (dmax < CONVERGED_STEP_DECREASE
                    && gd.abs() <= CONVERGED_DECREASE * loc.f.abs()));
        // Step, then pull back onto the curved constraint set (Gauss-Newton projection), then
        // the ℓ₁-merit Armijo test; halve the step when it fails.
        // No acceptable step at all means rounding level: keep z (checked for feasibility below).
        let mut t = 1.0;
        let found = loop {
            for i in 0..dim {
                trial.z[i] = cur.z[i] + t * d[i];
            }
            if project(&kink, &mut trial, &mut jac_buf)
                && accept(
                    trial.f + nu * trial.c.iter().map(|c| c.abs()).sum::<f64>(),
                    t,
                )
            {
                break true;
            }
            t *= 0.5;
            if t < 1e-10 || last {
                break false;
            }
        };
        if found {
            std::mem::swap(&mut cur, &mut trial);
            lam = new_lam;
        }
        if last || (found && t * dmax < 1e-13 && viol < 1e-12) {
            converged = true;
            break;
        }
        if !found {
            break;
        }
    }
    if !converged && cur.c.iter().any(|c| c.abs() > 1e-9) {
        return None;
    }
    let theta: Vec<f64> = cur.z[..n].to_vec();
    let f = objective.value(&theta);
    f.is_finite().then_some((theta, f))
}

/// Gauss-Newton projection z ← z − Aᵀ(AAᵀ)⁻¹c(z) onto the constraint set (a few iterations);
/// leaves `p` evaluated at the projected z. False when AAᵀ is singular.
fn project(kink: &Kink, p: &mut Point, jac: &mut [Vec<f64>; 3]) -> bool {
    let dim = p.z.len();
    let tol = 1e-14 * (dim * dim) as f64;
    let mut evaluated = false;
    for _ in 0..4 {
        kink.eval_point(p);
        evaluated = true;
        if p.c.iter().all(|c| c.abs() < tol) || !p.f.is_finite() {
            break;
        }
        kink.jacobian(p, jac);
        let mut aat = [[0.0; 3]; 3];
        for k in 0..3 {
            for l in 0..3 {
                aat[k][l] = (0..dim).map(|i| jac[k][i] * jac[l][i]).sum();
            }
        }
        let Some(w) = gauss_solve(aat, p.c, 3) else {
            return false;
        };
        for i in 0..dim {
            p.z[i] -= (0..3).map(|k| jac[k][i] * w[k]).sum::<f64>();
        }
        evaluated = false;
    }
    if !evaluated {
        kink.eval_point(p);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::Formation;

    #[test]
    fn polishes_onto_a_double_top_eigenvalue_above_the_floor() {
        // A square-lattice pentomino whose optimum sits off the floor (λ₁ = λ₂ > n/(2R²)).
        let f = Formation::from_centers(
            "p",
            &[[0.0, 0.0], [0.1, 0.0], [-0.1, 0.0], [0.0, 0.1], [0.1, -0.1]],
        )
        .unwrap();
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let s = crate::optimize::optimize(&obj, &crate::optimize::OptimizeSettings::default());
        let e = obj.evaluate_svd(&s.headings);
        let floor = 5.0 / (2.0 * f.wheel_radius.powi(2));
        assert!(e.sigma_max.powi(2) > floor, "off the floor");
        // Independent check: the reported optimum of this shape (probe refinement, 1e-10).
        assert!(
            (s.objective - 3196.0530945876).abs() < 1e-6,
            "{}",
            s.objective
        );
    }
}
