//! Controllers (paper §IV): the lone module's Kanayama law ([`module`]) and the structure's PI
//! tracking law in the world frame ([`structure`]), with their gains and input limits.
//!
//! The hierarchy: each lone module follows its own reference with the module controller (before
//! docking); the docked structure follows a 3-DoF reference with [`StructureController`], whose
//! world-frame twist is rotated into the structure frame and mapped to wheel speeds by Ω = M V
//! ([`crate::kinematics`]). This module only computes commands: delays, noise, saturation and the
//! motion they cause are the simulation's ([`crate::sim`]), which uses these laws and never the
//! other way round.

pub mod module;
pub mod structure;

pub use module::{
    ModuleCommand, ModuleController, ModuleGains, ModuleLimits, ModuleReference, UnicycleReference,
    MAX_STEERING_RATE,
};
pub use structure::{PiGains, StructureController};

/// A gain or limit of a controller that is out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A gain is negative or not finite.
    #[error("gain {name} = {value} must be finite and ≥ 0")]
    Gain {
        /// The gain (e.g. "k1", "kp_x").
        name: String,
        /// Its value (1/s, 1/s², 1/m or 1/m² by gain).
        value: f64,
    },
    /// An input limit is not a finite number > 0.
    #[error("{value} must be a finite number > 0")]
    Limit {
        /// The limit as its CLI option ("max-speed", "max-steering-rate").
        name: &'static str,
        /// Its value (m/s or rad/s).
        value: f64,
    },
}

impl ControlError {
    /// The setting to blame, named as its CLI option: "gains" for any gain, else the limit's name.
    pub fn setting(&self) -> &'static str {
        match self {
            ControlError::Gain { .. } => "gains",
            ControlError::Limit { name, .. } => name,
        }
    }
}

/// Ok when `value` is finite and ≥ 0, else the gain error naming `name`.
pub(crate) fn check_gain(name: impl Into<String>, value: f64) -> Result<(), ControlError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ControlError::Gain {
            name: name.into(),
            value,
        })
    }
}
