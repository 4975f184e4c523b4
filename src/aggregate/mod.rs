//! Aggregation around an object (paper §VI, Case 3, Fig. 3): lone modules drive to the slots of a
//! target formation placed around the object, dock one by one, turn their wheels to the optimized
//! headings without moving, and the docked structure carries the caged object along a trajectory.
//!
//! [`run`] is a pipeline of stages over one shared [`World`] (the modules' poses, the clock, the
//! clearance tracker, the recorded frames); each stage lives in its own module and returns its
//! part of the [`AggregateReport`]:
//!
//! 1. [`mod@place`]: the wheel headings (the formation's own, or [`crate::optimize::optimize`]'s
//!    when it has none), the caging check ([`cage`]: the object, at the structure origin, must fit
//!    and be unable to escape), and the formation's origin on the trajectory's initial pose;
//! 2. [`mod@assign`]: which module fills which slot (the Hungarian method on travel distance);
//! 3. [`mod@approach`]: one module at a time drives around the others on a planned path
//!    ([`plan`]), the last [`FINAL_APPROACH`] straight in along the docking face normal, and docks
//!    within [`DOCK_ALIGN_RANGE`];
//! 4. [`mod@reorient`]: every wheel turns on the spot to its optimized heading, the bases fixed;
//! 5. [`mod@transport`]: the structure carries the object along the trajectory.
//!
//! Place and assign take no simulated time; the other three are the timed [`Stage`]s, one span
//! each in the report, and they record a [`Frame`] per control step into the [`Timeline`].
//! Every recorded step measures the clearance between every pair of modules and between every
//! module and the object (modules are disks of diameter d); [`AggregateReport::min_clearance`] is
//! the smallest, and an overlap deeper than [`OVERLAP_TOLERANCE`] clears
//! [`AggregateReport::overlap_free`].

pub mod approach;
pub mod assign;
pub mod cage;
pub mod object;
pub mod place;
pub mod plan;
pub mod plot;
pub mod reorient;
pub mod report;
pub mod start;
pub mod timeline;
pub mod transport;
pub mod transport_dynamic;
pub mod world;

use crate::clock::Instant;
use crate::math;

use serde::Serialize;

pub use assign::{assign, Assignment, SlotPlan};
pub use cage::{check_cage, CageReport};
pub use object::Object;
pub use report::{
    AggregateReport, ClearanceAt, DockEvent, Outcome, SlotAssignment, StageSpan, TransportPhysics,
    TransportReport,
};
pub use start::{random_start, read_start_file, validate_start, StartPose, StartSpec};
pub use timeline::{Frame, Phase, Timeline};
pub use world::{ClearanceTracker, World};

use crate::control::module::ModuleController;
use crate::formation::Formation;
use crate::sim::{PlantModel, SimError};
use crate::trajectory::Trajectory;

/// Docking align range, m (paper Table I): a module that stops this close to its slot is pulled in.
pub use crate::params::DOCK_ALIGN_RANGE;
/// Length of the straight final approach along the docking face normal, m.
pub const FINAL_APPROACH: f64 = 0.06;
/// Clearance the free-space paths keep from other modules and the object, m.
pub const SAFETY_MARGIN: f64 = 0.02;
/// Depth of interpenetration counted as an overlap, m (0.1 mm: rounding and docking contact).
pub const OVERLAP_TOLERANCE: f64 = 1e-4;
/// Time a module holds still after its reference stops, before docking or the next stage, s.
pub const SETTLE_TIME: f64 = 1.0;
/// Gap the final approach leaves before the magnets close it, m: with the 20 ms command delay a
/// module runs on about v·delay = 0.02 m/s × 0.02 s = 0.4 mm after its reference stops, so
/// aiming at contact would press into the neighbour; 3 mm is well inside the align range.
pub const DOCK_STANDOFF: f64 = 0.003;
/// Penetration of a docked module into the object that the dynamic transport counts as a
/// resting contact, not an overlap, m (rapier's contacts settle a fraction of a millimetre deep).
pub const CONTACT_TOLERANCE: f64 = 5e-4;
/// Default Coulomb friction coefficient between the object and the ground (dynamic model), 1.
pub const DEFAULT_OBJECT_FRICTION: f64 = 0.4;

