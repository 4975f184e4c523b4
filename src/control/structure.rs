//! The structure controller: a PI law per world-frame DoF with velocity feed-forward,
//!
//! ```text
//! v_x^d = v_x^r + k_p,x e_x + k_i,x ∫e_x dt      (likewise y and ψ, e_ψ wrapped to (−π, π])
//! ```
//!
//! then the linear part rotated by −ψ (world → structure frame), giving V = (v_x, v_y, ψ̇) in the
//! structure frame for Ω = M V.

use super::{check_gain, ControlError};
use crate::kinematics::{turn_to_structure, world_to_structure};
use crate::trajectory::{wrap_angle, Sample};

/// PI gains per DoF (x, y, ψ): proportional in 1/s, integral in 1/s².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiGains {
    /// Proportional gains k_p (1/s) for x, y, ψ.
    pub kp: [f64; 3],
    /// Integral gains k_i (1/s²) for x, y, ψ.
    pub ki: [f64; 3],
}

impl Default for PiGains {
    /// k_p = 1.0 /s and k_i = 0.1 /s² on every DoF: a 1 s error time constant, well-damped
    /// (ζ ≈ 1.6) and robust to the 20 ms command delay (phase margin ≈ 83°).
    fn default() -> Self {
        PiGains {
            kp: [1.0; 3],
            ki: [0.1; 3],
        }
    }
}

impl PiGains {
    /// Checks that every gain is finite and non-negative; names the first bad one.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (name, g) in [("kp", self.kp), ("ki", self.ki)] {
            for (axis, v) in ["x", "y", "psi"].iter().zip(g) {
                check_gain(format!("{name}_{axis}"), v)?;
            }
        }
        Ok(())
    }
}

/// The structure's PI tracking controller, with its integrator state.
#[derive(Debug, Clone)]
pub struct StructureController {
    /// The gains.
    pub gains: PiGains,
    integral: [f64; 3],
}

impl StructureController {
    /// A controller with zero integrator state.
    pub fn new(gains: PiGains) -> StructureController {
        StructureController {
            gains,
            integral: [0.0; 3],
        }
    }

    /// Tracking error reference − pose (m, m, rad), the heading error wrapped to (−π, π].
    pub fn error(reference: &Sample, pose: [f64; 3]) -> [f64; 3] {
        [
            reference.pose[0] - pose[0],
            reference.pose[1] - pose[1],
            wrap_angle(reference.pose[2] - pose[2]),
        ]
    }

    /// The world-frame twist command (ẋ, ẏ, ψ̇) for the measured `pose`; advances the integral by `dt` (s).
    pub fn world_twist(&mut self, reference: &Sample, pose: [f64; 3], dt: f64) -> [f64; 3] {
        self.world_twist_of_error(reference.velocity, Self::error(reference, pose), dt)
    }

    /// [`StructureController::world_twist`] for the tracking error `e` ([`StructureController::error`],
    /// m, m, rad) of a reference moving at `velocity` (m/s, m/s, rad/s).
    #[inline]
    pub fn world_twist_of_error(&mut self, velocity: [f64; 3], e: [f64; 3], dt: f64) -> [f64; 3] {
        let mut out = [0.0; 3];
        for k in 0..3 {
            self.integral[k] += e[k] * dt;
            out[k] = velocity[k] + self.gains.kp[k] * e[k] + self.gains.ki[k] * self.integral[k];
        }
        out
    }

    /// The structure-frame twist V = (v_x, v_y, ψ̇) (m/s, m/s, rad/s) for the measured `pose`.
    pub fn command(&mut self, reference: &Sample, pose: [f64; 3], dt: f64) -> [f64; 3] {
        let w = self.world_twist(reference, pose, dt);
        let v = world_to_structure([w[0], w[1]], pose[2]);
        [v[0], v[1], w[2]]
    }

