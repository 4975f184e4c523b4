//! The Householder QR of a tall dim × K matrix (K ≤ dim small, here the transposed Jacobian of a
//! few constraints), kept as its reflectors so that products with Q and Qᵀ cost O(dim·K).
//!
//! Aᵀ = Q [R; 0] with Q = H_0 H_1 ⋯ H_{K−1}, H_k = I − β_k v_k v_kᵀ (v_k zero above entry k,
//! β_k = 2/|v_k|²). The first K columns of Q span the range of Aᵀ, the other dim − K its null space.

/// Householder QR of a dim × K matrix, with buffers reused from one factorization to the next.
#[derive(Debug, Clone)]
pub struct Householder<const K: usize> {
    dim: usize,
    /// Householder vectors v_k (zero above k).
    v: [Vec<f64>; K],
    /// 2/|v_k|².
    beta: [f64; K],
    /// The upper-triangular R (entries below the diagonal stay 0).
    r: [[f64; K]; K],
    /// The columns being reduced during [`Householder::factor`].
    cols: [Vec<f64>; K],
    /// Scratch of length dim for [`Householder::reflect_both`].
    w: Vec<f64>,
}

impl<const K: usize> Householder<K> {
    /// Buffers for a dim × K matrix (dim ≥ K).
    pub fn with_dim(dim: usize) -> Householder<K> {
        assert!(dim >= K, "a QR of a dim × K matrix needs dim ≥ K");
        Householder {
            dim,
            v: std::array::from_fn(|_| vec![0.0; dim]),
            beta: [0.0; K],
            r: [[0.0; K]; K],
            cols: std::array::from_fn(|_| vec![0.0; dim]),
            w: vec![0.0; dim],
        }
    }

    /// The number of rows, dim.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Factors the dim × K matrix whose columns are `columns` (e.g. the K rows of a constraint
    /// Jacobian A, to factor Aᵀ); false when a reduced column vanishes exactly or is not finite
    /// (the factors are then unusable; nearly dependent columns give a tiny diagonal of R).
    pub fn factor(&mut self, columns: &[Vec<f64>; K]) -> bool {
        let mut cols = std::mem::replace(&mut self.cols, std::array::from_fn(|_| Vec::new()));
        for (col, given) in cols.iter_mut().zip(columns) {
            col.copy_from_slice(given);
        }
        let ok = self.reduce(&mut cols);
        self.cols = cols;
        ok
    }

    /// The reflection steps on `cols` (overwritten).
    fn reduce(&mut self, cols: &mut [Vec<f64>; K]) -> bool {
        let dim = self.dim;
        for k in 0..K {
            let norm = cols[k][k..].iter().map(|x| x * x).sum::<f64>().sqrt();
            if !(norm > 0.0 && norm.is_finite()) {
                return false;
            }
            let alpha = if cols[k][k] > 0.0 { -norm } else { norm };
            let v = &mut self.v[k];
            v[..k].fill(0.0);
            v[k..].copy_from_slice(&cols[k][k..]);
            v[k] -= alpha;
            let vv: f64 = v[k..].iter().map(|x| x * x).sum();
            if vv.is_nan() || vv <= 0.0 {
                return false;
            }
            let beta = 2.0 / vv;
            self.beta[k] = beta;
            self.r[k][k] = alpha;
            for j in k + 1..K {
                let s = beta * (k..dim).map(|i| v[i] * cols[j][i]).sum::<f64>();
                for i in k..dim {
                    cols[j][i] -= s * v[i];
                }
                self.r[k][j] = cols[j][k];
            }
        }
        true
    }

    /// The K × K upper-triangular factor R (row k, column j; zero below the diagonal).
    pub fn r(&self) -> &[[f64; K]; K] {
        &self.r
    }

    /// x ← H_k x (H_k = I − β_k v_k v_kᵀ).
    pub fn reflect(&self, k: usize, x: &mut [f64]) {
        let v = &self.v[k];
        let s = self.beta[k] * (k..self.dim).map(|i| v[i] * x[i]).sum::<f64>();
        for i in k..self.dim {
            x[i] -= s * v[i];
        }
    }

    /// x ← Qᵀ x = H_{K−1} ⋯ H_0 x.
    pub fn apply_transpose(&self, x: &mut [f64]) {
        for k in 0..K {
            self.reflect(k, x);
        }
    }

    /// x ← Q x = H_0 ⋯ H_{K−1} x.
    pub fn apply(&self, x: &mut [f64]) {
        for k in (0..K).rev() {
            self.reflect(k, x);
        }
    }

