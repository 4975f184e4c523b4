//! The heading objective f(θ) = cond(M) + W·σ_max(M)², its rank rule and lower bound
//! (docs/design.md#the-objective).
//!
//! W is the σ-weight (m², default 1: the paper's f). cond is dimensionless while σ_max² is in 1/m²,
//! so the paper's f depends on the length unit; W makes the mix explicit. Every value, bound and
//! polish of the crate follows the W of its [`Objective`].
//!
//! Two evaluations agree to 1e-10 relative wherever the fast one is used:
//! - **fast path**: the 3×3 Gram matrix G = MᵀM = (1/R²) Σ m̂_i m̂_iᵀ accumulated in one pass, its
//!   eigenvalues λ₁ ≥ λ₂ ≥ λ₃ in closed form, σ_k = √λ_k. Squaring M loses accuracy in σ_min as
//!   ε·cond², so the fast path is used only when cond < [`FAST_PATH_MAX_COND`];
//! - **SVD**: the singular values of the n × 3 matrix M by one-sided Jacobi ([`svd3`], the same
//!   bits on every target), used near rank loss and for reports.
//!
//! Rank rule: rank M < 3 when σ_min ≤ max(n, 3)·ε·σ_max (the LAPACK/numpy rule; [`numerical_rank`]);
//! f = ∞ then. The fast path never decides rank: below cond 100 M is full rank by a wide margin.

use faer::Mat;

use crate::kinematics;
use crate::linalg::{svd3, Sym3};

#[path = "objective_kernel.rs"]
mod kernel;

pub(crate) use kernel::{sin_cos_many, SIN_COS_RANGE};

/// Above this condition number the fast Gram path hands over to the SVD (relative error ≲ 1e-11).
pub const FAST_PATH_MAX_COND: f64 = 100.0;

/// The paper's σ-weight W = 1 m² (f = cond + σ_max² in SI units).
pub const DEFAULT_SIGMA_WEIGHT: f64 = 1.0;

/// Invalid objective settings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObjectiveError {
    /// The σ-weight must be finite and positive.
    #[error("sigma weight must be a finite number > 0 (m²), got {0}")]
    SigmaWeight(f64),
}

/// Finite stand-in for f = ∞ handed to solvers (argmin's Nelder-Mead cannot handle ∞ or NaN).
pub const RANK_PENALTY: f64 = 1.0e12;

/// How an [`Evaluation`] was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Closed-form eigenvalues of the 3×3 Gram matrix.
    Gram,
    /// Singular value decomposition of M ([`svd3`]).
    Svd,
}

/// f(θ) and its parts at one heading vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// f = cond + W·σ_max² (σ_max² in 1/m², W in m², cond dimensionless); ∞ when rank M < 3.
    pub objective: f64,
    /// cond(M) = σ_max/σ_min; ∞ when rank M < 3.
    pub cond: f64,
    /// Largest singular value of M, 1/m.
    pub sigma_max: f64,
    /// Smallest singular value of M, 1/m.
    pub sigma_min: f64,
    /// Numerical rank of M (0..=3) by the rank rule.
    pub rank: usize,
    /// Which computation produced the values.
    pub method: Method,
}

impl Evaluation {
    fn from_sigmas(
        sigma_max: f64,
        sigma_min: f64,
        rank: usize,
        method: Method,
        sigma_weight: f64,
    ) -> Evaluation {
        let cond = if rank < 3 {
            f64::INFINITY
        } else {
            sigma_max / sigma_min
        };
        let objective = if rank < 3 {
            f64::INFINITY
        } else {
            // W·(σ²) rounds exactly like σ² when W = 1.
            cond + sigma_weight * (sigma_max * sigma_max)
        };
        Evaluation {
            objective,
            cond,
            sigma_max,
            sigma_min,
            rank,
            method,
        }
    }
}

/// The heading objective for one formation: module positions (metres, structure frame) and R.
#[derive(Debug, Clone)]
pub struct Objective {
    x: Vec<f64>,
    y: Vec<f64>,
    wheel_radius: f64,
    inv_wheel_radius: f64,
    sigma_weight: f64,
    lower_bound: f64,
    /// Whether the fast path runs on AVX2 (the CPU has it; the same bits as without).
    avx2: bool,
}

