//! The dynamic plant: a docked structure on rapier2d-f64 with wheel traction and slip, DC gear
//! motors under a 500 Hz speed loop, magnetic docks that can fail, and an optional object that
//! is a real body.
//!
//! The kinematic model takes the twist V = M⁺Ω as given: every heading configuration tracks
//! perfectly, and energy Σω² depends only on the path. This model answers what the
//! optimized headings buy in joules and millimetres. Its pieces:
//!
//! - **Rigid body** ([`structure`]): one rapier body per structure, a compound of one disk
//!   collider per module (diameter d, mass m_module) plus the carried payload as the modules'
//!   footprint shifted by `payload_offset`; gravity is zero in the top-down plane and rapier
//!   integrates the body and its contacts with the object.
//! - **Wheel loads** ([`loads`]): equal vertical springs under the rigid structure, so the loads
//!   N_i balance the weight and its moments about the centre of mass, with the load transfer
//!   of acceleration at `com_height`.
//! - **Wheel–ground** ([`traction`]): wheel i at its module centre drives along
//!   e_i = (cos θ_i, sin θ_i) (structure frame, as in M). Its slip speed is
//!   s_i = R ω_i − e_i·u_i (u_i the ground velocity of the contact point); traction is
//!   F_i = k N_i s_i limited to |F_i| ≤ μ N_i: the small-slip stiffness k (s/m) is the
//!   tyre's and μ only caps the force, so lowering μ changes a run only where a wheel
//!   reaches the cap.
//!   Across e_i the passive rollers roll with resistance c_r N_i · sign_ε(lateral speed).
//!   The traction, the body twist and the wheel speeds are solved together by backward Euler
//!   each 2 ms step, the Coulomb limit by an active set — stable for the stiff law.
//! - **Motors** ([`motor`]): per wheel a DC gear motor (R_a, k_t = k_e, G, η, reflected inertia,
//!   viscous friction, supply voltage) with inductance neglected, under a PI wheel-speed loop
//!   at the motor rate toward the setpoints the structure controller sends. The supply
//!   voltage is the only saturation.
//! - **Docks** ([`docks`]): statics on the dock graph from the wheel, contact and inertial
//!   forces of every module, split over loops by the docks' axial and bending stiffness (an
//!   elastic structure); a dock over 1.29 N tension or 8.39 N·mm bending moment fails: it is
//!   counted, flagged, and the structure stays rigid.
//! - **Object** ([`object`]): a cylinder or convex polygon with mass and regularized Coulomb
//!   ground friction, touching the modules only through rapier contacts.
//! - **Ledger** ([`ledger`]): electrical energy and where it goes — copper, drivetrain, rim work
//!   (slip, rolling resistance, work on the structure), stored wheel energy — closing exactly.
//!
//! What the defaults imply (see the tests): the paper's magnets are weak next to the wheels'
//! μN ≈ 2 N. Driving the 2×3 rectangle on a figure-eight at up to ≈ 0.05 m/s stays below the
//! dock limits; three wheels pushing against each other break a dock at once,
//! and a hexagon ring pushing a 0.3 kg cylinder (μ = 0.4, 1.2 N of friction) overloads its
//! docks while still caging it. The gearbox and axle friction dominate the electrical energy,
//! so the joules track Σω² closely.
//!
//! Plant-shaped API: [`DynamicStructure::new`], then [`DynamicStructure::advance`] once per
//! control period with the wheel-speed setpoints Ω (rad/s); it returns a [`DynamicStep`].
//! Deterministic: rapier's `enhanced-determinism`, no threads, no hash-order dependence; the
//! same inputs give the same bits. Every number lives in [`PhysicsSettings`].

pub mod docks;
pub mod ledger;
pub mod loads;
pub mod motor;
pub mod object;
pub mod settings;
mod step;
pub mod structure;
pub mod traction;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_contact;

pub use docks::DockLoad;
pub use ledger::{DynamicStep, EnergyLedger, PeriodFigures, PhysicsTotals};
pub use object::{ObjectShape, ObjectSpec};
pub use settings::PhysicsSettings;
pub use structure::DynamicStructure;

/// Why a dynamic plant cannot be built or advanced.
#[derive(Debug, thiserror::Error)]
pub enum PhysicsError {
    /// A setting is out of range.
    #[error("physics setting {field}: {message}")]
    Setting {
        /// The field of `PhysicsSettings`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A settings file cannot be read or parsed, or holds a bad value.
    #[error("{file}: {field}: {message}")]
    SettingsFile {
        /// The file.
        file: String,
        /// The field (`.` for the whole file).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The structure is malformed (sizes, overlaps, docks).
    #[error("structure: {message}")]
    Structure {
        /// What is wrong.
        message: String,
    },
    /// The carried payload is heavier than the modules can carry.
    #[error("carried payload {mass} kg must be between 0 and {max} kg (the modules' limit)")]
    Payload {
        /// Requested payload, kg.
        mass: f64,
        /// Largest allowed, kg.
        max: f64,
    },
    /// The object is malformed.
    #[error("object {field}: {message}")]
    Object {
        /// The field of `ObjectSpec`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// An `advance` argument is wrong.
    #[error("advance: {message}")]
    Input {
        /// What is wrong.
        message: String,
    },
}
