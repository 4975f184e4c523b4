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
//! B_kl B_jj − B_kj B_lj = 0. Everything is a function of the seven numbers h = (Ĝ, μ̂), so
//! gradients and the exact Hessian of the Lagrangian follow by the chain rule through h
//! (O(n²) to assemble); the SQP step is a dense KKT solve with an ℓ₁ merit line search and a
//! second-order correction.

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
    /// The linear forms (e_kl, e_jj, e_kj, e_lj) of the three constraints
    /// c = (e_kl·h)(e_jj·h) − (e_kj·h)(e_lj·h), for the pivot j.
    forms: [[Hub; 4]; 3],
}

/// Everything about (θ, μ̂) goes through the hub h = (ĝ00, ĝ01, ĝ02, ĝ11, ĝ12, ĝ22, μ̂).
type Hub = [f64; 7];

/// Value, gradient, constraints and Jacobian at z = (θ, μ̂), plus the hub quantities the
/// Hessian needs.
struct Local {
    f: f64,
    grad: Vec<f64>,
    c: [f64; 3],
    jac: [Vec<f64>; 3],
    /// ∂h/∂θ_i per module.
    dh: Vec<Hub>,
    /// ∂²h/∂θ_i² per module.
    d2h: Vec<Hub>,
    /// ∇_h F and ∇_h c_r.
    hub_grad: [Hub; 4],
    h: Hub,
}

fn dot7(a: &Hub, b: &Hub) -> f64 {
    (0..7).map(|k| a[k] * b[k]).sum()
}

/// Coefficients of b(a, c) = ĝ_ac − μ̂ δ_ac as a linear form in the hub.
fn form(a: usize, c: usize) -> Hub {
    let mut v = [0.0; 7];
    v[IDX[a][c]] = 1.0;
    if a == c {
        v[6] = -1.0;
    }
    v
}

