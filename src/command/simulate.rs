//! `simulate`: the structure controller on a reference trajectory, with the energy bound; also the
//! simulation settings `compare` shares and the outputs of every run that keeps a time series.

use std::path::{Path, PathBuf};

use serde::{Serialize, Serializer};
use serde_json::{json, Map, Value};

use super::{bad, read_formation, CommandError, Context, Verdict};
use crate::control::PiGains;
use crate::formation::Formation;
use crate::io::{FigureName, OutputSet};
use crate::optimize::DEFAULT_SEED;
use crate::params::{self, DEFAULT_DELAY, DEFAULT_DT};
use crate::physics::PhysicsSettings;
use crate::plot::series::Grid;
use crate::sim::energy::DirectionSweep;
use crate::sim::{self, SimReport, SimSettings, SimTrace, Structure};
use crate::trajectory::Trajectory;
use crate::{plot, report};

/// The simulation settings shared by `simulate` and `compare` (SI units); they also deserialize
/// from a JSON object with these field names, every field optional (the browser build's options).
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimOptions {
    /// Reference trajectory: NAME[:key=value,...] or waypoints:FILE.
    pub trajectory: String,
    /// Simulated time, s (None: the trajectory's natural length).
    pub duration: Option<f64>,
    /// Control period, s.
    pub dt: f64,
    /// Command delay, s (rounded to whole control periods).
    pub delay: f64,
    /// Standard deviation of the measured position noise, m.
    pub noise: f64,
    /// Standard deviation of the measured heading noise, rad.
    pub noise_psi: f64,
    /// Seed of the noise (and of random configurations in `compare`).
    pub seed: u64,
    /// Wheel-speed saturation |ω_i| ≤ ω_max on.
    pub saturation: bool,
    /// ω_max, rad/s (None: v_max / R).
    pub max_wheel_speed: Option<f64>,
    /// Initial pose offset from the reference: x, y, psi (m, m, rad).
    pub offset: [f64; 3],
    /// Proportional gains x, y, psi, 1/s.
    pub kp: [f64; 3],
    /// Integral gains x, y, psi, 1/s².
    pub ki: [f64; 3],
    /// Payload mass, kg.
    pub payload: f64,
    /// Plant model: "kinematic" or "dynamic".
    pub model: String,
    /// Physics settings JSON overriding the dynamic model's defaults.
    pub physics: Option<PathBuf>,
}

impl Default for SimOptions {
    fn default() -> Self {
        let gains = PiGains::default();
        Self {
            trajectory: "figure8".to_string(),
            duration: None,
            dt: DEFAULT_DT,
            delay: DEFAULT_DELAY,
            noise: 0.0,
            noise_psi: 0.0,
            seed: DEFAULT_SEED,
            saturation: true,
            max_wheel_speed: None,
            offset: [0.0; 3],
            kp: gains.kp,
            ki: gains.ki,
            payload: 0.0,
            model: "kinematic".to_string(),
            physics: None,
        }
    }
}

impl SimOptions {
    /// The trajectory and validated simulation settings for `formation`'s wheels (its radius)
    /// and modules (its diameter, for the dynamic model's bodies and docks).
    pub fn build(&self, formation: &Formation) -> Result<(Trajectory, SimSettings), CommandError> {
        self.build_with(formation, None)
    }

    /// As [`SimOptions::build`], with `physics` (when given) in place of the `physics` file.
    pub fn build_with(
        &self,
        formation: &Formation,
        physics: Option<&PhysicsSettings>,
    ) -> Result<(Trajectory, SimSettings), CommandError> {
        let wheel_radius = formation.wheel_radius;
        let model = || {
            match physics {
                Some(p) => super::plant_model_with(&self.model, Some(p.clone())),
                None => super::plant_model(&self.model, self.physics.as_deref()),
            }
            .map(|m| m.with_module_diameter(formation.module_diameter))
        };
        let trajectory = Trajectory::parse(&self.trajectory).ctx(|| "--trajectory".to_string())?;
        let settings = SimSettings {
            duration: self
                .duration
                .unwrap_or_else(|| trajectory.default_duration()),
            dt: self.dt,
            delay: self.delay,
            noise_position: self.noise,
            noise_heading: self.noise_psi,
            seed: self.seed,
            saturation: self.saturation,
            max_wheel_speed: self
                .max_wheel_speed
                .unwrap_or_else(|| params::max_wheel_speed(wheel_radius)),
            initial_offset: self.offset,
            gains: PiGains {
                kp: self.kp,
                ki: self.ki,
            },
            payload_mass: self.payload,
            record: true,
            model: model()?,
        };
        settings.validate().map_err(|e| bad(format!("--{e}")))?;
        Ok((trajectory, settings))
    }
}