/// Why an aggregation cannot run.
#[derive(Debug, thiserror::Error)]
pub enum AggregateError {
    /// The object spec is malformed.
    #[error("object \"{spec}\": {message}")]
    Object {
        /// The spec as given.
        spec: String,
        /// What is wrong.
        message: String,
    },
    /// The start spec is malformed.
    #[error("start \"{spec}\": {message}")]
    StartSpec {
        /// The spec as given.
        spec: String,
        /// What is wrong.
        message: String,
    },
    /// The start file is malformed.
    #[error("{file}: field `{field}`: {message}")]
    StartFile {
        /// The file.
        file: String,
        /// JSON path of the field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// Two start modules, or a module and the object, overlap.
    #[error("{origin}: {what} overlap: {distance:.4} m apart, at least {needed:.4} m needed")]
    StartOverlap {
        /// Where the starts came from.
        origin: String,
        /// The two things that overlap.
        what: String,
        /// Their centre distance (module–object: distance to the object's boundary), m.
        distance: f64,
        /// The least distance without overlap, m.
        needed: f64,
    },
    /// Fewer lone modules than slots in the formation.
    #[error("{modules} modules cannot fill the {slots} slots of the formation")]
    TooFewModules {
        /// Lone modules available.
        modules: usize,
        /// Slots to fill.
        slots: usize,
    },
    /// The formation does not cage the object.
    #[error("{formation} does not cage {object}: {reason}")]
    NotCaged {
        /// Formation name.
        formation: String,
        /// Object spec.
        object: String,
        /// Why not.
        reason: String,
    },
    /// No module can reach any open slot.
    #[error("slot {slot} cannot be reached by module {module}: {reason}")]
    Unreachable {
        /// Slot (formation module id).
        slot: String,
        /// Module id.
        module: String,
        /// What blocks it.
        reason: String,
    },
    /// A module stopped too far from its slot to dock.
    #[error("module {module} stopped {distance:.4} m from slot {slot}, beyond the docking align range of {DOCK_ALIGN_RANGE} m")]
    DockFailed {
        /// Module id.
        module: String,
        /// Slot id.
        slot: String,
        /// Distance from the slot, m.
        distance: f64,
    },
    /// A setting is out of range.
    #[error("{field}: {message}")]
    Config {
        /// The setting (CLI option name without dashes).
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The transport simulation refused the structure or its settings.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// An internal inconsistency (a bug).
    #[error("internal error: {0}")]
    Internal(String),
}

/// Settings of [`run`].
#[derive(Debug, Clone)]
pub struct AggregateSettings {
    /// Control period of every stage, s (default 0.01).
    pub dt: f64,
    /// Command delay of every controller, s (default 0.02, the paper's 20 ms).
    pub delay: f64,
    /// Payload mass carried during transport, kg (default 0.3).
    pub payload_mass: f64,
    /// Transport duration, s (None: the trajectory's natural length).
    pub transport_duration: Option<f64>,
    /// Clearance kept by the free-space paths, m (default [`SAFETY_MARGIN`]).
    pub margin: f64,
    /// The module controller (gains and limits).
    pub controller: ModuleController,
    /// Heading optimizer settings, used when the formation has no headings.
    pub optimizer: crate::optimize::OptimizeSettings,
    /// Seed of the transport simulation's noise (no noise by default).
    pub seed: u64,
    /// Plant of the transport stage: kinematic (payload lag model) or dynamic (the object is a
    /// rapier body of mass `payload_mass` pushed by the modules; see [`transport_dynamic`]).
    pub model: PlantModel,
    /// The object's Coulomb ground friction coefficient under the dynamic model, 1.
    pub object_friction: f64,
}

impl Default for AggregateSettings {
    fn default() -> Self {
        AggregateSettings {
            dt: crate::params::DEFAULT_DT,
            delay: crate::params::DEFAULT_DELAY,
            payload_mass: 0.3,
            transport_duration: None,
            margin: SAFETY_MARGIN,
            controller: ModuleController::default(),
            optimizer: crate::optimize::OptimizeSettings::default(),
            seed: crate::optimize::DEFAULT_SEED,
            model: PlantModel::Kinematic,
            object_friction: DEFAULT_OBJECT_FRICTION,
        }
    }
}

impl AggregateSettings {
    /// Checks every setting; the error names it and says what is wrong.
    pub fn validate(&self) -> Result<(), AggregateError> {
        let bad = |field: &'static str, v: f64, want: &str| AggregateError::Config {
            field,
            message: format!("{v} must be {want}"),
        };
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= crate::params::MAX_DT) {
            return Err(bad("dt", self.dt, "in (0, 0.1] s"));
        }
        if !(self.delay.is_finite() && (0.0..=1.0).contains(&self.delay)) {
            return Err(bad("delay", self.delay, "in [0, 1] s"));
        }
        if !(self.payload_mass.is_finite() && self.payload_mass >= 0.0) {
            return Err(bad("payload", self.payload_mass, "a finite mass ≥ 0 kg"));
        }
        if !(self.object_friction.is_finite() && self.object_friction >= 0.0) {
            return Err(bad(
                "object-friction",
                self.object_friction,
                "a finite number ≥ 0",
            ));
        }
        if self.model.dynamic_settings().is_some() && self.payload_mass <= 0.0 {
            return Err(bad(
                "payload",
                self.payload_mass,
                "> 0 kg under the dynamic model (it is the object's mass)",
            ));
        }
        self.model
            .validate(self.dt)
            .map_err(|e| AggregateError::Config {
                field: "physics",
                message: e.to_string(),
            })?;
        if let Some(d) = self.transport_duration {
            if !(d.is_finite() && d > 0.0 && d <= 1e5) {
                return Err(bad("duration", d, "in (0, 1e5] s"));
            }
        }
        if !(self.margin.is_finite() && (0.0..=0.5).contains(&self.margin)) {
            return Err(bad("margin", self.margin, "in [0, 0.5] m"));
        }
        self.controller
            .gains
            .validate()
            .map_err(|e| AggregateError::Config {
                field: "gains",
                message: e.to_string(),
            })
    }
}

