//! The module controller (paper §IV): a lone module is a unicycle whose inputs are the wheel's
//! linear speed v = ωR and the steering rate θ̇ of its wheel heading θ. It tracks a unicycle
//! reference (x_r, y_r, θ_r, v_r, θ̇_r) with Kanayama's stable tracking law
//!
//! ```text
//! e_x =  cos θ (x_r − x) + sin θ (y_r − y)        (errors in the module's own frame, metres)
//! e_y = −sin θ (x_r − x) + cos θ (y_r − y)
//! e_θ = wrap(θ_r − θ) ∈ (−π, π]
//! v_d  = v_r cos e_θ + k_1 e_x
//! θ̇_d = θ̇_r + k_2 v_r e_y + (k_3 v_r + k_4) sin e_θ,       θ_d = θ + θ̇_d dt
//! ```
//!
//! k_4 = 0 gives the paper's law exactly; our default k_4 > 0 also corrects the heading when the
//! reference stands still (v_r = 0, turning on the spot), which the paper's law cannot: with
//! V = k_2 (e_x² + e_y²)/2 + (1 − cos e_θ), V̇ = −k_1 k_2 e_x² − (k_3 v_r + k_4) sin² e_θ ≤ 0 for
//! v_r ≥ 0, so the extra term keeps Kanayama's Lyapunov argument.
//!
//! Limits: |v| ≤ [`MAX_LINEAR_SPEED`] (0.073 m/s, paper Table I) and |θ̇| ≤ [`MAX_STEERING_RATE`];
//! each input is clipped on its own. The lone-module simulation (delay, noise, the unicycle's
//! motion) is [`crate::sim::simulate_module`].

use crate::math;
use serde::Serialize;

use super::{check_gain, ControlError};
use crate::params::MAX_LINEAR_SPEED;
use crate::trajectory::{wrap_angle, Sample, Trajectory};

/// Steering-rate limit of the wheel heading, rad/s (our choice: 1.5 rad/s ≈ 86°/s, a half turn in
/// about 2 s, a typical hobby servo's speed with margin; the paper gives no figure).
pub const MAX_STEERING_RATE: f64 = 1.5;

/// Gains of the module controller (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModuleGains {
    /// Along-track gain k_1, 1/s.
    pub k1: f64,
    /// Cross-track gain k_2, 1/m².
    pub k2: f64,
    /// Heading gain k_3 (scaled by v_r), 1/m.
    pub k3: f64,
    /// Heading gain k_4 that acts also at standstill, 1/s (0 = the paper's law).
    pub k4: f64,
}

impl Default for ModuleGains {
    /// k_1 = 1 /s, k_2 = 900 /m², k_3 = 60 /m, k_4 = 0.5 /s. Linearized about zero error at speed
    /// v_r, the cross-track error obeys ë_y + (k_3 v_r + k_4) ė_y + k_2 v_r² e_y = 0: at the
    /// reference speed 0.04 m/s, ω_n = 1.2 rad/s with damping ζ ≈ 1.2 (no overshoot), slowest pole
    /// ≈ 0.64 /s; the along-track error decays at k_1 = 1 /s. Both are far below the 20 ms delay's
    /// bandwidth (phase loss 1.4° at 1.2 rad/s).
    fn default() -> Self {
        ModuleGains {
            k1: 1.0,
            k2: 900.0,
            k3: 60.0,
            k4: 0.5,
        }
    }
}

impl ModuleGains {
    /// Checks that every gain is finite and non-negative; names the first bad one.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (name, v) in [
            ("k1", self.k1),
            ("k2", self.k2),
            ("k3", self.k3),
            ("k4", self.k4),
        ] {
            check_gain(name, v)?;
        }
        Ok(())
    }
}

/// A unicycle reference at one instant: pose, speed and turn rate (world frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UnicycleReference {
    /// Reference x, m.
    pub x: f64,
    /// Reference y, m.
    pub y: f64,
    /// Reference heading θ_r (direction of travel), rad.
    pub theta: f64,
    /// Reference speed v_r, m/s.
    pub v: f64,
    /// Reference turn rate θ̇_r, rad/s.
    pub omega: f64,
}

