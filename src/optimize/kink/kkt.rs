//! The SQP step of the kink polish by the null-space method, with the Hessian convexified on the
//! null space of the constraints.

// Small dense linear algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::linalg::{cholesky_or_column, cholesky_solve, failed_pivot_rayleigh, Householder};

/// The SQP step by the null-space method, with the Hessian convexified on the null space.
///
/// A Householder QR of Aᵀ (A the 3 × dim constraint Jacobian) gives Q = [Y Z] with Z spanning
/// the null space of A. τI is added to the Lagrangian Hessian H (τ = 0, then 1e-8·max|H|·4ᵏ)
/// until ZᵀHZ + τI is positive definite, so the step is a descent step (τ = 0 near a strict local
/// minimum). Then A d = −c fixes Yᵀd, the reduced Newton equation (a Cholesky solve) fixes Zᵀd,
/// and the multipliers solve R λ = −Yᵀ(H d + g). All work is O(dim²) in reused buffers.
pub(super) struct NullSpaceKkt {
    dim: usize,
    /// The QR of Aᵀ.
    qr: Householder<3>,
    /// Reduced Hessian block and its Cholesky factor, (dim − 3)² row-major.
    red: Vec<f64>,
    chol: Vec<f64>,
    /// Scratch vectors of length dim.
    p: Vec<f64>,
    qg: Vec<f64>,
}

impl NullSpaceKkt {
    /// Buffers for dim unknowns (θ and μ̂) and three constraints.
    pub(super) fn with_dim(dim: usize) -> NullSpaceKkt {
        let r = dim - 3;
        NullSpaceKkt {
            dim,
            qr: Householder::with_dim(dim),
            red: vec![0.0; r * r],
            chol: vec![0.0; r * r],
            p: vec![0.0; dim],
            qg: vec![0.0; dim],
        }
    }

    /// Solves for the step d and returns the new multipliers; `hess` (dim², row-major) is
    /// overwritten with QᵀHQ. None when A is rank-deficient or no τ makes ZᵀHZ + τI definite.
    pub(super) fn solve(
        &mut self,
        hess: &mut [f64],
        grad: &[f64],
        jac: &[Vec<f64>; 3],
        c: &[f64; 3],
        d: &mut [f64],
    ) -> Option<[f64; 3]> {
        let dim = self.dim;
        let nr = dim - 3;
        let scale = hess.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
        if !self.qr.factor(jac) {
            return None;
        }
        self.qr.transform_symmetric(hess);
        for i in 0..nr {
            for j in 0..nr {
                self.red[i * nr + j] = hess[(i + 3) * dim + (j + 3)];
            }
        }
        let tau = self.convexify(scale)?;
        // Qᵀg.
        self.qg.copy_from_slice(grad);
        let mut qg = std::mem::take(&mut self.qg);
        self.qr.apply_transpose(&mut qg);
        // Rᵀ p_r = −c (forward substitution).
        let r = *self.qr.r();
        let mut pr = [0.0; 3];
        for k in 0..3 {
            let s: f64 = (0..k).map(|j| r[j][k] * pr[j]).sum();
            pr[k] = (-c[k] - s) / r[k][k];
        }
        // (B_nn + τI) p_n = −(Qᵀg)_n − B_nr p_r.
        let mut p = std::mem::take(&mut self.p);
        p[..3].copy_from_slice(&pr);
        for i in 0..nr {
            let row = &hess[(i + 3) * dim..(i + 4) * dim];
            p[i + 3] = -qg[i + 3] - (0..3).map(|j| row[j] * pr[j]).sum::<f64>();
        }
        cholesky_solve(&self.chol, nr, &mut p[3..]);
        // R λ = −((B + τI) p + Qᵀg)_r (back substitution).
        let mut rhs = [0.0; 3];
        for k in 0..3 {
            let row = &hess[k * dim..(k + 1) * dim];
            let bp: f64 = (0..dim).map(|j| row[j] * p[j]).sum::<f64>() + tau * p[k];
            rhs[k] = -(bp + qg[k]);
        }
        let mut lam = [0.0; 3];
        for k in (0..3).rev() {
            let s: f64 = (k + 1..3).map(|j| r[k][j] * lam[j]).sum();
            lam[k] = (rhs[k] - s) / r[k][k];
        }
        // d = Q p.
        d.copy_from_slice(&p);
        self.qr.apply(d);
        self.qg = qg;
        self.p = p;
        Some(lam)
    }