/// Where a run that keeps a time series writes: the JSON report, the CSV, the figure.
#[derive(Debug, Clone, Default)]
pub struct RunOutputs {
    /// JSON report (None or `-`: stdout).
    pub out: Option<PathBuf>,
    /// Time series as CSV.
    pub csv: Option<PathBuf>,
    /// Figure of the run (see [`FigureName`]).
    pub plot: Option<PathBuf>,
}

impl RunOutputs {
    /// The parsed figure name (checked before the run).
    pub fn figure(&self) -> Result<Option<FigureName>, CommandError> {
        Ok(self.plot.as_deref().map(FigureName::parse).transpose()?)
    }

    /// Stages the CSV, the figure and the JSON report.
    pub fn stage(
        &self,
        csv: impl FnOnce() -> String,
        grid: impl FnOnce() -> Grid,
        json: &str,
    ) -> Result<OutputSet, CommandError> {
        let mut set = OutputSet::new();
        if let Some(p) = &self.csv {
            set.file(p, csv())?;
        }
        if let Some(name) = self.figure()? {
            let grid = grid();
            name.stage(&mut set, |p: &Path| grid.save(p))?;
        }
        set.text(self.out.as_deref(), json)?;
        Ok(set)
    }
}

/// The settings of one `simulate` run.
#[derive(Debug, Clone, Default)]
pub struct SimulateRequest {
    /// Formation with headings (a result file); `-` reads stdin.
    pub file: PathBuf,
    /// Simulation settings.
    pub sim: SimOptions,
    /// Outputs.
    pub outputs: RunOutputs,
}

/// One simulation: its report, time series and direction sweep.
#[derive(Debug, Clone)]
pub struct SimulateReport {
    /// The simulated formation.
    pub formation: Formation,
    /// Its structure (headings, M).
    pub structure: Structure,
    /// The reference.
    pub trajectory: Trajectory,
    /// The settings used.
    pub settings: SimSettings,
    /// The run's figures.
    pub report: SimReport,
    /// The time series.
    pub trace: SimTrace,
    /// Energy rate against direction.
    pub sweep: DirectionSweep,
}

/// The structure of a file with headings, with the file named in the error.
pub fn structure_of(file: &Path, formation: &Formation) -> Result<Structure, CommandError> {
    Structure::from_formation(formation).ctx(|| file.display().to_string())
}

/// Runs `simulate` on the file `req.file`.
pub fn run(req: &SimulateRequest) -> Result<SimulateReport, CommandError> {
    req.outputs.figure()?;
    let formation = read_formation(&req.file)?;
    run_on(req, formation, None)
}

/// Runs `simulate` on an already loaded `formation` (named `req.file` in errors, which is not
/// read), with `physics` (when given) in place of the `physics` file.
pub fn run_on(
    req: &SimulateRequest,
    formation: Formation,
    physics: Option<&PhysicsSettings>,
) -> Result<SimulateReport, CommandError> {
    req.outputs.figure()?;
    let structure = structure_of(&req.file, &formation)?;
    let (trajectory, settings) = req.sim.build_with(&formation, physics)?;
    let (report, trace) =
        sim::simulate(&structure, &trajectory, &settings).map_err(super::other)?;
    let trace = trace.ok_or_else(|| bad("no time series recorded"))?;
    let sweep = sim::energy::direction_sweep(&structure, sim::compare::SWEEP_DIRECTIONS);
    Ok(SimulateReport {
        formation,
        structure,
        trajectory,
        settings,
        report,
        trace,
        sweep,
    })
}

