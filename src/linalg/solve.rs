//! Small linear solves: Gaussian elimination for general systems of at most N unknowns, and
//! Cholesky factorizations of symmetric matrices stored row-major in flat slices.

/// Solves the leading m × m block of A x = b (m ≤ N) by Gaussian elimination with partial
/// pivoting; None when a pivot is below 1e-14 of the largest diagonal entry (numerically singular).
pub fn gauss_solve<const N: usize>(
    mut a: [[f64; N]; N],
    mut b: [f64; N],
    m: usize,
) -> Option<[f64; N]> {
    let scale = (0..m)
        .fold(0.0f64, |acc, i| acc.max(a[i][i].abs()))
        .max(1e-300);
    for col in 0..m {
        let piv = (col..m).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() <= 1e-14 * scale {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..m {
            let f = a[row][col] / a[col][col];
            for k in col..m {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; N];
    for i in (0..m).rev() {
        let mut v = b[i];
        for k in i + 1..m {
            v -= a[i][k] * x[k];
        }
        x[i] = v / a[i][i];
    }
    Some(x)
}

/// What [`cholesky`] does with a pivot d_j that is not positive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pivot {
    /// Stop: the matrix is not (numerically) positive definite.
    Fail,
    /// Replace every pivot by max(d_j, floor) (NaN becomes the floor), so the factorization
    /// always completes: a regularized factor of a semidefinite matrix.
    Floor(f64),
}

/// Cholesky factor L (lower triangle, row-major n × n, into `l`) of A + shift·I for the symmetric
/// n × n matrix `a` (row-major; only its lower triangle is read); false when a pivot fails.
///
/// Column by column: d_j = a_jj + shift − Σ_{k<j} l_jk², l_jj = √d_j, and
/// l_ij = (a_ij − Σ_{k<j} l_ik l_jk) / l_jj below the diagonal, each sum subtracted term by term.
/// Entries of `l` above the diagonal are not written.
#[inline]
pub fn cholesky(a: &[f64], n: usize, shift: f64, pivot: Pivot, l: &mut [f64]) -> bool {
    factor(a, n, shift, pivot, l).is_ok()
}

/// [`cholesky`] with [`Pivot::Fail`] that names the failing column: Err(j) when d_j is not
/// positive (or NaN); columns before j of `l` and row j's entries left of the diagonal are then
/// complete, which [`failed_pivot_rayleigh`] reads.
#[inline]
pub fn cholesky_or_column(a: &[f64], n: usize, shift: f64, l: &mut [f64]) -> Result<(), usize> {
    factor(a, n, shift, Pivot::Fail, l)
}

#[inline(always)]
fn factor(a: &[f64], n: usize, shift: f64, pivot: Pivot, l: &mut [f64]) -> Result<(), usize> {
    for j in 0..n {
        let mut dj = a[j * n + j] + shift;
        for k in 0..j {
            dj -= l[j * n + k] * l[j * n + k];
        }
        let dj = match pivot {
            Pivot::Fail if dj.is_nan() || dj <= 0.0 => return Err(j),
            Pivot::Fail => dj,
            Pivot::Floor(floor) => dj.max(floor),
        };
        let dj = dj.sqrt();
        l[j * n + j] = dj;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s / dj;
        }
    }
    Ok(())
}

/// After [`cholesky_or_column`] of A + shift·I failed at column j: the Rayleigh quotient
/// vᵀ(A + shift·I)v / vᵀv of the failed pivot's direction v = (−L₁₁⁻ᵀ l_j, 1, 0, …), an upper
/// bound on the least eigenvalue of A + shift·I (in exact arithmetic vᵀ(A + shift·I)v is the
/// failed pivot d_j ≤ 0). `v` is scratch of length n; only A's lower triangle is read.
pub fn failed_pivot_rayleigh(
    a: &[f64],
    n: usize,
    shift: f64,
    l: &[f64],
    j: usize,
    v: &mut [f64],
) -> f64 {
    // L₁₁ᵀ u = −l_j by back substitution (l_j: row j of L left of the diagonal).
    for k in (0..j).rev() {
        let mut s = -l[j * n + k];
        for i in k + 1..j {
            s -= l[i * n + k] * v[i];
        }
        v[k] = s / l[k * n + k];
    }
    v[j] = 1.0;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..=j {
        num += (a[i * n + i] + shift) * v[i] * v[i];
        for k in 0..i {
            num += 2.0 * a[i * n + k] * v[i] * v[k];
        }
        den += v[i] * v[i];
    }
    num / den
}

/// x ← (L Lᵀ)⁻¹ x for the n × n factor from [`cholesky`]: forward then back substitution, each
/// row's inner products summed first and then subtracted.
pub fn cholesky_solve(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let s: f64 = (0..i).map(|k| l[i * n + k] * x[k]).sum();
        x[i] = (x[i] - s) / l[i * n + i];
    }
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| l[k * n + i] * x[k]).sum();
        x[i] = (x[i] - s) / l[i * n + i];
    }
}

