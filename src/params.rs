//! The one home of the physical constants and the simulation defaults.
//!
//! Two kinds of numbers live here, and each doc says which it is:
//! - **paper**: the module's data sheet (Table I of Wang, Su et al.), in SI units;
//! - **ours**: choices this crate makes where the paper gives no figure (simulation defaults, step
//!   limits, the payload model).
//!
//! Every fixed-step run (structure, lone module, aggregation) takes its control period, command
//! delay and step limits from here, and every run refuses a control period above [`MAX_DT`].

/// Module "diameter": the center-to-center distance of two docked modules, m (paper).
pub const MODULE_DIAMETER: f64 = 0.100;
/// Omni-wheel radius R, m (paper).
pub const WHEEL_RADIUS: f64 = 0.028;
/// Top linear speed of a module's wheel v_max, m/s (paper); ω_max = v_max / R ≈ 2.607 rad/s.
pub const MAX_LINEAR_SPEED: f64 = 0.073;
/// Mass of one module, kg (paper).
pub const MODULE_MASS: f64 = 0.253;
/// Largest payload one module is rated to carry, kg (paper).
pub const MODULE_MAX_PAYLOAD: f64 = 0.330;
/// Tensile force of a docking magnet pair, N (paper).
pub const MAGNET_TENSILE_FORCE: f64 = 1.29;
/// Shear torque a docking magnet pair holds, N·m (paper: 8.39 N·mm).
pub const MAGNET_SHEAR_TORQUE: f64 = 8.39e-3;
/// Docking align range: a module this close to its slot is pulled in by the magnets, m (paper).
pub const DOCK_ALIGN_RANGE: f64 = 0.010;
/// Communication delay between a command and its effect at the wheels, s (paper: 20 ms).
pub const COMMUNICATION_DELAY: f64 = 0.02;
/// Rate of the wheel motors' own speed loop, Hz (paper: 500 Hz, a 2 ms sub-step).
pub const MOTOR_CONTROL_RATE: f64 = 500.0;
/// Rate of the motion capture and of the controllers that use it, Hz (paper: 100 Hz).
pub const CONTROL_RATE: f64 = 100.0;

/// Default control period, s (ours: one motion-capture frame, 1 / [`CONTROL_RATE`] = 10 ms).
pub const DEFAULT_DT: f64 = 0.01;
/// Default command delay, s (ours: the paper's [`COMMUNICATION_DELAY`], two control periods).
pub const DEFAULT_DELAY: f64 = COMMUNICATION_DELAY;
/// Default simulated time of a run when nothing else sets it, s (ours).
pub const DEFAULT_DURATION: f64 = 60.0;
/// Largest control period any run accepts, s (ours).
///
/// The rule: a step must stay well below the fastest closed-loop time constant so that holding a
/// command for one step (and integrating it exactly) is a faithful model. The default structure
/// gains give a 1 s error time constant and the module law's cross-track mode has ω_n ≈ 1.2 rad/s,
/// so 0.1 s (ten times the paper's control period, a tenth of the fastest time constant) is the
/// coarsest step that still resolves them.
pub const MAX_DT: f64 = 0.1;
/// Most control steps of one run (duration / dt), ours: bounds the run time.
pub const MAX_STEPS: f64 = 1e8;
/// Most control steps when the time series is kept, ours: ≈ 5.5 h at 100 Hz, ~0.3 GB for six
/// wheels.
pub const MAX_RECORDED_STEPS: f64 = 2e6;
/// Fraction of a lone-module run left out of its error statistics (the initial transient), ours.
pub const SETTLING_FRACTION: f64 = 0.2;

/// Payload lag time constant per unit payload-to-structure mass ratio, s (ours, not the paper's).
pub const PAYLOAD_LAG: f64 = 0.25;
/// Speed loss when every module carries its rated payload, dimensionless (ours, not the paper's).
pub const PAYLOAD_SPEED_LOSS: f64 = 0.2;

// The default period is one every run accepts.
const _: () = assert!(DEFAULT_DT <= MAX_DT);

/// ω_max = v_max / R for a wheel of radius `wheel_radius` (m): the largest wheel speed, rad/s.
pub fn max_wheel_speed(wheel_radius: f64) -> f64 {
    MAX_LINEAR_SPEED / wheel_radius
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_follow_the_paper_rates() {
        assert_eq!(DEFAULT_DT, 1.0 / CONTROL_RATE);
        assert_eq!((DEFAULT_DELAY / DEFAULT_DT).round(), 2.0);
        // The motor loop sub-steps a control period a whole number of times.
        assert_eq!(MOTOR_CONTROL_RATE / CONTROL_RATE, 5.0);
        assert!((max_wheel_speed(WHEEL_RADIUS) - 2.607142857142857).abs() < 1e-12);
        assert!((MAGNET_SHEAR_TORQUE * 1e3 - 8.39).abs() < 1e-12);
    }
}
