//! Polish on the kink: optima where the top two eigenvalues of MᵀM coincide above the floor.
//!
//! Off the floor, f is still non-smooth where λ₁ = λ₂ = μ, and small irregular formations have their
//! optimum there. With Ĝ = R²·MᵀM = Σ m̂_i m̂_iᵀ and μ̂ = R²μ, that set is
//! {(θ, μ̂) : Ĝ(θ) − μ̂I has rank 1} (codimension 3 in (θ, μ̂)), and on it λ̂₃ = tr Ĝ − 2μ̂, so
//!
//! ```text
//! f = μ̂/R² + √(μ̂ / (tr Ĝ − 2μ̂))
//! ```
//!
//! is smooth. Rank 1 is written as the vanishing 2×2 Schur complement of B = Ĝ − μ̂I on a pivot
//! j (the largest |B_jj|, i.e. the largest entry of the λ₃ eigenvector): three smooth equations
//! B_kl B_jj − B_kj B_lj = 0. The problem is solved by SQP on the n + 1 variables with the exact
//! constraint Jacobian, a finite-difference Hessian of the Lagrangian (O(n²) per iteration), a
//! dense KKT solve and an ℓ₁ merit line search.

// Small dense linear algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};

use super::sqp::solve_small;
use crate::objective::{sym3_eigenvalues, Objective};

/// Index pairs of a symmetric 3×3 matrix stored as [00, 01, 02, 11, 12, 22].
const IDX: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];

struct Kink<'a> {
    x: &'a [f64],
    y: &'a [f64],
    inv_r2: f64,
    pivot: usize,
}

/// Value, gradient, constraints and Jacobian at (θ, μ̂).
struct Local {
    f: f64,
    grad: Vec<f64>,
    c: [f64; 3],
    jac: [Vec<f64>; 3],
}