impl Objective {
    /// Prepares the objective for modules at `positions` (metres, structure frame), wheel radius R (m).
    pub fn new(positions: &[[f64; 2]], wheel_radius: f64) -> Objective {
        let x: Vec<f64> = positions.iter().map(|p| p[0]).collect();
        let y: Vec<f64> = positions.iter().map(|p| p[1]).collect();
        let lower_bound = lower_bound(positions, wheel_radius);
        Objective {
            x,
            y,
            wheel_radius,
            inv_wheel_radius: 1.0 / wheel_radius,
            sigma_weight: DEFAULT_SIGMA_WEIGHT,
            lower_bound,
            avx2: kernel::avx2_available(),
        }
    }

    /// The same objective with σ-weight W (m², finite and > 0): f = cond + W·σ_max².
    pub fn with_sigma_weight(mut self, sigma_weight: f64) -> Result<Objective, ObjectiveError> {
        if !(sigma_weight.is_finite() && sigma_weight > 0.0) {
            return Err(ObjectiveError::SigmaWeight(sigma_weight));
        }
        self.sigma_weight = sigma_weight;
        self.lower_bound = weighted_lower_bound(&self.positions(), self.wheel_radius, sigma_weight);
        Ok(self)
    }

    /// The σ-weight W (m²) of f = cond + W·σ_max² (1 for the paper's f).
    pub fn sigma_weight(&self) -> f64 {
        self.sigma_weight
    }

    /// The same objective (wheel radius R in m, σ-weight W in m²) over the modules taken in
    /// `order`: module k of the result is module `order[k]` of `self`.
    pub fn reordered(&self, order: &[usize]) -> Objective {
        let positions = self.positions();
        let picked: Vec<[f64; 2]> = order.iter().map(|&i| positions[i]).collect();
        let mut o = Objective::new(&picked, self.wheel_radius);
        if self.sigma_weight != o.sigma_weight {
            o.sigma_weight = self.sigma_weight;
            o.lower_bound = weighted_lower_bound(&picked, self.wheel_radius, self.sigma_weight);
        }
        o
    }

    /// Number of modules n.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Always false (formations have n ≥ 3).
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Wheel radius R, metres.
    pub fn wheel_radius(&self) -> f64 {
        self.wheel_radius
    }

    /// Module positions (metres, structure frame).
    pub fn positions(&self) -> Vec<[f64; 2]> {
        self.x.iter().zip(&self.y).map(|(&x, &y)| [x, y]).collect()
    }

    /// The certified lower bound LB = max(1, √(n / (2 Σ|r_i|²))) + W·n / (2R²) (docs/design.md#the-lower-bound).
    pub fn lower_bound(&self) -> f64 {
        self.lower_bound
    }

    /// R² G = Σ m̂_i m̂_iᵀ as [g00, g01, g02, g11, g12, g22] (m̂_i = R·m_i, units 1, 1, m).
    #[inline]
    pub fn scaled_gram(&self, theta: &[f64]) -> Sym3 {
        debug_assert_eq!(theta.len(), self.x.len());
        kernel::scaled_gram(self.avx2, &self.x, &self.y, theta)
    }

    /// f(θ) and its parts: the fast Gram path, or the SVD when cond ≥ [`FAST_PATH_MAX_COND`].
    #[inline]
    pub fn evaluate(&self, theta: &[f64]) -> Evaluation {
        debug_assert_eq!(theta.len(), self.x.len());
        let [e1, _, e3] = kernel::gram_eigenvalues(self.avx2, &self.x, &self.y, theta);
        self.evaluation_from_extremes(e1, e3, theta)
    }

    /// The evaluation at `theta` from λ₁ and λ₃ of its scaled Gram matrix: the fast path's
    /// values, or the SVD's when cond ≥ [`FAST_PATH_MAX_COND`] (or λ₃ is not finite).
    #[inline(always)]
    fn evaluation_from_extremes(&self, e1: f64, e3: f64, theta: &[f64]) -> Evaluation {
        if e3 * (FAST_PATH_MAX_COND * FAST_PATH_MAX_COND) > e1 && e3.is_finite() {
            let inv_r = self.inv_wheel_radius;
            Evaluation::from_sigmas(
                e1.sqrt() * inv_r,
                e3.sqrt() * inv_r,
                3,
                Method::Gram,
                self.sigma_weight,
            )
        } else {
            self.evaluate_svd(theta)
        }
    }