    /// The least τ of 0, 1e-8·scale·4ᵏ (k < 39) for which the reduced block + τI has a Cholesky
    /// factor (left in `chol`); None when none does.
    ///
    /// A failed factorization at τ gives q, the Rayleigh quotient of its failed pivot's direction
    /// ([`failed_pivot_rayleigh`]), so λmin(block + τ'I) ≤ q + τ' − τ. A τ' below τ − q by more
    /// than the margin [`skip_margin`] would fail too (Cholesky's backward error is far smaller),
    /// so it is skipped without a factorization: the τ returned is the one the plain sequence of
    /// attempts returns, bit for bit.
    fn convexify(&mut self, scale: f64) -> Option<f64> {
        let nr = self.dim - 3;
        let block_max = self.red.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut tau = 0.0;
        let mut k = 0;
        while k < 40 {
            let j = match cholesky_or_column(&self.red, nr, tau, &mut self.chol) {
                Ok(()) => return Some(tau),
                Err(j) => j,
            };
            let q = failed_pivot_rayleigh(&self.red, nr, tau, &self.chol, j, &mut self.p);
            let needed = tau - q;
            loop {
                tau = if tau == 0.0 { 1e-8 * scale } else { tau * 4.0 };
                k += 1;
                // A NaN bound (a NaN block) skips nothing.
                let skip = tau + skip_margin(nr, block_max, tau) < needed;
                if k >= 40 || !skip {
                    break;
                }
            }
        }
        None
    }
}

/// How far below the failed pivot's bound a shift τ must lie to be skipped: 1e-6·nr·(max|B| + τ),
/// far above the backward error of Cholesky (≈ nr²·ε·‖B + τI‖₂ ≤ nr³·ε·(max|B| + τ)) and of
/// the Rayleigh quotient's rounding for any block the kink polish factors (nr < 10⁴).
fn skip_margin(nr: usize, block_max: f64, tau: f64) -> f64 {
    1e-6 * nr as f64 * (block_max + tau)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convexify_returns_the_plain_sequences_shift_and_factor_bit_for_bit() {
        // The plain rule: try τ = 0, 1e-8·scale, ×4 … in turn (40 values), the first that factors.
        use crate::linalg::{cholesky, Pivot};
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(17);
        let mut skipped_some = false;
        for case in 0..3000 {
            let dim = 4 + case % 12;
            let nr = dim - 3;
            let mut kkt = NullSpaceKkt::with_dim(dim);
            // Symmetric blocks from definite to strongly indefinite, on scales 1e-6 … 1e6.
            let mag = 10f64.powi((case % 13) as i32 - 6);
            let lift = rng.random::<f64>() * 3.0 - 2.0;
            let mut b = vec![0.0; nr * nr];
            for i in 0..nr {
                for j in 0..=i {
                    let v = mag * (rng.random::<f64>() * 2.0 - 1.0);
                    b[i * nr + j] = v;
                    b[j * nr + i] = v;
                }
                b[i * nr + i] += mag * lift * nr as f64 * 0.5;
            }
            kkt.red.copy_from_slice(&b);
            let scale = mag * (0.5 + rng.random::<f64>());
            let got = kkt.convexify(scale);
            let mut want = None;
            let mut tau = 0.0;
            let mut l = vec![0.0; nr * nr];
            let mut tries = 0;
            for _ in 0..40 {
                tries += 1;
                if cholesky(&b, nr, tau, Pivot::Fail, &mut l) {
                    want = Some(tau);
                    break;
                }
                tau = if tau == 0.0 { 1e-8 * scale } else { tau * 4.0 };
            }
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "case {case}");
            if want.is_some() {
                for i in 0..nr {
                    for j in 0..=i {
                        assert_eq!(kkt.chol[i * nr + j].to_bits(), l[i * nr + j].to_bits());
                    }
                }
            }
            skipped_some |= tries > 3;
        }
        assert!(skipped_some, "the sample needs long shift sequences");
    }

    #[test]
    fn the_step_satisfies_the_kkt_conditions_of_a_convex_problem() {
        // min ½ dᵀH d + gᵀd  s.t.  A d = −c, with H positive definite: the null-space step must
        // solve H d + g + Aᵀλ = 0 and A d = −c exactly (to rounding).
        let dim = 6;
        let h: Vec<f64> = (0..dim * dim)
            .map(|k| {
                let (i, j) = (k / dim, k % dim);
                if i == j {
                    3.0 + i as f64
                } else {
                    0.3 / (1.0 + (i + j) as f64)
                }
            })
            .collect();
        let g = [0.5, -1.0, 0.25, 2.0, -0.75, 1.5];
        let jac = [
            vec![1.0, 0.0, 2.0, -1.0, 0.5, 0.0],
            vec![0.0, 1.0, -1.0, 0.0, 1.0, 2.0],
            vec![1.0, 1.0, 0.0, 1.0, 0.0, -1.0],
        ];
        let c = [0.1, -0.2, 0.3];
        let mut kkt = NullSpaceKkt::with_dim(dim);
        let (mut hess, mut d) = (h.clone(), vec![0.0; dim]);
        let lam = kkt.solve(&mut hess, &g, &jac, &c, &mut d).unwrap();
        for r in 0..3 {
            let ad: f64 = (0..dim).map(|i| jac[r][i] * d[i]).sum();
            assert!((ad + c[r]).abs() < 1e-12, "constraint {r}");
        }
        for i in 0..dim {
            let hd: f64 = (0..dim).map(|j| h[i * dim + j] * d[j]).sum();
            let at: f64 = (0..3).map(|r| jac[r][i] * lam[r]).sum();
            assert!((hd + g[i] + at).abs() < 1e-12, "stationarity {i}");
        }
    }
}