impl SimulateReport {
    /// The JSON object of the report.
    pub fn to_map(&self) -> Map<String, Value> {
        let mut out = Map::new();
        out.insert("formation".into(), json!(self.formation.name));
        out.insert("n".into(), json!(self.formation.len()));
        out.insert("trajectory".into(), json!(self.trajectory.to_string()));
        out.insert("headings".into(), json!(self.structure.headings()));
        out.insert("cond".into(), json!(self.structure.evaluation().cond));
        out.insert(
            "sigma_max_squared".into(),
            json!(self.structure.sigma_max_sq()),
        );
        out.extend(report::simulation_json(&self.report));
        out.extend(report::sweep_json(&self.sweep));
        out.insert(
            "settings".into(),
            Value::Object(report::sim_config_json(&self.settings)),
        );
        out
    }

    /// The columns of the CSV (`stage` writes with `csv`) by name, one value per step (SI units;
    /// `saturated` as 0 or 1; `i0..` in A, `slip0..` in m/s and the step's energies in J under
    /// the dynamic model).
    pub fn columns(&self) -> Vec<(String, Vec<f64>)> {
        let trace = &self.trace;
        let n = trace.n;
        let pick = |v: &[[f64; 3]], k: usize| v.iter().map(|p| p[k]).collect::<Vec<f64>>();
        let per_wheel = |v: &[f64], i: usize| v.iter().skip(i).step_by(n.max(1)).copied().collect();
        let mut cols: Vec<(String, Vec<f64>)> = vec![("t".into(), trace.t.clone())];
        let groups: [(&[[f64; 3]], [&str; 3]); 4] = [
            (&trace.reference, ["x_ref", "y_ref", "psi_ref"]),
            (&trace.pose, ["x", "y", "psi"]),
            (&trace.error, ["e_x", "e_y", "e_psi"]),
            (&trace.twist, ["vx", "vy", "wz"]),
        ];
        for (values, names) in groups {
            cols.extend((0..3).map(|k| (names[k].to_string(), pick(values, k))));
        }
        cols.extend((0..n).map(|i| (format!("w{i}"), per_wheel(&trace.wheels, i))));
        cols.push(("sum_w2".into(), trace.power.clone()));
        let saturated = trace.saturated.iter().map(|&s| f64::from(u8::from(s)));
        cols.push(("saturated".into(), saturated.collect()));
        if trace.has_dynamics() {
            cols.extend((0..n).map(|i| (format!("i{i}"), per_wheel(&trace.currents, i))));
            cols.extend((0..n).map(|i| (format!("slip{i}"), per_wheel(&trace.slips, i))));
            for (k, name) in crate::sim::energy_columns().iter().enumerate() {
                cols.push((
                    name.to_string(),
                    trace.energy.iter().map(|e| e[k]).collect(),
                ));
            }
        }
        cols
    }

    /// The run's figure: path, errors and wheel speeds.
    pub fn figure(&self) -> Grid {
        let rep = &self.report;
        let title = format!(
            "{} on {}: E = {:.1} rad²/s, RMS error x {:.2} mm, y {:.2} mm, ψ {:.2}°",
            self.formation.name,
            self.trajectory.name(),
            rep.energy,
            rep.rms_error.x * 1e3,
            rep.rms_error.y * 1e3,
            rep.rms_error.heading.to_degrees()
        );
        plot::simulation::simulation_grid(
            &title,
            &self.structure,
            &self.trace,
            self.settings.dt,
            self.formation.module_diameter,
            self.settings.max_wheel_speed,
        )
    }

    /// Stages the CSV, the figure and the report.
    pub fn stage(&self, outputs: &RunOutputs) -> Result<OutputSet, CommandError> {
        outputs.stage(
            || self.trace.to_csv(),
            || self.figure(),
            &super::pretty(self),
        )
    }

