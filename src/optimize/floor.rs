//! The structured polish: f restricted to its energy floor σ_max² = n/(2R²).
//!
//! With u_i = 2θ_i, w_i = e^{j u_i} and p_i = x_i + j y_i (structure frame), G = MᵀM satisfies
//! R²G ≼ (n/2)·I exactly when (the translation block of R²G has trace n, docs/design.md#the-floor)
//!
//! ```text
//! Σ w_i = 0,    Σ p̄_i w_i = Σ p_i,    K = Σ k_i² = ½(Σ|p_i|² − Re Σ p̄_i² w_i) ≤ n/2.
//! ```
//!
//! On that set σ_max² = n/(2R²) and cond = √(n/(2K)), so the optimum on the floor maximizes K:
//! minimize Re Σ a_i w_i (a_i = p̄_i²) subject to four linear constraints on the unit circle —
//! a smooth, separable problem ([`FloorProblem`]) solved to machine precision by
//! [`super::sqp::Sqp`]. When the largest K exceeds n/2 (wide formations), any floor point with
//! K = n/2 gives G = (n/(2R²))·I and f equals the lower bound: [`FloorProblem::feasibility`].
//!
//! The Lagrangian dual, max over (α, β) ∈ ℂ² of −Σ|a_i + α + β p̄_i| − Re(β Σp_i), is concave in
//! four real variables; [`dual_candidate`] maximizes it by Newton's method and reads the primal
//! point off as w_i = −conj(g_i)/|g_i|. When that point is feasible it is the global optimum on the
//! floor (zero duality gap).
//!
//! The floor problem does not depend on the σ-weight W of f = cond + W·σ_max²: σ_max² is the same
//! n/(2R²) at every floor point, so the best floor point for one W is the best for all; callers
//! compare its f with other candidates through the weighted [`crate::objective::Objective`].

// Small dense linear algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use super::sqp::{SeparableEval, SeparableProblem, MAX_CONSTRAINTS};
use crate::linalg::{gauss_solve, Complex as C};

/// What the floor problem optimizes.
#[derive(Debug, Clone)]
enum Mode {
    /// Maximize K on the floor (4 constraints).
    MaxK,
    /// Find a floor point with K = n/2 nearest (in u) to an anchor (5 constraints).
    Isotropic { anchor: Vec<f64> },
}

/// f on its floor as a separable equality-constrained problem in u = 2θ.
#[derive(Debug, Clone)]
pub struct FloorProblem {
    pc: Vec<C>,
    a: Vec<C>,
    sum_p: C,
    sum_rho2: f64,
    mode: Mode,
}

impl FloorProblem {
    /// The max-K problem for modules at `positions` (metres, structure frame).
    pub fn new(positions: &[[f64; 2]]) -> FloorProblem {
        let pc: Vec<C> = positions
            .iter()
            .map(|p| C::new(p[0], p[1]).conj())
            .collect();
        let a = pc.iter().map(|&z| z * z).collect();
        let sum_p = positions
            .iter()
            .fold(C::ZERO, |s, p| s + C::new(p[0], p[1]));
        let sum_rho2 = positions.iter().map(|p| p[0] * p[0] + p[1] * p[1]).sum();
        FloorProblem {
            pc,
            a,
            sum_p,
            sum_rho2,
            mode: Mode::MaxK,
        }
    }

    /// The feasibility problem K = n/2 on the floor, anchored at `anchor_u` (u = 2θ).
    pub fn feasibility(&self, anchor_u: &[f64]) -> FloorProblem {
        FloorProblem {
            mode: Mode::Isotropic {
                anchor: anchor_u.to_vec(),
            },
            ..self.clone()
        }
    }

    /// K(u) = Σ k_i² in m² (k_i = r_ix sin θ_i − r_iy cos θ_i).
    pub fn k_of(&self, u: &[f64]) -> f64 {
        let re: f64 = self
            .a
            .iter()
            .zip(u)
            .map(|(a, &ui)| {
                let (s, c) = super::sin_cos(ui);
                a.re * c - a.im * s
            })
            .sum();
        0.5 * (self.sum_rho2 - re)
    }

