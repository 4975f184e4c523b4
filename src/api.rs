//! One-call entry points for programs that embed omniform, such as the Python package in
//! `python/`: the result file of an optimization with its energy check, a simulation's JSON report
//! with its time series as named columns, simulation settings by name with the command line's
//! defaults, and the loaded inputs of a sweep.
//!
//! Each function returns exactly what the matching subcommand writes (same keys, same numbers),
//! so a binding only converts types and never repeats the library's logic. SI units throughout:
//! metres, radians, seconds.

use serde_json::{json, Map, Value};

use crate::control::PiGains;
use crate::formation::Formation;
use crate::optimize::{self, OptimizeSettings, Solution};
use crate::params;
use crate::report;
use crate::sim::energy_check::{self, EnergyCheck, EnergyCheckLevel};
use crate::sim::{self, PlantModel, SimError, SimReport, SimSettings, SimTrace, Structure};
use crate::sweep::row::Failure;
use crate::sweep::run::{self, SweepError};
use crate::trajectory::Trajectory;
use crate::Objective;

/// An optimized formation: the result file's formation, the solution and the energy check run.
#[derive(Debug, Clone)]
pub struct Optimized {
    /// The result formation: optimal headings (rad), `optimization` and, when run, `energy_check`.
    pub result: Formation,
    /// The optimizer's solution (headings in rad, objective, lower bound, gap).
    pub solution: Solution,
    /// The energy check, when one was asked for.
    pub energy_check: Option<EnergyCheck>,
}

/// Optimizes the headings (rad) of `formation` and, unless `level` is None, runs the energy check:
/// the result file `omniform optimize` writes (`result.to_json_string()`), `elapsed_s` aside.
pub fn optimize_formation(
    formation: &Formation,
    settings: &OptimizeSettings,
    level: Option<EnergyCheckLevel>,
) -> Result<Optimized, SimError> {
    let positions = formation.positions();
    let r = formation.wheel_radius;
    let solution = optimize::optimize(&Objective::new(&positions, r), settings);
    let energy_check = level
        .map(|l| energy_check::run(&positions, &solution.headings, r, l, false))
        .transpose()?;
    let mut result = report::result_formation(formation, &solution, settings);
    result.energy_check = energy_check.as_ref().map(report::energy_check_json);
    Ok(Optimized {
        result,
        solution,
        energy_check,
    })
}

/// The energy check level named `quick`, `full` or `dynamic`; `none` gives None.
pub fn energy_check_level(name: &str) -> Result<Option<EnergyCheckLevel>, String> {
    Ok(Some(match name {
        "none" => return Ok(None),
        "quick" => EnergyCheckLevel::Quick,
        "full" => EnergyCheckLevel::Full,
        "dynamic" => EnergyCheckLevel::Dynamic,
        other => {
            return Err(format!(
                "unknown energy check \"{other}\" (expected none, quick, full or dynamic)"
            ))
        }
    }))
}

/// Simulation settings by name, as `omniform simulate` takes them; None takes the command line's default.
#[derive(Debug, Clone, Default)]
pub struct SimOptions {
    /// Simulated time, s (default: the trajectory's natural length).
    pub duration: Option<f64>,
    /// Control period, s (default 0.01).
    pub dt: Option<f64>,
    /// Command delay, s (default 0.02).
    pub delay: Option<f64>,
    /// Standard deviation of the measured position noise, m (default 0).
    pub noise: Option<f64>,
    /// Standard deviation of the measured heading noise, rad (default 0).
    pub noise_psi: Option<f64>,
    /// Seed of the noise (default the optimizer's seed).
    pub seed: Option<u64>,
    /// Wheel-speed saturation |ω_i| ≤ ω_max on (default true).
    pub saturation: Option<bool>,
    /// ω_max, rad/s (default v_max / R).
    pub max_wheel_speed: Option<f64>,
    /// Initial pose offset from the reference (m, m, rad; default zero).
    pub offset: Option<[f64; 3]>,
    /// Proportional gains per DoF x, y, ψ, 1/s (default 1).
    pub kp: Option<[f64; 3]>,
    /// Integral gains per DoF x, y, ψ, 1/s² (default 0.1).
    pub ki: Option<[f64; 3]>,
    /// Payload mass, kg (default 0).
    pub payload: Option<f64>,
    /// Plant model (default kinematic).
    pub model: Option<PlantModel>,
}

impl SimOptions {
    /// The validated settings for `trajectory` and a structure of wheel radius `wheel_radius` (m);
    /// the error names the setting as the command-line option does.
    pub fn settings(
        &self,
        trajectory: &Trajectory,
        wheel_radius: f64,
    ) -> Result<SimSettings, SimError> {
        let base = SimSettings::default();
        let gains = PiGains {
            kp: self.kp.unwrap_or(base.gains.kp),
            ki: self.ki.unwrap_or(base.gains.ki),
        };
        let settings = SimSettings {
            duration: self
                .duration
                .unwrap_or_else(|| trajectory.default_duration()),
            dt: self.dt.unwrap_or(base.dt),
            delay: self.delay.unwrap_or(base.delay),
            noise_position: self.noise.unwrap_or(base.noise_position),
            noise_heading: self.noise_psi.unwrap_or(base.noise_heading),
            seed: self.seed.unwrap_or(base.seed),
            saturation: self.saturation.unwrap_or(base.saturation),
            max_wheel_speed: self
                .max_wheel_speed
                .unwrap_or_else(|| params::max_wheel_speed(wheel_radius)),
            initial_offset: self.offset.unwrap_or(base.initial_offset),
            gains,
            payload_mass: self.payload.unwrap_or(base.payload_mass),
            record: true,
            model: self.model.clone().unwrap_or(base.model),
        };
        settings.validate()?;
        Ok(settings)
    }
}

