//! Aggregation around an object (paper §VI, Case 3, Fig. 3): lone modules drive to the slots of a
//! target formation placed around the object, dock one by one, turn their wheels to the optimized
//! headings without moving, and the docked structure carries the caged object along a trajectory.
//!
//! [`run`] does it all and returns an [`Outcome`] (a serializable [`Report`] and the per-step
//! [`Timeline`]):
//!
//! 1. headings: the formation's own, or [`crate::optimize::optimize`]'s when it has none;
//! 2. caging ([`cage`]): the object, at the structure origin, must fit and be unable to escape;
//! 3. placement: the formation's origin at the trajectory's initial position, its axes at the
//!    initial heading ψ(0), so the structure starts on its reference;
//! 4. assignment ([`mod@assign`]): the Hungarian method on straight-line travel distance;
//! 5. approach ([`plan`]): one module at a time, in an order that keeps the structure connected
//!    (each new module docks to one already in place; inner slots first, then the nearest), every
//!    module driving around the others and the object on an A* path, then straight in along the
//!    docking face normal (the sum of the normals of the faces it docks to) for the last
//!    [`FINAL_APPROACH`], tracked by the module controller ([`crate::control::module`]). It docks
//!    when it stops within the docking align range ([`DOCK_ALIGN_RANGE`], paper Table I), the magnets
//!    pulling it onto the slot;
//! 6. reorientation: every wheel turns on the spot to its optimized heading (or that plus π, whichever
//!    is nearer: the same M up to a row sign), the bases do not move;
//! 7. transport: [`crate::sim::simulate`] with the structure controller and the payload model
//!    ([`crate::sim::payload_response`]).
//!
//! Every step of every stage measures the clearance between every pair of modules and between
//! every module and the object (modules are disks of diameter d); [`Report::min_clearance`] is the
//! smallest, and an overlap deeper than [`OVERLAP_TOLERANCE`] clears [`Report::overlap_free`].

pub mod assign;
pub mod cage;
pub mod object;
pub mod plan;
pub mod plot;
pub mod start;

use std::time::Instant;

use serde::Serialize;

pub use assign::{assign, Assignment};
pub use cage::{check_cage, CageReport};
pub use object::Object;
pub use start::{random_start, read_start_file, validate_start, StartPose, StartSpec};

use crate::control::module::{ModuleController, ModuleReference};
use crate::formation::Formation;
use crate::sim::{ModuleSim, SimError, SimSettings, Structure};
use crate::trajectory::{wrap_angle, Trajectory};
use plan::{ApproachPlan, Disk};

/// Docking align range, m (paper Table I): a module that stops this close to its slot is pulled in.
pub const DOCK_ALIGN_RANGE: f64 = 0.010;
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
pub struct Options {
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
    pub optimizer: crate::optimize::Options,
    /// Seed of the transport simulation's noise (no noise by default).
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            dt: 0.01,
            delay: 0.02,
            payload_mass: 0.3,
            transport_duration: None,
            margin: SAFETY_MARGIN,
            controller: ModuleController::default(),
            optimizer: crate::optimize::Options::default(),
            seed: crate::optimize::DEFAULT_SEED,
        }
    }
}

impl Options {
    /// Checks every setting; the error names it and says what is wrong.
    pub fn validate(&self) -> Result<(), AggregateError> {
        let bad = |field: &'static str, v: f64, want: &str| AggregateError::Config {
            field,
            message: format!("{v} must be {want}"),
        };
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 0.1) {
            return Err(bad("dt", self.dt, "in (0, 0.1] s"));
        }
        if !(self.delay.is_finite() && (0.0..=1.0).contains(&self.delay)) {
            return Err(bad("delay", self.delay, "in [0, 1] s"));
        }
        if !(self.payload_mass.is_finite() && self.payload_mass >= 0.0) {
            return Err(bad("payload", self.payload_mass, "a finite mass ≥ 0 kg"));
        }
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

/// The stage a frame belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Stage {
    /// A module drives through free space towards its slot.
    Approach,
    /// A module's final approach along the docking face normal.
    Dock,
    /// The wheels turn to the optimized headings.
    Reorient,
    /// The structure carries the object along the trajectory.
    Transport,
}

impl Stage {
    /// Lower-case name used in reports and plots.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Approach => "approach",
            Stage::Dock => "dock",
            Stage::Reorient => "reorient",
            Stage::Transport => "transport",
        }
    }
}

