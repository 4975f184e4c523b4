//! Structure kinematics: the matrix M, its Gram matrix MᵀM, wheel speeds from a twist,
//! tangential headings, and the world ↔ structure frame changes
//! (docs/design.md#structure-kinematics).
//!
//! For module i at r_i (metres, structure frame) with wheel heading θ_i (radians), row i of M is
//!
//! ```text
//! m_i = (1/R) · [cos θ_i,  sin θ_i,  r_ix sin θ_i − r_iy cos θ_i]
//! ```
//!
//! and the wheel speeds (rad/s) for a structure twist V = (v_x, v_y, ψ̇) in the structure frame
//! (m/s, m/s, rad/s) are Ω = M V. The unit row m̂_i = R·m_i (units 1, 1, m) is what the heading
//! objective works with; [`gram`] and [`gram_of_rows`] are the one way the crate sums m_i m_iᵀ.
//!
//! Frames: a structure at world pose (x, y, ψ) maps a structure-frame vector v to the world
//! vector Rot(ψ)·v ([`structure_to_world`]) and a structure-frame point r to the world point
//! (x, y) + Rot(ψ)·r ([`structure_point_to_world`]); the inverses rotate by −ψ.

use crate::math;
use faer::Mat;

use crate::linalg::{sym3_add_outer, Sym3};

/// The unit row m̂ = R·m = [cos θ, sin θ, r_x sin θ − r_y cos θ] (units 1, 1, m) from sin θ and cos θ.
#[inline(always)]
pub fn unit_row(r: [f64; 2], sin: f64, cos: f64) -> [f64; 3] {
    [cos, sin, r[0] * sin - r[1] * cos]
}

/// ∂m̂/∂θ = [−sin θ, cos θ, r_x cos θ + r_y sin θ] (units 1, 1, m per radian) from sin θ and cos θ.
#[inline(always)]
pub fn unit_row_derivative(r: [f64; 2], sin: f64, cos: f64) -> [f64; 3] {
    [-sin, cos, r[0] * cos + r[1] * sin]
}

/// Row i of M (units 1/m, 1/m, 1): wheel speed per unit twist for a module at `r` with heading `theta`.
#[inline]
pub fn row(r: [f64; 2], theta: f64, wheel_radius: f64) -> [f64; 3] {
    let (s, c) = math::sin_cos(theta);
    let k = 1.0 / wheel_radius;
    unit_row(r, s, c).map(|u| k * u)
}

/// ∂m_i/∂θ_i, the derivative of row i of M with respect to its heading (per radian).
#[inline]
pub fn row_derivative(r: [f64; 2], theta: f64, wheel_radius: f64) -> [f64; 3] {
    let (s, c) = math::sin_cos(theta);
    let k = 1.0 / wheel_radius;
    unit_row_derivative(r, s, c).map(|u| k * u)
}

/// Σ m_i m_iᵀ over `rows`, packed as [`Sym3`], summed in row order (the Gram matrix of the rows).
#[inline]
pub fn gram_of_rows(rows: impl IntoIterator<Item = [f64; 3]>) -> Sym3 {
    let mut g = [0.0; 6];
    for m in rows {
        sym3_add_outer(&mut g, m);
    }
    g
}

/// G = MᵀM (units 1/m², 1/m², 1/m, 1/m², 1/m, 1) for modules at `positions` (m) with `headings` (rad).
pub fn gram(positions: &[[f64; 2]], headings: &[f64], wheel_radius: f64) -> Sym3 {
    assert_eq!(positions.len(), headings.len(), "one heading per module");
    gram_of_rows(
        positions
            .iter()
            .zip(headings)
            .map(|(&r, &t)| row(r, t, wheel_radius)),
    )
}