/// Solves the leading m × m block of S x = b for a symmetric positive semidefinite S (m ≤ N ≤ 8):
/// Cholesky of S + ρI with the ridge ρ = 1e-14·tr S, pivots floored at ρ, so it never fails.
///
/// The substitutions subtract term by term in place (unlike [`cholesky_solve`]); both orders are
/// kept as they are because the optimizer's results depend on them bit for bit.
#[inline]
pub fn spd_solve_ridged<const N: usize>(s: &[[f64; N]; N], mut b: [f64; N], m: usize) -> [f64; N] {
    let trace: f64 = (0..m).map(|k| s[k][k]).sum();
    let ridge = 1e-14 * trace.max(1e-300);
    // Stack buffers (this runs once per SQP iteration): room for 8 × 8.
    assert!(
        m <= N && m <= 8,
        "spd_solve_ridged handles at most 8 unknowns"
    );
    let (mut a, mut l) = ([0.0; 64], [0.0; 64]);
    for i in 0..m {
        a[i * m..(i + 1) * m].copy_from_slice(&s[i][..m]);
    }
    cholesky(&a, m, ridge, Pivot::Floor(ridge), &mut l);
    for i in 0..m {
        for k in 0..i {
            b[i] -= l[i * m + k] * b[k];
        }
        b[i] /= l[i * m + i];
    }
    for i in (0..m).rev() {
        for k in i + 1..m {
            b[i] -= l[k * m + i] * b[k];
        }
        b[i] /= l[i * m + i];
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};
    use rand::{Rng, SeedableRng};

    fn random_matrix(rng: &mut rand::rngs::StdRng, n: usize) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |_, _| rng.random::<f64>() * 2.0 - 1.0)
    }

    #[test]
    fn a_failed_pivots_rayleigh_quotient_bounds_the_least_eigenvalue_and_is_the_pivot() {
        // Indefinite symmetric matrices: the factorization fails at some column j; the Rayleigh
        // quotient of that pivot's direction is ≥ λmin (any vector's is) and equals d_j / vᵀv.
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let mut failed = 0;
        for k in 0..400 {
            let n = 2 + k % 9;
            let b = random_matrix(&mut rng, n);
            let a = &b + b.transpose() - DMatrix::identity(n, n) * (0.5 * (k % 4) as f64);
            let shift = 0.1 * (k % 3) as f64;
            let flat: Vec<f64> = (0..n * n).map(|i| a[(i / n, i % n)]).collect();
            let mut l = vec![0.0; n * n];
            let ok = cholesky(&flat, n, shift, Pivot::Fail, &mut l);
            let mut l2 = vec![0.0; n * n];
            let r = cholesky_or_column(&flat, n, shift, &mut l2);
            assert_eq!(ok, r.is_ok(), "same verdict as cholesky");
            let lmin = a.clone().symmetric_eigen().eigenvalues.min() + shift;
            if let Err(j) = r {
                failed += 1;
                let mut v = vec![0.0; n];
                let q = failed_pivot_rayleigh(&flat, n, shift, &l2, j, &mut v);
                assert!(q >= lmin - 1e-12, "bound: {q} < {lmin}");
                assert!(q <= 1e-12, "a failed pivot's quotient is not positive: {q}");
                // Independently: vᵀ(A + shift·I)v with v as returned, by nalgebra.
                let vv = DVector::from_fn(n, |i, _| if i <= j { v[i] } else { 0.0 });
                let full = (&a + DMatrix::identity(n, n) * shift) * &vv;
                let want = vv.dot(&full) / vv.dot(&vv);
                assert!(
                    (q - want).abs() <= 1e-9 * (1.0 + want.abs()),
                    "{q} vs {want}"
                );
            } else {
                assert!(
                    lmin > -1e-12,
                    "a factor exists only for a positive definite matrix"
                );
            }
        }
        assert!(failed > 100, "the sample exercises failures: {failed}");
    }

    #[test]
    fn gauss_solve_matches_nalgebra_lu() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(21);
        for k in 0..300 {
            let m = 1 + k % 5;
            let a = random_matrix(&mut rng, m);
            let b = DVector::from_fn(m, |_, _| rng.random::<f64>() - 0.5);
            let want = a.clone().lu().solve(&b).unwrap();
            let mut arr = [[0.0; 5]; 5];
            let mut rhs = [7.0; 5]; // entries past m are ignored
            for i in 0..m {
                for j in 0..m {
                    arr[i][j] = a[(i, j)];
                }
                rhs[i] = b[i];
            }
            let x = gauss_solve(arr, rhs, m).unwrap();
            let cond = a.clone().svd(false, false).singular_values;
            let tol = 1e-12 * cond.max() / cond.min();
            for i in 0..m {
                assert!(
                    (x[i] - want[i]).abs() < tol * (1.0 + want[i].abs()),
                    "m={m}"
                );
            }
        }
        assert!(gauss_solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0], 2).is_none());
    }

    #[test]
    fn cholesky_matches_nalgebra_and_rejects_indefinite_matrices() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(22);
        for n in 1..8 {
            let b = random_matrix(&mut rng, n);
            let spd = &b * b.transpose() + DMatrix::identity(n, n) * 0.1;
            let a: Vec<f64> = (0..n * n).map(|k| spd[(k / n, k % n)]).collect();
            let mut l = vec![0.0; n * n];
            assert!(cholesky(&a, n, 0.0, Pivot::Fail, &mut l));
            let want = spd.clone().cholesky().unwrap().l();
            for i in 0..n {
                for j in 0..=i {
                    assert!(
                        (l[i * n + j] - want[(i, j)]).abs() < 1e-12,
                        "n={n} ({i},{j})"
                    );
                }
            }
            let rhs = DVector::from_fn(n, |_, _| rng.random::<f64>());
            let mut x: Vec<f64> = rhs.iter().copied().collect();
            cholesky_solve(&l, n, &mut x);
            let x0 = spd.clone().cholesky().unwrap().solve(&rhs);
            for i in 0..n {
                assert!((x[i] - x0[i]).abs() < 1e-9 * (1.0 + x0[i].abs()));
            }
            // Shifted far enough down, the matrix is indefinite; shifted back up, definite again.
            let top = spd.symmetric_eigenvalues().max();
            assert!(!cholesky(&a, n, -2.0 * top, Pivot::Fail, &mut l));
            assert!(cholesky(&a, n, 1.0, Pivot::Fail, &mut l));
        }
    }

    #[test]
    fn ridged_spd_solve_matches_nalgebra_and_survives_singular_matrices() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(23);
        for m in 1..=5 {
            let b = random_matrix(&mut rng, m);
            let spd = &b * b.transpose() + DMatrix::identity(m, m);
            let mut s = [[0.0; 5]; 5];
            let mut rhs = [0.0; 5];
            for i in 0..m {
                for j in 0..m {
                    s[i][j] = spd[(i, j)];
                }
                rhs[i] = rng.random::<f64>();
            }
            let x = spd_solve_ridged(&s, rhs, m);
            let want = spd.lu().solve(&DVector::from_row_slice(&rhs[..m])).unwrap();
            for i in 0..m {
                assert!(
                    (x[i] - want[i]).abs() < 1e-10 * (1.0 + want[i].abs()),
                    "m={m}"
                );
            }
        }
        // Rank 1: still a finite answer.
        let x = spd_solve_ridged(&[[1.0, 1.0], [1.0, 1.0]], [1.0, 1.0], 2);
        assert!(x.iter().all(|v| v.is_finite()));
    }
}
