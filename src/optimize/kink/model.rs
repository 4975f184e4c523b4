//! The smooth model of f on the kink λ₁ = λ₂ (see the parent module): values, gradients,
//! constraint Jacobians and the exact Hessian of the Lagrangian, all through the hub
//! h = (ĝ00, ĝ01, ĝ02, ĝ11, ĝ12, ĝ22, μ̂).

// Small dense linear algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::kinematics::{unit_row, unit_row_derivative};
use crate::linalg::{sym3_add_outer, Sym3, SYM3_INDEX as IDX};
use crate::objective::sin_cos_many;

/// The kink model for modules at (x_i, y_i) (metres, structure frame) with W/R² (W the σ-weight in m², R in m).
pub(super) struct Kink<'a> {
    pub(super) x: &'a [f64],
    pub(super) y: &'a [f64],
    /// W/R², the coefficient of μ̂ in f (1/m² · m² = dimensionless per unit of μ̂).
    pub(super) inv_r2: f64,
    /// The linear forms (e_kl, e_jj, e_kj, e_lj) of the three constraints
    /// c = (e_kl·h)(e_jj·h) − (e_kj·h)(e_lj·h), for the pivot j.
    pub(super) forms: [[Hub; 4]; 3],
}

/// Everything about (θ, μ̂) goes through the hub h = (ĝ00, ĝ01, ĝ02, ĝ11, ĝ12, ĝ22, μ̂).
pub(super) type Hub = [f64; 7];

/// Value, gradient, constraints and Jacobian at z = (θ, μ̂), plus the hub quantities the
/// Hessian needs (buffers reused from one SQP iteration to the next).
pub(super) struct Local {
    pub(super) f: f64,
    pub(super) grad: Vec<f64>,
    pub(super) c: [f64; 3],
    pub(super) jac: [Vec<f64>; 3],
    /// ∂h/∂θ_i per module.
    pub(super) dh: Vec<Hub>,
    /// ∂²h/∂θ_i² per module.
    pub(super) d2h: Vec<Hub>,
    /// ∇_h F and ∇_h c_r.
    pub(super) hub_grad: [Hub; 4],
    pub(super) h: Hub,
}

impl Local {
    /// Buffers for n modules.
    pub(super) fn with_dim(n: usize) -> Local {
        Local {
            f: 0.0,
            grad: vec![0.0; n + 1],
            c: [0.0; 3],
            jac: [vec![0.0; n + 1], vec![0.0; n + 1], vec![0.0; n + 1]],
            dh: vec![[0.0; 7]; n],
            d2h: vec![[0.0; 7]; n],
            hub_grad: [[0.0; 7]; 4],
            h: [0.0; 7],
        }
    }
}

