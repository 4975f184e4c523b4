//! Singular values of a tall matrix with three columns (M is n × 3) by one-sided Jacobi
//! (Hestenes): plane rotations of pairs of columns until the three columns are orthogonal to
//! working precision; the singular values are then the column norms.
//!
//! Written out rather than taken from faer so that the order of floating-point operations is
//! fixed: faer picks SIMD kernels at run time natively and scalar ones on wasm32, which round
//! differently, while these use only +, −, ×, ÷ and √ (correctly rounded on every target) in one
//! order, so the values are the same bits everywhere. One-sided Jacobi is backward stable and
//! computes even the smallest singular value to high relative accuracy when the columns are
//! well scaled; on M (n ≤ a few hundred) it converges in four to six sweeps.

/// Most sweeps over the three column pairs (convergence takes about six).
const MAX_SWEEPS: usize = 40;

/// A pair of columns counts as orthogonal when |aᵖ·aᵠ| ≤ TOL·‖aᵖ‖‖aᵠ‖.
const TOL: f64 = f64::EPSILON;

/// The three singular values (descending, in the rows' unit) of the matrix whose rows are `rows`
/// (n × 3; with n < 3 the missing ones are 0); NaN if an entry is not finite.
pub fn singular_values(rows: &[[f64; 3]]) -> [f64; 3] {
    if rows.iter().flatten().any(|v| !v.is_finite()) {
        return [f64::NAN; 3];
    }
    let mut a: Vec<[f64; 3]> = rows.to_vec();
    // The rotations' product V (rows of vᵀ here: v[j] is row j of V), so that M·V = A.
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if let Some((c, s)) = orthogonalize(&mut a, p, q) {
                rotate(&mut v, p, q, c, s);
                rotated = true;
            }
        }
        if !rotated {
            break;
        }
    }
    // σ_k = ‖M v_k‖/‖v_k‖ from M itself: one rounding per product instead of the rounding
    // errors every rotation left in the columns of A.
    let mut s = [0, 1, 2].map(|k| {
        let w: Vec<[f64; 3]> = rows
            .iter()
            .map(|r| [r[0] * v[0][k] + r[1] * v[1][k] + r[2] * v[2][k], 0.0, 0.0])
            .collect();
        column_dot(&w, 0, 0).sqrt() / column_dot(&v, k, k).sqrt()
    });
    s.sort_by(|x, y| y.total_cmp(x));
    s
}

/// Columns p and q of `a` ← (c·a_p − s·a_q, s·a_p + c·a_q).
fn rotate(a: &mut [[f64; 3]], p: usize, q: usize, c: f64, s: f64) {
    for r in a.iter_mut() {
        let (x, y) = (r[p], r[q]);
        r[p] = c * x - s * y;
        r[q] = s * x + c * y;
    }
}

/// Σᵢ a[i][p]·a[i][q], in row order.
fn column_dot(a: &[[f64; 3]], p: usize, q: usize) -> f64 {
    a.iter().fold(0.0, |acc, r| acc + r[p] * r[q])
}

