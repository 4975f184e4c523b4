//! The structure's kinematic plant: the wheels reach their setpoints at once, they produce the
//! least-squares twist V = M⁺Ω, the body follows it (through the payload lag when loaded) and
//! the body twist is integrated exactly on SE(2).

use super::WheelStep;
use crate::math;
use crate::params::{MODULE_MASS, MODULE_MAX_PAYLOAD, PAYLOAD_LAG, PAYLOAD_SPEED_LOSS};
use crate::sim::engine::Plant;
use crate::sim::Structure;

/// The payload model: returns (time constant τ in s, efficiency η) of the body's response.
///
/// The structure does not move exactly with the wheels' twist V_w = M⁺Ω when it pushes a payload
/// that drags on the floor: its twist V_b follows η·V_w through a first-order lag,
/// τ dV_b/dt = η V_w − V_b, with τ = [`PAYLOAD_LAG`]·m_p/(n·m_module) (inertia grows with load) and
/// η = 1 − [`PAYLOAD_SPEED_LOSS`]·m_p/(n·m_max) (wheel slip grows with load). With no payload
/// τ = 0 and η = 1: the body moves with the wheels. Energy is still Σω²Δt of the wheels.
pub fn payload_response(payload_mass: f64, modules: usize) -> (f64, f64) {
    let n = modules.max(1) as f64;
    let tau = PAYLOAD_LAG * payload_mass / (n * MODULE_MASS);
    let eta = (1.0 - PAYLOAD_SPEED_LOSS * payload_mass / (n * MODULE_MAX_PAYLOAD)).max(0.0);
    (tau, eta)
}

/// Exact SE(2) motion for time `h` (s) under the body twist `v` from `pose`.
#[cfg(test)]
fn integrate(pose: [f64; 3], v: [f64; 3], h: f64) -> [f64; 3] {
    integrate_turned(pose, v, h, math::sin_cos(pose[2]))
}

/// Exact SE(2) motion for time `h` (s) under the body twist `v` from `pose`, given (sin, cos) of the pose's heading (`turn`, as [`math::sin_cos`] gives it).
#[inline]
pub(crate) fn integrate_turned(pose: [f64; 3], v: [f64; 3], h: f64, turn: (f64, f64)) -> [f64; 3] {
    let a = v[2] * h;
    // sin(a)/a and (1 − cos a)/a, by series near 0.
    let (s_a, c_a) = if a.abs() < 1e-4 {
        let a2 = a * a;
        (1.0 - a2 / 6.0, a / 2.0 - a * a2 / 24.0)
    } else {
        let (s, c) = math::sin_cos(a);
        (s / a, (1.0 - c) / a)
    };
    let bx = h * (s_a * v[0] - c_a * v[1]);
    let by = h * (c_a * v[0] + s_a * v[1]);
    let (s, c) = turn;
    [
        pose[0] + c * bx - s * by,
        pose[1] + s * bx + c * by,
        pose[2] + a,
    ]
}

/// A docked structure moved kinematically by its wheels (one channel per wheel, rad/s).
#[derive(Debug, Clone)]
pub struct KinematicPlant<'a> {
    structure: &'a Structure,
    pose: [f64; 3],
    body: [f64; 3],
    tau: f64,
    eta: f64,
    /// The lag's per-step blend 1 − e^(−dt/τ) and the dt it was computed for.
    blend: (f64, f64),
}

impl<'a> KinematicPlant<'a> {
    /// The structure at `pose` (m, m, rad), at rest, pushing a payload of `payload_mass` kg.
    pub fn new(structure: &'a Structure, pose: [f64; 3], payload_mass: f64) -> KinematicPlant<'a> {
        let (tau, eta) = payload_response(payload_mass, structure.len());
        KinematicPlant {
            structure,
            pose,
            body: [0.0; 3],
            tau,
            eta,
            blend: (f64::NAN, 1.0),
        }
    }

    /// The body twist's first-order lag for steps of `dt` (s): the per-step blend 1 − e^(−dt/τ)
    /// and the gain η the twist is scaled by.
    pub(crate) fn lag(&mut self, dt: f64) -> (f64, f64) {
        (self.blend(dt), self.eta)
    }

    fn blend(&mut self, dt: f64) -> f64 {
        if self.blend.0 != dt {
            let b = if self.tau > 0.0 {
                1.0 - math::exp(-dt / self.tau)
            } else {
                1.0
            };
            self.blend = (dt, b);
        }
        self.blend.1
    }
}

impl Plant for KinematicPlant<'_> {
    type Step = WheelStep;

    fn pose(&self) -> [f64; 3] {
        self.pose
    }

    fn blank_step(&self) -> WheelStep {
        WheelStep::new(self.structure.len())
    }