    /// n/2 (m²): the K above which the floor optimum is replaced by the isotropic point K = n/2 (f = LB).
    pub fn isotropic_target(&self) -> f64 {
        self.pc.len() as f64 / 2.0
    }
}

impl SeparableProblem for FloorProblem {
    fn dim(&self) -> usize {
        self.pc.len()
    }

    fn num_constraints(&self) -> usize {
        match self.mode {
            Mode::MaxK => 4,
            Mode::Isotropic { .. } => 5,
        }
    }

    fn eval(&self, u: &[f64], out: &mut SeparableEval) {
        let (phi, c) = self.accumulate(u, |i, t| {
            out.grad[i] = t.grad;
            out.hess[i] = t.hess;
            out.jac[i] = t.jac;
            out.chess[i] = t.chess;
        });
        out.phi = phi;
        out.c = c;
    }

    fn values(&self, u: &[f64]) -> (f64, [f64; MAX_CONSTRAINTS]) {
        self.accumulate(u, |_, _| {})
    }
}

/// Module i's contribution to φ and the constraints, with derivatives in u_i.
struct Term {
    phi: f64,
    grad: f64,
    hess: f64,
    c: [f64; MAX_CONSTRAINTS],
    jac: [f64; MAX_CONSTRAINTS],
    chess: [f64; MAX_CONSTRAINTS],
}

impl FloorProblem {
    /// Sums φ and c over the modules, handing each module's term (with derivatives) to `each`.
    #[inline]
    fn accumulate(
        &self,
        u: &[f64],
        mut each: impl FnMut(usize, &Term),
    ) -> (f64, [f64; MAX_CONSTRAINTS]) {
        let mut c = self.constraint_offsets();
        let mut phi = 0.0;
        for i in 0..self.pc.len() {
            let t = self.term(i, u[i]);
            phi += t.phi;
            for k in 0..MAX_CONSTRAINTS {
                c[k] += t.c[k];
            }
            each(i, &t);
        }
        (phi, c)
    }

    /// g_i = a_i + α + β p̄_i for dual variables y = (Re α, Im α, Re β, Im β).
    #[inline]
    fn dual_g(&self, i: usize, y: &[f64; 4]) -> C {
        let bp = C::new(y[2], y[3]) * self.pc[i];
        C {
            re: self.a[i].re + y[0] + bp.re,
            im: self.a[i].im + y[1] + bp.im,
        }
    }

    /// Constant parts of the constraints: −Σp (2 entries) and −(Σ|p|² − n).
    fn constraint_offsets(&self) -> [f64; MAX_CONSTRAINTS] {
        let n = self.pc.len() as f64;
        [
            0.0,
            0.0,
            -self.sum_p.re,
            -self.sum_p.im,
            -(self.sum_rho2 - n),
        ]
    }

    #[inline]
    fn term(&self, i: usize, ui: f64) -> Term {
        let (s, co) = super::sin_cos(ui);
        let w = C::from_sin_cos(s, co);
        let pw = self.pc[i] * w;
        let aw = self.a[i] * w;
        let (phi, grad, hess) = match &self.mode {
            Mode::MaxK => (aw.re, -aw.im, -aw.re),
            Mode::Isotropic { anchor } => {
                let d = ui - anchor[i];
                (0.5 * d * d, d, 1.0)
            }
        };
        Term {
            phi,
            grad,
            hess,
            c: [co, s, pw.re, pw.im, aw.re],
            jac: [-s, co, -pw.im, pw.re, -aw.im],
            chess: [-co, -s, -pw.re, -pw.im, -aw.re],
        }
    }
}

/// The dual's answer: the primal point read off it and the lower bound it proves.
#[derive(Debug, Clone, PartialEq)]
pub struct DualSolution {
    /// u = 2θ read off the dual point (w_i = −conj(g_i)/|g_i|).
    pub u: Vec<f64>,
    /// A rigorous lower bound of Re Σ a_i w_i over every floor point (m²; weak duality, with the
    /// rounding of its sum subtracted), so K ≤ ½(Σ|p_i|² − bound) on the floor.
    pub bound: f64,
}