impl Kink<'_> {
    fn n(&self) -> usize {
        self.x.len()
    }

    /// m̂_i and ∂m̂_i/∂θ_i.
    #[inline]
    fn rows(&self, i: usize, t: f64) -> ([f64; 3], [f64; 3]) {
        let (s, c) = t.sin_cos();
        let (x, y) = (self.x[i], self.y[i]);
        ([c, s, x * s - y * c], [-s, c, x * c + y * s])
    }

    fn gram(&self, theta: &[f64]) -> [f64; 6] {
        let mut g = [0.0; 6];
        for (i, &t) in theta.iter().enumerate() {
            let (m, _) = self.rows(i, t);
            for a in 0..3 {
                for b in a..3 {
                    g[IDX[a][b]] += m[a] * m[b];
                }
            }
        }
        g
    }

    /// The other two indices than the pivot.
    fn others(&self) -> (usize, usize) {
        match self.pivot {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        }
    }

    fn objective_value(&self, g: &[f64; 6], mu: f64) -> f64 {
        let l3 = g[0] + g[3] + g[5] - 2.0 * mu;
        if !(l3 > 0.0 && mu > 0.0) {
            return f64::INFINITY;
        }
        mu * self.inv_r2 + (mu / l3).sqrt()
    }

    fn constraints(&self, g: &[f64; 6], mu: f64) -> [f64; 3] {
        let b = |a: usize, c: usize| g[IDX[a][c]] - if a == c { mu } else { 0.0 };
        let (p, q, j) = (self.others().0, self.others().1, self.pivot);
        let bjj = b(j, j);
        [
            b(p, p) * bjj - b(p, j) * b(p, j),
            b(p, q) * bjj - b(p, j) * b(q, j),
            b(q, q) * bjj - b(q, j) * b(q, j),
        ]
    }

    fn values(&self, z: &[f64]) -> (f64, [f64; 3]) {
        let n = self.n();
        let g = self.gram(&z[..n]);
        (self.objective_value(&g, z[n]), self.constraints(&g, z[n]))
    }

    fn local(&self, z: &[f64]) -> Local {
        let n = self.n();
        let (theta, mu) = (&z[..n], z[n]);
        let g = self.gram(theta);
        let f = self.objective_value(&g, mu);
        let c = self.constraints(&g, mu);
        let tr = g[0] + g[3] + g[5];
        let l3 = tr - 2.0 * mu;
        let root = (mu / l3).sqrt();
        // ∂√(μ/l3) = ½√(l3/μ)·(dμ/l3 − μ dl3/l3²).
        let half = 0.5 / root.max(1e-300);
        let df_dl3 = -half * mu / (l3 * l3);
        let df_dmu = self.inv_r2 + half / l3 + df_dl3 * (-2.0);
        let b = |a: usize, cc: usize| g[IDX[a][cc]] - if a == cc { mu } else { 0.0 };
        let (p, q, j) = (self.others().0, self.others().1, self.pivot);
        let pairs = [(p, p), (p, q), (q, q)];
        let mut grad = vec![0.0; n + 1];
        let mut jac = [vec![0.0; n + 1], vec![0.0; n + 1], vec![0.0; n + 1]];
        for i in 0..n {
            let (m, dm) = self.rows(i, theta[i]);
            let db = |a: usize, cc: usize| dm[a] * m[cc] + m[a] * dm[cc];
            let dtr = 2.0 * (m[0] * dm[0] + m[1] * dm[1] + m[2] * dm[2]);
            grad[i] = df_dl3 * dtr;
            for (r, &(k, l)) in pairs.iter().enumerate() {
                jac[r][i] = db(k, l) * b(j, j) + b(k, l) * db(j, j)
                    - db(k, j) * b(l, j)
                    - b(k, j) * db(l, j);
            }
        }
        grad[n] = df_dmu;
        for (r, &(k, l)) in pairs.iter().enumerate() {
            // ∂B/∂μ̂ = −I.
            let dkl = if k == l { -1.0 } else { 0.0 };
            let dkj = if k == j { -1.0 } else { 0.0 };
            let dlj = if l == j { -1.0 } else { 0.0 };
            jac[r][n] = dkl * b(j, j) - b(k, l) - dkj * b(l, j) - b(k, j) * dlj;
        }
        Local { f, grad, c, jac }
    }
}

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
        inv_r2: 1.0 / (r * r),
        pivot: 0,
    };
    let g = kink.gram(theta);
    let [e1, e2, e3] = sym3_eigenvalues(g);
    if !(e3 > 0.0 && e2 - e3 > 1e-6 * e1) {
        return None;
    }
    let mu0 = 0.5 * (e1 + e2);
    // Pivot: largest diagonal of B = Ĝ − μ̂I ≈ (λ̂₃ − μ̂) v vᵀ.
    let diag = [g[0] - mu0, g[3] - mu0, g[5] - mu0];
    kink.pivot = (0..3)
        .max_by(|&a, &b| diag[a].abs().total_cmp(&diag[b].abs()))
        .unwrap_or(0);
    let mut z: Vec<f64> = theta.iter().copied().chain(std::iter::once(mu0)).collect();
    let mut lam = [0.0; 3];
    let mut nu = 0.0f64;
    let dim = n + 1;
    let mut converged = false;
    for _ in 0..60 {
        let loc = kink.local(&z);
        if !loc.f.is_finite() {
            return None;
        }
        // Hessian of the Lagrangian by central differences of its gradient.
        let lag_grad = |l: &Local, lam: &[f64; 3]| -> Vec<f64> {
            (0..dim)
                .map(|i| l.grad[i] + (0..3).map(|k| lam[k] * l.jac[k][i]).sum::<f64>())
                .collect()
        };
        let mut h = DMatrix::<f64>::zeros(dim, dim);
        for i in 0..dim {
            let step = 1e-6 * (1.0 + z[i].abs());
            let mut zp = z.clone();
            zp[i] += step;
            let mut zm = z.clone();
            zm[i] -= step;
            let (gp, gm) = (
                lag_grad(&kink.local(&zp), &lam),
                lag_grad(&kink.local(&zm), &lam),
            );
            for k in 0..dim {
                h[(k, i)] = (gp[k] - gm[k]) / (2.0 * step);
            }
        }
        let h = (&h + h.transpose()) * 0.5;
        let mut kkt = DMatrix::<f64>::zeros(dim + 3, dim + 3);
        kkt.view_mut((0, 0), (dim, dim)).copy_from(&h);
        let mut rhs = DVector::<f64>::zeros(dim + 3);
        for i in 0..dim {
            rhs[i] = -loc.grad[i];
            for k in 0..3 {
                kkt[(dim + k, i)] = loc.jac[k][i];
                kkt[(i, dim + k)] = loc.jac[k][i];
            }
        }
        for k in 0..3 {
            rhs[dim + k] = -loc.c[k];
        }
        let sol = kkt.lu().solve(&rhs)?;
        let d: Vec<f64> = (0..dim).map(|i| sol[i]).collect();
        let new_lam = [sol[dim], sol[dim + 1], sol[dim + 2]];
        if !d.iter().chain(new_lam.iter()).all(|v| v.is_finite()) {
            return None;
        }
        let dmax = d[..n].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let viol: f64 = loc.c.iter().map(|c| c.abs()).sum();
        nu = nu.max(1.5 * new_lam.iter().fold(0.0f64, |a, l| a.max(l.abs())) + 1e-9);
        let merit0 = loc.f + nu * viol;
        let slope: f64 = d.iter().zip(&loc.grad).map(|(a, b)| a * b).sum::<f64>() - nu * viol;
        let merit_of = |zz: &[f64]| {
            let (f, c) = kink.values(zz);
            f + nu * c.iter().map(|c| c.abs()).sum::<f64>()
        };
        let accept = |m: f64, t: f64| m.is_finite() && m <= merit0 + 1e-4 * t * slope.min(0.0);
        let mut trial: Vec<f64> = (0..dim).map(|i| z[i] + d[i]).collect();
        let mut t = 1.0;
        if !accept(merit_of(&trial), 1.0) {
            // Second-order correction against the Maratos effect: d_c = −Aᵀ(AAᵀ)⁻¹ c(z + d).
            let (_, c1) = kink.values(&trial);
            let mut aat = [[0.0; 5]; 5];
            for k in 0..3 {
                for l in 0..3 {
                    aat[k][l] = (0..dim).map(|i| loc.jac[k][i] * loc.jac[l][i]).sum();
                }
            }
            let corrected = solve_small(aat, [-c1[0], -c1[1], -c1[2], 0.0, 0.0], 3).map(|w| {
                (0..dim)
                    .map(|i| trial[i] + (0..3).map(|k| loc.jac[k][i] * w[k]).sum::<f64>())
                    .collect::<Vec<f64>>()
            });
            match corrected {
                Some(zc) if accept(merit_of(&zc), 1.0) => trial = zc,
                _ => loop {
                    t *= 0.5;
                    if t < 1e-10 {
                        return None;
                    }
                    for i in 0..dim {
                        trial[i] = z[i] + t * d[i];
                    }
                    if accept(merit_of(&trial), t) {
                        break;
                    }
                },
            }
        }
        z = trial;
        lam = new_lam;
        if t * dmax < 1e-13 && viol < 1e-12 {
            converged = true;
            break;
        }
    }
    let (_, c) = kink.values(&z);
    if !converged && c.iter().any(|c| c.abs() > 1e-9) {
        return None;
    }
    let theta: Vec<f64> = z[..n].to_vec();
    let f = objective.value(&theta);
    f.is_finite().then_some((theta, f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::Formation;

    #[test]
    fn jacobian_and_gradient_match_finite_differences() {
        let xs = [0.1, -0.2, 0.05, 0.0, 0.15];
        let ys = [0.0, 0.1, -0.1, 0.2, 0.05];
        for pivot in 0..3 {
            let k = Kink {
                x: &xs,
                y: &ys,
                inv_r2: 1.0 / 0.028f64.powi(2),
                pivot,
            };
            let z = [0.3, 1.2, 2.0, -0.5, 0.9, 1.7];
            let loc = k.local(&z);
            for i in 0..6 {
                let h = 1e-6;
                let (mut a, mut b) = (z, z);
                a[i] += h;
                b[i] -= h;
                let ((fa, ca), (fb, cb)) = (k.values(&a), k.values(&b));
                let fd = (fa - fb) / (2.0 * h);
                assert!(
                    (fd - loc.grad[i]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "grad {i}: {fd} vs {}",
                    loc.grad[i]
                );
                for r in 0..3 {
                    let fd = (ca[r] - cb[r]) / (2.0 * h);
                    assert!(
                        (fd - loc.jac[r][i]).abs() < 1e-6 * (1.0 + fd.abs()),
                        "jac {r},{i}"
                    );
                }
            }
        }
    }

    #[test]
    fn polishes_onto_a_double_top_eigenvalue_above_the_floor() {
        // A square-lattice pentomino whose optimum sits off the floor (λ₁ = λ₂ > n/(2R²)).
        let f = Formation::from_centers(
            "p",
            &[[0.0, 0.0], [0.1, 0.0], [-0.1, 0.0], [0.0, 0.1], [0.1, -0.1]],
        )
        .unwrap();
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let s = crate::optimize::optimize(&obj, &crate::optimize::Options::default());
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