/// A point z = (θ, μ̂) with its rows m̂_i, ∂m̂_i/∂θ_i, hub, f and constraint values.
pub(super) struct Point {
    pub(super) z: Vec<f64>,
    pub(super) m: Vec<[f64; 3]>,
    pub(super) dm: Vec<[f64; 3]>,
    pub(super) h: Hub,
    pub(super) f: f64,
    pub(super) c: [f64; 3],
    /// Scratch: sin θ_i and cos θ_i.
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl Point {
    /// Buffers for n modules.
    pub(super) fn with_dim(n: usize) -> Point {
        Point {
            z: vec![0.0; n + 1],
            m: vec![[0.0; 3]; n],
            dm: vec![[0.0; 3]; n],
            h: [0.0; 7],
            f: 0.0,
            c: [0.0; 3],
            sin: vec![0.0; n],
            cos: vec![0.0; n],
        }
    }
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
    pub(super) fn n(&self) -> usize {
        self.x.len()
    }

    /// m̂_i and ∂m̂_i/∂θ_i (∂²m̂_i/∂θ_i² = −m̂_i).
    #[inline]
    fn rows(&self, i: usize, t: f64) -> ([f64; 3], [f64; 3]) {
        let (s, c) = crate::optimize::sin_cos(t);
        let r = [self.x[i], self.y[i]];
        (unit_row(r, s, c), unit_row_derivative(r, s, c))
    }

    /// Ĝ = Σ m̂_i m̂_iᵀ at θ (packed).
    pub(super) fn gram(&self, theta: &[f64]) -> Sym3 {
        let mut g = [0.0; 6];
        for (i, &t) in theta.iter().enumerate() {
            sym3_add_outer(&mut g, self.rows(i, t).0);
        }
        g
    }

    /// The constraint forms for pivot j (the other two indices k, l ∈ {p, q}).
    pub(super) fn forms_for(j: usize) -> [[Hub; 4]; 3] {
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

    /// Evaluates z from scratch and returns its [`Local`] (tests).
    #[cfg(test)]
    fn local_at(&self, z: &[f64]) -> Local {
        let n = self.n();
        let mut p = Point::with_dim(n);
        p.z.copy_from_slice(z);
        self.eval_point(&mut p);
        let mut loc = Local::with_dim(n);
        self.local(&p, &mut loc);
        loc
    }

    #[cfg(test)]
    fn hub_of(&self, z: &[f64]) -> Hub {
        let n = self.n();
        let g = self.gram(&z[..n]);
        [g[0], g[1], g[2], g[3], g[4], g[5], z[n]]
    }

    #[cfg(test)]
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

    /// Fills the rows, hub, f and c of `p` from `p.z` (the sums in module order, as in `gram`).
    pub(super) fn eval_point(&self, p: &mut Point) {
        let n = self.n();
        let mut g = [0.0; 6];
        // The sines and cosines of all headings at once (the bits of `rows`' scalar rule).
        sin_cos_many(&p.z[..n], &mut p.sin, &mut p.cos);
        for i in 0..n {
            let r = [self.x[i], self.y[i]];
            let (s, c) = (p.sin[i], p.cos[i]);
            let (m, dm) = (unit_row(r, s, c), unit_row_derivative(r, s, c));
            sym3_add_outer(&mut g, m);
            p.m[i] = m;
            p.dm[i] = dm;
        }
        let h = [g[0], g[1], g[2], g[3], g[4], g[5], p.z[n]];
        p.h = h;
        (p.f, p.c) = self.hub_values(&h);
    }

    /// ∇_h c_r for the three constraints at hub h.
    fn constraint_hub_grads(&self, h: &Hub) -> [Hub; 3] {
        let mut out = [[0.0; 7]; 3];
        for (r, [kl, jj, kj, lj]) in self.forms.iter().enumerate() {
            let (vkl, vjj, vkj, vlj) = (dot7(kl, h), dot7(jj, h), dot7(kj, h), dot7(lj, h));
            for k in 0..7 {
                out[r][k] = kl[k] * vjj + jj[k] * vkl - kj[k] * vlj - lj[k] * vkj;
            }
        }
        out
    }

    /// ∂h/∂θ_i and ∂²h/∂θ_i² from the rows of module i.
    #[inline]
    fn hub_derivatives(m: &[f64; 3], dm: &[f64; 3]) -> (Hub, Hub) {
        let (mut dh, mut d2h) = ([0.0; 7], [0.0; 7]);
        for a in 0..3 {
            for b in a..3 {
                let k = IDX[a][b];
                dh[k] = dm[a] * m[b] + m[a] * dm[b];
                d2h[k] = 2.0 * (dm[a] * dm[b] - m[a] * m[b]);
            }
        }
        (dh, d2h)
    }

    /// The constraint Jacobian at an evaluated point, into `jac` (3 rows of n + 1).
    pub(super) fn jacobian(&self, p: &Point, jac: &mut [Vec<f64>; 3]) {
        let n = self.n();
        let hg = self.constraint_hub_grads(&p.h);
        for i in 0..n {
            let (dh, _) = Self::hub_derivatives(&p.m[i], &p.dm[i]);
            for r in 0..3 {
                jac[r][i] = dot7(&dh, &hg[r]);
            }
        }
        for r in 0..3 {
            jac[r][n] = hg[r][6];
        }
    }

    /// Value, gradient, constraints, Jacobian and hub derivatives at an evaluated point.
    pub(super) fn local(&self, p: &Point, loc: &mut Local) {
        let n = self.n();
        for i in 0..n {
            (loc.dh[i], loc.d2h[i]) = Self::hub_derivatives(&p.m[i], &p.dm[i]);
        }
        let h = p.h;
        loc.h = h;
        loc.f = p.f;
        loc.c = p.c;
        let mut hub_grad = [[0.0; 7]; 4];
        if p.f.is_finite() {
            let (_, [s_t, s_m], _) = Self::root_partials(&h);
            for k in [0, 3, 5] {
                hub_grad[0][k] = s_t;
            }
            hub_grad[0][6] = self.inv_r2 + s_m;
        }
        let [c1, c2, c3] = self.constraint_hub_grads(&h);
        hub_grad[1] = c1;
        hub_grad[2] = c2;
        hub_grad[3] = c3;
        loc.hub_grad = hub_grad;
        for i in 0..n {
            loc.grad[i] = dot7(&loc.dh[i], &hub_grad[0]);
            for r in 0..3 {
                loc.jac[r][i] = dot7(&loc.dh[i], &hub_grad[r + 1]);
            }
        }
        loc.grad[n] = hub_grad[0][6];
        for r in 0..3 {
            loc.jac[r][n] = hub_grad[r + 1][6];
        }
    }

    /// Exact Hessian of the Lagrangian F + λᵀc in z = (θ, μ̂), through the hub, into `out`
    /// ((n + 1)² entries, row-major); `hcol` is scratch of n + 1 hub vectors.
    pub(super) fn hessian(&self, loc: &Local, lam: &[f64; 3], hcol: &mut [Hub], out: &mut [f64]) {
        let n = self.n();
        let dim = n + 1;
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
        for (i, v) in hcol.iter_mut().enumerate().take(dim) {
            let c = col(i);
            for a in 0..7 {
                v[a] = (0..7).map(|b| hh[a][b] * c[b]).sum();
            }
        }
        // Symmetric: the upper triangle, mirrored.
        for i in 0..dim {
            for j in i..dim {
                let mut v = dot7(col(i), &hcol[j]);
                if i == j && i < n {
                    v += dot7(&loc.d2h[i], &lg);
                }
                out[i * dim + j] = v;
                out[j * dim + i] = v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Five modules off any lattice (m) and a point z = (θ, μ̂) away from the kink.
    const XS: [f64; 5] = [0.1, -0.2, 0.05, 0.0, 0.15];
    const YS: [f64; 5] = [0.0, 0.1, -0.1, 0.2, 0.05];
    const Z: [f64; 6] = [0.3, 1.2, 2.0, -0.5, 0.9, 1.7];

    /// The kink model of XS, YS with R = 0.028 m and the given pivot.
    fn test_kink(pivot: usize) -> Kink<'static> {
        Kink {
            x: &XS,
            y: &YS,
            inv_r2: 1.0 / 0.028f64.powi(2),
            forms: Kink::forms_for(pivot),
        }
    }

    #[test]
    fn jacobian_and_gradient_match_finite_differences() {
        for pivot in 0..3 {
            let k = test_kink(pivot);
            let z = Z;
            let loc = k.local_at(&z);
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
        let lam = [0.7, -1.3, 2.1];
        for pivot in 0..3 {
            let k = test_kink(pivot);
            let z = Z;
            let (mut hcol, mut h) = (vec![[0.0; 7]; 6], vec![0.0; 36]);
            k.hessian(&k.local_at(&z), &lam, &mut hcol, &mut h);
            let lag = |z: &[f64; 6]| {
                let l = k.local_at(z);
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
                        (fd - h[i * 6 + j]).abs() < 1e-5 * (1.0 + fd.abs()),
                        "H[{i},{j}] {fd} vs {}",
                        h[i * 6 + j]
                    );
                }
            }
        }
    }
}