/// Maximizes the concave Lagrangian dual of the max-K floor problem; returns u = 2θ read off it.
///
/// Returns None when Newton's method meets a non-differentiable point (some g_i = 0), where the
/// read-off is undefined. `iterations` counts Newton steps.
pub fn dual_candidate(problem: &FloorProblem, iterations: &mut u64) -> Option<Vec<f64>> {
    dual_solution(problem, iterations).map(|d| d.u)
}

impl FloorProblem {
    /// The dual function's bound at y = (Re α, Im α, Re β, Im β): for every floor point
    /// Re Σ a_i w_i ≥ −Σ|a_i + α + β p̄_i| − Re(β Σp_i), minus an allowance for the rounding of
    /// the sum ((n + 4)·4ε times the sum of magnitudes).
    fn dual_bound(&self, y: &[f64; 4]) -> f64 {
        let re_beta_p = y[2] * self.sum_p.re - y[3] * self.sum_p.im;
        let sum: f64 = (0..self.pc.len()).map(|i| self.dual_g(i, y).abs()).sum();
        let magnitude = sum + (y[2] * self.sum_p.re).abs() + (y[3] * self.sum_p.im).abs();
        let allowance = 4.0 * (self.pc.len() + 4) as f64 * f64::EPSILON * magnitude;
        -sum - re_beta_p - allowance
    }

    /// Whether u = 2θ is a floor point (every floor equation within 1e-9 of its scale) whose
    /// Re Σ a_i w_i is within 1e-9·scale of `bound` (a [`DualSolution::bound`]): then u maximizes
    /// K over the floor, and the dual certifies it the best floor point.
    pub fn certified_by(&self, u: &[f64], bound: f64) -> bool {
        let scale = self.sum_rho2 + self.pc.len() as f64;
        let tol = 1e-9 * scale;
        let (phi, c) = self.with_mode(Mode::MaxK).values(u);
        c[..4].iter().all(|c| c.abs() <= tol) && phi - bound <= tol
    }

    fn with_mode(&self, mode: Mode) -> FloorProblem {
        FloorProblem {
            mode,
            ..self.clone()
        }
    }
}