    /// The human summary (stderr).
    pub fn summary(&self) -> String {
        let rep = &self.report;
        let mut s = format!(
            "{} on {} ({:.1} s, dt {} s, delay {} s): energy {:.3} rad²/s; bound Σω² ≤ σmax²‖V‖² {} (min slack {:.3e}); \
             RMS error x {:.3} mm, y {:.3} mm, heading {:.3} deg; max |ω| {:.3} rad/s; saturated {:.1} % of steps.\n",
            self.formation.name, self.trajectory, rep.duration, rep.dt, rep.delay, rep.energy,
            if rep.bound_holds { "holds at every step" } else { "FAILED" },
            rep.bound_min_slack, rep.rms_error.x * 1e3, rep.rms_error.y * 1e3,
            rep.rms_error.heading.to_degrees(), rep.max_wheel_speed, 100.0 * rep.saturated_fraction,
        );
        if let Some(x) = &rep.extras {
            s.push_str(&format!(
                "dynamic model: electrical {:.3} J, copper loss {:.3} J, max current {:.3} A, max slip {:.2} mm/s, \
                 sliding {:.2} % of wheel-substeps, {} dock failure(s).\n",
                x.electrical_energy, x.copper_loss_energy, x.peak_current, x.max_slip_speed * 1e3,
                100.0 * x.slip_fraction(), x.dock_failures
            ));
        }
        s
    }

    /// Failed when the energy bound failed under the kinematic model (a bug): under the dynamic
    /// model the reached wheel speeds need not lie in the range of M (wheels slip or fight).
    pub fn verdict(&self) -> Verdict {
        let rep = &self.report;
        if rep.bound_holds || rep.extras.is_some() {
            Verdict::Passed
        } else {
            Verdict::Failed(format!(
                "the energy bound failed at {} of {} steps: this is a bug, please report it",
                rep.bound_violations, rep.steps
            ))
        }
    }
}

impl Serialize for SimulateReport {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_map().serialize(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::families;

    #[test]
    fn a_run_serializes_stages_and_passes() {
        let dir = std::env::temp_dir().join(format!("omniform-cmd-sim-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = families::ring(4).unwrap();
        let f = f.with_headings(&crate::kinematics::tangential_headings(&f.positions()));
        let file = dir.join("ring.json");
        std::fs::write(&file, f.to_json_string()).unwrap();
        let req = SimulateRequest {
            file,
            sim: SimOptions {
                trajectory: "line".into(),
                duration: Some(1.0),
                ..SimOptions::default()
            },
            outputs: RunOutputs {
                out: Some(dir.join("r.json")),
                csv: Some(dir.join("r.csv")),
                plot: None,
            },
        };
        let rep = run(&req).unwrap();
        let keys: Vec<String> = rep.to_map().keys().take(3).cloned().collect();
        assert_eq!(keys, ["formation", "n", "trajectory"]);
        assert_eq!(rep.verdict(), Verdict::Passed);
        rep.stage(&req.outputs).unwrap().commit().unwrap();
        let json: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("r.json")).unwrap()).unwrap();
        assert_eq!(json["steps"], json!(rep.report.steps));
        let csv = std::fs::read_to_string(dir.join("r.csv")).unwrap();
        assert_eq!(csv.lines().count(), rep.report.steps + 1);
        // The named columns are the CSV's, header and values.
        let cols = rep.columns();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let names: Vec<&str> = cols.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, header);
        let second: Vec<f64> = lines
            .nth(1)
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(cols.iter().map(|(_, v)| v[1]).collect::<Vec<f64>>(), second);
        // A loaded formation gives the file's report; physics settings given replace the file.
        let loaded = run_on(&req, f.clone(), None).unwrap();
        assert_eq!(loaded.to_map(), rep.to_map());
        let dynamic = SimulateRequest {
            sim: SimOptions {
                model: "dynamic".into(),
                physics: Some(dir.join("no-such-physics.json")),
                ..req.sim.clone()
            },
            ..req.clone()
        };
        let e = run(&dynamic).unwrap_err().to_string();
        assert!(e.starts_with("--physics"), "{e}");
        let physics = PhysicsSettings::default();
        let d = run_on(&dynamic, f, Some(&physics)).unwrap();
        assert!(d.report.extras.is_some());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