/// Every module's pose at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Time, s.
    pub t: f64,
    /// Stage at this instant.
    pub stage: Stage,
    /// The module that moves (approach and dock stages), index into [`Timeline::ids`].
    pub moving: Option<usize>,
    /// Pose of every module (x m, y m, wheel heading rad, world frame).
    pub poses: Vec<[f64; 3]>,
    /// The object's pose (x m, y m, ψ rad).
    pub object: [f64; 3],
}

/// The whole run, one frame per control step (and one at t = 0).
#[derive(Debug, Clone)]
pub struct Timeline {
    /// Module ids (start order).
    pub ids: Vec<String>,
    /// Slot (formation module id) each module fills, if any.
    pub slots: Vec<Option<String>>,
    /// When each module docked, s (None: it never moves).
    pub docked_at: Vec<Option<f64>>,
    /// Docked centre distance d, m.
    pub diameter: f64,
    /// The object.
    pub object: Object,
    /// The frames.
    pub frames: Vec<Frame>,
}

impl Timeline {
    /// Indices of frames about `every` s apart, the first and the last included.
    pub fn sampled_indices(&self, every: f64) -> Vec<usize> {
        let mut out = Vec::new();
        let mut next = f64::NEG_INFINITY;
        for (k, f) in self.frames.iter().enumerate() {
            if f.t >= next - 1e-9 {
                out.push(k);
                next = f.t + every;
            }
        }
        let last = self.frames.len().saturating_sub(1);
        if out.last().is_some_and(|&k| k != last) {
            out.push(last);
        }
        out
    }

    /// Frames about `every` s apart (and the last one), for output.
    pub fn sampled(&self, every: f64) -> Vec<&Frame> {
        self.sampled_indices(every)
            .into_iter()
            .map(|k| &self.frames[k])
            .collect()
    }

    /// The timeline as JSON with frames about `every` s apart: ids, slots, diameter, object spec
    /// and `frames: [{t, stage, moving, poses: [[x, y, theta], ...], object: [x, y, psi]}]`.
    pub fn to_json(&self, every: f64) -> String {
        let frames: Vec<serde_json::Value> = self
            .sampled(every)
            .into_iter()
            .map(|f| {
                serde_json::json!({
                    "t": f.t,
                    "stage": f.stage.name(),
                    "moving": f.moving.map(|m| self.ids[m].clone()),
                    "poses": f.poses,
                    "object": f.object,
                })
            })
            .collect();
        let v = serde_json::json!({
            "units": {"t": "s", "x": "m", "y": "m", "theta": "rad", "psi": "rad"},
            "ids": self.ids,
            "slots": self.slots,
            "module_diameter": self.diameter,
            "object": self.object.spec(),
            "frame_interval": every,
            "frames": frames,
        });
        let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
        s.push('\n');
        s
    }
}

/// One stage's time span.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageSpan {
    /// Stage name: approach, reorient or transport.
    pub name: String,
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
    /// RMS tracking error over the stage (x m, y m, ψ rad).
    pub rms_error: [f64; 3],
    /// Largest |error| (x m, y m, ψ rad).
    pub max_error: [f64; 3],
    /// |error| at the end (x m, y m, ψ rad).
    pub final_error: [f64; 3],
    /// E = Σ_steps Σ_i ω_i² Δt, rad²/s.
    pub energy: f64,
    /// Largest |ω_i|, rad/s.
    pub max_wheel_speed: f64,
    /// Share of steps whose wheel command was scaled down by the saturation.
    pub saturated_fraction: f64,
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
pub struct Report {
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
    /// Stage spans: approach, reorient, transport.
    pub stages: Vec<StageSpan>,
    /// Smallest clearance over all module pairs and module–object pairs, all steps, m (docked
    /// contacts count, so ≈ 0 once two modules dock).
    pub min_clearance: f64,
    /// Smallest clearance over module pairs not docked to each other and between the object and
    /// modules not yet in their slots, m: the collision margin of the run.
    pub min_clearance_undocked: ClearanceAt,
    /// No overlap deeper than [`OVERLAP_TOLERANCE`] at any step.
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

/// The result of [`run`].
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The report.
    pub report: Report,
    /// The per-step timeline.
    pub timeline: Timeline,
}

/// Where the structure starts: the trajectory's initial pose (x m, y m, ψ rad).
pub fn object_start(trajectory: &Trajectory) -> [f64; 3] {
    trajectory.sample(0.0).pose
}

