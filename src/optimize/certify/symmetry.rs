//! Symmetry reduction of the root box: where a rotation or reflection of the plane about the
//! origin maps the module positions onto themselves and fixes module j, one heading θ_j ranges
//! over a fundamental arc instead of [0, π].
//!
//! ## Why it is exact
//!
//! Let g be a rotation by α or a reflection in the line at angle β (through the origin) with
//! g·p_i = p_σ(i) for a permutation σ. Map headings by θ'_σ(i) = θ_i + α (rotation) or
//! θ'_σ(i) = 2β − θ_i (reflection). Row σ(i) of R·M at θ' is (g h_i, (g p_i) × (g h_i)) with
//! h_i = (cos θ_i, sin θ_i): for a rotation the cross product is unchanged, for a reflection it
//! changes sign, so R·M(θ') = Π·R·M(θ)·T with Π a permutation and T = diag(g, ±1) orthogonal.
//! The singular values, hence f, are the same at θ and θ'. If g fixes module j, it acts on θ_j
//! alone (mod π, the period of f in each heading): the symmetries fixing j induce a finite group
//! of shifts by multiples of s = π/k and, when a reflection is among them, reflections
//! θ ↦ 2β − θ whose fixed points are β + m·s/2. Every θ_j mod π is moved into [β₀, β₀ + s/2]
//! (dihedral case) or [0, s] (cyclic case) by one of them, so the box with θ_j there (the others
//! over [0, π]) holds an image of every heading vector: a lower bound of f on it holds everywhere.
//!
//! ## Floating-point positions
//!
//! The stored positions are symmetric only to rounding: g·p_i = p_σ(i) + e_i with |e_i| ≤ δ
//! (δ measured, plus 16ε·max|p| for the rounding of g·p). Then f at θ equals f of the positions
//! p + e at θ', and Ĝ changes by at most ε_G = Σ_i |e_i|(2√(1 + |p_i|²) + |e_i|) in spectral norm
//! (only the third entry of each unit row moves, by ≤ |e_i|), so λ̂₁ and λ̂₃ move by ≤ ε_G
//! (Weyl). The certificate subtracts the resulting change of f (`allowance`), ~1e-12 here.

use std::f64::consts::PI;

/// Unit round-off of f64.
const EPS: f64 = f64::EPSILON;

/// Positions match a symmetry's image when within this fraction of the formation's radius.
const MATCH_TOLERANCE: f64 = 1e-9;

/// The fundamental arc is widened by this much on each side (radians): the group's angles are
/// rounded, and a wider arc still covers.
const ARC_MARGIN: f64 = 1e-12;

/// One isometry of the plane about the origin, on a 24-step grid of angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Isometry {
    /// Rotation by k·π/12 (k in 0..24; 0 is the identity).
    Rotation(u32),
    /// Reflection in the line at angle m·π/24 (m in 0..24).
    Reflection(u32),
}

impl Isometry {
    /// The image of a point (metres).
    fn apply(self, [x, y]: [f64; 2]) -> [f64; 2] {
        match self {
            Isometry::Rotation(k) => {
                let (s, c) = (k as f64 * PI / 12.0).sin_cos();
                [c * x - s * y, s * x + c * y]
            }
            Isometry::Reflection(m) => {
                let (s, c) = (m as f64 * PI / 12.0).sin_cos();
                [c * x + s * y, s * x - c * y]
            }
        }
    }

    /// self ∘ other (apply `other` first).
    fn compose(self, other: Isometry) -> Isometry {
        use Isometry::{Reflection, Rotation};
        match (self, other) {
            (Rotation(a), Rotation(b)) => Rotation((a + b) % 24),
            (Rotation(a), Reflection(b)) => Reflection((a + b) % 24),
            (Reflection(a), Rotation(b)) => Reflection((a + 24 - b) % 24),
            (Reflection(a), Reflection(b)) => Rotation((a + 24 - b) % 24),
        }
    }
}

/// The reduced root: module `module`'s heading over [lo, hi] (radians), and the bound on the
/// change of Ĝ from the positions' asymmetry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Reduction {
    /// The module whose heading is restricted.
    pub(crate) module: usize,
    /// Lower end of its arc, radians.
    pub(crate) lo: f64,
    /// Upper end of its arc, radians.
    pub(crate) hi: f64,
    /// ε_G: spectral-norm bound of the change of Ĝ (dimensionless).
    pub(crate) mismatch: f64,
}

