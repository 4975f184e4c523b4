//! Structure kinematics (DESIGN.md §3): the matrix M, wheel speeds from a twist, and frames.
//!
//! For module i at r_i (metres, structure frame) with wheel heading θ_i (radians), row i of M is
//!
//! ```text
//! m_i = (1/R) · [cos θ_i,  sin θ_i,  r_ix sin θ_i − r_iy cos θ_i]
//! ```
//!
//! and the wheel speeds (rad/s) for a structure twist V = (v_x, v_y, ψ̇) in the structure frame
//! (m/s, m/s, rad/s) are Ω = M V.

use faer::Mat;

/// Row i of M (units 1/m, 1/m, 1): wheel speed per unit twist for a module at `r` with heading `theta`.
#[inline]
pub fn row(r: [f64; 2], theta: f64, wheel_radius: f64) -> [f64; 3] {
    let (s, c) = theta.sin_cos();
    let k = 1.0 / wheel_radius;
    [k * c, k * s, k * (r[0] * s - r[1] * c)]
}

/// ∂m_i/∂θ_i, the derivative of row i of M with respect to its heading (per radian).
#[inline]
pub fn row_derivative(r: [f64; 2], theta: f64, wheel_radius: f64) -> [f64; 3] {
    let (s, c) = theta.sin_cos();
    let k = 1.0 / wheel_radius;
    [-k * s, k * c, k * (r[0] * c + r[1] * s)]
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
    let (s, c) = psi.sin_cos();
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}

/// Rotates a structure-frame vector into the world frame for a structure at heading `psi` (rad).
#[inline]
pub fn structure_to_world(v: [f64; 2], psi: f64) -> [f64; 2] {
    let (s, c) = psi.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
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
    }
}