impl Kink<'_> {
    fn n(&self) -> usize {
        self.x.len()
    }

    /// m̂_i and ∂m̂_i/∂θ_i (∂²m̂_i/∂θ_i² = −m̂_i).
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

    /// The constraint forms for pivot j (the other two indices k, l ∈ {p, q}).
    fn forms_for(j: usize) -> [[Hub; 4]; 3] {
        let (p, q) = match j {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        [(p, p), (p, q), (q, q)].map(|(k, l)| [form(k, l), form(j, j), form(k, j), form(l, j)])
    }

    fn hub_values(&self, h: &Hub) -> (f64, [f64; 3]) {
        let (t, mu) = (h[0] + h[3] + h[5], h[6]);
        let d = t - 2.0 * mu;
        // The pair must be the top one (λ̂₃ = D ≤ μ̂); elsewhere the model is not f.
        let f = if d > 0.0 && mu > 0.0 && d <= mu {
            mu * self.inv_r2 + (mu / d).sqrt()
        } else {
            f64::INFINITY
        };
        let c = self
            .forms
            .map(|[kl, jj, kj, lj]| dot7(&kl, h) * dot7(&jj, h) - dot7(&kj, h) * dot7(&lj, h));
        (f, c)
    }

    fn hub_of(&self, z: &[f64]) -> Hub {
        let n = self.n();
        let g = self.gram(&z[..n]);
        [g[0], g[1], g[2], g[3], g[4], g[5], z[n]]
    }

    fn values(&self, z: &[f64]) -> (f64, [f64; 3]) {
        self.hub_values(&self.hub_of(z))
    }

    /// s = √(μ/D), D = T − 2μ, and its first and second partials in (T, μ).
    fn root_partials(h: &Hub) -> (f64, [f64; 2], [f64; 3]) {
        let (t, mu) = (h[0] + h[3] + h[5], h[6]);
        let d = t - 2.0 * mu;
        let s = (mu / d).sqrt();
        let q = 0.5 / mu + 1.0 / d;
        let s_t = -s / (2.0 * d);
        let s_m = s * q;
        let s_tt = 3.0 * s / (4.0 * d * d);
        let s_tm = -s_m / (2.0 * d) - s / (d * d);
        let s_mm = s_m * q + s * (-0.5 / (mu * mu) + 2.0 / (d * d));
        (s, [s_t, s_m], [s_tt, s_tm, s_mm])
    }

    fn local(&self, z: &[f64]) -> Local {
        let n = self.n();
        let mut h = [0.0; 7];
        let mut dh = vec![[0.0; 7]; n];
        let mut d2h = vec![[0.0; 7]; n];
        for i in 0..n {
            let (m, dm) = self.rows(i, z[i]);
            for a in 0..3 {
                for b in a..3 {
                    let k = IDX[a][b];
                    h[k] += m[a] * m[b];
                    dh[i][k] = dm[a] * m[b] + m[a] * dm[b];
                    d2h[i][k] = 2.0 * (dm[a] * dm[b] - m[a] * m[b]);
                }
            }
        }
        h[6] = z[n];
        let (f, c) = self.hub_values(&h);
        let mut hub_grad = [[0.0; 7]; 4];
        if f.is_finite() {
            let (_, [s_t, s_m], _) = Self::root_partials(&h);
            for k in [0, 3, 5] {
                hub_grad[0][k] = s_t;
            }
            hub_grad[0][6] = self.inv_r2 + s_m;
        }
        for (r, [kl, jj, kj, lj]) in self.forms.iter().enumerate() {
            let (vkl, vjj, vkj, vlj) = (dot7(kl, &h), dot7(jj, &h), dot7(kj, &h), dot7(lj, &h));
            for k in 0..7 {
                hub_grad[r + 1][k] = kl[k] * vjj + jj[k] * vkl - kj[k] * vlj - lj[k] * vkj;
            }
        }
        let chain = |g: &Hub| -> Vec<f64> {
            (0..n)
                .map(|i| dot7(&dh[i], g))
                .chain(std::iter::once(g[6]))
                .collect()
        };
        let grad = chain(&hub_grad[0]);
        let jac = [
            chain(&hub_grad[1]),
            chain(&hub_grad[2]),
            chain(&hub_grad[3]),
        ];
        Local {
            f,
            grad,
            c,
            jac,
            dh,
            d2h,
            hub_grad,
            h,
        }
    }

    /// Exact Hessian of the Lagrangian F + λᵀc in z = (θ, μ̂), through the hub.
    fn hessian(&self, loc: &Local, lam: &[f64; 3]) -> DMatrix<f64> {
        let n = self.n();
        // Hub Hessian of the Lagrangian.
        let mut hh = [[0.0; 7]; 7];
        let (_, _, [s_tt, s_tm, s_mm]) = Self::root_partials(&loc.h);
        let tv: Hub = [1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0];
        for a in 0..7 {
            for b in 0..7 {
                let (ta, tb) = (tv[a], tv[b]);
                let (ma, mb) = ((a == 6) as u8 as f64, (b == 6) as u8 as f64);
                hh[a][b] = s_tt * ta * tb + s_tm * (ta * mb + ma * tb) + s_mm * ma * mb;
            }
        }
        for (r, [kl, jj, kj, lj]) in self.forms.iter().enumerate() {
            for a in 0..7 {
                for b in 0..7 {
                    hh[a][b] +=
                        lam[r] * (kl[a] * jj[b] + jj[a] * kl[b] - kj[a] * lj[b] - lj[a] * kj[b]);
                }
            }
        }
        let mut lg = [0.0; 7];
        for k in 0..7 {
            lg[k] =
                loc.hub_grad[0][k] + (0..3).map(|r| lam[r] * loc.hub_grad[r + 1][k]).sum::<f64>();
        }
        // Columns of ∂h/∂z: dh_i for θ_i, e₆ for μ̂.
        let mut e6 = [0.0; 7];
        e6[6] = 1.0;
        let col = |i: usize| if i < n { &loc.dh[i] } else { &e6 };
        let hcol: Vec<Hub> = (0..=n)
            .map(|i| {
                let c = col(i);
                let mut v = [0.0; 7];
                for a in 0..7 {
                    v[a] = (0..7).map(|b| hh[a][b] * c[b]).sum();
                }
                v
            })
            .collect();
        DMatrix::from_fn(n + 1, n + 1, |i, j| {
            let mut v = dot7(col(i), &hcol[j]);
            if i == j && i < n {
                v += dot7(&loc.d2h[i], &lg);
            }
            v
        })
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
        let h = convexify(kink.hessian(&loc, &lam), &loc.jac);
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
        // Step, then pull back onto the curved constraint set (Gauss-Newton projection), then
        // the ℓ₁-merit Armijo test; halve the step when it fails.
        // No acceptable step at all means rounding level: keep z (checked for feasibility below).
        let mut t = 1.0;
        let trial = loop {
            let step: Vec<f64> = (0..dim).map(|i| z[i] + t * d[i]).collect();
            let projected = project(&kink, step);
            if let Some(p) = projected.filter(|p| accept(merit_of(p), t)) {
                break Some(p);
            }
            t *= 0.5;
            if t < 1e-10 {
                break None;
            }
        };
        let Some(trial) = trial else { break };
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

/// Gauss-Newton projection z ← z − Aᵀ(AAᵀ)⁻¹c(z) onto the constraint set (a few iterations).
fn project(kink: &Kink, mut z: Vec<f64>) -> Option<Vec<f64>> {
    let dim = z.len();
    let tol = 1e-14 * (dim * dim) as f64;
    for _ in 0..4 {
        let (f, c) = kink.values(&z);
        if c.iter().all(|c| c.abs() < tol) || !f.is_finite() {
            break;
        }
        let loc = kink.local(&z);
        let mut aat = [[0.0; 5]; 5];
        for k in 0..3 {
            for l in 0..3 {
                aat[k][l] = (0..dim).map(|i| loc.jac[k][i] * loc.jac[l][i]).sum();
            }
        }
        let w = solve_small(aat, [loc.c[0], loc.c[1], loc.c[2], 0.0, 0.0], 3)?;
        for i in 0..dim {
            z[i] -= (0..3).map(|k| loc.jac[k][i] * w[k]).sum::<f64>();
        }
    }
    Some(z)
}

/// Adds τI to the Lagrangian Hessian H until it is positive definite on the null space of the
/// constraint Jacobian A (so the SQP step is a descent step; τ = 0 near a strict local minimum).
fn convexify(h: DMatrix<f64>, jac: &[Vec<f64>; 3]) -> DMatrix<f64> {
    let dim = h.nrows();
    let a = DMatrix::from_fn(3, dim, |r, i| jac[r][i]);
    let scale = h.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
    let aat = &a * a.transpose();
    let Some(w) = aat.clone().try_inverse() else {
        return h;
    };
    // With P = I − AᵀWA (W = (AAᵀ)⁻¹, the null-space projector), PHP + s·AᵀA is PD iff ZᵀHZ
    // is. PHP = H − AᵀWY ᵀ − YWA + AᵀW(AY)WA with Y = HAᵀ: rank-3 updates, O(n²).
    let y = &h * a.transpose();
    let wa = &w * &a;
    let ay = &a * &y;
    let php = &h - a.transpose() * (&w * y.transpose()) - &y * &wa + wa.transpose() * (&ay * &wa);
    let s = scale / aat.diagonal().max().max(1e-300);
    let base = php + a.transpose() * &a * s;
    let p = DMatrix::<f64>::identity(dim, dim) - a.transpose() * &wa;
    let mut tau = 0.0;
    for _ in 0..40 {
        // P(H + τI)P = PHP + τP.
        if (&base + &p * tau).cholesky().is_some() {
            break;
        }
        tau = if tau == 0.0 { 1e-8 * scale } else { tau * 4.0 };
    }
    if tau == 0.0 {
        h
    } else {
        h + DMatrix::<f64>::identity(dim, dim) * tau
    }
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
                forms: Kink::forms_for(pivot),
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
    fn hessian_matches_finite_differences_of_the_lagrangian_gradient() {
        let xs = [0.1, -0.2, 0.05, 0.0, 0.15];
        let ys = [0.0, 0.1, -0.1, 0.2, 0.05];
        let lam = [0.7, -1.3, 2.1];
        for pivot in 0..3 {
            let k = Kink {
                x: &xs,
                y: &ys,
                inv_r2: 1.0 / 0.028f64.powi(2),
                forms: Kink::forms_for(pivot),
            };
            let z = [0.3, 1.2, 2.0, -0.5, 0.9, 1.7];
            let h = k.hessian(&k.local(&z), &lam);
            let lag = |z: &[f64; 6]| {
                let l = k.local(z);
                (0..6)
                    .map(|i| l.grad[i] + (0..3).map(|r| lam[r] * l.jac[r][i]).sum::<f64>())
                    .collect::<Vec<f64>>()
            };
            for j in 0..6 {
                let e = 1e-6;
                let (mut a, mut b) = (z, z);
                a[j] += e;
                b[j] -= e;
                let (ga, gb) = (lag(&a), lag(&b));
                for i in 0..6 {
                    let fd = (ga[i] - gb[i]) / (2.0 * e);
                    assert!(
                        (fd - h[(i, j)]).abs() < 1e-5 * (1.0 + fd.abs()),
                        "H[{i},{j}] {fd} vs {}",
                        h[(i, j)]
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
