//! A sequential quadratic programming solver for separable problems with a few equality constraints.
//!
//! The solver knows nothing of headings: it minimizes φ(u) subject to c(u) = 0 (m ≤
//! [`MAX_CONSTRAINTS`] constraints) for any [`SeparableProblem`], one whose objective and constraints
//! are sums of functions of one variable each, so the Hessian of the Lagrangian is diagonal.
//! Each step solves the KKT system through its m × m Schur complement (O(n m²) work), with the
//! diagonal made positive (|h_i| floored) and an ℓ₁ merit line search. Near a solution with a
//! positive diagonal the steps are Newton steps and converge quadratically.

// Small dense linear algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::linalg::{gauss_solve, spd_solve_ridged};

/// Largest number of equality constraints a [`SeparableProblem`] may have.
pub const MAX_CONSTRAINTS: usize = 5;

/// Values and derivatives of a separable problem at one point.
#[derive(Debug, Clone, Default)]
pub struct SeparableEval {
    /// Objective φ(u).
    pub phi: f64,
    /// ∂φ/∂u_i.
    pub grad: Vec<f64>,
    /// ∂²φ/∂u_i² (φ is separable, so this is the whole Hessian).
    pub hess: Vec<f64>,
    /// Constraint values c_k(u), k < m.
    pub c: [f64; MAX_CONSTRAINTS],
    /// ∂c_k/∂u_i, stored per variable.
    pub jac: Vec<[f64; MAX_CONSTRAINTS]>,
    /// ∂²c_k/∂u_i², stored per variable.
    pub chess: Vec<[f64; MAX_CONSTRAINTS]>,
}

impl SeparableEval {
    /// Storage for n variables.
    pub fn with_dim(n: usize) -> SeparableEval {
        SeparableEval {
            phi: 0.0,
            grad: vec![0.0; n],
            hess: vec![0.0; n],
            c: [0.0; MAX_CONSTRAINTS],
            jac: vec![[0.0; MAX_CONSTRAINTS]; n],
            chess: vec![[0.0; MAX_CONSTRAINTS]; n],
        }
    }
}

/// An equality-constrained problem whose objective and constraints are separable in the variables.
pub trait SeparableProblem {
    /// Number of variables n.
    fn dim(&self) -> usize;
    /// Number of equality constraints m (≤ [`MAX_CONSTRAINTS`]).
    fn num_constraints(&self) -> usize;
    /// Fills `out` with φ, c and their first and second derivatives at `u`.
    fn eval(&self, u: &[f64], out: &mut SeparableEval);
    /// Objective φ and constraint values only (for line searches).
    fn values(&self, u: &[f64]) -> (f64, [f64; MAX_CONSTRAINTS]);
}

/// Settings of the [`Sqp`] solver.
#[derive(Debug, Clone, Copy)]
pub struct Sqp {
    /// Iteration limit.
    pub max_iters: usize,
    /// Stop when the step's largest component is below this.
    pub step_tol: f64,
    /// Constraint violation (max |c_k|) accepted as feasible.
    pub feas_tol: f64,
}

impl Default for Sqp {
    fn default() -> Self {
        Sqp {
            max_iters: 100,
            step_tol: 1e-13,
            feas_tol: 1e-13,
        }
    }
}

/// Outcome of an SQP run.
#[derive(Debug, Clone)]
pub struct SqpResult {
    /// Final point.
    pub u: Vec<f64>,
    /// Objective at `u`.
    pub phi: f64,
    /// Largest constraint violation at `u`.
    pub violation: f64,
    /// Lagrange multipliers of the last step.
    pub multipliers: [f64; MAX_CONSTRAINTS],
    /// Iterations taken.
    pub iterations: usize,
    /// Whether the step and violation tolerances were met.
    pub converged: bool,
}