/// Tangential headings θ_i = atan2(r_iy, r_ix) + π/2 (radians, every wheel perpendicular to its
/// radius); 0 for a module exactly on the origin.
///
/// The tolerance is exact zero, on purpose. A module meant to sit on the centroid usually lands
/// a rounding error away from it (2e-18 m for the shipped flower); its row of M is then
/// [cos θ, sin θ, ≈ 0] whatever θ, so no heading is more tangential than another, and this
/// function keeps atan2's answer for the rounding-level offset. The optimizer's tangential start
/// is this vector, and its results (evaluation counts, the dual certificate) depend on it bit for
/// bit, so a tolerance (e.g. 1e-12 m, which changes the flower's) would change them.
pub fn tangential_headings(positions: &[[f64; 2]]) -> Vec<f64> {
    positions
        .iter()
        .map(|r| {
            if r[0] == 0.0 && r[1] == 0.0 {
                0.0
            } else {
                math::atan2(r[1], r[0]) + std::f64::consts::FRAC_PI_2
            }
        })
        .collect()
}

/// The n × 3 matrix M as a faer matrix.
pub fn matrix(positions: &[[f64; 2]], headings: &[f64], wheel_radius: f64) -> Mat<f64> {
    assert_eq!(positions.len(), headings.len(), "one heading per module");
    let rows: Vec<[f64; 3]> = positions
        .iter()
        .zip(headings)
        .map(|(&r, &t)| row(r, t, wheel_radius))
        .collect();
    Mat::from_fn(rows.len(), 3, |i, j| rows[i][j])
}

/// Wheel speeds Ω = M V in rad/s for twist `v` = (v_x, v_y, ψ̇) in the structure frame; writes `out`.
pub fn wheel_speeds(
    positions: &[[f64; 2]],
    headings: &[f64],
    wheel_radius: f64,
    v: [f64; 3],
    out: &mut [f64],
) {
    for ((o, &r), &t) in out.iter_mut().zip(positions).zip(headings) {
        let m = row(r, t, wheel_radius);
        *o = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
    }
}

/// Rotates a world-frame vector (m/s) into the structure frame of a structure at heading `psi` (rad).
#[inline]
pub fn world_to_structure(v: [f64; 2], psi: f64) -> [f64; 2] {
    turn_to_structure(v, math::sin_cos(psi))
}

/// [`world_to_structure`] given (sin ψ, cos ψ) (`turn`, as [`math::sin_cos`] gives it).
#[inline]
pub fn turn_to_structure(v: [f64; 2], turn: (f64, f64)) -> [f64; 2] {
    let (s, c) = turn;
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}

