//! Wheel loads from the structure: equal vertical springs under a rigid structure.
//!
//! The compliance model: every wheel stands on the ground through the same vertical spring and
//! the structure is rigid, so the springs' compressions, and with them the loads, are a plane
//! over the floor: N_i = a + b x_i + c y_i at the wheel positions (x_i, y_i). The three
//! coefficients follow from vertical equilibrium (Σ N_i = W) and the two moment equations
//! about the floor (Σ N_i x_i = W x_G, Σ N_i y_i = W y_G, G the centre of mass):
//!
//! ```text
//! [ n    Σx   Σy  ] [a]       [ 1  ]
//! [ Σx   Σx²  Σxy ] [b]  =  W [ x_G ]
//! [ Σy   Σxy  Σy² ] [c]       [ y_G ]
//! ```
//!
//! With three wheels not on a line this is the statically determinate answer; with more it is
//! the spring (least-squares) one. Wheels on one line cannot balance a moment across it: the
//! pseudo-inverse gives the least-norm loads, which still sum to W. A wheel whose load comes
//! out negative has lifted off: it carries nothing and the rest are solved again. (A centre of
//! mass outside the wheels' support would tip the structure over; that is not modelled.)
//!
//! Acceleration a of the centre of mass at height h shifts the loads as if G moved by
//! −(h/g)·a (the inertial force −m a at height h tilts the resultant): [`WheelLoads::at`].

use nalgebra::{Matrix3, Vector3};

/// The wheel-load distribution of one structure (structure frame).
#[derive(Debug, Clone)]
pub struct WheelLoads {
    positions: Vec<[f64; 2]>,
    /// Per wheel u_i = G⁻¹ (1, x_i, y_i): N_i = W u_i · (1, x_G, y_G) when no wheel lifts.
    coefficients: Vec<[f64; 3]>,
    /// Total weight W, N.
    weight: f64,
    /// Centre of mass at rest, structure frame, m.
    com: [f64; 2],
}

/// The pseudo-inverse of the load system over the wheels in `active` (rank ≤ 3).
fn system_inverse(positions: &[[f64; 2]], active: &[bool]) -> Matrix3<f64> {
    let mut g = Matrix3::zeros();
    for (p, _) in positions.iter().zip(active).filter(|(_, a)| **a) {
        let v = Vector3::new(1.0, p[0], p[1]);
        g += v * v.transpose();
    }
    let scale = g.amax().max(f64::MIN_POSITIVE);
    g.pseudo_inverse(1e-12 * scale)
        .unwrap_or_else(|_| Matrix3::zeros())
}

fn coefficients_of(positions: &[[f64; 2]], active: &[bool]) -> Vec<[f64; 3]> {
    let inv = system_inverse(positions, active);
    positions
        .iter()
        .zip(active)
        .map(|(p, a)| {
            if *a {
                let u = inv * Vector3::new(1.0, p[0], p[1]);
                [u[0], u[1], u[2]]
            } else {
                [0.0; 3]
            }
        })
        .collect()
}

fn apply(coefficients: &[[f64; 3]], weight: f64, g: [f64; 2], out: &mut [f64]) {
    for (n, u) in out.iter_mut().zip(coefficients) {
        *n = weight * (u[0] + u[1] * g[0] + u[2] * g[1]);
    }
}

impl WheelLoads {
    /// Loads for wheels at `positions` (m) under a structure of weight `weight` (N) whose centre
    /// of mass at rest is `com` (m), all in the structure frame.
    pub fn new(positions: &[[f64; 2]], weight: f64, com: [f64; 2]) -> WheelLoads {
        let active = vec![true; positions.len()];
        WheelLoads {
            positions: positions.to_vec(),
            coefficients: coefficients_of(positions, &active),
            weight,
            com,
        }
    }

    /// Total weight W carried by the wheels, N.
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// Centre of mass at rest, structure frame, m.
    pub fn com(&self) -> [f64; 2] {
        self.com
    }