/// The formation's module centres in the world when assembled at `pose` (x m, y m, ψ rad).
pub fn slot_positions(formation: &Formation, pose: [f64; 3]) -> Vec<[f64; 2]> {
    let (s, c) = pose[2].sin_cos();
    formation
        .positions()
        .iter()
        .map(|r| [pose[0] + c * r[0] - s * r[1], pose[1] + s * r[0] + c * r[1]])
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
                .map(|r| r[0].hypot(r[1]))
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

/// Clearances of one configuration: module pairs and module–object.
struct Meter<'a> {
    ids: &'a [String],
    diameter: f64,
    object: &'a Object,
    /// docked[i][j]: modules i and j are docked to each other.
    docked: Vec<Vec<bool>>,
    /// in_place[i]: module i is docked in its slot (its contact with the caged object is by design).
    in_place: Vec<bool>,
    min_all: f64,
    min_undocked: ClearanceAt,
}

impl Meter<'_> {
    fn measure(&mut self, t: f64, poses: &[[f64; 3]], object_pose: [f64; 3]) {
        let n = poses.len();
        for i in 0..n {
            for j in i + 1..n {
                let c =
                    (poses[i][0] - poses[j][0]).hypot(poses[i][1] - poses[j][1]) - self.diameter;
                self.min_all = self.min_all.min(c);
                if !self.docked[i][j] && c < self.min_undocked.clearance {
                    self.min_undocked = ClearanceAt {
                        clearance: c,
                        t,
                        between: [self.ids[i].clone(), self.ids[j].clone()],
                    };
                }
            }
            let c = self
                .object
                .signed_distance([poses[i][0], poses[i][1]], object_pose)
                - 0.5 * self.diameter;
            self.min_all = self.min_all.min(c);
            if !self.in_place[i] && c < self.min_undocked.clearance {
                self.min_undocked = ClearanceAt {
                    clearance: c,
                    t,
                    between: [self.ids[i].clone(), "object".into()],
                };
            }
        }
    }
}