/// Rotates columns p and q in their plane so that they become orthogonal (the Jacobi rotation of
/// their 2 × 2 Gram matrix) and returns its (cos, sin); None when they already are.
fn orthogonalize(a: &mut [[f64; 3]], p: usize, q: usize) -> Option<(f64, f64)> {
    let alpha = column_dot(a, p, p);
    let beta = column_dot(a, q, q);
    let gamma = column_dot(a, p, q);
    if gamma == 0.0 || gamma.abs() <= TOL * alpha.sqrt() * beta.sqrt() {
        return None;
    }
    // tan of the rotation angle, the smaller root of t² + 2ζt − 1 = 0.
    let zeta = (beta - alpha) / (2.0 * gamma);
    let t = if zeta >= 0.0 {
        1.0 / (zeta + (1.0 + zeta * zeta).sqrt())
    } else {
        -1.0 / (-zeta + (1.0 + zeta * zeta).sqrt())
    };
    let c = 1.0 / (1.0 + t * t).sqrt();
    let s = c * t;
    rotate(a, p, q, c, s);
    Some((c, s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;
    use rand::{rngs::StdRng, Rng, SeedableRng};

    fn faer_values(rows: &[[f64; 3]]) -> [f64; 3] {
        let m = Mat::from_fn(rows.len(), 3, |i, j| rows[i][j]);
        let s = m.singular_values().unwrap();
        [s[0], s[1], s[2]]
    }

    /// An n × 3 matrix U·diag(sigma)·Vᵀ with random orthonormal U (n × 3) and V (3 × 3).
    fn with_singular_values(rng: &mut StdRng, n: usize, sigma: [f64; 3]) -> Vec<[f64; 3]> {
        let gauss = |rng: &mut StdRng, len: usize| -> Vec<Vec<f64>> {
            (0..3)
                .map(|_| (0..len).map(|_| rng.random_range(-1.0..1.0)).collect())
                .collect()
        };
        let orthonormal = |mut cols: Vec<Vec<f64>>| {
            for k in 0..3 {
                for j in 0..k {
                    let d: f64 = cols[k].iter().zip(&cols[j]).map(|(a, b)| a * b).sum();
                    let cj = cols[j].clone();
                    cols[k].iter_mut().zip(&cj).for_each(|(a, b)| *a -= d * b);
                }
                let norm = cols[k].iter().map(|a| a * a).sum::<f64>().sqrt();
                cols[k].iter_mut().for_each(|a| *a /= norm);
            }
            cols
        };
        let u = orthonormal(gauss(rng, n));
        let v = orthonormal(gauss(rng, 3));
        (0..n)
            .map(|i| [0, 1, 2].map(|j| (0..3).map(|k| u[k][i] * sigma[k] * v[k][j]).sum::<f64>()))
            .collect()
    }

    fn rows_of(rng: &mut StdRng, n: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|_| [0, 1, 2].map(|_| rng.random_range(-40.0..40.0)))
            .collect()
    }

    #[test]
    fn agrees_with_faer_on_well_conditioned_matrices() {
        let mut rng = StdRng::seed_from_u64(7);
        for n in [3, 4, 6, 12, 50, 200] {
            for _ in 0..50 {
                let rows = rows_of(&mut rng, n);
                let (ours, theirs) = (singular_values(&rows), faer_values(&rows));
                for k in 0..3 {
                    let rel = (ours[k] - theirs[k]).abs() / theirs[0];
                    assert!(rel < 1e-14, "n {n} k {k}: {ours:?} vs {theirs:?}");
                    if theirs[2] > 1e-3 * theirs[0] {
                        let rel = (ours[k] - theirs[k]).abs() / theirs[k];
                        assert!(rel < 1e-13, "n {n} k {k}: {ours:?} vs {theirs:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn near_singular_matrices_keep_their_rank_and_small_values() {
        let mut rng = StdRng::seed_from_u64(11);
        for n in [3, 6, 24] {
            for smallest in [1e-4, 1e-8, 1e-12, 1e-14, 1e-17, 0.0] {
                for _ in 0..20 {
                    let sigma = [60.0, rng.random_range(5.0..60.0), 60.0 * smallest];
                    let rows = with_singular_values(&mut rng, n, sigma);
                    let (ours, theirs) = (singular_values(&rows), faer_values(&rows));
                    for k in 0..3 {
                        let abs = (ours[k] - theirs[k]).abs();
                        assert!(
                            abs < 1e-14 * theirs[0],
                            "{smallest}: {ours:?} vs {theirs:?}"
                        );
                    }
                    // Far from the rank tolerance (max(n,3)·ε ≈ 1e-15 of σmax), both decide alike.
                    let rank = |s| crate::objective::numerical_rank(s, n);
                    if smallest == 0.0 || smallest >= 1e-12 || smallest <= 1e-17 {
                        assert_eq!(
                            rank(ours),
                            rank(theirs),
                            "{smallest}: {ours:?} vs {theirs:?}"
                        );
                    }
                    if smallest >= 1e-8 {
                        let rel = (ours[2] - sigma[2]).abs() / sigma[2];
                        assert!(rel < 1e-6, "{smallest}: {ours:?} vs {sigma:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn closed_forms() {
        // Orthogonal columns: the values are the column norms, exactly.
        let rows = [
            [3.0, 0.0, 0.0],
            [0.0, 0.0, 2.0],
            [0.0, 4.0, 0.0],
            [4.0, 0.0, 0.0],
        ];
        assert_eq!(singular_values(&rows), [5.0, 4.0, 2.0]);
        // Rank one: a·bᵀ has the single value ‖a‖‖b‖.
        let (a, b) = ([1.0, 2.0, 2.0, 4.0], [2.0, -1.0, 2.0]);
        let rows: Vec<[f64; 3]> = a.iter().map(|x| b.map(|y| x * y)).collect();
        let s = singular_values(&rows);
        assert!(
            (s[0] - 15.0).abs() < 1e-13 && s[1] < 1e-14 && s[2] < 1e-14,
            "{s:?}"
        );
        // The hexagon cage at tangential headings: σ₁² = σ₂² = n/(2R²), σ₃² = Σ|r|²/R².
        let (radius, wheel) = (0.1, 0.028);
        let rows: Vec<[f64; 3]> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::FRAC_PI_3;
                let r = [radius * a.cos(), radius * a.sin()];
                crate::kinematics::row(r, a + std::f64::consts::FRAC_PI_2, wheel)
            })
            .collect();
        let s = singular_values(&rows);
        let (floor, third) = ((3.0f64).sqrt() / wheel, (6.0f64).sqrt() * radius / wheel);
        assert!((s[0] - floor).abs() < 1e-13 * floor, "{s:?}");
        assert!((s[1] - floor).abs() < 1e-13 * floor, "{s:?}");
        assert!((s[2] - third).abs() < 1e-13 * floor, "{s:?}");
        // Fewer than three rows: zeros; non-finite entries: NaN.
        assert_eq!(singular_values(&[[0.0, 3.0, 4.0]]), [5.0, 0.0, 0.0]);
        assert!(singular_values(&[[f64::NAN, 0.0, 0.0]; 3])[0].is_nan());
        assert_eq!(singular_values(&[[0.0; 3]; 4]), [0.0; 3]);
    }

    #[test]
    fn values_do_not_depend_on_the_row_scale_beyond_rounding() {
        let mut rng = StdRng::seed_from_u64(3);
        let rows = rows_of(&mut rng, 8);
        let s = singular_values(&rows);
        let scaled: Vec<[f64; 3]> = rows.iter().map(|r| r.map(|v| v * 1024.0)).collect();
        assert_eq!(singular_values(&scaled), s.map(|v| v * 1024.0));
    }
}