impl Sqp {
    /// Minimizes `problem` from `u0`.
    pub fn minimize<P: SeparableProblem>(&self, problem: &P, u0: &[f64]) -> SqpResult {
        let m = problem.num_constraints();
        assert!(m <= MAX_CONSTRAINTS && u0.len() == problem.dim());
        // One copy of the iteration per constraint count: the loops over constraints then have
        // fixed bounds (the same operations in the same order as a loop to m).
        match m {
            0 => self.minimize_with::<P, 0>(problem, u0),
            1 => self.minimize_with::<P, 1>(problem, u0),
            2 => self.minimize_with::<P, 2>(problem, u0),
            3 => self.minimize_with::<P, 3>(problem, u0),
            4 => self.minimize_with::<P, 4>(problem, u0),
            _ => self.minimize_with::<P, 5>(problem, u0),
        }
    }

    /// [`Sqp::minimize`] for a problem of `M` constraints.
    fn minimize_with<P: SeparableProblem, const M: usize>(
        &self,
        problem: &P,
        u0: &[f64],
    ) -> SqpResult {
        let n = problem.dim();
        let m = M;
        let mut u = u0.to_vec();
        let mut trial = vec![0.0; n];
        let mut d = vec![0.0; n];
        let mut hdiag = vec![0.0; n];
        let mut ev = SeparableEval::with_dim(n);
        let mut lam = [0.0; MAX_CONSTRAINTS];
        let mut nu = 0.0f64;
        let mut converged = false;
        let mut close = false;
        let mut iterations = 0;
        for it in 0..self.max_iters {
            iterations = it + 1;
            problem.eval(&u, &mut ev);
            // Diagonal Hessian of the Lagrangian, made safely positive.
            let mut scale = 0.0f64;
            for i in 0..n {
                let mut h = ev.hess[i];
                for k in 0..m {
                    h += lam[k] * ev.chess[i][k];
                }
                hdiag[i] = h.abs();
                scale = scale.max(hdiag[i]);
            }
            let floor = 1e-3 * scale.max(1e-12);
            for h in hdiag.iter_mut() {
                *h = h.max(floor);
            }
            // Schur complement S = A H⁻¹ Aᵀ and rhs = c − A H⁻¹ g.
            let mut s = [[0.0; MAX_CONSTRAINTS]; MAX_CONSTRAINTS];
            let mut rhs = [0.0; MAX_CONSTRAINTS];
            rhs[..m].copy_from_slice(&ev.c[..m]);
            for i in 0..n {
                let inv = 1.0 / hdiag[i];
                let a = &ev.jac[i];
                for k in 0..m {
                    rhs[k] -= a[k] * inv * ev.grad[i];
                    for l in 0..=k {
                        s[k][l] += a[k] * inv * a[l];
                    }
                }
            }
            for k in 0..m {
                for l in 0..k {
                    s[l][k] = s[k][l];
                }
            }
            let mut new_lam = spd_solve_ridged(&s, rhs, M);
            for i in 0..n {
                let mut r = ev.grad[i];
                for k in 0..m {
                    r += ev.jac[i][k] * new_lam[k];
                }
                d[i] = -r / hdiag[i];
            }
            if close {
                // Near a solution: the exact Newton step on the KKT system (quadratic convergence
                // even where the Lagrangian's diagonal is not positive).
                if let Some(l) = exact_kkt_step::<M>(&ev, &lam, n, &mut d) {
                    new_lam = l;
                }
            }
            let mut dmax = 0.0f64;
            let mut gd = 0.0;
            for i in 0..n {
                dmax = dmax.max(d[i].abs());
                gd += ev.grad[i] * d[i];
            }
            let viol: f64 = ev.c[..m].iter().map(|c| c.abs()).sum();
            let lam_max = new_lam[..m].iter().fold(0.0f64, |a, &l| a.max(l.abs()));
            nu = nu.max(1.5 * lam_max + 1e-12);
            lam = new_lam;
            let vmax = ev.c[..m].iter().fold(0.0f64, |a, c| a.max(c.abs()));
            if (dmax < self.step_tol && vmax < self.feas_tol) || dmax < 1e-15 {
                converged = vmax < self.feas_tol.max(1e-12);
                break;
            }
            close = dmax < 1e-2 && vmax < 1e-4;
            // ℓ₁ merit line search; near the solution full steps are taken (avoids the Maratos effect).
            let merit0 = ev.phi + nu * viol;
            let slope = gd - nu * viol;
            let mut t = 1.0;
            loop {
                for i in 0..n {
                    trial[i] = u[i] + t * d[i];
                }
                let (phi, c) = problem.values(&trial);
                let merit: f64 = phi + nu * c[..m].iter().map(|c| c.abs()).sum::<f64>();
                if merit <= merit0 + 1e-4 * t * slope.min(0.0) || t * dmax < 1e-3 || t < 1e-10 {
                    break;
                }
                t *= 0.5;
            }
            std::mem::swap(&mut u, &mut trial);
            if t * dmax < self.step_tol && vmax < self.feas_tol {
                converged = true;
                break;
            }
        }
        let (phi, c) = problem.values(&u);
        let violation = c[..m].iter().fold(0.0f64, |a, c| a.max(c.abs()));
        SqpResult {
            u,
            phi,
            violation,
            multipliers: lam,
            iterations,
            converged,
        }
    }
}

