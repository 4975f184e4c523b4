//! Fixed-step simulation: the docked structure under the structure controller, a lone module
//! under the module controller, and the energy check.
//!
//! Every run goes through one loop, [`engine::run`]: it samples the reference, measures the pose
//! with seeded noise ([`signals`]), lets a controller compute a command, saturates and delays it,
//! drives a [`plant`] for one control period and keeps the error statistics ([`stats`]); the
//! [`engine`] docs give the timing convention (a structure on the kinematic plant with an exact
//! measurement and no time series takes a tighter loop with the same operations, `kinematic_run`,
//! the same report bit for bit). Two runs use it:
//! - [`simulate`]: the PI structure controller, Ω = M V for a [`Structure`] (M, M⁺, σ for one
//!   heading vector), all wheels scaled together under saturation, the kinematic plant V = M⁺Ω
//!   (with the payload lag) integrated exactly on SE(2), and the [`energy`] account: the paper's
//!   indicator E = Σ_steps Σ_i ω_i² Δt and the per-step bound Σω² ≤ σ_max²‖V‖²; with
//!   [`PlantModel::Dynamic`] in the settings the same run drives [`plant::DynamicPlant`] (the
//!   rapier2d model of [`crate::physics`]) instead, see [`model`];
//! - [`simulate_module`]: Kanayama's law for a lone module, each input clipped, a unicycle plant;
//!   [`ModuleSim`] is the same pieces stepped by a caller that moves several modules at once.
//!
//! [`energy_check`] is the check `optimize` records beside θ; [`compare`] runs one task under
//! several heading configurations (the paper's Fig. 4 study).

pub mod compare;
pub mod energy;
pub mod energy_check;
pub mod engine;
mod kinematic_pair;
mod kinematic_run;
pub mod model;
mod module_run;
pub mod plant;
pub(crate) mod settings;
pub mod signals;
pub mod stats;
mod structure;
mod structure_run;
mod trace;
pub use trace::energy_columns;

pub use crate::params::{
    MAX_RECORDED_STEPS, MAX_STEPS, MODULE_MASS, MODULE_MAX_PAYLOAD, PAYLOAD_LAG, PAYLOAD_SPEED_LOSS,
};
pub use model::{DynamicModel, PlantModel};
pub use module_run::{
    simulate_module, ModuleError, ModuleReport, ModuleSettings, ModuleSim, ModuleTrace,
};
pub use plant::{integrate_unicycle, payload_response};
pub use signals::Gaussian;
pub use stats::{DofError, ErrorStats};
pub use structure::{bound_tolerance, Structure, StructureBody, MAX_SIMULATED_COND};
pub use structure_run::{
    simulate, simulate_on, simulate_sampled, simulate_together, ReferenceTable, SimReport,
    SimSettings, SimTrace,
};

/// Why a simulation cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The formation has no (or not every) wheel heading.
    #[error("the formation has no wheel headings (run `omniform optimize` first, or give every module a \"heading\")")]
    NoHeadings,
    /// A heading is not a finite number (radians).
    #[error("the heading of module {index} is not a finite number ({value}): the headings were not computed")]
    NonFiniteHeading {
        /// Module index.
        index: usize,
        /// The heading value, radians.
        value: f64,
    },
    /// The headings make M so ill-conditioned that the least-squares twist, and with it the energy
    /// bound, cannot be computed reliably (docs/design.md#controllers-and-the-energy-bound).
    #[error(
        "the headings are near-singular: cond(M) = {cond:.3e} exceeds {limit:.0e}, beyond which the \
         twist V = M⁺Ω the wheels produce is lost to rounding; choose better conditioned headings \
         (`omniform optimize`)"
    )]
    NearSingular {
        /// cond(M) of the headings.
        cond: f64,
        /// The largest cond a simulation accepts ([`structure::MAX_SIMULATED_COND`]).
        limit: f64,
    },
    /// The headings make M rank-deficient.
    #[error(
        "M has rank {rank} < 3 with these headings (σ_min = {sigma_min:.3e}, σ_max = {sigma_max:.3e} 1/m): \
         the structure cannot follow a 3-DoF path"
    )]
    RankDeficient {
        /// Numerical rank of M.
        rank: usize,
        /// Smallest singular value, 1/m.
        sigma_min: f64,
        /// Largest singular value, 1/m.
        sigma_max: f64,
    },
    /// The dynamic model's settings or plant are invalid.
    #[error(transparent)]
    Physics(#[from] crate::physics::PhysicsError),
    /// A configuration value is out of range.
    #[error("{field}: {message}")]
    Config {
        /// The setting (CLI option name without dashes).
        field: &'static str,
        /// What is wrong.
        message: String,
    },
}
