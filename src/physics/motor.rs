//! The DC gear motor of one wheel and its 500 Hz wheel-speed PI loop.
//!
//! Armature inductance is neglected: for a motor of this class L/R_a is a fraction of a
//! millisecond, below the 2 ms loop period, so the current follows the voltage at once:
//!
//! ```text
//! I = (u − k G ω) / R_a                       (A; k = k_t = k_e, ω the wheel speed)
//! J ω̇ = η G k I − b ω − R F                   (J = J_rotor G² + J_wheel, F the traction)
//! ```
//!
//! Backward Euler over a step h with the voltage u held (zero-order hold) gives, with
//! D = η G² k² / R_a + b the electrical plus viscous damping at the wheel,
//!
//! ```text
//! ω⁺ = a − β F,   a = (J ω / h + η G k u / R_a) / (J / h + D),   β = R / (J / h + D)
//! ```
//!
//! so the end-of-step wheel speed is affine in the traction force: the traction solve uses
//! this to couple the wheels and the body implicitly. The gearbox efficiency η scales the torque
//! reaching the wheel in both directions (a constant-efficiency model: in back-driven operation
//! it under-states the gearbox friction; our runs motor almost all the time).

use super::PhysicsSettings;

/// Constants of one wheel's drive, derived from the settings (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorModel {
    /// Armature resistance R_a, Ω.
    pub resistance: f64,
    /// Torque / back-EMF constant k, N·m/A = V·s/rad.
    pub constant: f64,
    /// Gear ratio G, 1.
    pub gear_ratio: f64,
    /// Gearbox efficiency η, 1.
    pub efficiency: f64,
    /// Inertia reflected to the wheel J = J_rotor G² + J_wheel, kg·m².
    pub inertia: f64,
    /// Viscous friction at the wheel b, N·m·s/rad.
    pub viscous: f64,
    /// Supply voltage (saturation), V.
    pub voltage_limit: f64,
}

impl MotorModel {
    /// The motor model of the settings.
    pub fn from_settings(s: &PhysicsSettings) -> MotorModel {
        MotorModel {
            resistance: s.armature_resistance,
            constant: s.torque_constant,
            gear_ratio: s.gear_ratio,
            efficiency: s.gearbox_efficiency,
            inertia: s.rotor_inertia * s.gear_ratio * s.gear_ratio + s.wheel_inertia,
            viscous: s.viscous_friction,
            voltage_limit: s.supply_voltage,
        }
    }

    /// Wheel torque per volt at stall, η G k / R_a, N·m/V.
    pub fn torque_per_volt(&self) -> f64 {
        self.efficiency * self.gear_ratio * self.constant / self.resistance
    }

    /// Damping at the wheel D = η G² k² / R_a + b, N·m·s/rad.
    pub fn damping(&self) -> f64 {
        self.torque_per_volt() * self.gear_ratio * self.constant + self.viscous
    }

    /// Unloaded wheel speed at voltage `u` (V), rad/s.
    pub fn no_load_speed(&self, u: f64) -> f64 {
        self.torque_per_volt() * u / self.damping()
    }

    /// Wheel speed at the end of a step of `h` s from `omega` rad/s at voltage `u` V with no traction, rad/s.
    pub fn free_speed(&self, omega: f64, u: f64, h: f64) -> f64 {
        (self.inertia * omega / h + self.torque_per_volt() * u)
            / (self.inertia / h + self.damping())
    }

    /// Drop of the end-of-step wheel speed per newton of traction at rim radius `radius` m, rad/(s·N).
    pub fn compliance(&self, radius: f64, h: f64) -> f64 {
        radius / (self.inertia / h + self.damping())
    }

    /// Armature current at voltage `u` V and wheel speed `omega` rad/s, A.
    pub fn current(&self, u: f64, omega: f64) -> f64 {
        (u - self.constant * self.gear_ratio * omega) / self.resistance
    }

    /// Wheel torque delivered by current `i` A, N·m.
    pub fn wheel_torque(&self, i: f64) -> f64 {
        self.efficiency * self.gear_ratio * self.constant * i
    }
}

/// The wheel-speed PI loop: u = k_p e + k_i ∫e dt, clamped to ±V_max, with conditional-integration anti-windup.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpeedLoop {
    /// ∫(ω_ref − ω) dt, rad.
    pub integral: f64,
}

impl SpeedLoop {
    /// The voltage (V) for setpoint `reference` and measured `omega` (rad/s) over a period `h` s.
    ///
    /// The integral is not advanced while the output is saturated in the direction the error
    /// pushes (it would wind up); it is advanced while it helps leave saturation.
    pub fn voltage(
        &mut self,
        reference: f64,
        omega: f64,
        h: f64,
        kp: f64,
        ki: f64,
        limit: f64,
    ) -> f64 {
        let e = reference - omega;
        let trial = self.integral + e * h;
        let u = kp * e + ki * trial;
        if u.abs() <= limit {
            self.integral = trial;
            return u;
        }
        let clamped = u.clamp(-limit, limit);
        if e * clamped < 0.0 {
            self.integral = trial;
        }
        clamped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_motor_matches_its_datasheet_and_reaches_the_paper_speed() {
        let s = PhysicsSettings::default();
        let m = MotorModel::from_settings(&s);
        // No-load ≈ 32 rpm at the output.
        let rpm = m.no_load_speed(s.supply_voltage) * 60.0 / std::f64::consts::TAU;
        assert!((rpm - 32.0).abs() < 1.0, "no-load {rpm} rpm");
        // The paper's v_max = 0.073 m/s at R = 0.028 m is within the no-load speed.
        assert!(m.no_load_speed(s.supply_voltage) * 0.028 > 0.073);
        // Stall current and torque.
        let i = m.current(s.supply_voltage, 0.0);
        assert!((i - 1.6).abs() < 1e-9, "stall {i} A");
        assert!((m.wheel_torque(i) - 0.88).abs() < 0.02);
        // Free-run current ≈ 0.1 A.
        let i0 = m.current(s.supply_voltage, m.no_load_speed(s.supply_voltage));
        assert!((i0 - 0.1).abs() < 0.01, "free-run {i0} A");
    }

    #[test]
    fn backward_euler_step_satisfies_the_wheel_equation() {
        let m = MotorModel::from_settings(&PhysicsSettings::default());
        let (h, omega, u, f, r) = (0.002, 1.3, 4.0, 0.7, 0.028);
        let next = m.free_speed(omega, u, h) - m.compliance(r, h) * f;
        let lhs = m.inertia * (next - omega) / h;
        let rhs = m.wheel_torque(m.current(u, next)) - m.viscous * next - r * f;
        assert!(
            (lhs - rhs).abs() < 1e-12 * lhs.abs().max(1.0),
            "{lhs} vs {rhs}"
        );
    }

    #[test]
    fn speed_loop_saturates_and_does_not_wind_up() {
        let mut l = SpeedLoop::default();
        let u = l.voltage(100.0, 0.0, 0.002, 2.0, 40.0, 6.0);
        assert_eq!(u, 6.0);
        assert_eq!(l.integral, 0.0, "no integration into saturation");
        let u = l.voltage(0.1, 0.0, 0.002, 2.0, 40.0, 6.0);
        assert!(u < 6.0 && u > 0.0);
        assert!(l.integral > 0.0);
    }
}
