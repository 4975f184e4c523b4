//! What an aggregation run reports: [`AggregateReport`] (the JSON on stdout) with one part per
//! stage — the placement (headings, cage), the assignment, the docking trips, the stage spans, the
//! clearances and the transport — and [`Outcome`], the report with its [`Timeline`].

use serde::Serialize;

use super::{CageReport, Stage, Timeline};
use crate::sim::stats::DofError;

/// One stage's time span.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageSpan {
    /// The stage (serialized by its lower-case name: approach, reorient or transport).
    pub name: Stage,
    /// Start time, s.
    pub start: f64,
    /// End time, s.
    pub end: f64,
}

/// One module's trip to its slot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DockEvent {
    /// Position in the docking order (0 first).
    pub order: usize,
    /// Module id.
    pub module: String,
    /// Slot (formation module id).
    pub slot: String,
    /// Slots already in place that it docks to (empty for the first).
    pub docked_to: Vec<String>,
    /// Direction of travel of the final approach, rad (world).
    pub approach_heading: f64,
    /// When the module starts to move, s.
    pub start: f64,
    /// When its final approach starts, s.
    pub final_approach: f64,
    /// When it docks, s.
    pub docked: f64,
    /// Length of its planned path, m.
    pub path_length: f64,
    /// Distance from the slot when it docked (closed by the magnets), m.
    pub snap_distance: f64,
}

/// Which slot each module fills.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlotAssignment {
    /// Slot (formation module id).
    pub slot: String,
    /// Module id.
    pub module: String,
    /// Straight-line distance from the module's start to the slot, m.
    pub distance: f64,
}

/// Tracking and energy of the transport stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransportReport {
    /// Trajectory spec.
    pub trajectory: String,
    /// Payload mass, kg.
    pub payload_mass: f64,
    /// Duration, s.
    pub duration: f64,
    /// RMS tracking error over the stage (`{x, y, heading}`: m, m, rad).
    pub rms_error: DofError,
    /// Largest |error| (`{x, y, heading}`: m, m, rad).
    pub max_error: DofError,
    /// |error| at the end (`{x, y, heading}`: m, m, rad).
    pub final_error: DofError,
    /// E = Σ_steps Σ_i ω_i² Δt, rad²/s.
    pub energy: f64,
    /// Largest |ω_i|, rad/s.
    pub max_wheel_speed: f64,
    /// Share of steps whose wheel command was scaled down by the saturation.
    pub saturated_fraction: f64,
    /// The dynamic model's figures (None, and no keys, under the kinematic model).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub physics: Option<TransportPhysics>,
}

/// What the transport stage measures under the dynamic model (keys beside the kinematic ones).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransportPhysics {
    /// The plant model, "dynamic".
    pub model: &'static str,
    /// Whether the object's centre left the cage at some recorded step (see
    /// [`super::transport_dynamic`]).
    pub object_escaped: bool,
    /// Largest distance of the object's centre from the structure origin, m.
    pub object_max_offset: f64,
    /// The offset beyond which the object counts as escaped, m.
    pub escape_distance: f64,
    /// The object's ground friction coefficient, 1.
    pub object_friction: f64,
    /// Deepest resting contact of a module in the object, m (counted as touching up to
    /// [`super::CONTACT_TOLERANCE`]).
    pub contact_penetration: f64,
    /// Docks that broke during the stage (the structure is kept rigid), count.
    pub dock_failures: usize,
    /// Electrical energy drawn by the motors, J.
    pub electrical_energy: f64,
    /// Energy lost in the armature resistances, J.
    pub copper_loss: f64,
    /// Share of wheel sub-steps spent sliding, 0..1.
    pub slip_fraction: f64,
}

/// Where the smallest clearance occurred.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClearanceAt {
    /// Clearance, m.
    pub clearance: f64,
    /// Time, s.
    pub t: f64,
    /// The two things (module ids or "object").
    pub between: [String; 2],
}

/// The aggregation report (JSON on stdout).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AggregateReport {
    /// Formation name.
    pub formation: String,
    /// Slots in the formation.
    pub slots: usize,
    /// Lone modules available.
    pub modules: usize,
    /// Object spec.
    pub object: String,
    /// Object pose at the start (x m, y m, ψ rad): the trajectory's initial pose.
    pub object_start: [f64; 3],
    /// Whether the object is caged (always true in a report: an uncaged object is an error).
    pub caged: bool,
    /// The caging check.
    pub cage: CageReport,
    /// Wheel headings used, rad, structure frame (optimized, possibly turned by π).
    pub headings: Vec<f64>,
    /// "file" or "optimized".
    pub headings_source: String,
    /// f = cond(M) + σ_max² of the headings.
    pub objective: f64,
    /// cond(M).
    pub cond: f64,
    /// The assignment, one entry per slot.
    pub assignment: Vec<SlotAssignment>,
    /// Σ distances of the assignment, m.
    pub assignment_distance: f64,
    /// The trips, in docking order.
    pub docking: Vec<DockEvent>,
    /// Stage spans, one per [`Stage`] in [`Stage::ALL`] order.
    pub stages: Vec<StageSpan>,
    /// Smallest clearance over all module pairs and module–object pairs, all steps, m (docked
    /// contacts count, so ≈ 0 once two modules dock).
    pub min_clearance: f64,
    /// Smallest clearance over module pairs not docked to each other and between the object and
    /// modules not yet in their slots, m: the collision margin of the run.
    pub min_clearance_undocked: ClearanceAt,
    /// No overlap deeper than [`super::OVERLAP_TOLERANCE`] at any step.
    pub overlap_free: bool,
    /// Largest base motion during the reorientation stage, m (0: the bases stay put).
    pub reorient_base_motion: f64,
    /// Largest wheel heading error left after the reorientation, rad.
    pub reorient_residual: f64,
    /// The transport stage.
    pub transport: TransportReport,
    /// Total simulated time, s.
    pub duration: f64,
    /// Control steps simulated.
    pub steps: usize,
    /// Wall-clock time of the run, s.
    pub elapsed_s: f64,
}

/// The result of [`super::run`].
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The report.
    pub report: AggregateReport,
    /// The per-step timeline.
    pub timeline: Timeline,
}

impl AggregateReport {
    /// The time span of `stage`, s (None if the run has none).
    pub fn span(&self, stage: Stage) -> Option<&StageSpan> {
        self.stages.iter().find(|s| s.name == stage)
    }

    /// How long `stage` took, s (0 if the run has no span for it).
    pub fn stage_duration(&self, stage: Stage) -> f64 {
        self.span(stage).map_or(0.0, |s| s.end - s.start)
    }
}