    #[inline]
    fn step(&mut self, applied: Option<&[f64]>, dt: f64, out: &mut WheelStep) {
        match applied {
            Some(omega) => out.wheels.copy_from_slice(omega),
            None => out.wheels.fill(0.0),
        }
        let turn = math::sin_cos(self.pose[2]);
        (out.twist, out.power) = self.advance(applied, dt, turn);
    }
}

impl KinematicPlant<'_> {
    /// [`Plant::step`] without the step record: drives the body for `dt` (s) with the `applied`
    /// wheel speeds (rad/s; `None`: zero) given (sin, cos) of its heading now (`turn`), and
    /// returns the twist they produce (V = M⁺ω, structure frame) and Σω² (rad²/s², −0.0 for none).
    #[inline]
    pub(crate) fn advance(
        &mut self,
        applied: Option<&[f64]>,
        dt: f64,
        turn: (f64, f64),
    ) -> ([f64; 3], f64) {
        let twist = applied.map_or([0.0; 3], |omega| self.structure.twist(omega));
        let power = power_of(applied);
        self.follow(twist, dt, turn);
        (twist, power)
    }

    /// Moves the body for `dt` (s) after the wheels' `twist` (structure frame; through the
    /// payload lag when loaded), given (sin, cos) of its heading now (`turn`).
    #[inline(always)]
    pub(crate) fn follow(&mut self, twist: [f64; 3], dt: f64, turn: (f64, f64)) {
        let (blend, eta) = (self.blend(dt), self.eta);
        for (b, t) in self.body.iter_mut().zip(twist) {
            *b += (eta * t - *b) * blend;
        }
        self.pose = integrate_turned(self.pose, self.body, dt, turn);
    }
}

/// Σω² (rad²/s²) of the `applied` wheel speeds; over none (an empty sum, −0.0) before the first
/// command.
#[inline(always)]
pub(crate) fn power_of(applied: Option<&[f64]>) -> f64 {
    applied.unwrap_or(&[]).iter().map(|w| w * w).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn exact_integration_follows_a_circle() {
        // Body twist (v, 0, w) drives a circle of radius v/w; after a quarter turn from the origin
        // heading +x the pose is (r, r, π/2).
        let (v, w) = (0.05, 0.25);
        let r = v / w;
        let mut p = [0.0; 3];
        let steps = 1000;
        let h = FRAC_PI_2 / w / steps as f64;
        for _ in 0..steps {
            p = integrate(p, [v, 0.0, w], h);
        }
        assert!(
            (p[0] - r).abs() < 1e-12 && (p[1] - r).abs() < 1e-12,
            "{p:?}"
        );
        assert!((p[2] - FRAC_PI_2).abs() < 1e-12);
        let q = integrate([0.0; 3], [v, 0.0, 1e-9], 2.0);
        assert!((q[0] - 0.1).abs() < 1e-12 && q[1].abs() < 1e-9);
    }

    #[test]
    fn the_payload_model_and_the_plant_record() {
        assert_eq!(payload_response(0.0, 6), (0.0, 1.0));
        let (tau, eta) = payload_response(1.2, 6);
        assert!(
            (tau - 0.25 * 1.2 / (6.0 * 0.253)).abs() < 1e-15
                && (eta - (1.0 - 0.2 * 1.2 / 1.98)).abs() < 1e-15
        );
        let pos = [[0.1, 0.0], [-0.05, 0.0866], [-0.05, -0.0866]];
        let s = Structure::new(&pos, &[1.0, 2.5, 0.3], 0.028).unwrap();
        let mut p = KinematicPlant::new(&s, [0.0; 3], 0.0);
        let mut rec = p.blank_step();
        p.step(None, 0.01, &mut rec);
        assert_eq!(p.pose(), [0.0; 3]);
        assert!(rec.power == 0.0 && rec.power.is_sign_negative() && rec.wheels == [0.0; 3]);
        let mut w = [0.0; 3];
        s.wheel_speeds([0.02, 0.0, 0.0], &mut w);
        p.step(Some(&w), 1.0, &mut rec);
        assert!((p.pose()[0] - 0.02).abs() < 1e-15 && p.pose()[1].abs() < 1e-15);
        assert_eq!(rec.power, w.iter().map(|x| x * x).sum::<f64>());
        // Loaded, the body lags: after one step it moves less than the wheels ask.
        let mut heavy = KinematicPlant::new(&s, [0.0; 3], 1.2);
        heavy.step(Some(&w), 0.01, &mut rec);
        assert!(heavy.pose()[0] > 0.0 && heavy.pose()[0] < 0.02 * 0.01 * 0.5);
    }
}