/// One simulation: the JSON report `omniform simulate` writes, the run's figures and its time series.
#[derive(Debug, Clone)]
pub struct Simulated {
    /// The JSON report (formation, headings, cond, energy, bound, errors, direction sweep, settings).
    pub report: Map<String, Value>,
    /// The run's figures.
    pub summary: SimReport,
    /// The time series, one entry per control step.
    pub trace: SimTrace,
}

/// Simulates `formation` (every module with a heading, rad) on `trajectory` under `settings`.
pub fn simulate_formation(
    formation: &Formation,
    trajectory: &Trajectory,
    settings: &SimSettings,
) -> Result<Simulated, SimError> {
    let structure = Structure::from_formation(formation)?;
    let settings = SimSettings {
        record: true,
        ..settings.clone()
    };
    let (summary, trace) = sim::simulate(&structure, trajectory, &settings)?;
    let directions = sim::energy::direction_sweep(&structure, sim::compare::SWEEP_DIRECTIONS);
    let head = json!({
        "formation": formation.name,
        "n": formation.len(),
        "trajectory": trajectory.to_string(),
        "headings": structure.headings(),
        "cond": structure.evaluation().cond,
        "sigma_max_squared": structure.sigma_max_sq(),
    });
    let mut report = match head {
        Value::Object(m) => m,
        _ => Map::new(),
    };
    report.extend(report::simulation_json(&summary));
    report.extend(report::sweep_json(&directions));
    let config = report::sim_config_json(&settings);
    report.insert("settings".into(), Value::Object(config));
    Ok(Simulated {
        report,
        summary,
        trace: trace.unwrap_or_default(),
    })
}

/// The columns of the CSV `omniform simulate --csv` writes, by name, one value per step
/// (SI units; `saturated` as 0 or 1; `i0..` in A and `slip0..` in m/s under the dynamic model).
pub fn trace_columns(trace: &SimTrace) -> Vec<(String, Vec<f64>)> {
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
    }
    cols
}

/// The inputs of a sweep (formation files, directories searched for `*.json`, family specs such
/// as `polyhex:n=3..8`), loaded on `pool`: the formations in input order, and the inputs that
/// could not be loaded with the reason.
pub fn sweep_inputs(
    inputs: &[String],
    pool: &rayon::ThreadPool,
) -> Result<(Vec<Formation>, Vec<Failure>), SweepError> {
    let items = run::load(pool, run::collect_sources(inputs)?);
    let mut formations = Vec::with_capacity(items.len());
    let mut failures = Vec::new();
    for item in items {
        match item {
            Ok(f) => formations.push(f),
            Err(e) => failures.push(e),
        }
    }
    Ok((formations, failures))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rectangle() -> Formation {
        Formation::from_path(std::path::Path::new("formations/rectangle-2x3.json")).unwrap()
    }

    #[test]
    fn optimized_result_carries_its_check_and_headings() {
        let f = rectangle();
        let o = optimize_formation(
            &f,
            &OptimizeSettings::default(),
            energy_check_level("quick").unwrap(),
        )
        .unwrap();
        assert_eq!(o.result.headings().unwrap(), o.solution.headings);
        let check = o
            .result
            .energy_check
            .as_ref()
            .expect("energy check recorded");
        assert_eq!(check.get("bound_holds"), Some(&Value::Bool(true)));
        let none = optimize_formation(&f, &OptimizeSettings::default(), None).unwrap();
        assert!(none.result.energy_check.is_none() && none.energy_check.is_none());
        assert!(energy_check_level("fast").unwrap_err().contains("\"fast\""));
    }

    #[test]
    fn trace_columns_follow_the_csv() {
        let f = rectangle();
        let o = optimize_formation(&f, &OptimizeSettings::default(), None).unwrap();
        let trajectory = Trajectory::parse("circle").unwrap();
        let options = SimOptions {
            duration: Some(2.0),
            ..SimOptions::default()
        };
        let settings = options.settings(&trajectory, f.wheel_radius).unwrap();
        let s = simulate_formation(&o.result, &trajectory, &settings).unwrap();
        let cols = trace_columns(&s.trace);
        let csv = s.trace.to_csv();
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
        let ours: Vec<f64> = cols.iter().map(|(_, v)| v[1]).collect();
        assert_eq!(ours, second);
        assert_eq!(s.report["trajectory"], json!(trajectory.to_string()));
        assert_eq!(s.report["energy"], json!(s.summary.energy));
    }

    #[test]
    fn bad_settings_name_the_option() {
        let trajectory = Trajectory::parse("line").unwrap();
        let options = SimOptions {
            dt: Some(-1.0),
            ..SimOptions::default()
        };
        let e = options
            .settings(&trajectory, 0.028)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("dt:"), "{e}");
    }
}