impl UnicycleReference {
    /// The unicycle reference of a trajectory sample: v_r = |(ẋ, ẏ)|, θ_r = atan2(ẏ, ẋ),
    /// θ̇_r = (ẋÿ − ẏẍ)/v_r²; where the path stands still (v_r < 1e-12 m/s) θ_r is the direction of
    /// the acceleration (where the path goes next), or the sample's ψ when that is zero too, and θ̇_r = 0.
    pub fn from_sample(s: &Sample) -> UnicycleReference {
        let [vx, vy, _] = s.velocity;
        let [ax, ay, _] = s.acceleration;
        let v2 = vx * vx + vy * vy;
        let v = v2.sqrt();
        let (theta, omega) = if v < 1e-12 {
            if math::hypot(ax, ay) > 1e-12 {
                (math::atan2(ay, ax), 0.0)
            } else {
                (s.pose[2], 0.0)
            }
        } else {
            (math::atan2(vy, vx), (vx * ay - vy * ax) / v2)
        };
        UnicycleReference {
            x: s.pose[0],
            y: s.pose[1],
            theta,
            v,
            omega,
        }
    }

    /// The reference pose (x, y, θ_r): m, m, rad.
    pub fn pose(&self) -> [f64; 3] {
        [self.x, self.y, self.theta]
    }
}

/// A time-parametrized reference a lone module can track.
pub trait ModuleReference {
    /// The reference at time `t` (s).
    fn at(&self, t: f64) -> UnicycleReference;
}

impl ModuleReference for Trajectory {
    /// The path of the trajectory with its tangent as heading (the trajectory's ψ is not used).
    fn at(&self, t: f64) -> UnicycleReference {
        UnicycleReference::from_sample(&self.sample(t))
    }
}

impl<F: Fn(f64) -> UnicycleReference> ModuleReference for F {
    /// A closure t ↦ reference.
    fn at(&self, t: f64) -> UnicycleReference {
        self(t)
    }
}

/// The input limits of a module.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModuleLimits {
    /// Largest |v|, m/s (default [`MAX_LINEAR_SPEED`]).
    pub max_speed: f64,
    /// Largest |θ̇|, rad/s (default [`MAX_STEERING_RATE`]).
    pub max_steering_rate: f64,
}

impl Default for ModuleLimits {
    /// The module's top speed 0.073 m/s and our steering limit 1.5 rad/s.
    fn default() -> Self {
        ModuleLimits {
            max_speed: MAX_LINEAR_SPEED,
            max_steering_rate: MAX_STEERING_RATE,
        }
    }
}

impl ModuleLimits {
    /// Checks that both limits are finite and > 0; names the first bad one as its CLI option.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (name, value) in [
            ("max-speed", self.max_speed),
            ("max-steering-rate", self.max_steering_rate),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ControlError::Limit { name, value });
            }
        }
        Ok(())
    }

    /// The limits as one bound per input: [|v| m/s, |θ̇| rad/s].
    pub fn bounds(&self) -> [f64; 2] {
        [self.max_speed, self.max_steering_rate]
    }
}

/// One command (v, θ̇) and whether a limit clipped it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModuleCommand {
    /// Wheel linear speed v = ωR, m/s.
    pub v: f64,
    /// Steering rate θ̇, rad/s.
    pub steer: f64,
    /// Whether |v| or |θ̇| was clipped to its limit.
    pub saturated: bool,
}

/// The module controller: Kanayama's law with the module's limits.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModuleController {
    /// Gains.
    pub gains: ModuleGains,
    /// Input limits.
    pub limits: ModuleLimits,
}

impl ModuleController {
    /// Errors (e_x, e_y, e_θ) of `pose` (x m, y m, θ rad) against `r`, in the module's frame.
    pub fn errors(r: &UnicycleReference, pose: [f64; 3]) -> [f64; 3] {
        let (s, c) = math::sin_cos(pose[2]);
        let (dx, dy) = (r.x - pose[0], r.y - pose[1]);
        [
            c * dx + s * dy,
            -s * dx + c * dy,
            wrap_angle(r.theta - pose[2]),
        ]
    }

