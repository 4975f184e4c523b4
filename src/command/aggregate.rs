//! `aggregate`: lone modules gather around an object, dock, reorient their wheels and carry the
//! object (the paper's Cases 3 and 4).

use std::path::{Path, PathBuf};

use serde::{Serialize, Serializer};

use super::{bad, read_formation, CommandError, Context, Verdict};
use crate::aggregate::{
    self, plot, AggregateError, AggregateReport, AggregateSettings, Object, Outcome, Stage,
    StartSpec,
};
use crate::io::OutputSet;
use crate::optimize::{OptimizeSettings, DEFAULT_SEED};
use crate::trajectory::Trajectory;

/// Default time between frames of timeline.json, s.
pub const DEFAULT_FRAME_INTERVAL: f64 = 0.1;
/// Default number of frames of the animation.
pub const DEFAULT_ANIMATION_FRAMES: usize = 120;
/// Side of the animation's frames, px.
const ANIMATION_SIZE: (u32, u32) = (480, 480);
/// Time between the animation's frames, ms.
const ANIMATION_DELAY_MS: u32 = 100;

/// The settings of one `aggregate` run (SI units) and its output directory.
#[derive(Debug, Clone)]
pub struct AggregateRequest {
    /// Target formation (headings optional); `-` reads stdin.
    pub formation: PathBuf,
    /// The object: cylinder:radius=R or polygon:x1,y1,x2,y2,... (m).
    pub object: String,
    /// Start poses: a JSON file, or random:seed=S[,n=N].
    pub start: String,
    /// Transport trajectory: NAME[:key=value,...] or waypoints:FILE.
    pub trajectory: String,
    /// Payload mass carried during transport, kg.
    pub payload: f64,
    /// Transport plant: "kinematic" or "dynamic".
    pub model: String,
    /// Physics settings JSON overriding the dynamic model's defaults.
    pub physics: Option<PathBuf>,
    /// The object's Coulomb ground friction coefficient under the dynamic model, 1.
    pub object_friction: f64,
    /// Transport duration, s (None: the trajectory's natural length).
    pub duration: Option<f64>,
    /// Control period of every stage, s.
    pub dt: f64,
    /// Command delay, s.
    pub delay: f64,
    /// Clearance the free-space paths keep from other bodies, m.
    pub margin: f64,
    /// Seed of the heading optimizer (used when the formation has no headings).
    pub seed: u64,
    /// Directory for report.json, timeline.json, the figures and the animation.
    pub out: Option<PathBuf>,
    /// Time between frames of timeline.json, s (> 0).
    pub frame_interval: f64,
    /// Number of frames of the animation (2..=2000).
    pub animation_frames: usize,
    /// Write the animation.
    pub animation: bool,
}

impl Default for AggregateRequest {
    fn default() -> Self {
        let s = AggregateSettings::default();
        Self {
            formation: PathBuf::from("-"),
            object: String::new(),
            start: "random".to_string(),
            trajectory: "line".to_string(),
            payload: s.payload_mass,
            model: "kinematic".to_string(),
            physics: None,
            object_friction: s.object_friction,
            duration: None,
            dt: s.dt,
            delay: s.delay,
            margin: s.margin,
            seed: DEFAULT_SEED,
            out: None,
            frame_interval: DEFAULT_FRAME_INTERVAL,
            animation_frames: DEFAULT_ANIMATION_FRAMES,
            animation: true,
        }
    }
}

impl AggregateRequest {
    /// The run's settings.
    pub fn settings(&self) -> Result<AggregateSettings, CommandError> {
        let model = super::plant_model(&self.model, self.physics.as_deref())?;
        Ok(AggregateSettings {
            dt: self.dt,
            delay: self.delay,
            payload_mass: self.payload,
            transport_duration: self.duration,
            margin: self.margin,
            optimizer: OptimizeSettings {
                seed: self.seed,
                ..OptimizeSettings::default()
            },
            seed: self.seed,
            model,
            object_friction: self.object_friction,
            ..AggregateSettings::default()
        })
    }
}

/// The run: its report and timeline, and the reference it carried the object along.
#[derive(Debug)]
pub struct AggregateRun {
    /// Report and timeline.
    pub outcome: Outcome,
    /// The transport reference.
    pub trajectory: Trajectory,
}

/// Runs `aggregate`.
pub fn run(req: &AggregateRequest) -> Result<AggregateRun, CommandError> {
    let formation = read_formation(&req.formation)?;
    let object = Object::parse(&req.object).ctx(|| "--object".to_string())?;
    let trajectory = Trajectory::parse(&req.trajectory).ctx(|| "--trajectory".to_string())?;
    if !(req.frame_interval.is_finite() && req.frame_interval > 0.0) {
        return Err(bad(format!(
            "--frame-interval {}: must be a finite number > 0 (s)",
            req.frame_interval
        )));
    }
    if !(2..=2000).contains(&req.animation_frames) {
        return Err(bad(format!(
            "--animation-frames {}: must be in 2..=2000",
            req.animation_frames
        )));
    }
    let spec = StartSpec::parse(&req.start).ctx(|| "--start".to_string())?;
    let starts =
        aggregate::resolve_start(&spec, &formation, &trajectory).ctx(|| "--start".to_string())?;
    let settings = req.settings()?;
    let outcome = aggregate::run(&formation, &object, &starts, &trajectory, &settings).map_err(
        |e| match e {
            AggregateError::Config { field, message } => bad(format!("--{field}: {message}")),
            other => CommandError::Context {
                context: req.formation.display().to_string(),
                source: Box::new(other),
            },
        },
    )?;
    Ok(AggregateRun {
        outcome,
        trajectory,
    })
}