    /// [`StructureController::command`] for the tracking error `e` (m, m, rad) of a reference
    /// moving at `velocity` (m/s, m/s, rad/s), given (sin ψ, cos ψ) of the measured heading
    /// (`turn`, as [`crate::math::sin_cos`] gives it).
    #[inline]
    pub fn command_of_error(
        &mut self,
        velocity: [f64; 3],
        e: [f64; 3],
        turn: (f64, f64),
        dt: f64,
    ) -> [f64; 3] {
        let w = self.world_twist_of_error(velocity, e, dt);
        let v = turn_to_structure([w[0], w[1]], turn);
        [v[0], v[1], w[2]]
    }

    /// The integrator state ∫e dt (m·s, m·s, rad·s).
    pub fn integral(&self) -> [f64; 3] {
        self.integral
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still(pose: [f64; 3]) -> Sample {
        Sample {
            pose,
            velocity: [0.0; 3],
            acceleration: [0.0; 3],
        }
    }

    #[test]
    fn command_is_feedforward_plus_pi_rotated_into_the_structure_frame() {
        let gains = PiGains {
            kp: [2.0, 3.0, 4.0],
            ki: [0.5, 0.5, 0.5],
        };
        let mut c = StructureController::new(gains);
        let r = Sample {
            pose: [1.0, 2.0, 0.5],
            velocity: [0.1, 0.0, 0.2],
            acceleration: [0.0; 3],
        };
        let pose = [0.9, 2.0, std::f64::consts::FRAC_PI_2];
        let v = c.command(&r, pose, 0.01);
        // World: ẋ = 0.1 + 2·0.1 + 0.5·0.001, ẏ = 0; at ψ = π/2 the world x axis is the structure −y.
        let wx = 0.1 + 0.2 + 0.5 * 0.1 * 0.01;
        assert!(v[0].abs() < 1e-15 && (v[1] + wx).abs() < 1e-15, "{v:?}");
        let epsi = 0.5 - std::f64::consts::FRAC_PI_2;
        assert!((v[2] - (0.2 + 4.0 * epsi + 0.5 * epsi * 0.01)).abs() < 1e-15);
        assert!((c.integral()[0] - 0.001).abs() < 1e-15);
    }

    #[test]
    fn default_gains_have_the_documented_damping_and_phase_margin() {
        // Error dynamics s² + k_p s + k_i: ζ = k_p / (2√k_i). Loop L(s) = (k_p s + k_i) e^{−sτ} / s²
        // with τ = 20 ms: |L(jω)| = 1 at ω⁴ = k_p² ω² + k_i², phase margin atan(k_p ω / k_i) − ωτ.
        let g = PiGains::default();
        for k in 0..3 {
            let (kp, ki) = (g.kp[k], g.ki[k]);
            let zeta = kp / (2.0 * ki.sqrt());
            assert!((zeta - 1.6).abs() < 0.05, "ζ = {zeta}");
            let w2 = 0.5 * (kp * kp + (kp.powi(4) + 4.0 * ki * ki).sqrt());
            let w = w2.sqrt();
            let pm = ((kp * w / ki).atan() - w * 0.020).to_degrees();
            assert!((pm - 83.0).abs() < 1.0, "phase margin {pm}°");
        }
    }

    #[test]
    fn heading_error_takes_the_short_way_round() {
        let e = StructureController::error(&still([0.0, 0.0, 3.1]), [0.0, 0.0, -3.1]);
        assert!((e[2] - (6.2 - std::f64::consts::TAU)).abs() < 1e-12);
    }

    #[test]
    fn gains_are_validated() {
        assert!(PiGains::default().validate().is_ok());
        let mut g = PiGains::default();
        g.ki[2] = f64::NAN;
        assert!(g.validate().unwrap_err().to_string().contains("ki_psi"));
        g = PiGains::default();
        g.kp[0] = -1.0;
        let e = g.validate().unwrap_err();
        assert_eq!(e.setting(), "gains");
        assert_eq!(e.to_string(), "gain kp_x = -1 must be finite and ≥ 0");
    }
}