    /// The law's raw inputs (v_d m/s, θ̇_d rad/s) for the measured `pose`, before the limits.
    pub fn desired(&self, r: &UnicycleReference, pose: [f64; 3]) -> [f64; 2] {
        let [ex, ey, et] = Self::errors(r, pose);
        let g = &self.gains;
        let v = r.v * math::cos(et) + g.k1 * ex;
        let steer = r.omega + g.k2 * r.v * ey + (g.k3 * r.v + g.k4) * math::sin(et);
        [v, steer]
    }

    /// The limited command (v, θ̇) for the measured `pose`: [`Self::desired`], each input clipped.
    pub fn command(&self, r: &UnicycleReference, pose: [f64; 3]) -> ModuleCommand {
        let [v, steer] = self.desired(r, pose);
        let [max_v, max_s] = self.limits.bounds();
        let (vc, sc) = (v.clamp(-max_v, max_v), steer.clamp(-max_s, max_s));
        ModuleCommand {
            v: vc,
            steer: sc,
            saturated: vc != v || sc != steer,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_of_a_circle_is_tangent_with_curvature_one_over_radius() {
        let tr = Trajectory::parse("circle:radius=0.25").unwrap();
        for t in [0.0, 3.0, 17.0] {
            let r = tr.at(t);
            let s = tr.sample(t);
            assert!((r.v - 0.04).abs() < 1e-12, "{r:?}");
            assert!((r.omega - 0.04 / 0.25).abs() < 1e-12, "{r:?}");
            // The heading is the direction of the velocity.
            assert!((r.theta.cos() * s.velocity[1] - r.theta.sin() * s.velocity[0]).abs() < 1e-12);
        }
        // At rest: the acceleration's direction.
        let still = Sample {
            pose: [1.0, 2.0, 0.3],
            velocity: [0.0; 3],
            acceleration: [0.0, -1.0, 0.0],
        };
        let r = UnicycleReference::from_sample(&still);
        assert!(
            r.v == 0.0 && r.omega == 0.0 && (r.theta + std::f64::consts::FRAC_PI_2).abs() < 1e-15
        );
    }

    #[test]
    fn errors_are_in_the_module_frame() {
        let r = UnicycleReference {
            x: 1.0,
            y: 1.0,
            theta: 3.0,
            v: 0.0,
            omega: 0.0,
        };
        // Module at the origin facing +y: the reference is ahead (y) by 1 and to the right (−x) ...
        // in the module frame x points along +y world, y along −x world.
        let e = ModuleController::errors(&r, [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        assert!(
            (e[0] - 1.0).abs() < 1e-15 && (e[1] + 1.0).abs() < 1e-15,
            "{e:?}"
        );
        // The heading error takes the short way round.
        let e = ModuleController::errors(&r, [0.0, 0.0, -3.0]);
        assert!((e[2] - (6.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }

    #[test]
    fn commands_respect_the_limits() {
        let c = ModuleController::default();
        let r = UnicycleReference {
            x: 1.0,
            y: 0.5,
            theta: 2.0,
            v: 0.04,
            omega: 0.0,
        };
        let cmd = c.command(&r, [0.0; 3]);
        assert!(cmd.saturated);
        assert!(cmd.v.abs() <= MAX_LINEAR_SPEED && cmd.steer.abs() <= MAX_STEERING_RATE);
        // On the reference the command is the feed-forward.
        let cmd = c.command(&r, r.pose());
        assert!(!cmd.saturated && (cmd.v - 0.04).abs() < 1e-15 && cmd.steer.abs() < 1e-15);
    }

    #[test]
    fn bad_gains_and_limits_name_themselves() {
        let mut c = ModuleController::default();
        assert!(c.gains.validate().is_ok() && c.limits.validate().is_ok());
        c.gains.k3 = -1.0;
        assert_eq!(
            c.gains.validate().unwrap_err().to_string(),
            "gain k3 = -1 must be finite and ≥ 0"
        );
        c.limits.max_steering_rate = 0.0;
        assert_eq!(
            c.limits.validate().unwrap_err().setting(),
            "max-steering-rate"
        );
    }
}
