//! Plants: what the applied command drives.
//!
//! A structure's plant takes one wheel-speed setpoint per wheel (rad/s) for one control period
//! and reports a [`WheelStep`]: the wheel speeds it actually reached, Σω² of them, the twist they
//! ask for (V = M⁺ω) and, for a dynamic model, [`PlantExtras`]. The engine's energy account and
//! traces read only that record, so a dynamic plant (rigid bodies, traction, motors sub-stepped
//! at the motor rate inside the period) plugs in beside the kinematic one without changing them.
//! A lone module's plant is a unicycle driven by (v m/s, θ̇ rad/s).

mod dynamic;
mod kinematic;
mod unicycle;

pub use crate::physics::PeriodFigures;
pub use dynamic::DynamicPlant;
pub(crate) use kinematic::power_of;
pub use kinematic::{payload_response, KinematicPlant};
pub use unicycle::{integrate_unicycle, UnicyclePlant};

/// What a structure plant reports about one control period.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelStep {
    /// Wheel speeds actually reached during the period, rad/s, one per wheel (the applied
    /// setpoints for the kinematic plant).
    pub wheels: Vec<f64>,
    /// Σ_i ω_i² of those wheel speeds, rad²/s² (−0.0 while no command has arrived).
    pub power: f64,
    /// The twist the wheel speeds produce, V = M⁺ω, structure frame (m/s, m/s, rad/s).
    pub twist: [f64; 3],
    /// Figures only a dynamic plant has (None for the kinematic plant).
    pub extras: Option<PlantExtras>,
}

impl WheelStep {
    /// An empty record for `wheels` wheels.
    pub fn new(wheels: usize) -> WheelStep {
        WheelStep {
            wheels: vec![0.0; wheels],
            power: 0.0,
            twist: [0.0; 3],
            extras: None,
        }
    }
}

/// Per-period figures of a dynamic plant (one control period).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlantExtras {
    /// Energies, peaks, slip and dock counts of the period (see [`PeriodFigures`]).
    pub figures: PeriodFigures,
    /// Motor current per wheel at the end of the period, A.
    pub currents: Vec<f64>,
    /// Slip speed R ω_i − e_i·u_i of each wheel at the end of the period, m/s.
    pub slip_speeds: Vec<f64>,
}