/// A stage that takes simulated time, in the order the pipeline runs them; each has one span in
/// [`AggregateReport::stages`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Stage {
    /// The modules drive to their slots one at a time and dock.
    Approach,
    /// The wheels turn to the optimized headings.
    Reorient,
    /// The structure carries the object along the trajectory.
    Transport,
}

impl Stage {
    /// Every timed stage, in run order.
    pub const ALL: [Stage; 3] = [Stage::Approach, Stage::Reorient, Stage::Transport];

    /// Lower-case name used in reports and plots.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Approach => "approach",
            Stage::Reorient => "reorient",
            Stage::Transport => "transport",
        }
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Where the structure starts: the trajectory's initial pose (x m, y m, ψ rad).
pub fn object_start(trajectory: &Trajectory) -> [f64; 3] {
    trajectory.sample(0.0).pose
}

/// The formation's module centres in the world when assembled at `pose` (x m, y m, ψ rad).
pub fn slot_positions(formation: &Formation, pose: [f64; 3]) -> Vec<[f64; 2]> {
    formation
        .positions()
        .iter()
        .map(|&r| crate::kinematics::structure_point_to_world(pose, r))
        .collect()
}

/// The start poses of `spec`: read from the file, or random in an annulus from 0.15 m outside the
/// assembled formation, 0.15 m apart (n defaults to one module per slot).
pub fn resolve_start(
    spec: &StartSpec,
    formation: &Formation,
    trajectory: &Trajectory,
) -> Result<Vec<StartPose>, AggregateError> {
    match spec {
        StartSpec::File(p) => read_start_file(p),
        StartSpec::Random { seed, n } => {
            let n = n.unwrap_or(formation.len());
            let reach = formation
                .positions()
                .iter()
                .map(|r| math::hypot(r[0], r[1]))
                .fold(0.0, f64::max);
            let d = formation.module_diameter;
            let inner = reach + 0.5 * d + 0.15 + 0.5 * d;
            let spacing = d + 0.05;
            // Room for n modules at about four times their own area each.
            let area = 4.0 * n as f64 * spacing * spacing;
            let outer = (inner * inner + area / std::f64::consts::PI)
                .sqrt()
                .max(inner + 0.4);
            let p = object_start(trajectory);
            random_start(n, *seed, [p[0], p[1]], inner, outer, spacing)
        }
    }
}

/// Runs the whole aggregation, stage after stage (see the module docs).
pub fn run(
    formation: &Formation,
    object: &Object,
    starts: &[StartPose],
    trajectory: &Trajectory,
    settings: &AggregateSettings,
) -> Result<Outcome, AggregateError> {
    let clock = Instant::now();
    settings.validate()?;
    let mut world = World::new(formation, object, starts, trajectory, settings);
    let placement = place::place(&world)?;
    let plan = assign::assign_slots(&world, &placement)?;
    let docking = approach::approach(&mut world, &placement, &plan)?;
    let reoriented = reorient::reorient(&mut world, &placement, &plan);
    let carried = transport::transport(&mut world, &plan, &reoriented, &placement.cage)?;
    let mut report = AggregateReport {
        formation: formation.name.clone(),
        slots: formation.len(),
        modules: starts.len(),
        object: object.spec(),
        object_start: placement.origin,
        caged: placement.cage.caged,
        cage: placement.cage.clone(),
        headings: reoriented.headings,
        headings_source: placement.source.into(),
        objective: carried.objective,
        cond: carried.cond,
        assignment: plan.entries(&placement.slot_ids, &world.ids),
        assignment_distance: plan.total,
        docking,
        stages: world.spans.clone(),
        min_clearance: world.clearance.min_all,
        overlap_free: world.clearance.overlap_free(),
        min_clearance_undocked: world.clearance.min_undocked.clone(),
        reorient_base_motion: reoriented.base_motion,
        reorient_residual: reoriented.residual,
        transport: carried.report,
        duration: world.spans.last().map_or(0.0, |s| s.end),
        steps: world.steps,
        elapsed_s: 0.0,
    };
    let timeline = world.into_timeline(plan.slot_names(&placement.slot_ids));
    report.elapsed_s = clock.elapsed().as_secs_f64();
    Ok(Outcome { report, timeline })
}

#[cfg(test)]
mod tests;