    /// [`Objective::evaluate`] of every heading vector of `thetas` (rad), handed to `put` with its
    /// index in index order: the same bits, four vectors at a time in AVX2 lanes where it can.
    pub fn evaluate_each<T: AsRef<[f64]>>(
        &self,
        thetas: &[T],
        mut put: impl FnMut(usize, Evaluation),
    ) {
        let fits = |t: &[f64]| t.len() == self.x.len() && kernel::in_range(t);
        for (c, chunk) in thetas.chunks(4).enumerate() {
            let at = 4 * c;
            let mut lanes = [false; 4];
            for (ok, t) in lanes.iter_mut().zip(chunk) {
                *ok = self.avx2 && fits(t.as_ref());
            }
            let extremes = match lanes.iter().position(|&ok| ok) {
                Some(first) if lanes.iter().filter(|&&ok| ok).count() > 1 => {
                    // Lanes of vectors the batch cannot take, and past the chunk, repeat a vector
                    // it can (their results are dropped).
                    let pick = |k: usize| {
                        let k = if lanes[k] { k } else { first };
                        chunk[k].as_ref()
                    };
                    kernel::extreme_eigenvalues_x4(
                        self.avx2,
                        &self.x,
                        &self.y,
                        [pick(0), pick(1), pick(2), pick(3)],
                    )
                }
                _ => None,
            };
            for (k, theta) in chunk.iter().enumerate() {
                let theta = theta.as_ref();
                let e = match extremes {
                    Some(e) if lanes[k] => self.evaluation_from_extremes(e[k][0], e[k][1], theta),
                    _ => self.evaluate(theta),
                };
                put(at + k, e);
            }
        }
    }

    /// f of every heading vector of `thetas` (rad) into `out` (as long): [`Objective::value`]'s
    /// bits, four vectors at a time where the CPU has AVX2.
    pub fn values<T: AsRef<[f64]>>(&self, thetas: &[T], out: &mut [f64]) {
        assert_eq!(thetas.len(), out.len(), "one value per heading vector");
        self.evaluate_each(thetas, |k, e| out[k] = e.objective);
    }

    /// [`Objective::penalized`] of every heading vector of `thetas` (rad) into `out` (as long),
    /// with its bits: four vectors at a time where the CPU has AVX2.
    pub fn penalized_values<T: AsRef<[f64]>>(&self, thetas: &[T], out: &mut [f64]) {
        assert_eq!(thetas.len(), out.len(), "one value per heading vector");
        self.evaluate_each(thetas, |k, e| out[k] = penalty(e.objective));
    }

    /// f(θ) and its parts from the SVD of M (the reference computation).
    pub fn evaluate_svd(&self, theta: &[f64]) -> Evaluation {
        let s = self.singular_values(theta);
        let rank = numerical_rank(s, self.x.len());
        Evaluation::from_sigmas(s[0], s[2], rank, Method::Svd, self.sigma_weight)
    }

    /// The three singular values of M (1/m), descending, by the one-sided Jacobi SVD of
    /// [`svd3`] (the same bits on every target); NaN if M has fewer than three rows or a
    /// non-finite entry.
    pub fn singular_values(&self, theta: &[f64]) -> [f64; 3] {
        assert_eq!(theta.len(), self.x.len(), "one heading per module");
        if theta.len() < 3 {
            return [f64::NAN; 3];
        }
        let rows: Vec<[f64; 3]> = self
            .positions()
            .iter()
            .zip(theta)
            .map(|(&r, &t)| kinematics::row(r, t, self.wheel_radius))
            .collect();
        svd3::singular_values(&rows)
    }

    /// f(θ) with ∞ for rank-deficient M (fast path where valid).
    #[inline]
    pub fn value(&self, theta: &[f64]) -> f64 {
        self.evaluate(theta).objective
    }

    /// f(θ) for solvers: [`RANK_PENALTY`] instead of ∞ or NaN.
    #[inline]
    pub fn penalized(&self, theta: &[f64]) -> f64 {
        penalty(self.value(theta))
    }