    /// The loads (N, one per wheel) with the centre of mass displaced by `shift` (m, structure
    /// frame), e.g. −(h/g)·a under an acceleration a; writes `out`.
    pub fn at(&self, shift: [f64; 2], out: &mut [f64]) {
        let g = [self.com[0] + shift[0], self.com[1] + shift[1]];
        apply(&self.coefficients, self.weight, g, out);
        if out.iter().all(|n| *n >= 0.0) {
            return;
        }
        // Lift-off: drop the wheels with negative loads until none is left (at most n passes).
        let mut active: Vec<bool> = out.iter().map(|n| *n > 0.0).collect();
        for _ in 0..self.positions.len() {
            if !active.iter().any(|a| *a) {
                break;
            }
            let c = coefficients_of(&self.positions, &active);
            apply(&c, self.weight, g, out);
            let mut changed = false;
            for (a, n) in active.iter_mut().zip(out.iter()) {
                if *a && *n < 0.0 {
                    *a = false;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        for (n, a) in out.iter_mut().zip(&active) {
            if !*a || *n < 0.0 {
                *n = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moments(p: &[[f64; 2]], n: &[f64]) -> [f64; 3] {
        let mut m = [0.0; 3];
        for (r, f) in p.iter().zip(n) {
            m[0] += f;
            m[1] += f * r[0];
            m[2] += f * r[1];
        }
        m
    }

    #[test]
    fn static_loads_sum_to_the_weight_and_balance_the_centre_of_mass() {
        // An L pentomino (asymmetric), its centre of mass off the centroid of the wheels.
        let p = [[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.3, 0.0], [0.0, 0.1]];
        let (w, com) = (12.4, [0.09, 0.03]);
        let loads = WheelLoads::new(&p, w, com);
        let mut n = vec![0.0; 5];
        loads.at([0.0; 2], &mut n);
        let m = moments(&p, &n);
        assert!((m[0] - w).abs() < 1e-12 * w, "{n:?}");
        assert!((m[1] - w * com[0]).abs() < 1e-12 * w, "{m:?}");
        assert!((m[2] - w * com[1]).abs() < 1e-12 * w, "{m:?}");
        assert!(n.iter().all(|v| *v > 0.0));
        // Symmetric: centred weight on a 2×3 rectangle is shared equally.
        let rect: Vec<[f64; 2]> = (0..6)
            .map(|i| [(i % 3) as f64 * 0.1 - 0.1, (i / 3) as f64 * 0.1 - 0.05])
            .collect();
        let mut n = vec![0.0; 6];
        WheelLoads::new(&rect, 6.0, [0.0; 2]).at([0.0; 2], &mut n);
        assert!(n.iter().all(|v| (v - 1.0).abs() < 1e-12), "{n:?}");
    }

    #[test]
    fn an_off_centre_load_moves_weight_to_the_near_wheels_and_lifts_the_far_ones() {
        let rect: Vec<[f64; 2]> = (0..6)
            .map(|i| [(i % 3) as f64 * 0.1 - 0.1, (i / 3) as f64 * 0.1 - 0.05])
            .collect();
        let loads = WheelLoads::new(&rect, 6.0, [0.04, 0.0]);
        let mut n = vec![0.0; 6];
        loads.at([0.0; 2], &mut n);
        // Plane in x: the +x column carries most, the −x column least, the sum stays 6 N.
        assert!(n[2] > n[1] && n[1] > n[0] && n[0] > 0.0, "{n:?}");
        assert!((n.iter().sum::<f64>() - 6.0).abs() < 1e-12);
        // Centre of mass past x = 1/15 m: the −x column would pull, so it lifts off and the
        // other two columns carry 0.9 N and 2.1 N per wheel.
        loads.at([0.03, 0.0], &mut n);
        assert_eq!((n[0], n[3]), (0.0, 0.0), "{n:?}");
        assert!(
            (n[1] - 0.9).abs() < 1e-12 && (n[2] - 2.1).abs() < 1e-12,
            "{n:?}"
        );
        let m = moments(&rect, &n);
        assert!((m[0] - 6.0).abs() < 1e-12, "{n:?}");
        assert!((m[1] - 6.0 * 0.07).abs() < 1e-12, "{m:?}");
    }

    #[test]
    fn wheels_on_a_line_share_a_least_norm_load() {
        let line = [[-0.15, 0.0], [-0.05, 0.0], [0.05, 0.0], [0.15, 0.0]];
        let mut n = vec![0.0; 4];
        WheelLoads::new(&line, 4.0, [0.0, 0.0]).at([0.0, 0.02], &mut n);
        assert!(n.iter().all(|v| (v - 1.0).abs() < 1e-12), "{n:?}");
    }
}