/// Runs the whole aggregation: see the module docs.
pub fn run(
    formation: &Formation,
    object: &Object,
    starts: &[StartPose],
    trajectory: &Trajectory,
    options: &Options,
) -> Result<Outcome, AggregateError> {
    let clock = Instant::now();
    options.validate()?;
    let n_slots = formation.len();
    let d = formation.module_diameter;
    let dt = options.dt;
    let delay_steps = (options.delay / dt).round() as usize;

    // 1. Headings.
    let objective_fn = crate::Objective::new(&formation.positions(), formation.wheel_radius);
    let (headings, source) = match formation.headings() {
        Some(h) => (h, "file"),
        None => (
            crate::optimize::optimize(&objective_fn, &options.optimizer).headings,
            "optimized",
        ),
    };

    // 2. Caging.
    let cage = check_cage(formation, object);
    if let Some(reason) = &cage.reason {
        return Err(AggregateError::NotCaged {
            formation: formation.name.clone(),
            object: object.spec(),
            reason: reason.clone(),
        });
    }

    // 3. Placement and the starts.
    let object_pose = object_start(trajectory);
    let slots = slot_positions(formation, object_pose);
    let slot_ids: Vec<String> = formation.modules.iter().map(|m| m.id.clone()).collect();
    validate_start(starts, d, object, object_pose, "start")?;
    if starts.len() < n_slots {
        return Err(AggregateError::TooFewModules {
            modules: starts.len(),
            slots: n_slots,
        });
    }
    let ids: Vec<String> = starts.iter().map(|s| s.id.clone()).collect();
    let n_mod = starts.len();

    // 4. Assignment.
    let start_xy: Vec<[f64; 2]> = starts.iter().map(|s| [s.pose[0], s.pose[1]]).collect();
    let costs = assign::distance_costs(&slots, &start_xy);
    let assignment = assign(&costs)?;
    let module_of_slot = assignment.module_of_slot.clone();
    let mut slot_of_module = vec![None; n_mod];
    for (s, &m) in module_of_slot.iter().enumerate() {
        slot_of_module[m] = Some(s);
    }

    // 5. Approach, one module at a time.
    let mut poses: Vec<[f64; 3]> = starts.iter().map(|s| s.pose).collect();
    let mut frames = vec![Frame {
        t: 0.0,
        stage: Stage::Approach,
        moving: None,
        poses: poses.clone(),
        object: object_pose,
    }];
    let mut meter = Meter {
        ids: &ids,
        diameter: d,
        object,
        docked: vec![vec![false; n_mod]; n_mod],
        in_place: vec![false; n_mod],
        min_all: f64::INFINITY,
        min_undocked: ClearanceAt {
            clearance: f64::INFINITY,
            t: 0.0,
            between: [String::new(), String::new()],
        },
    };
    meter.measure(0.0, &poses, object_pose);
    let neighbours: Vec<Vec<usize>> = (0..n_slots)
        .map(|s| {
            formation
                .docks
                .iter()
                .filter_map(|&(a, b)| {
                    if a == s {
                        Some(b)
                    } else if b == s {
                        Some(a)
                    } else {
                        None
                    }
                })
                .collect()
        })
        .collect();
    let object_disk = Disk {
        centre: [object_pose[0], object_pose[1]],
        radius: 0.5 * d + object.outer_radius(),
    };
    let mut placed = vec![false; n_slots];
    let mut docked_at = vec![None; n_mod];
    let mut docking: Vec<DockEvent> = Vec::with_capacity(n_slots);
    let mut t = 0.0;
    let mut steps = 0usize;
    for order in 0..n_slots {
        let mut candidates: Vec<usize> = (0..n_slots)
            .filter(|&s| !placed[s] && (order == 0 || neighbours[s].iter().any(|&j| placed[j])))
            .collect();
        let positions = formation.positions();
        candidates.sort_by(|&a, &b| {
            let ra = (positions[a][0].hypot(positions[a][1]) * 1e3).round();
            let rb = (positions[b][0].hypot(positions[b][1]) * 1e3).round();
            ra.total_cmp(&rb)
                .then(costs[a][module_of_slot[a]].total_cmp(&costs[b][module_of_slot[b]]))
                .then(a.cmp(&b))
        });
        let mut chosen = None;
        let mut first_failure: Option<(usize, String)> = None;
        for &s in &candidates {
            let m = module_of_slot[s];
            let g = slots[s];
            let partners: Vec<usize> = neighbours[s]
                .iter()
                .copied()
                .filter(|&j| placed[j])
                .collect();
            let obstacles: Vec<Disk> = (0..n_mod)
                .filter(|&k| k != m)
                .map(|k| Disk {
                    centre: [poses[k][0], poses[k][1]],
                    radius: d,
                })
                .chain(std::iter::once(object_disk))
                .collect();
            let here = [poses[m][0], poses[m][1]];
            let mut dirs: Vec<[f64; 2]> = Vec::new();
            let unit = |v: [f64; 2]| {
                let l = v[0].hypot(v[1]);
                (l > 1e-9).then(|| [v[0] / l, v[1] / l])
            };
            let normals: Vec<[f64; 2]> = partners
                .iter()
                .filter_map(|&j| unit([g[0] - slots[j][0], g[1] - slots[j][1]]))
                .collect();
            if normals.len() > 1 {
                let sum = normals
                    .iter()
                    .fold([0.0, 0.0], |a, n| [a[0] + n[0], a[1] + n[1]]);
                dirs.extend(unit(sum));
            }
            dirs.extend(normals.iter().copied());
            if partners.is_empty() {
                dirs.extend(unit([g[0] - object_pose[0], g[1] - object_pose[1]]));
                dirs.extend(unit([here[0] - g[0], here[1] - g[1]]));
            }
            for k in 0..crate::formation::FACES {
                let a = object_pose[2]
                    + k as f64 * std::f64::consts::TAU / crate::formation::FACES as f64;
                dirs.push([a.cos(), a.sin()]);
            }
            let mut why =
                String::from("every final approach along a docking face normal is blocked");
            for dir in dirs {
                let pre = [
                    g[0] + FINAL_APPROACH * dir[0],
                    g[1] + FINAL_APPROACH * dir[1],
                ];
                if plan::segment_clearance(pre, g, &obstacles) < -1e-9 {
                    continue;
                }
                match plan::plan_path(here, pre, &obstacles, options.margin) {
                    Some(path) => {
                        chosen = Some((s, partners.clone(), path, dir));
                        break;
                    }
                    None => {
                        why = format!(
                            "no collision-free path from ({:.3}, {:.3}) to the pre-docking point ({:.3}, {:.3})",
                            here[0], here[1], pre[0], pre[1]
                        );
                    }
                }
            }
            if chosen.is_some() {
                break;
            }
            if first_failure.is_none() {
                first_failure = Some((s, why));
            }
        }
        let Some((s, partners, path, dir)) = chosen else {
            let (s, reason) =
                first_failure.unwrap_or((0, "no open slot next to the placed ones".into()));
            return Err(AggregateError::Unreachable {
                slot: slot_ids[s].clone(),
                module: ids[module_of_slot[s]].clone(),
                reason,
            });
        };
        let m = module_of_slot[s];
        let g = slots[s];
        let stop = [g[0] + DOCK_STANDOFF * dir[0], g[1] + DOCK_STANDOFF * dir[1]];
        let plan = ApproachPlan::new(poses[m][2], &path, stop);
        let mut sim = ModuleSim::new(poses[m], options.controller, delay_steps);
        let n_steps = ((plan.duration() + SETTLE_TIME) / dt).ceil() as usize;
        let t_start = t;
        for k in 0..n_steps {
            let local = k as f64 * dt;
            let r = plan.at(local);
            sim.step(&r, dt);
            poses[m] = sim.pose();
            t = t_start + (k + 1) as f64 * dt;
            steps += 1;
            meter.measure(t, &poses, object_pose);
            frames.push(Frame {
                t,
                stage: if local >= plan.final_leg_start {
                    Stage::Dock
                } else {
                    Stage::Approach
                },
                moving: Some(m),
                poses: poses.clone(),
                object: object_pose,
            });
        }
        let miss = (poses[m][0] - g[0]).hypot(poses[m][1] - g[1]);
        if miss > DOCK_ALIGN_RANGE {
            return Err(AggregateError::DockFailed {
                module: ids[m].clone(),
                slot: slot_ids[s].clone(),
                distance: miss,
            });
        }
        // The magnets pull the module onto its slot.
        poses[m][0] = g[0];
        poses[m][1] = g[1];
        if let Some(f) = frames.last_mut() {
            f.poses[m] = poses[m];
        }
        placed[s] = true;
        docked_at[m] = Some(t);
        meter.in_place[m] = true;
        for &j in &partners {
            let mj = module_of_slot[j];
            meter.docked[m][mj] = true;
            meter.docked[mj][m] = true;
        }
        meter.measure(t, &poses, object_pose);
        docking.push(DockEvent {
            order,
            module: ids[m].clone(),
            slot: slot_ids[s].clone(),
            docked_to: partners.iter().map(|&j| slot_ids[j].clone()).collect(),
            approach_heading: (-dir[1]).atan2(-dir[0]),
            start: t_start,
            final_approach: t_start + plan.final_leg_start,
            docked: t,
            path_length: plan.length,
            snap_distance: miss,
        });
    }
    let approach_end = t;

    // 6. Reorientation: every wheel at once, bases fixed.
    let mut targets = vec![0.0; n_slots];
    let mut structure_headings = vec![0.0; n_slots];
    let mut sims: Vec<(usize, ModuleSim, ApproachPlan)> = Vec::with_capacity(n_slots);
    for s in 0..n_slots {
        let m = module_of_slot[s];
        let th = poses[m][2];
        let want = headings[s] + object_pose[2];
        let a = wrap_angle(want - th);
        let b = wrap_angle(want + std::f64::consts::PI - th);
        let delta = if a.abs() <= b.abs() { a } else { b };
        targets[s] = th + delta;
        structure_headings[s] = if a.abs() <= b.abs() {
            headings[s]
        } else {
            headings[s] + std::f64::consts::PI
        };
        sims.push((
            m,
            ModuleSim::new(poses[m], options.controller, delay_steps),
            ApproachPlan::turn([poses[m][0], poses[m][1]], th, targets[s]),
        ));
    }
    let longest = sims.iter().map(|x| x.2.duration()).fold(0.0, f64::max);
    let n_steps = ((longest + SETTLE_TIME) / dt).ceil() as usize;
    let base: Vec<[f64; 3]> = poses.clone();
    let mut base_motion = 0.0f64;
    for k in 0..n_steps {
        let local = k as f64 * dt;
        for (m, sim, plan) in sims.iter_mut() {
            sim.step(&plan.at(local), dt);
            poses[*m] = sim.pose();
            base_motion =
                base_motion.max((poses[*m][0] - base[*m][0]).hypot(poses[*m][1] - base[*m][1]));
        }
        t = approach_end + (k + 1) as f64 * dt;
        steps += 1;
        meter.measure(t, &poses, object_pose);
        frames.push(Frame {
            t,
            stage: Stage::Reorient,
            moving: None,
            poses: poses.clone(),
            object: object_pose,
        });
    }
    let mut residual = 0.0f64;
    for s in 0..n_slots {
        let m = module_of_slot[s];
        residual = residual.max(wrap_angle(poses[m][2] - targets[s]).abs());
        poses[m][2] = targets[s];
    }
    let reorient_end = t;

    // 7. Transport.
    let structure = Structure::new(
        &formation.positions(),
        &structure_headings,
        formation.wheel_radius,
    )?;
    let evaluation = *structure.evaluation();
    let config = SimSettings {
        duration: options
            .transport_duration
            .unwrap_or_else(|| trajectory.default_duration()),
        dt,
        delay: options.delay,
        payload_mass: options.payload_mass,
        seed: options.seed,
        record: true,
        ..SimSettings::default()
    };
    let (sim_report, trace) = crate::sim::simulate(&structure, trajectory, &config)?;
    let trace = trace.ok_or_else(|| AggregateError::Internal("no transport trace".into()))?;
    let rel = formation.positions();
    for k in 0..trace.t.len() {
        let p = trace.pose[k];
        let (sn, cs) = p[2].sin_cos();
        for s in 0..n_slots {
            let m = module_of_slot[s];
            let r = rel[s];
            poses[m] = [
                p[0] + cs * r[0] - sn * r[1],
                p[1] + sn * r[0] + cs * r[1],
                structure_headings[s] + p[2],
            ];
        }
        let tk = reorient_end + trace.t[k];
        if k > 0 {
            steps += 1;
        }
        meter.measure(tk, &poses, p);
        frames.push(Frame {
            t: tk,
            stage: Stage::Transport,
            moving: None,
            poses: poses.clone(),
            object: p,
        });
    }
    let end = reorient_end + sim_report.duration;

    let min_all = meter.min_all;
    let min_undocked = meter.min_undocked.clone();
    let report = Report {
        formation: formation.name.clone(),
        slots: n_slots,
        modules: n_mod,
        object: object.spec(),
        object_start: object_pose,
        caged: cage.caged,
        cage,
        headings: structure_headings,
        headings_source: source.into(),
        objective: evaluation.objective,
        cond: evaluation.cond,
        assignment: (0..n_slots)
            .map(|s| SlotAssignment {
                slot: slot_ids[s].clone(),
                module: ids[module_of_slot[s]].clone(),
                distance: costs[s][module_of_slot[s]],
            })
            .collect(),
        assignment_distance: assignment.total,
        docking,
        stages: vec![
            StageSpan {
                name: "approach".into(),
                start: 0.0,
                end: approach_end,
            },
            StageSpan {
                name: "reorient".into(),
                start: approach_end,
                end: reorient_end,
            },
            StageSpan {
                name: "transport".into(),
                start: reorient_end,
                end,
            },
        ],
        min_clearance: min_all,
        overlap_free: min_all >= -OVERLAP_TOLERANCE,
        min_clearance_undocked: min_undocked,
        reorient_base_motion: base_motion,
        reorient_residual: residual,
        transport: TransportReport {
            trajectory: trajectory.to_string(),
            payload_mass: options.payload_mass,
            duration: sim_report.duration,
            rms_error: sim_report.rms_error.into(),
            max_error: sim_report.max_error.into(),
            final_error: sim_report.final_error.into(),
            energy: sim_report.energy,
            max_wheel_speed: sim_report.max_wheel_speed,
            saturated_fraction: sim_report.saturated_fraction,
        },
        duration: end,
        steps,
        elapsed_s: clock.elapsed().as_secs_f64(),
    };
    let timeline = Timeline {
        ids,
        slots: slot_of_module
            .iter()
            .map(|s| s.map(|s| slot_ids[s].clone()))
            .collect(),
        docked_at,
        diameter: d,
        object: object.clone(),
        frames,
    };
    Ok(Outcome { report, timeline })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hexagon() -> Formation {
        let p =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("formations/hexagon-cage.json");
        Formation::from_path(&p).unwrap()
    }

    fn short(payload: f64) -> Options {
        Options {
            payload_mass: payload,
            transport_duration: Some(3.0),
            ..Options::default()
        }
    }

    #[test]
    fn hexagon_cages_a_cylinder_up_to_its_inner_clearance_and_no_larger() {
        let f = hexagon();
        let inner = check_cage(&f, &Object::Cylinder { radius: 0.01 }).inner_clearance_radius;
        // Centres 0.1 m from the middle, module radius 0.05 m.
        assert!((inner - 0.05).abs() < 1e-12, "{inner}");
        for r in [1e-4, 0.02, 0.04, inner] {
            let c = check_cage(&f, &Object::Cylinder { radius: r });
            assert!(c.caged && c.fits && c.reason.is_none(), "{r}: {c:?}");
            assert!((c.clearance - (inner - r)).abs() < 1e-12);
            assert_eq!(c.escape_gap, Some(0.0), "docked ring: no gap");
        }
        for r in [inner + 1e-6, 0.06, 0.2] {
            let c = check_cage(&f, &Object::Cylinder { radius: r });
            assert!(!c.caged && !c.fits, "{r}: {c:?}");
            assert!(c.reason.unwrap().contains("does not fit"));
        }
        // A square turns freely inside: its corners must clear, its sides cannot slip out.
        let sq = Object::parse("polygon:0.03,0.03,-0.03,0.03,-0.03,-0.03,0.03,-0.03").unwrap();
        assert!(check_cage(&f, &sq).caged);
        let big = Object::parse("polygon:0.04,0.04,-0.04,0.04,-0.04,-0.04,0.04,-0.04").unwrap();
        assert!(
            !check_cage(&f, &big).caged,
            "corners reach 0.0566 m > 0.05 m"
        );
    }

    /// Minimum clearance recomputed from the timeline alone (independent of the run's meter).
    fn timeline_clearance(tl: &Timeline) -> f64 {
        let d = tl.diameter;
        let mut min = f64::INFINITY;
        for f in &tl.frames {
            for i in 0..f.poses.len() {
                for j in i + 1..f.poses.len() {
                    let (a, b) = (f.poses[i], f.poses[j]);
                    min = min.min((a[0] - b[0]).hypot(a[1] - b[1]) - d);
                }
                let c = tl
                    .object
                    .signed_distance([f.poses[i][0], f.poses[i][1]], f.object)
                    - 0.5 * d;
                min = min.min(c);
            }
        }
        min
    }

    #[test]
    fn seeded_random_starts_aggregate_without_overlap() {
        let f = hexagon();
        let object = Object::Cylinder { radius: 0.045 };
        let tr = Trajectory::parse("circle").unwrap();
        for seed in 1..=6u64 {
            let n = 6 + (seed as usize % 3);
            let starts = resolve_start(&StartSpec::Random { seed, n: Some(n) }, &f, &tr).unwrap();
            let out = run(&f, &object, &starts, &tr, &short(0.3)).unwrap();
            let r = &out.report;
            assert!(r.overlap_free && r.caged, "seed {seed}: {r:?}");
            // Undocked bodies never touch; docked contacts and the cage are the only zeros.
            assert!(
                r.min_clearance_undocked.clearance > 0.0,
                "seed {seed}: {:?}",
                r.min_clearance_undocked
            );
            let independent = timeline_clearance(&out.timeline);
            assert!(
                independent >= -OVERLAP_TOLERANCE,
                "seed {seed}: {independent}"
            );
            assert!((independent - r.min_clearance).abs() < 1e-12);
            // Stages follow each other; the bases stand still while the wheels turn.
            assert_eq!(r.stages.len(), 3);
            assert!(r.stages.windows(2).all(|w| w[0].end == w[1].start));
            assert_eq!(r.reorient_base_motion, 0.0);
            assert_eq!(r.docking.len(), 6);
            // Each module docks to one already in place (the formation's docks), the first to none.
            let mut placed: Vec<&str> = Vec::new();
            for (k, e) in r.docking.iter().enumerate() {
                assert_eq!(e.docked_to.is_empty(), k == 0, "{e:?}");
                assert!(e.docked_to.iter().all(|s| placed.contains(&s.as_str())));
                let slot = f.modules.iter().position(|m| m.id == e.slot).unwrap();
                for s in &e.docked_to {
                    let j = f.modules.iter().position(|m| &m.id == s).unwrap();
                    assert!(f.docks.contains(&(slot.min(j), slot.max(j))));
                }
                assert!(e.snap_distance <= DOCK_ALIGN_RANGE);
                placed.push(&e.slot);
            }
            // Idle modules (n > 6) never move.
            let first = &out.timeline.frames[0];
            let last = out.timeline.frames.last().unwrap();
            for (i, s) in out.timeline.slots.iter().enumerate() {
                if s.is_none() {
                    assert_eq!(first.poses[i], last.poses[i]);
                }
            }
        }
    }

    #[test]
    fn the_final_approach_runs_along_the_docking_face_normal() {
        let f = hexagon();
        let tr = Trajectory::parse("line").unwrap();
        let starts = resolve_start(&StartSpec::Random { seed: 3, n: None }, &f, &tr).unwrap();
        let out = run(
            &f,
            &Object::Cylinder { radius: 0.03 },
            &starts,
            &tr,
            &short(0.0),
        )
        .unwrap();
        let slots = slot_positions(&f, object_start(&tr));
        let id = |s: &str| f.modules.iter().position(|m| m.id == s).unwrap();
        for e in &out.report.docking {
            let g = slots[id(&e.slot)];
            if !e.docked_to.is_empty() {
                // Travel direction: the sum of the unit vectors from the slot to its partners.
                let sum = e.docked_to.iter().fold([0.0, 0.0], |a, s| {
                    let p = slots[id(s)];
                    let l = (p[0] - g[0]).hypot(p[1] - g[1]);
                    [a[0] + (p[0] - g[0]) / l, a[1] + (p[1] - g[1]) / l]
                });
                let want = sum[1].atan2(sum[0]);
                assert!(wrap_angle(want - e.approach_heading).abs() < 1e-9, "{e:?}");
            }
            // Every position of the final approach lies on the line through the slot (1 mm).
            let m = out
                .timeline
                .ids
                .iter()
                .position(|i| i == &e.module)
                .unwrap();
            let (s, c) = e.approach_heading.sin_cos();
            let dock_frames: Vec<&Frame> = out
                .timeline
                .frames
                .iter()
                .filter(|fr| fr.moving == Some(m) && fr.stage == Stage::Dock)
                .collect();
            assert!(dock_frames.len() > 100, "{}", dock_frames.len());
            for fr in dock_frames {
                let p = fr.poses[m];
                let lateral = -s * (p[0] - g[0]) + c * (p[1] - g[1]);
                assert!(lateral.abs() < 1e-3, "{e:?}: {lateral}");
            }
        }
    }

    #[test]
    fn wheels_end_at_the_optimized_headings_and_transport_tracks() {
        let f = hexagon();
        let tr = Trajectory::parse("s-curve").unwrap();
        let starts = resolve_start(&StartSpec::Random { seed: 9, n: None }, &f, &tr).unwrap();
        let out = run(
            &f,
            &Object::Cylinder { radius: 0.05 },
            &starts,
            &tr,
            &short(0.3),
        )
        .unwrap();
        let r = &out.report;
        let opt = crate::optimize::optimize(
            &crate::Objective::new(&f.positions(), f.wheel_radius),
            &crate::optimize::Options::default(),
        );
        assert!(
            (r.objective - opt.objective).abs() < 1e-6,
            "{} {}",
            r.objective,
            opt.objective
        );
        for (h, o) in r.headings.iter().zip(&opt.headings) {
            // The same wheel axis: equal modulo π.
            let d = (h - o).rem_euclid(std::f64::consts::PI);
            assert!(d.min(std::f64::consts::PI - d) < 1e-9, "{h} {o}");
        }
        // The structure starts on its reference: errors stay at the delay level (mm).
        assert!(
            r.transport.max_error[0] < 2e-3 && r.transport.max_error[1] < 2e-3,
            "{:?}",
            r.transport
        );
        assert!(r.reorient_residual < 0.05);
    }

    #[test]
    fn payload_of_1_2_kg_tracks_worse_than_0_3_kg() {
        let f = hexagon();
        let tr = Trajectory::parse("figure8").unwrap();
        let starts = resolve_start(&StartSpec::Random { seed: 2, n: None }, &f, &tr).unwrap();
        let go = |kg: f64| {
            let o = Options {
                payload_mass: kg,
                ..Options::default()
            };
            run(&f, &Object::Cylinder { radius: 0.04 }, &starts, &tr, &o)
                .unwrap()
                .report
                .transport
        };
        let (light, heavy) = (go(0.3), go(1.2));
        let worst = |t: &TransportReport| t.rms_error[0].hypot(t.rms_error[1]);
        assert!(worst(&heavy) > 1.2 * worst(&light), "{light:?} {heavy:?}");
        assert!(
            heavy.max_error[0].max(heavy.max_error[1]) > light.max_error[0].max(light.max_error[1])
        );
    }

    #[test]
    fn bad_setups_are_errors_that_say_why() {
        let f = hexagon();
        let tr = Trajectory::parse("line").unwrap();
        let starts = resolve_start(
            &StartSpec::Random {
                seed: 1,
                n: Some(4),
            },
            &f,
            &tr,
        )
        .unwrap();
        let e = run(
            &f,
            &Object::Cylinder { radius: 0.04 },
            &starts,
            &tr,
            &short(0.3),
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                AggregateError::TooFewModules {
                    modules: 4,
                    slots: 6
                }
            ),
            "{e}"
        );
        let starts = resolve_start(&StartSpec::Random { seed: 1, n: None }, &f, &tr).unwrap();
        let e = run(
            &f,
            &Object::Cylinder { radius: 0.07 },
            &starts,
            &tr,
            &short(0.3),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("does not cage") && e.to_string().contains("does not fit"),
            "{e}"
        );
        let mut bad = starts.clone();
        bad[1].pose = [bad[0].pose[0] + 0.05, bad[0].pose[1], 0.0];
        let e = run(
            &f,
            &Object::Cylinder { radius: 0.04 },
            &bad,
            &tr,
            &short(0.3),
        )
        .unwrap_err();
        assert!(matches!(e, AggregateError::StartOverlap { .. }), "{e}");
        let e = run(
            &f,
            &Object::Cylinder { radius: 0.04 },
            &starts,
            &tr,
            &Options {
                dt: 0.0,
                ..short(0.3)
            },
        )
        .unwrap_err();
        assert!(
            matches!(e, AggregateError::Config { field: "dt", .. }),
            "{e}"
        );
    }
}