/// [`dual_candidate`] with the bound the dual point proves.
pub fn dual_solution(problem: &FloorProblem, iterations: &mut u64) -> Option<DualSolution> {
    let n = problem.pc.len();
    let scale = problem.sum_rho2 / n as f64;
    // y = (Re α, Im α, Re β, Im β); ∂g_i/∂y = (1, j, p̄_i, j p̄_i).
    let mut y = [0.0137 * scale, 0.0071 * scale, 0.0, 0.0];
    // D(y) = Σ|g_i| + Re(βP), to be minimized (the negated dual function).
    let dual = |y: &[f64; 4]| -> f64 {
        let re_beta_p = y[2] * problem.sum_p.re - y[3] * problem.sum_p.im;
        re_beta_p + (0..n).map(|i| problem.dual_g(i, y).abs()).sum::<f64>()
    };
    let mut value = dual(&y);
    for _ in 0..100 {
        *iterations += 1;
        let mut grad = [0.0, 0.0, problem.sum_p.re, -problem.sum_p.im];
        let mut h = [[0.0; MAX_CONSTRAINTS]; MAX_CONSTRAINTS];
        for i in 0..n {
            let g = problem.dual_g(i, &y);
            let r = g.abs();
            if r < 1e-14 * scale {
                return None;
            }
            let pc = problem.pc[i];
            let dirs = [C::new(1.0, 0.0), C::new(0.0, 1.0), pc, pc.times_j()];
            // ∂|g|/∂y_k = Re(ḡ δ_k)/|g|;  ∂²|g|/∂y_k∂y_l = (Re(δ̄_k δ_l) − ∂_k|g| ∂_l|g|)/|g|.
            let mut d1 = [0.0; 4];
            for k in 0..4 {
                d1[k] = g.dot(dirs[k]) / r;
                grad[k] += d1[k];
            }
            for k in 0..4 {
                for l in 0..4 {
                    let dd = dirs[k].dot(dirs[l]);
                    h[k][l] += (dd - d1[k] * d1[l]) / r;
                }
            }
        }
        let gnorm = grad.iter().fold(0.0f64, |a, g| a.max(g.abs()));
        if gnorm < 1e-13 {
            break;
        }
        let tr = h[0][0] + h[1][1] + h[2][2] + h[3][3];
        for (k, row) in h.iter_mut().enumerate().take(4) {
            row[k] += 1e-12 * tr;
        }
        let neg = [-grad[0], -grad[1], -grad[2], -grad[3], 0.0];
        let step = gauss_solve(h, neg, 4)?;
        let slope: f64 = (0..4).map(|k| step[k] * grad[k]).sum();
        let mut t = 1.0;
        let mut improved = false;
        while t > 1e-12 {
            let trial = [
                y[0] + t * step[0],
                y[1] + t * step[1],
                y[2] + t * step[2],
                y[3] + t * step[3],
            ];
            let v = dual(&trial);
            if v <= value + 1e-4 * t * slope {
                y = trial;
                value = v;
                improved = true;
                break;
            }
            t *= 0.5;
        }
        if !improved {
            break;
        }
    }
    // w = −ḡ/|g|  ⇒  arg w = atan2(Im g, −Re g).
    let u = (0..n)
        .map(|i| {
            let g = problem.dual_g(i, &y);
            g.im.atan2(-g.re)
        })
        .collect();
    Some(DualSolution {
        u,
        bound: problem.dual_bound(&y),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::families;
    use crate::objective::Objective;
    use crate::optimize::sqp::Sqp;

    #[test]
    fn derivatives_match_finite_differences() {
        let f = families::grid(2, 3).unwrap();
        let p = FloorProblem::new(&f.positions());
        let u: Vec<f64> = (0..6).map(|i| 0.4 + 0.9 * i as f64).collect();
        for prob in [p.clone(), p.feasibility(&[0.1; 6])] {
            let mut e = SeparableEval::with_dim(6);
            prob.eval(&u, &mut e);
            let h = 1e-6;
            for i in 0..6 {
                let (mut a, mut b) = (u.clone(), u.clone());
                a[i] += h;
                b[i] -= h;
                let (pa, ca) = prob.values(&a);
                let (pb, cb) = prob.values(&b);
                assert!(((pa - pb) / (2.0 * h) - e.grad[i]).abs() < 1e-7);
                for k in 0..prob.num_constraints() {
                    assert!(((ca[k] - cb[k]) / (2.0 * h) - e.jac[i][k]).abs() < 1e-7);
                }
                let mut ea = SeparableEval::with_dim(6);
                prob.eval(&a, &mut ea);
                let mut eb = SeparableEval::with_dim(6);
                prob.eval(&b, &mut eb);
                assert!(((ea.grad[i] - eb.grad[i]) / (2.0 * h) - e.hess[i]).abs() < 1e-6);
                for k in 0..prob.num_constraints() {
                    assert!(
                        ((ea.jac[i][k] - eb.jac[i][k]) / (2.0 * h) - e.chess[i][k]).abs() < 1e-6
                    );
                }
            }
        }
    }

    #[test]
    fn a_feasible_floor_point_has_sigma_max_on_the_floor_and_cond_from_k() {
        let f = families::grid(2, 3).unwrap();
        let pos = f.positions();
        let p = FloorProblem::new(&pos);
        let mut it = 0;
        let u0 = dual_candidate(&p, &mut it).unwrap();
        let r = Sqp::default().minimize(&p, &u0);
        assert!(r.violation < 1e-12, "{r:?}");
        let theta: Vec<f64> = r.u.iter().map(|u| u / 2.0).collect();
        let e = Objective::new(&pos, f.wheel_radius).evaluate_svd(&theta);
        let n = 6.0;
        let rr = f.wheel_radius * f.wheel_radius;
        assert!((e.sigma_max * e.sigma_max - n / (2.0 * rr)).abs() < 1e-8);
        let k = p.k_of(&r.u);
        assert!((e.cond - (n / (2.0 * k)).sqrt()).abs() < 1e-9);
    }
}