/// Finds a point with c(u) = 0 near `u0` by damped minimum-norm Newton steps (the objective of
/// the problem is ignored).
///
/// Each step solves the linearized constraints c + J d = 0 for the shortest d (d = −Jᵀ(JJᵀ)⁻¹c,
/// an m × m solve, O(n m²) work) and halves it until ‖c‖₂ falls. With n ≫ m the steps converge
/// quadratically from far away; the run stops when ‖c‖∞ ≤ `feas_tol` times the constraints' scale
/// Σ_i ‖∂c/∂u_i‖∞ (so the test is relative for large n), or when ‖c‖ no longer falls.
pub fn feasible_point<P: SeparableProblem>(
    problem: &P,
    u0: &[f64],
    max_iters: usize,
    feas_tol: f64,
) -> SqpResult {
    let n = problem.dim();
    let m = problem.num_constraints();
    assert!(m <= MAX_CONSTRAINTS && u0.len() == n);
    let norm2 = |c: &[f64; MAX_CONSTRAINTS]| c[..m].iter().map(|c| c * c).sum::<f64>();
    let mut u = u0.to_vec();
    let mut trial = vec![0.0; n];
    let mut ev = SeparableEval::with_dim(n);
    let (mut converged, mut iterations) = (false, 0);
    for it in 0..max_iters {
        iterations = it + 1;
        problem.eval(&u, &mut ev);
        let scale = ev
            .jac
            .iter()
            .map(|a| a[..m].iter().fold(0.0f64, |x, v| x.max(v.abs())))
            .sum::<f64>();
        let vmax = ev.c[..m].iter().fold(0.0f64, |x, c| x.max(c.abs()));
        if vmax <= feas_tol * scale.max(1.0) {
            converged = true;
            break;
        }
        let mut jjt = [[0.0; MAX_CONSTRAINTS]; MAX_CONSTRAINTS];
        for a in &ev.jac {
            for k in 0..m {
                for l in 0..=k {
                    jjt[k][l] += a[k] * a[l];
                }
            }
        }
        for k in 0..m {
            for l in 0..k {
                jjt[l][k] = jjt[k][l];
            }
        }
        let y = spd_solve_ridged(&jjt, ev.c, m);
        let c0 = norm2(&ev.c);
        let mut t = 1.0;
        let accepted = loop {
            for i in 0..n {
                let d: f64 = (0..m).map(|k| ev.jac[i][k] * y[k]).sum();
                trial[i] = u[i] - t * d;
            }
            let (_, c) = problem.values(&trial);
            if norm2(&c) < (1.0 - 1e-4 * t) * c0 {
                break true;
            }
            t *= 0.5;
            if t < 1e-10 {
                break false;
            }
        };
        if !accepted {
            break;
        }
        std::mem::swap(&mut u, &mut trial);
    }
    let (phi, c) = problem.values(&u);
    let violation = c[..m].iter().fold(0.0f64, |a, c| a.max(c.abs()));
    SqpResult {
        u,
        phi,
        violation,
        multipliers: [0.0; MAX_CONSTRAINTS],
        iterations,
        converged,
    }
}

