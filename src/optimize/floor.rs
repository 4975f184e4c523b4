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
use crate::math;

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

/// Angles per block of sines and cosines in [`FloorProblem`]'s sums.
const SIN_COS_BLOCK: usize = 16;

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
        // The sines and cosines a block at a time (a loop that vectorizes), then the terms.
        let (mut sb, mut cb) = ([0.0; SIN_COS_BLOCK], [0.0; SIN_COS_BLOCK]);
        for (b, block) in u.chunks(SIN_COS_BLOCK).enumerate() {
            let (sb, cb) = (&mut sb[..block.len()], &mut cb[..block.len()]);
            crate::objective::sin_cos_many(block, sb, cb);
            for (j, ((&ui, &s), &co)) in block.iter().zip(sb.iter()).zip(cb.iter()).enumerate() {
                let i = b * SIN_COS_BLOCK + j;
                let t = self.term(i, ui, s, co);
                phi += t.phi;
                for k in 0..MAX_CONSTRAINTS {
                    c[k] += t.c[k];
                }
                each(i, &t);
            }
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

    /// Module i's term at u_i, given (s, co) = [`super::sin_cos`]`(u_i)`.
    #[inline]
    fn term(&self, i: usize, ui: f64, s: f64, co: f64) -> Term {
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
        let (sum, re_beta_p) = self.dual_terms(y);
        let magnitude = sum + (y[2] * self.sum_p.re).abs() + (y[3] * self.sum_p.im).abs();
        let allowance = 4.0 * (self.pc.len() + 4) as f64 * f64::EPSILON * magnitude;
        -sum - re_beta_p - allowance
    }

    /// (Σ|g_i|, Re(β Σp_i)) at y: their sum is the negated dual function (to be minimized).
    fn dual_terms(&self, y: &[f64; 4]) -> (f64, f64) {
        let re_beta_p = y[2] * self.sum_p.re - y[3] * self.sum_p.im;
        let sum = (0..self.pc.len()).map(|i| self.dual_g(i, y).abs()).sum();
        (sum, re_beta_p)
    }

    /// Whether u = 2θ is a floor point (every floor equation within 1e-9 of its scale) whose
    /// Re Σ a_i w_i is within 1e-9·scale of `bound` (a [`DualSolution::bound`]): then u maximizes
    /// K over the floor, and the dual certifies it the best floor point.
    pub fn certified_by(&self, u: &[f64], bound: f64) -> bool {
        self.certified_k(u, bound).is_some()
    }

    /// Whether [`FloorProblem::certified_by`] holds and the certified K is at most n/2: then u is
    /// the optimum of f over the floor (with K > n/2 the formation is wide, and an isotropic
    /// point, K = n/2, is better).
    pub fn proves_floor_optimum(&self, u: &[f64], bound: f64) -> bool {
        self.certified_k(u, bound)
            .is_some_and(|k| k <= self.isotropic_target())
    }

    /// K(u) (m², as [`FloorProblem::k_of`]) when u is certified by `bound`, else None.
    fn certified_k(&self, u: &[f64], bound: f64) -> Option<f64> {
        let scale = self.sum_rho2 + self.pc.len() as f64;
        let tol = 1e-9 * scale;
        let (phi, c) = self.with_mode(Mode::MaxK).values(u);
        (c[..4].iter().all(|c| c.abs() <= tol) && phi - bound <= tol)
            .then_some(0.5 * (self.sum_rho2 - phi))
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
        let (sum, re_beta_p) = problem.dual_terms(y);
        re_beta_p + sum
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
            math::atan2(g.im, -g.re)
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

    /// An irregular formation (no symmetry hides a wrong sign) and headings u = 2θ.
    fn irregular() -> (Vec<[f64; 2]>, Vec<f64>) {
        let pos = vec![
            [0.11, -0.03],
            [-0.07, 0.09],
            [0.02, 0.13],
            [-0.12, -0.08],
            [0.05, 0.04],
        ];
        let u = vec![0.7, -2.1, 2.9, 1.3, -0.4];
        (pos, u)
    }

    #[test]
    fn values_are_the_floor_constraints_in_real_form() {
        let (pos, u) = irregular();
        let n = pos.len() as f64;
        let sum = |f: &dyn Fn(usize) -> f64| (0..pos.len()).map(f).sum::<f64>();
        let (x, y) = (|i: usize| pos[i][0], |i: usize| pos[i][1]);
        // Re(p̄²w) = (x² − y²) cos u + 2xy sin u, p̄w = (x cos u + y sin u) + j(x sin u − y cos u).
        let re_aw =
            |i: usize| (x(i) * x(i) - y(i) * y(i)) * u[i].cos() + 2.0 * x(i) * y(i) * u[i].sin();
        let want = [
            sum(&|i| u[i].cos()),
            sum(&|i| u[i].sin()),
            sum(&|i| x(i) * u[i].cos() + y(i) * u[i].sin() - x(i)),
            sum(&|i| x(i) * u[i].sin() - y(i) * u[i].cos() - y(i)),
            sum(&|i| re_aw(i) - x(i) * x(i) - y(i) * y(i)) + n,
        ];
        let anchor = [0.3, 0.1, -0.2, 1.0, 0.5];
        let max_k = FloorProblem::new(&pos);
        let iso = max_k.feasibility(&anchor);
        assert_eq!((max_k.dim(), max_k.num_constraints()), (5, 4));
        assert_eq!((iso.dim(), iso.num_constraints()), (5, 5));
        let (phi, c) = max_k.values(&u);
        assert!((phi - sum(&re_aw)).abs() < 1e-15, "{phi}");
        let (phi_iso, c_iso) = iso.values(&u);
        let dist = 0.5 * sum(&|i| (u[i] - anchor[i]).powi(2));
        assert!((phi_iso - dist).abs() < 1e-14, "{phi_iso} {dist}");
        for k in 0..5 {
            assert!(
                (c[k] - want[k]).abs() < 1e-14,
                "c[{k}] {} vs {}",
                c[k],
                want[k]
            );
            assert_eq!(c_iso[k], c[k], "c[{k}]");
        }
        // eval agrees with values.
        let mut e = SeparableEval::with_dim(5);
        iso.eval(&u, &mut e);
        assert_eq!((e.phi, e.c), (phi_iso, c_iso));
    }

    #[test]
    fn k_is_the_sum_of_squared_rotation_lever_arms() {
        // K = Σ (x sin θ − y cos θ)² with θ = u/2, and the fifth constraint is n − 2K.
        let (pos, u) = irregular();
        let p = FloorProblem::new(&pos);
        let k: f64 = pos
            .iter()
            .zip(&u)
            .map(|(r, u)| (r[0] * (u / 2.0).sin() - r[1] * (u / 2.0).cos()).powi(2))
            .sum();
        assert!((p.k_of(&u) - k).abs() < 1e-15, "{} vs {k}", p.k_of(&u));
        let c4 = p.feasibility(&u).values(&u).1[4];
        assert!((c4 - (5.0 - 2.0 * k)).abs() < 1e-14);
        assert_eq!(p.isotropic_target(), 2.5);
    }

    #[test]
    fn dual_g_is_a_plus_alpha_plus_beta_conj_p() {
        let (pos, _) = irregular();
        let p = FloorProblem::new(&pos);
        let y = [0.3, -0.2, 0.7, 0.4];
        for (i, r) in pos.iter().enumerate() {
            let (x, yy) = (r[0], r[1]);
            // (x − jy)² + (y0 + j y1) + (y2 + j y3)(x − jy)
            let re = x * x - yy * yy + y[0] + y[2] * x + y[3] * yy;
            let im = -2.0 * x * yy + y[1] + y[3] * x - y[2] * yy;
            let g = p.dual_g(i, &y);
            assert!(
                (g.re - re).abs() < 1e-15 && (g.im - im).abs() < 1e-15,
                "{i}"
            );
        }
    }

    /// max |c_k| over the four floor constraints at `u`.
    fn floor_violation(p: &FloorProblem, u: &[f64]) -> f64 {
        p.values(u).1[..4]
            .iter()
            .fold(0.0f64, |a, c| a.max(c.abs()))
    }

    #[test]
    fn the_dual_read_off_is_feasible_and_no_primal_point_beats_it() {
        // Formations without a module on the centroid, where the duality gap closes; the last
        // is off the origin (Σp ≠ 0), so the terms in β·Σp count.
        let grid = families::grid(2, 3).unwrap().positions();
        let shifted = grid.iter().map(|p| [p[0] + 0.03, p[1] - 0.02]).collect();
        let formations = [
            grid,
            families::grid(2, 4).unwrap().positions(),
            families::ring(6).unwrap().positions(),
            shifted,
        ];
        for pos in formations {
            let p = FloorProblem::new(&pos);
            let mut it = 0;
            let u = dual_candidate(&p, &mut it).unwrap();
            assert_eq!(u.len(), pos.len());
            // Newton's method on a smooth concave dual: a handful of steps.
            assert!((1..=20).contains(&it), "{it} Newton steps");
            assert!(floor_violation(&p, &u) < 1e-12, "{u:?}");
            // SQP from the tangential headings finds nothing lower on the floor.
            let start: Vec<f64> = crate::kinematics::tangential_headings(&pos)
                .iter()
                .map(|t| 2.0 * t)
                .collect();
            let r = Sqp::default().minimize(&p, &start);
            assert!(r.violation < 1e-12);
            assert!(
                p.values(&u).0 <= r.phi + 1e-12,
                "{} vs {}",
                p.values(&u).0,
                r.phi
            );
        }
    }

    #[test]
    fn a_module_on_the_centroid_gives_no_dual_read_off() {
        // The centre module of a 3 × 3 grid has p = 0, so g = α there, and α → 0 at the dual
        // optimum by symmetry: the read-off w = −ḡ/|g| is undefined.
        let p = FloorProblem::new(&families::grid(3, 3).unwrap().positions());
        let mut it = 0;
        assert_eq!(dual_candidate(&p, &mut it), None);
        assert!(it > 0);
    }

    #[test]
    fn the_dual_bound_is_weak_duality_less_its_rounding_allowance() {
        let grid = families::grid(2, 3).unwrap().positions();
        let shifted: Vec<[f64; 2]> = grid.iter().map(|p| [p[0] + 0.03, p[1] - 0.02]).collect();
        for pos in [grid, shifted] {
            let p = FloorProblem::new(&pos);
            let optimum = p.values(&dual_candidate(&p, &mut 0).unwrap()).0;
            let n = pos.len();
            let (px, py) = (
                pos.iter().map(|r| r[0]).sum::<f64>(),
                pos.iter().map(|r| r[1]).sum::<f64>(),
            );
            for y in [[0.01, -0.02, 0.3, 0.9], [-0.05, 0.04, -0.2, 0.6], [0.0; 4]] {
                let b = p.dual_bound(&y);
                // −Σ|a_i + α + β p̄_i| − Re(β Σp), with Re(β Σp) = y₂ Σx − y₃ Σy.
                let g: f64 = (0..n).map(|i| p.dual_g(i, &y).abs()).sum();
                let magnitude = g + (y[2] * px).abs() + (y[3] * py).abs();
                let allowance = 4.0 * (n + 4) as f64 * f64::EPSILON * magnitude;
                let want = -g - (y[2] * px - y[3] * py) - allowance;
                assert!(
                    (b - want).abs() <= 2.0 * f64::EPSILON * b.abs(),
                    "{b} vs {want}"
                );
                assert!(b <= optimum, "weak duality: {b} > {optimum}");
            }
        }
    }

    #[test]
    fn a_floor_point_at_the_dual_bound_is_certified_and_nothing_else_is() {
        let pos = families::grid(2, 3).unwrap().positions();
        let p = FloorProblem::new(&pos);
        let d = dual_solution(&p, &mut 0).unwrap();
        let phi = p.values(&d.u).0;
        assert!(
            d.bound <= phi && phi - d.bound < 1e-12,
            "gap {}",
            phi - d.bound
        );
        // The tolerance is 1e-9·(Σ|p|² + n).
        let tol = 1e-9 * (pos.iter().map(|r| r[0] * r[0] + r[1] * r[1]).sum::<f64>() + 6.0);
        assert!(p.certified_by(&d.u, d.bound));
        assert!(p.certified_by(&d.u, d.bound - 0.5 * tol));
        assert!(!p.certified_by(&d.u, d.bound - 2.0 * tol));
        // Whatever mode the problem was built in.
        assert!(p.feasibility(&d.u).certified_by(&d.u, d.bound));
        // The unconstrained minimum w_i = −ā_i/|a_i| lies below the bound but off the floor.
        let free: Vec<f64> = pos
            .iter()
            .map(|r| (-2.0 * r[0] * r[1]).atan2(r[1] * r[1] - r[0] * r[0]))
            .collect();
        assert!(p.values(&free).0 < d.bound);
        assert!(!p.certified_by(&free, d.bound));
    }
}