    /// M ← H_k M H_k for the symmetric dim × dim matrix M (row-major).
    pub fn reflect_both(&mut self, k: usize, m: &mut [f64]) {
        let dim = self.dim;
        let (v, beta) = (&self.v[k], self.beta[k]);
        // w = β M v, q = w − (β/2)(wᵀv) v, M ← M − v qᵀ − q vᵀ.
        for i in 0..dim {
            self.w[i] = beta * (k..dim).map(|j| m[i * dim + j] * v[j]).sum::<f64>();
        }
        let kk = 0.5 * beta * (k..dim).map(|i| self.w[i] * v[i]).sum::<f64>();
        for i in 0..dim {
            self.w[i] -= kk * v[i];
        }
        for i in 0..dim {
            for j in 0..dim {
                m[i * dim + j] -= v[i] * self.w[j] + self.w[i] * v[j];
            }
        }
    }

    /// M ← Qᵀ M Q for the symmetric dim × dim matrix M (row-major).
    pub fn transform_symmetric(&mut self, m: &mut [f64]) {
        for k in 0..K {
            self.reflect_both(k, m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;
    use rand::{Rng, SeedableRng};

    #[test]
    fn qr_reproduces_the_matrix_and_matches_nalgebra_up_to_signs() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(31);
        for dim in [3, 4, 7, 12] {
            let cols: [Vec<f64>; 3] =
                std::array::from_fn(|_| (0..dim).map(|_| rng.random::<f64>() - 0.5).collect());
            let mut qr = Householder::<3>::with_dim(dim);
            assert!(qr.factor(&cols));
            // Q [R; 0] e_j is column j.
            for j in 0..3 {
                let mut x = vec![0.0; dim];
                for k in 0..=j {
                    x[k] = qr.r()[k][j];
                }
                qr.apply(&mut x);
                for i in 0..dim {
                    assert!((x[i] - cols[j][i]).abs() < 1e-14, "dim={dim}");
                }
                // Qᵀ undoes Q.
                qr.apply_transpose(&mut x);
                for k in 0..dim {
                    let want = if k <= j { qr.r()[k][j] } else { 0.0 };
                    assert!((x[k] - want).abs() < 1e-14);
                }
            }
            let a = DMatrix::from_fn(dim, 3, |i, j| cols[j][i]);
            let r = a.qr().r();
            for k in 0..3 {
                for j in k..3 {
                    assert!((qr.r()[k][j].abs() - r[(k, j)].abs()).abs() < 1e-13);
                }
            }
        }
    }

    #[test]
    fn symmetric_transform_matches_explicit_q() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(32);
        let dim = 6;
        let cols: [Vec<f64>; 3] =
            std::array::from_fn(|_| (0..dim).map(|_| rng.random::<f64>() - 0.5).collect());
        let mut qr = Householder::<3>::with_dim(dim);
        assert!(qr.factor(&cols));
        let b = DMatrix::from_fn(dim, dim, |_, _| rng.random::<f64>());
        let h = &b + b.transpose();
        let q = DMatrix::from_fn(dim, dim, |i, j| {
            let mut e = vec![0.0; dim];
            e[j] = 1.0;
            qr.apply(&mut e);
            e[i]
        });
        let want = q.transpose() * &h * &q;
        let mut m: Vec<f64> = (0..dim * dim).map(|k| h[(k / dim, k % dim)]).collect();
        qr.transform_symmetric(&mut m);
        for i in 0..dim {
            for j in 0..dim {
                assert!((m[i * dim + j] - want[(i, j)]).abs() < 1e-13, "({i},{j})");
            }
        }
    }

    #[test]
    fn dependent_or_zero_columns_are_rejected() {
        let mut qr = Householder::<3>::with_dim(4);
        let (e0, e1) = (vec![1.0, 0.0, 0.0, 0.0], vec![0.0, 1.0, 0.0, 0.0]);
        assert!(qr.factor(&[e0.clone(), e1.clone(), vec![1.0, 1.0, 1.0, 0.0]]));
        assert!(!qr.factor(&[e0.clone(), vec![2.0, 0.0, 0.0, 0.0], e1.clone()]));
        assert!(!qr.factor(&[vec![0.0; 4], e0.clone(), e1.clone()]));
        assert!(!qr.factor(&[e0, e1, vec![f64::NAN, 0.0, 1.0, 0.0]]));
    }
}