    /// ∇f(θ) (per radian) from the SVD of M, where the singular values are distinct; None otherwise.
    ///
    /// ∂σ_k/∂θ_i = u_k[i]·(∂m_i/∂θ_i · v_k) and f = σ₁/σ₃ + W·σ₁², so
    /// ∂f = ∂σ₁ (1/σ₃ + 2W·σ₁) − ∂σ₃ σ₁/σ₃².
    pub fn gradient(&self, theta: &[f64]) -> Option<Vec<f64>> {
        let pos = self.positions();
        let m: Mat<f64> = kinematics::matrix(&pos, theta, self.wheel_radius);
        let svd = m.thin_svd().ok()?;
        let (u, v, s) = (svd.U(), svd.V(), svd.S().column_vector());
        let (s1, s2, s3) = (s[0], s[1], s[2]);
        let sep = 1e-12 * s1;
        if s1 - s2 <= sep || s3 <= sep {
            return None;
        }
        let grad = (0..theta.len())
            .map(|i| {
                let dm = kinematics::row_derivative(pos[i], theta[i], self.wheel_radius);
                let ds = |k: usize| {
                    u[(i, k)] * (dm[0] * v[(0, k)] + dm[1] * v[(1, k)] + dm[2] * v[(2, k)])
                };
                let (d1, d3) = (ds(0), ds(2));
                d1 * (1.0 / s3 + 2.0 * self.sigma_weight * s1) - d3 * s1 / (s3 * s3)
            })
            .collect();
        Some(grad)
    }
}

/// f for solvers: [`RANK_PENALTY`] instead of ∞ or NaN, f capped at it.
#[inline]
fn penalty(f: f64) -> f64 {
    if f.is_finite() {
        f.min(RANK_PENALTY)
    } else {
        RANK_PENALTY
    }
}

/// (sin x, cos x) for |x| < 1e5 to within a few ulp, without branches (so loops of it vectorize).
///
/// x = kπ/2 + r with |r| ≤ π/4 (k rounded by the 1.5·2⁵² trick, π/2 split in two parts with the
/// first exact in 33 bits), Taylor polynomials of degree 15 and 16 in r (truncation < 1e-16), and
/// the quadrant k mod 4 read from the bits of the rounding.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    kernel::sin_cos(x)
}

/// The rank tolerance max(n, 3)·ε·σ_max (1/m) for an n × 3 matrix M with largest singular value
/// `sigma_max` (1/m): singular values at or below it count as zero.
#[inline]
pub fn rank_tolerance(rows: usize, sigma_max: f64) -> f64 {
    (rows.max(3) as f64) * f64::EPSILON * sigma_max
}

/// Numerical rank of an n × 3 matrix M (`rows` = n) from its singular values (1/m, descending):
/// how many exceed [`rank_tolerance`] (0 when they are NaN).
#[inline]
pub fn numerical_rank(singular_values: [f64; 3], rows: usize) -> usize {
    let tol = rank_tolerance(rows, singular_values[0]);
    singular_values.iter().filter(|&&v| v > tol).count()
}

/// LB = max(1, √(n / (2 Σ|r_i|²))) + n / (2R²) for positions in metres (structure frame), R in metres.
pub fn lower_bound(positions: &[[f64; 2]], wheel_radius: f64) -> f64 {
    weighted_lower_bound(positions, wheel_radius, DEFAULT_SIGMA_WEIGHT)
}

/// LB = max(1, √(n / (2 Σ|r_i|²))) + W·n / (2R²) (positions and R in metres, W in m²): σ_max² ≥ n/(2R²)
/// and cond ≥ √(n / (2Σ|r_i|²)) hold for every heading vector, whatever W ≥ 0.
pub fn weighted_lower_bound(positions: &[[f64; 2]], wheel_radius: f64, sigma_weight: f64) -> f64 {
    // W·floor rounds exactly like the floor when W = 1.
    cond_floor(positions) + sigma_weight * energy_floor(positions.len(), wheel_radius)
}

/// The cond floor max(1, √(n / (2 Σ|r_i|²))) for positions in metres (structure frame): no
/// headings give a smaller cond(M); ∞ when every module sits at the origin.
pub fn cond_floor(positions: &[[f64; 2]]) -> f64 {
    let n = positions.len() as f64;
    let s: f64 = positions.iter().map(|p| p[0] * p[0] + p[1] * p[1]).sum();
    if s > 0.0 {
        (n / (2.0 * s)).sqrt().max(1.0)
    } else {
        f64::INFINITY
    }
}