/// The permutation σ with g·p_i ≈ p_σ(i) and the largest mismatch, if g is a symmetry.
fn matching(g: Isometry, positions: &[[f64; 2]], tol: f64) -> Option<(Vec<usize>, f64)> {
    let mut sigma = Vec::with_capacity(positions.len());
    let mut worst = 0.0f64;
    let mut used = vec![false; positions.len()];
    for &p in positions {
        let q = g.apply(p);
        let hit = positions
            .iter()
            .position(|r| (r[0] - q[0]).hypot(r[1] - q[1]) <= tol)?;
        if used[hit] {
            return None;
        }
        used[hit] = true;
        worst = worst.max((positions[hit][0] - q[0]).hypot(positions[hit][1] - q[1]));
        sigma.push(hit);
    }
    Some((sigma, worst))
}

/// The symmetries among rotations by multiples of 15° and reflections in lines at multiples of
/// 7.5° (every symmetry of square- and triangular-lattice shapes), with their permutations.
fn symmetries(positions: &[[f64; 2]], tol: f64) -> Vec<(Isometry, Vec<usize>, f64)> {
    let rotations = (1..24).map(Isometry::Rotation);
    let reflections = (0..24).map(Isometry::Reflection);
    rotations
        .chain(reflections)
        .filter_map(|g| matching(g, positions, tol).map(|(s, w)| (g, s, w)))
        .collect()
}

/// Whether the set with the identity is a group (closed under composition).
fn closed(set: &[Isometry]) -> bool {
    let has = |g: Isometry| g == Isometry::Rotation(0) || set.contains(&g);
    set.iter().all(|&a| set.iter().all(|&b| has(a.compose(b))))
}

/// The fundamental arc of θ_j under the symmetries fixing module j: (lo, hi) radians. A rotation
/// by k·π/12 shifts θ_j by that angle (mod π: by (k mod 12)·π/12), a reflection in the line at β
/// maps it to 2β − θ_j.
fn arc(fixing: &[Isometry]) -> (f64, f64) {
    let mut step = 12u32;
    let mut mirror = None;
    for g in fixing {
        match *g {
            Isometry::Rotation(k) if k % 12 != 0 => step = step.min(k % 12).min(12 - k % 12),
            Isometry::Rotation(_) => {}
            Isometry::Reflection(m) => mirror = mirror.or(Some(m as f64 * PI / 24.0)),
        }
    }
    let step = step as f64 * PI / 12.0;
    match mirror {
        Some(b) => (b - ARC_MARGIN, b + 0.5 * step + ARC_MARGIN),
        None => (-ARC_MARGIN, step + ARC_MARGIN),
    }
}

/// The best reduction of the root for these positions (metres), if any symmetry fixes a module.
pub(crate) fn reduce(positions: &[[f64; 2]]) -> Option<Reduction> {
    let radius = positions
        .iter()
        .map(|p| p[0].hypot(p[1]))
        .fold(0.0, f64::max);
    if !(radius.is_finite() && radius > 0.0) {
        return None;
    }
    let syms = symmetries(positions, MATCH_TOLERANCE * radius);
    let delta = syms.iter().map(|s| s.2).fold(0.0, f64::max) + 16.0 * EPS * radius;
    let mut best: Option<Reduction> = None;
    for j in 0..positions.len() {
        let fixing: Vec<Isometry> = syms.iter().filter(|s| s.1[j] == j).map(|s| s.0).collect();
        if !closed(&fixing) {
            continue;
        }
        let (lo, hi) = arc(&fixing);
        if hi - lo < PI && best.is_none_or(|b| hi - lo < b.hi - b.lo) {
            best = Some(Reduction {
                module: j,
                lo,
                hi,
                mismatch: 0.0,
            });
        }
    }
    let reach = 2.0 * (1.0 + (radius + delta).powi(2)).sqrt() + delta;
    let mismatch = positions.len() as f64 * delta * reach * (1.0 + 1e-6);
    best.map(|b| Reduction { mismatch, ..b })
}

