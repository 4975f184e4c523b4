//! `track-module`: one lone module tracking a reference path with the module controller (the
//! paper's Case 1).

use crate::math;
use serde::{Serialize, Serializer};
use serde_json::{json, Map, Value};

use super::simulate::RunOutputs;
use super::{bad, CommandError, Context, Verdict};
use crate::aggregate::plot::module_tracking_grid;
use crate::io::OutputSet;
use crate::optimize::DEFAULT_SEED;
use crate::params::{DEFAULT_DELAY, DEFAULT_DT, SETTLING_FRACTION};
use crate::sim::{simulate_module, ModuleReport, ModuleSettings, ModuleTrace};
use crate::trajectory::Trajectory;

/// Default initial offset of the lone module from the reference: x, y, θ (m, m, rad).
pub const DEFAULT_OFFSET: [f64; 3] = [0.05, -0.05, 0.4];

/// The settings of one `track-module` run (SI units).
#[derive(Debug, Clone)]
pub struct TrackModuleRequest {
    /// Reference: NAME[:key=value,...] or waypoints:FILE.
    pub trajectory: String,
    /// Circle radius, m (shortcut for circle:radius=R; circle trajectories only).
    pub radius: Option<f64>,
    /// Simulated time, s (None: the trajectory's natural length).
    pub duration: Option<f64>,
    /// Control period, s.
    pub dt: f64,
    /// Command delay, s.
    pub delay: f64,
    /// Initial pose minus the reference's initial pose: x, y, θ (m, m, rad).
    pub offset: [f64; 3],
    /// Standard deviation of the measured position noise, m.
    pub noise: f64,
    /// Standard deviation of the measured heading noise, rad.
    pub noise_theta: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Outputs.
    pub outputs: RunOutputs,
}

impl Default for TrackModuleRequest {
    fn default() -> Self {
        Self {
            trajectory: "circle".to_string(),
            radius: None,
            duration: None,
            dt: DEFAULT_DT,
            delay: DEFAULT_DELAY,
            offset: DEFAULT_OFFSET,
            noise: 0.0,
            noise_theta: 0.0,
            seed: DEFAULT_SEED,
            outputs: RunOutputs::default(),
        }
    }
}

/// One lone-module run: settings, report and time series.
#[derive(Debug, Clone)]
pub struct TrackModuleReport {
    /// The reference.
    pub trajectory: Trajectory,
    /// The settings used.
    pub settings: ModuleSettings,
    /// The run's figures.
    pub report: ModuleReport,
    /// The time series.
    pub trace: ModuleTrace,
}

/// The trajectory spec with `radius` folded in.
fn trajectory_spec(spec: &str, radius: Option<f64>) -> Result<String, CommandError> {
    let Some(r) = radius else {
        return Ok(spec.to_string());
    };
    let name = spec.split(':').next().unwrap_or("").trim();
    if name != "circle" {
        return Err(bad(format!(
            "--radius applies to the circle trajectory only, not to \"{name}\""
        )));
    }
    Ok(if spec.contains(':') {
        format!("{spec},radius={r}")
    } else {
        format!("circle:radius={r}")
    })
}

/// Runs `track-module`.
pub fn run(req: &TrackModuleRequest) -> Result<TrackModuleReport, CommandError> {
    req.outputs.figure()?;
    let spec = trajectory_spec(&req.trajectory, req.radius)?;
    let trajectory = Trajectory::parse(&spec).ctx(|| "--trajectory".to_string())?;
    let settings = ModuleSettings {
        duration: req
            .duration
            .unwrap_or_else(|| trajectory.default_duration()),
        dt: req.dt,
        delay: req.delay,
        initial_offset: req.offset,
        noise_position: req.noise,
        noise_heading: req.noise_theta,
        seed: req.seed,
        ..ModuleSettings::default()
    };
    let (report, trace) =
        simulate_module(&trajectory, &settings).map_err(|e| bad(format!("--{e}")))?;
    let trace = trace.ok_or_else(|| bad("no trace recorded"))?;
    Ok(TrackModuleReport {
        trajectory,
        settings,
        report,
        trace,
    })
}