impl Serialize for AggregateRun {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.outcome.report.serialize(s)
    }
}

impl AggregateRun {
    /// Stages `out`/report.json, timeline.json, paths.png/.svg, states.png, assembled.png, the animation
    /// (unless turned off) and the report on stdout.
    pub fn stage(&self, req: &AggregateRequest) -> Result<OutputSet, CommandError> {
        let json = super::pretty(self);
        let mut set = OutputSet::new();
        if let Some(dir) = &req.out {
            std::fs::create_dir_all(dir).map_err(|source| crate::io::OutputError::Io {
                path: dir.clone(),
                source,
            })?;
            self.stage_files(req, dir, &json, &mut set)?;
        }
        set.text(None, &json)?;
        Ok(set)
    }

    fn stage_files(
        &self,
        req: &AggregateRequest,
        dir: &Path,
        json: &str,
        set: &mut OutputSet,
    ) -> Result<(), CommandError> {
        let outcome = &self.outcome;
        set.file(&dir.join("report.json"), json)?;
        let timeline = outcome.timeline.to_json(req.frame_interval);
        set.file(&dir.join("timeline.json"), timeline)?;
        let grid = plot::paths_grid(outcome, &self.trajectory);
        for name in ["paths.png", "paths.svg"] {
            set.figure(&dir.join(name), |p: &Path| grid.save(p))?;
        }
        let states = plot::states_grid(outcome);
        set.figure(&dir.join("states.png"), |p: &Path| states.save(p))?;
        if let Some(st) = outcome.report.span(Stage::Reorient) {
            set.figure(&dir.join("assembled.png"), |p: &Path| {
                plot::snapshot(outcome, st.end, p)
            })?;
        }
        if req.animation {
            set.figure(&dir.join("aggregation.gif"), |p: &Path| {
                let frames = req.animation_frames;
                plot::animate(outcome, p, frames, ANIMATION_SIZE, ANIMATION_DELAY_MS)
            })?;
        }
        Ok(())
    }

    /// The human summary (stderr).
    pub fn summary(&self, out: Option<&Path>) -> String {
        let report = &self.outcome.report;
        let mut s = summary_line(report, out) + "\n";
        if let Some(p) = &report.transport.physics {
            s.push_str(&format!(
                "dynamic transport: object {} (max offset {:.2} mm, escape beyond {:.1} mm), {} dock \
                 failures, electrical {:.3} J, copper loss {:.3} J, slip {:.2} %.\n",
                if p.object_escaped { "ESCAPED" } else { "stayed caged" },
                p.object_max_offset * 1e3,
                p.escape_distance * 1e3,
                p.dock_failures,
                p.electrical_energy,
                p.copper_loss,
                p.slip_fraction * 100.0
            ));
        }
        s
    }

    /// Failed when two bodies overlapped during the run.
    pub fn verdict(&self) -> Verdict {
        if self.outcome.report.overlap_free {
            Verdict::Passed
        } else {
            Verdict::Failed(String::new())
        }
    }
}

/// The one-line summary (`out`: the output directory, if any).
fn summary_line(report: &AggregateReport, out: Option<&Path>) -> String {
    let tr = &report.transport;
    let clear = &report.min_clearance_undocked;
    format!(
        "{}: {} of {} modules docked around {} in {:.1} s (approach; assignment {:.3} m in all), wheels \
         reoriented in {:.1} s ({} headings), transport on {} for {:.1} s with {} kg: RMS error x {:.2} mm, \
         y {:.2} mm, heading {:.2} deg, energy {:.2} rad²/s; min clearance {:.2} mm between {} and {} \
         (undocked), {}; {} steps in {:.2} s{}.",
        report.formation, report.slots, report.modules, report.object,
        report.stage_duration(Stage::Approach), report.assignment_distance,
        report.stage_duration(Stage::Reorient), report.headings_source, tr.trajectory, tr.duration,
        tr.payload_mass, tr.rms_error[0] * 1e3, tr.rms_error[1] * 1e3, tr.rms_error[2].to_degrees(),
        tr.energy, clear.clearance * 1e3, clear.between[0], clear.between[1],
        if report.overlap_free {
            "no overlap at any step".to_string()
        } else {
            format!("OVERLAP: min clearance {:.3} mm", report.min_clearance * 1e3)
        },
        report.steps, report.elapsed_s,
        out.map_or_else(String::new, |d| format!("; wrote {}", d.display())),
    )
}