/// Solves the (n + m) KKT system [[H, Aᵀ], [A, 0]] [d; λ] = −[g; c] with the exact diagonal
/// Lagrangian Hessian H at multipliers `lam`, through the m × m Schur complement A H⁻¹ Aᵀ
/// (H may be indefinite); writes d and returns the new λ (None if H or the complement is singular).
fn exact_kkt_step<const M: usize>(
    ev: &SeparableEval,
    lam: &[f64; MAX_CONSTRAINTS],
    n: usize,
    d: &mut [f64],
) -> Option<[f64; MAX_CONSTRAINTS]> {
    let m = M;
    let mut hinv = [0.0; 64];
    if n > hinv.len() {
        return None;
    }
    let hmax = (0..n).fold(0.0f64, |a, i| a.max(ev.hess[i].abs()));
    let mut s = [[0.0; MAX_CONSTRAINTS]; MAX_CONSTRAINTS];
    let mut rhs = [0.0; MAX_CONSTRAINTS];
    rhs[..m].copy_from_slice(&ev.c[..m]);
    for i in 0..n {
        let mut h = ev.hess[i];
        for k in 0..m {
            h += lam[k] * ev.chess[i][k];
        }
        if h.abs() <= 1e-10 * hmax.max(1e-300) {
            return None;
        }
        hinv[i] = 1.0 / h;
        let a = &ev.jac[i];
        for k in 0..m {
            rhs[k] -= a[k] * hinv[i] * ev.grad[i];
            for l in 0..m {
                s[k][l] += a[k] * hinv[i] * a[l];
            }
        }
    }
    let new_lam = gauss_solve(s, rhs, m)?;
    for i in 0..n {
        let mut r = ev.grad[i];
        for k in 0..m {
            r += ev.jac[i][k] * new_lam[k];
        }
        d[i] = -r * hinv[i];
        if !d[i].is_finite() {
            return None;
        }
    }
    Some(new_lam)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min Σ (u_i − t_i)² / 2 s.t. Σ u_i = 1 and Σ cos u_i = C (n = 3; `Toy` has C = 2.5).
    struct Toy(f64);
    const TOY: Toy = Toy(2.5);
    impl SeparableProblem for Toy {
        fn dim(&self) -> usize {
            3
        }
        fn num_constraints(&self) -> usize {
            2
        }
        fn eval(&self, u: &[f64], out: &mut SeparableEval) {
            let t = [0.3, -0.2, 0.5];
            out.phi = 0.0;
            out.c = [-1.0, -self.0, 0.0, 0.0, 0.0];
            for i in 0..3 {
                out.phi += 0.5 * (u[i] - t[i]).powi(2);
                out.grad[i] = u[i] - t[i];
                out.hess[i] = 1.0;
                out.c[0] += u[i];
                out.c[1] += u[i].cos();
                out.jac[i] = [1.0, -u[i].sin(), 0.0, 0.0, 0.0];
                out.chess[i] = [0.0, -u[i].cos(), 0.0, 0.0, 0.0];
            }
        }
        fn values(&self, u: &[f64]) -> (f64, [f64; MAX_CONSTRAINTS]) {
            let mut e = SeparableEval::with_dim(3);
            self.eval(u, &mut e);
            (e.phi, e.c)
        }
    }

    #[test]
    fn feasible_point_solves_the_constraints_from_far_away() {
        let r = feasible_point(&TOY, &[2.0, -1.5, 0.7], 50, 1e-15);
        assert!(r.converged, "{r:?}");
        let (_, c) = TOY.values(&r.u);
        assert!(c[0].abs() < 1e-13 && c[1].abs() < 1e-13, "{c:?}");
        // Σ cos u_i = 4 cannot hold for three angles: the run stops unconverged.
        let r = feasible_point(&Toy(4.0), &[2.0, -1.5, 0.7], 50, 1e-15);
        assert!(!r.converged && r.violation > 0.5, "{r:?}");
    }

    #[test]
    fn converges_to_a_kkt_point() {
        let r = Sqp::default().minimize(&TOY, &[0.0, 0.0, 0.0]);
        assert!(r.converged && r.violation < 1e-13, "{r:?}");
        // Stationarity: (u − t) + λ₀ − λ₁ sin u = 0 for every i.
        let t = [0.3, -0.2, 0.5];
        for i in 0..3 {
            let g = (r.u[i] - t[i]) + r.multipliers[0] - r.multipliers[1] * r.u[i].sin();
            assert!(g.abs() < 1e-10, "{g}");
        }
    }
}