impl TrackModuleReport {
    /// The JSON object of the report.
    pub fn to_map(&self) -> Map<String, Value> {
        let (s, c) = (&self.settings, &self.settings.controller);
        let mut out = Map::new();
        out.insert("trajectory".into(), json!(self.trajectory.to_string()));
        out.insert("initial_offset".into(), json!(s.initial_offset));
        out.insert("gains".into(), json!(c.gains));
        out.insert("limits".into(), json!(c.limits));
        out.insert(
            "noise".into(),
            json!({"position": s.noise_position, "heading": s.noise_heading, "seed": s.seed}),
        );
        if let Value::Object(m) = json!(self.report) {
            out.extend(m);
        }
        out.insert(
            "units".into(),
            json!({"x": "m", "y": "m", "heading": "rad", "t": "s", "speed": "m/s", "steering_rate": "rad/s"}),
        );
        out
    }

    /// Stages the CSV, the figure (the paper's Fig. 5) and the report.
    pub fn stage(&self, outputs: &RunOutputs) -> Result<OutputSet, CommandError> {
        let rep = &self.report;
        let title = format!(
            "lone module, {}: RMS error after {:.0} % x {:.2} mm, y {:.2} mm, θ {:.2}°",
            self.trajectory.name(),
            100.0 * SETTLING_FRACTION,
            rep.rms_error.x * 1e3,
            rep.rms_error.y * 1e3,
            rep.rms_error.heading.to_degrees()
        );
        outputs.stage(
            || self.trace.to_csv(),
            || module_tracking_grid(&title, &self.trace),
            &super::pretty(self),
        )
    }

    /// The human summary (stderr).
    pub fn summary(&self) -> String {
        let rep = &self.report;
        format!(
            "lone module on {} ({:.1} s, dt {} s, delay {} s, offset {:?}): after the first {:.0} % RMS error \
             x {:.3} mm, y {:.3} mm, θ {:.3} deg; max x {:.3} mm, y {:.3} mm, θ {:.3} deg; final |e| {:.3} mm; \
             max |v| {:.4} m/s, max |θ̇| {:.3} rad/s, limited {:.1} % of steps.\n",
            self.trajectory, rep.duration, rep.dt, rep.delay, self.settings.initial_offset,
            100.0 * SETTLING_FRACTION, rep.rms_error.x * 1e3, rep.rms_error.y * 1e3,
            rep.rms_error.heading.to_degrees(), rep.max_error.x * 1e3, rep.max_error.y * 1e3,
            rep.max_error.heading.to_degrees(), math::hypot(rep.final_error.x, rep.final_error.y) * 1e3,
            rep.max_speed, rep.max_steering_rate, 100.0 * rep.saturated_fraction,
        )
    }

    /// A lone-module run has no check that can fail.
    pub fn verdict(&self) -> Verdict {
        Verdict::Passed
    }
}

impl Serialize for TrackModuleReport {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_map().serialize(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    #[test]
    fn radius_folds_into_circles_only() {
        assert_eq!(
            trajectory_spec("circle", Some(0.3)).unwrap(),
            "circle:radius=0.3"
        );
        assert_eq!(
            trajectory_spec("circle:speed=0.02", Some(0.3)).unwrap(),
            "circle:speed=0.02,radius=0.3"
        );
        assert!(trajectory_spec("line", Some(0.3))
            .unwrap_err()
            .to_string()
            .contains("circle trajectory only"));
    }

    #[test]
    fn every_error_component_of_the_report_has_a_unit() {
        let req = TrackModuleRequest {
            trajectory: "circle:speed=0.04".into(),
            duration: Some(2.0),
            ..TrackModuleRequest::default()
        };
        let m = run(&req).unwrap().to_map();
        let units = m["units"].as_object().unwrap();
        for key in ["rms_error", "max_error", "final_error"] {
            for component in m[key].as_object().unwrap().keys() {
                assert!(
                    units.contains_key(component),
                    "{key}.{component} has no unit"
                );
            }
        }
    }

    #[test]
    fn a_jpg_figure_is_rejected() {
        let req = TrackModuleRequest {
            outputs: RunOutputs {
                plot: Some(PathBuf::from("case1.jpg")),
                ..RunOutputs::default()
            },
            ..TrackModuleRequest::default()
        };
        assert!(run(&req).unwrap_err().to_string().contains("case1.jpg"));
    }
}