/// The images of the heading vector `theta` (radians) under every symmetry of the positions
/// (metres) found to [`MATCH_TOLERANCE`], the identity excluded: θ'_σ(i) = θ_i + α for a
/// rotation by α, 2β − θ_i for a reflection in the line at β (module docs). They are (to the
/// positions' rounding) as good as `theta`.
pub(crate) fn images(positions: &[[f64; 2]], theta: &[f64]) -> Vec<Vec<f64>> {
    let radius = positions
        .iter()
        .map(|p| p[0].hypot(p[1]))
        .fold(0.0, f64::max);
    if !(radius.is_finite() && radius > 0.0) || positions.len() != theta.len() {
        return Vec::new();
    }
    symmetries(positions, MATCH_TOLERANCE * radius)
        .into_iter()
        .map(|(g, sigma, _)| {
            let mut image = vec![0.0; theta.len()];
            for (i, &t) in theta.iter().enumerate() {
                image[sigma[i]] = match g {
                    Isometry::Rotation(k) => t + k as f64 * PI / 12.0,
                    Isometry::Reflection(m) => m as f64 * PI / 12.0 - t,
                }
                .rem_euclid(PI);
            }
            image
        })
        .collect()
}

/// How far f can drop between a heading vector and its symmetric image, given the certified
/// bound's cond budget u = bound − c·n/2 (c = W/R², n modules): c·ε_G + 2u·ε_G·(2 + 8u²)/n, or
/// None when ε_G is too large for the argument (parent module docs).
pub(crate) fn allowance(mismatch: f64, c: f64, n: usize, u: f64) -> Option<f64> {
    let n = n as f64;
    if u <= 0.0 {
        return Some(0.0);
    }
    if !(mismatch <= n / (16.0 * u * u) && mismatch <= 0.005 * n) {
        return None;
    }
    let d = c * mismatch + 2.0 * u * mismatch * (2.0 + 8.0 * u * u) / n;
    Some(d * (1.0 + 1e-6) + EPS * (c * n + u))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex_disc() -> Vec<[f64; 2]> {
        let mut p = vec![[0.0, 0.0]];
        for k in 0..6 {
            let (s, c) = (k as f64 * PI / 3.0).sin_cos();
            p.push([0.1 * c, 0.1 * s]);
        }
        p
    }

    #[test]
    fn the_hexagonal_flower_reduces_its_centre_heading_to_a_sixth() {
        let r = reduce(&hex_disc()).expect("D6 fixes the centre");
        assert_eq!(r.module, 0);
        assert!((r.hi - r.lo - PI / 6.0).abs() < 1e-9, "{r:?}");
        assert!(r.mismatch > 0.0 && r.mismatch < 1e-13, "{r:?}");
    }

    #[test]
    fn a_mirror_halves_the_arc_and_an_asymmetric_shape_keeps_the_root() {
        // Three modules on the x axis: the reflection y ↦ −y fixes all of them (θ ↦ −θ).
        let line = [[-0.1, 0.0], [0.0, 0.0], [0.1, 0.0]];
        let r = reduce(&line).unwrap();
        assert!((r.hi - r.lo - PI / 2.0).abs() < 1e-9, "{r:?}");
        let skew = [[0.0, 0.0], [0.1, 0.0], [0.03, 0.07], [-0.05, -0.02]];
        assert_eq!(reduce(&skew), None);
    }

    #[test]
    fn the_objective_is_invariant_under_the_found_symmetries() {
        use crate::objective::Objective;
        let p = hex_disc();
        let obj = Objective::new(&p, 0.028);
        let theta: Vec<f64> = (0..7).map(|i| 0.1 + 0.41 * i as f64).collect();
        let f = obj.value(&theta);
        let images = images(&p, &theta);
        assert_eq!(images.len(), 11, "D6 without the identity");
        for image in &images {
            assert!(image.iter().all(|t| (0.0..PI).contains(t)), "{image:?}");
            assert_ne!(image, &theta);
            let v = obj.value(image);
            assert!((v - f).abs() <= 1e-9 * f, "{v} vs {f}");
        }
        let skew = [[0.0, 0.0], [0.1, 0.0], [0.03, 0.07], [-0.05, -0.02]];
        assert!(super::images(&skew, &[0.0; 4]).is_empty());
    }

    #[test]
    fn the_allowance_is_tiny_for_rounding_and_refused_for_gross_asymmetry() {
        let a = allowance(1e-15, 1275.5, 7, 6.0).unwrap();
        assert!(a > 0.0 && a < 1e-9, "{a}");
        assert_eq!(allowance(1.0, 1275.5, 7, 6.0), None);
        assert_eq!(allowance(1e-3, 1275.5, 7, 0.0), Some(0.0));
    }
}