/// The energy floor n / (2R²), 1/m²: the least σ_max² any headings of `n` wheels of radius
/// `wheel_radius` (m) can have (tr MᵀM over the translations is n/R², split over two axes).
pub fn energy_floor(n: usize, wheel_radius: f64) -> f64 {
    n as f64 / (2.0 * wheel_radius * wheel_radius)
}

#[cfg(test)]
#[path = "objective_rank_tests.rs"]
mod rank_tests;

#[cfg(test)]
#[path = "objective_core_tests.rs"]
mod core_tests;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::families;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn tangential(pos: &[[f64; 2]]) -> Vec<f64> {
        pos.iter().map(|p| p[1].atan2(p[0]) + FRAC_PI_2).collect()
    }

    #[test]
    fn hexagon_ring_with_tangential_headings_meets_the_lower_bound() {
        let f = families::ring(6).unwrap();
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let e = obj.evaluate_svd(&tangential(&f.positions()));
        // n = 6, |r| = d = 0.1: LB = √(6/0.12) + 6/(2·0.028²).
        let lb = 50f64.sqrt() + 3.0 / (0.028 * 0.028);
        assert!((obj.lower_bound() - lb).abs() < 1e-9);
        assert!((e.objective - lb).abs() < 1e-9, "{} vs {}", e.objective, lb);
    }

    #[test]
    fn fast_path_agrees_with_the_svd() {
        let f = families::grid(2, 3).unwrap();
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let mut th = vec![0.0; 6];
        for k in 0..2000 {
            for (i, t) in th.iter_mut().enumerate() {
                *t = ((k * 7 + i * 13) as f64 * 0.618_033_988_7).fract() * PI;
            }
            let a = obj.evaluate(&th);
            let b = obj.evaluate_svd(&th);
            if a.method == Method::Gram {
                assert!((a.sigma_max / b.sigma_max - 1.0).abs() < 1e-10);
                assert!(
                    (a.sigma_min / b.sigma_min - 1.0).abs() < 1e-10,
                    "{a:?} {b:?}"
                );
            }
        }
    }

    #[test]
    fn polynomial_sin_cos_matches_the_standard_library() {
        let mut worst = 0.0f64;
        for k in -250_000..250_000 {
            let x = k as f64 * 0.3999 + 1e-9 * (k % 7) as f64;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst {worst:e}");
        // Quadrant boundaries and the block path (including the large-angle fallback).
        let theta = [
            0.0,
            std::f64::consts::FRAC_PI_4,
            -std::f64::consts::FRAC_PI_4,
            2.356,
            -2.356,
            3.9,
            1e6,
        ];
        let (mut s, mut c) = ([0.0; 7], [0.0; 7]);
        kernel::sin_cos_block(&theta, &mut s, &mut c, |t| t.sin_cos());
        for i in 0..7 {
            let (s0, c0) = theta[i].sin_cos();
            assert!(
                (s[i] - s0).abs() < 4.0 * f64::EPSILON && (c[i] - c0).abs() < 4.0 * f64::EPSILON,
                "{i}"
            );
        }
    }

    #[test]
    fn rank_deficient_is_infinite_and_penalized_finitely() {
        // All wheels parallel: M has rank ≤ 2.
        let f = families::line(4).unwrap();
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let th = vec![0.0; 4];
        let e = obj.evaluate(&th);
        assert!(e.rank < 3 && e.objective.is_infinite());
        assert_eq!(obj.penalized(&th), RANK_PENALTY);
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let f = families::hexdisc(1).unwrap();
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let th: Vec<f64> = (0..7).map(|i| 0.3 + 0.41 * i as f64).collect();
        let g = obj.gradient(&th).unwrap();
        for i in 0..7 {
            let h = 1e-6;
            let mut a = th.clone();
            a[i] += h;
            let mut b = th.clone();
            b[i] -= h;
            let fd = (obj.evaluate_svd(&a).objective - obj.evaluate_svd(&b).objective) / (2.0 * h);
            assert!(
                (fd - g[i]).abs() < 1e-4 * (1.0 + fd.abs()),
                "i={i}: fd {fd} vs {}",
                g[i]
            );
        }
    }
}