/// Rotates a structure-frame vector into the world frame for a structure at heading `psi` (rad).
#[inline]
pub fn structure_to_world(v: [f64; 2], psi: f64) -> [f64; 2] {
    let (s, c) = math::sin_cos(psi);
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// The world point (m) of structure-frame point `r` (m) for a structure at world `pose` (x m, y m, ψ rad).
#[inline]
pub fn structure_point_to_world(pose: [f64; 3], r: [f64; 2]) -> [f64; 2] {
    let (s, c) = math::sin_cos(pose[2]);
    [pose[0] + c * r[0] - s * r[1], pose[1] + s * r[0] + c * r[1]]
}

/// The structure-frame point (m) of world point `p` (m) for a structure at world `pose` (x m, y m, ψ rad).
#[inline]
pub fn world_point_to_structure(pose: [f64; 3], p: [f64; 2]) -> [f64; 2] {
    world_to_structure([p[0] - pose[0], p[1] - pose[1]], pose[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wheel_speed_matches_the_module_velocity_projection() {
        // v_i = (v_x − ψ̇ r_iy) cos θ + (v_y + ψ̇ r_ix) sin θ, and ω_i = v_i / R.
        let r = [[0.1, -0.05], [-0.2, 0.3], [0.0, 0.1]];
        let th = [0.3, 2.0, -1.0];
        let v = [0.04, -0.02, 0.5];
        let mut w = [0.0; 3];
        wheel_speeds(&r, &th, 0.028, v, &mut w);
        for i in 0..3 {
            let vi = (v[0] - v[2] * r[i][1]) * th[i].cos() + (v[1] + v[2] * r[i][0]) * th[i].sin();
            assert!((w[i] - vi / 0.028).abs() < 1e-12);
        }
    }

    #[test]
    fn row_derivative_matches_finite_differences() {
        let (r, t, h) = ([0.13, -0.07], 0.9, 1e-6);
        let d = row_derivative(r, t, 0.028);
        let (a, b) = (row(r, t + h, 0.028), row(r, t - h, 0.028));
        for k in 0..3 {
            assert!(((a[k] - b[k]) / (2.0 * h) - d[k]).abs() < 1e-6);
        }
    }

    #[test]
    fn frame_rotations_are_inverse() {
        let v = [0.3, -0.7];
        let w = structure_to_world(world_to_structure(v, 1.1), 1.1);
        assert!((w[0] - v[0]).abs() < 1e-15 && (w[1] - v[1]).abs() < 1e-15);
        let s = world_to_structure([1.0, 0.0], std::f64::consts::FRAC_PI_2);
        assert!((s[0]).abs() < 1e-15 && (s[1] + 1.0).abs() < 1e-15);
        let pose = [0.4, -0.2, 2.3];
        let p = structure_point_to_world(pose, world_point_to_structure(pose, [1.5, 0.25]));
        assert!((p[0] - 1.5).abs() < 1e-15 && (p[1] - 0.25).abs() < 1e-15);
        // A structure at (1, 2) turned a quarter: its +x axis points along world +y.
        let w = structure_point_to_world([1.0, 2.0, std::f64::consts::FRAC_PI_2], [0.5, 0.0]);
        assert!((w[0] - 1.0).abs() < 1e-15 && (w[1] - 2.5).abs() < 1e-15);
    }

    #[test]
    fn gram_is_m_transpose_m() {
        let r = [[0.1, -0.05], [-0.2, 0.3], [0.0, 0.1], [0.07, 0.02]];
        let th = [0.3, 2.0, -1.0, 0.8];
        let g = gram(&r, &th, 0.028);
        let m = matrix(&r, &th, 0.028);
        let mtm = m.transpose() * &m;
        for i in 0..3 {
            for j in 0..3 {
                let want = mtm[(i, j)];
                let got = g[crate::linalg::SYM3_INDEX[i][j]];
                assert!(
                    (got - want).abs() < 1e-12 * want.abs().max(1.0),
                    "({i},{j})"
                );
            }
        }
        // The unit rows' Gram matrix is R² times it.
        let unit = gram_of_rows(
            r.iter()
                .zip(&th)
                .map(|(&p, t)| unit_row(p, t.sin(), t.cos())),
        );
        for k in 0..6 {
            assert!((unit[k] - 0.028 * 0.028 * g[k]).abs() < 1e-12 * g[k].abs().max(1.0));
        }
    }

    #[test]
    fn tangential_headings_are_perpendicular_to_the_radius_and_zero_on_the_origin() {
        let r = [
            [0.1, 0.0],
            [0.0, 0.2],
            [-0.3, -0.3],
            [0.0, 0.0],
            [-0.0, 0.0],
        ];
        let th = tangential_headings(&r);
        for (p, t) in r.iter().zip(&th).take(3) {
            // Perpendicular to r, and a positive (counter-clockwise) turn from it.
            assert!((p[0] * t.cos() + p[1] * t.sin()).abs() < 1e-15);
            assert!(p[0] * t.sin() - p[1] * t.cos() > 0.0);
        }
        assert_eq!(th[0], std::f64::consts::FRAC_PI_2);
        assert_eq!(&th[3..], &[0.0, 0.0], "modules on the origin get 0");
        // A rounding-level offset is still a direction (see the tolerance note).
        let noise = tangential_headings(&[[-2e-18, 0.0]]);
        assert!((noise[0] - 1.5 * std::f64::consts::PI).abs() < 1e-15);
    }
}
