//! `omniform simulate`: the structure controller on a reference trajectory, with the energy check.

use std::path::PathBuf;

use anyhow::Context;
use serde_json::{json, Value};

use super::{read_formation, triple, Failure};
use omniform::control::PiGains;
use omniform::formation::Formation;
use omniform::optimize::DEFAULT_SEED;
use omniform::params::{self, DEFAULT_DELAY, DEFAULT_DT};
use omniform::physics::PhysicsSettings;
use omniform::sim::{self, PlantModel, SimSettings, Structure};
use omniform::trajectory::Trajectory;
use omniform::{plot, report};

const EXAMPLES: &str = "\
Examples:
  omniform optimize formations/rectangle-2x3.json --out rect.result.json
  omniform simulate rect.result.json --trajectory figure8
  omniform simulate rect.result.json --trajectory circle:radius=0.3,spin=0.05 --plot rect-circle   # .png + .svg
  omniform simulate rect.result.json --trajectory s-curve --delay 0.02 --noise 0.001 --seed 3 --csv run.csv
  omniform simulate rect.result.json --trajectory spin-translate:rate=0.1 --offset 0.05,0,0.2 --no-saturation
  omniform simulate rect.result.json --trajectory waypoints:path.csv --payload 1.2
  omniform simulate rect.result.json --trajectory figure8 --model dynamic --physics grippy.json --csv dyn.csv

Trajectories (NAME or NAME:key=value,...; SI units):
  line:speed=0.04,direction=0,heading=0          circle:radius=0.25,speed=0.04,heading=0,spin=0
  figure8:size=0.3,period=60,heading_amplitude=0.5   spin-translate:speed=0.03,direction=0,rate=0.1
  s-curve:speed=0.02,amplitude=0.2,wavelength=0.8    waypoints:FILE (CSV t,x,y[,psi] or JSON)

The JSON report (stdout or --out) holds energy = Σ_steps Σ_i ω_i² Δt (rad²/s), the per-step bound
Σω² ≤ σmax²‖V‖² (bound_holds, bound_min_slack), rms/max/final tracking error (x, y m; heading rad),
max_wheel_speed (rad/s) and saturated_fraction. --csv writes every step (t, reference and actual
pose, errors, V in the structure frame, each wheel speed in rad/s) so the figures can be rechecked.
--model dynamic (rigid body, wheel slip, DC motors at 500 Hz; --physics FILE overrides its JSON
settings) adds electrical_energy_j, copper_loss_j, max_current_a, max_slip_speed (m/s),
slip_fraction and dock_failures, and per-wheel current (i0.., A) and slip (slip0.., m/s) CSV columns.
Exit status: 0 ok, 1 the energy bound failed at some step (a bug; kinematic model only), 2 bad input.";

/// Settings shared by `simulate` and `compare`.
#[derive(Debug, Clone, clap::Args)]
pub(super) struct SimArgs {
    /// Reference trajectory: NAME[:key=value,...] or waypoints:FILE (see below).
    #[arg(long, short)]
    pub trajectory: String,
    /// Simulated time, s (default: the trajectory's natural length: one lap, period or wavelength; 60 s for lines).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Control period, s.
    #[arg(long, default_value_t = DEFAULT_DT)]
    pub dt: f64,
    /// Command delay, s (rounded to whole control periods).
    #[arg(long, default_value_t = DEFAULT_DELAY)]
    pub delay: f64,
    /// Standard deviation of the measured position noise, m.
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Standard deviation of the measured heading noise, rad.
    #[arg(long, default_value_t = 0.0)]
    pub noise_psi: f64,
    /// Seed of the noise (and of random configurations in `compare`).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Turn the wheel-speed saturation |ω_i| ≤ ω_max off.
    #[arg(long)]
    pub no_saturation: bool,
    /// ω_max, rad/s (default v_max / R = 0.073 m/s / R).
    #[arg(long)]
    pub max_wheel_speed: Option<f64>,
    /// Initial pose offset from the reference: x,y,psi (m, m, rad).
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true)]
    pub offset: String,
    /// Proportional gains (1/s): one value for all DoF or x,y,psi.
    #[arg(long, default_value = "1")]
    pub kp: String,
    /// Integral gains (1/s²): one value for all DoF or x,y,psi.
    #[arg(long, default_value = "0.1")]
    pub ki: String,
    /// Payload mass, kg (kinematic model: a modelled response lag; dynamic model: a mass carried
    /// on the structure; see README).
    #[arg(long, default_value_t = 0.0)]
    pub payload: f64,
    /// Plant model: kinematic (wheels reach their setpoints at once) or dynamic (rigid body,
    /// wheel slip, DC motors at 500 Hz; the wheel-scaling saturation is off, the motors' voltage
    /// limit saturates instead).
    #[arg(long, default_value = "kinematic", value_parser = ["kinematic", "dynamic"])]
    pub model: String,
    /// Physics settings JSON overriding the dynamic model's defaults (unknown fields rejected).
    #[arg(long, value_name = "FILE")]
    pub physics: Option<PathBuf>,
}

impl SimArgs {
    /// The plant model of `--model` and `--physics`.
    pub(super) fn model(&self) -> anyhow::Result<PlantModel> {
        let physics = match &self.physics {
            Some(p) => Some(PhysicsSettings::from_json_file(p).context("--physics")?),
            None => None,
        };
        PlantModel::parse(&self.model, physics).map_err(|e| anyhow::anyhow!("--model: {e}"))
    }

    /// The trajectory and simulation settings for a structure with wheel radius `wheel_radius`.
    pub(super) fn build(&self, wheel_radius: f64) -> anyhow::Result<(Trajectory, SimSettings)> {
        let trajectory = Trajectory::parse(&self.trajectory).context("--trajectory")?;
        let settings = SimSettings {
            duration: self
                .duration
                .unwrap_or_else(|| trajectory.default_duration()),
            dt: self.dt,
            delay: self.delay,
            noise_position: self.noise,
            noise_heading: self.noise_psi,
            seed: self.seed,
            saturation: !self.no_saturation,
            max_wheel_speed: self
                .max_wheel_speed
                .unwrap_or_else(|| params::max_wheel_speed(wheel_radius)),
            initial_offset: triple("offset", &self.offset, false, "x,y,psi")?,
            gains: PiGains {
                kp: triple("kp", &self.kp, true, "x,y,psi")?,
                ki: triple("ki", &self.ki, true, "x,y,psi")?,
            },
            payload_mass: self.payload,
            record: true,
            model: self.model()?,
        };
        settings.validate().map_err(|e| anyhow::anyhow!("--{e}"))?;
        Ok((trajectory, settings))
    }
}

/// Simulate a structure (a result file) under the structure controller.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Formation with headings (a result file of `optimize`); `-` reads stdin.
    file: PathBuf,
    #[command(flatten)]
    sim: SimArgs,
    #[command(flatten)]
    outputs: super::RunOutputs,
}

/// `FILE.png` / `FILE.svg` as given; any other PREFIX gives `PREFIX.png` and `PREFIX.svg`.
pub(super) fn figure_targets(p: &std::path::Path) -> Vec<PathBuf> {
    let ext = p
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") | Some("svg") => vec![p.to_path_buf()],
        _ => ["png", "svg"]
            .iter()
            .map(|e| {
                let mut s = p.as_os_str().to_owned();
                s.push(format!(".{e}"));
                PathBuf::from(s)
            })
            .collect(),
    }
}

/// The structure of a file with headings, with the file named in the error.
pub(super) fn structure_of(
    file: &std::path::Path,
    formation: &Formation,
) -> anyhow::Result<Structure> {
    Structure::from_formation(formation).with_context(|| format!("{}", file.display()))
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let formation = read_formation(&args.file)?;
    let structure = structure_of(&args.file, &formation)?;
    let (trajectory, settings) = args.sim.build(formation.wheel_radius)?;
    let (rep, trace) =
        sim::simulate(&structure, &trajectory, &settings).map_err(anyhow::Error::from)?;
    let trace = trace.expect("recorded");
    let sweep = sim::energy::direction_sweep(&structure, sim::compare::SWEEP_DIRECTIONS);
    let e = structure.evaluation();
    let mut out = serde_json::Map::new();
    out.insert("formation".into(), json!(formation.name));
    out.insert("n".into(), json!(formation.len()));
    out.insert("trajectory".into(), json!(trajectory.to_string()));
    out.insert("headings".into(), json!(structure.headings()));
    out.insert("cond".into(), json!(e.cond));
    out.insert("sigma_max_squared".into(), json!(structure.sigma_max_sq()));
    out.extend(report::simulation_json(&rep));
    out.extend(report::sweep_json(&sweep));
    out.insert(
        "settings".into(),
        Value::Object(report::sim_config_json(&settings)),
    );
    args.outputs.write_csv(|| trace.to_csv())?;
    args.outputs.draw(|| {
        let title = format!(
            "{} on {}: E = {:.1} rad²/s, RMS error {:.2} mm / {:.2} mm / {:.2} deg",
            formation.name,
            trajectory.name(),
            rep.energy,
            rep.rms_error.x * 1e3,
            rep.rms_error.y * 1e3,
            rep.rms_error.heading.to_degrees()
        );
        plot::simulation::simulation_grid(
            &title,
            &structure,
            &trace,
            settings.dt,
            formation.module_diameter,
            settings.max_wheel_speed,
        )
    })?;
    args.outputs.write_report(out)?;
    eprintln!(
        "{} on {} ({:.1} s, dt {} s, delay {} s): energy {:.3} rad²/s; bound Σω² ≤ σmax²‖V‖² {} (min slack {:.3e}); \
         RMS error x {:.3} mm, y {:.3} mm, psi {:.3} deg; max |ω| {:.3} rad/s; saturated {:.1} % of steps.",
        formation.name,
        trajectory,
        rep.duration,
        rep.dt,
        rep.delay,
        rep.energy,
        if rep.bound_holds { "holds at every step" } else { "FAILED" },
        rep.bound_min_slack,
        rep.rms_error.x * 1e3,
        rep.rms_error.y * 1e3,
        rep.rms_error.heading.to_degrees(),
        rep.max_wheel_speed,
        100.0 * rep.saturated_fraction,
    );
    if let Some(x) = &rep.extras {
        eprintln!(
            "dynamic model: electrical {:.3} J, copper loss {:.3} J, max current {:.3} A, max slip {:.2} mm/s, \
             sliding {:.2} % of wheel-substeps, {} dock failure(s).",
            x.electrical_energy,
            x.copper_loss_energy,
            x.peak_current,
            x.max_slip_speed * 1e3,
            100.0 * x.slip_fraction(),
            x.dock_failures
        );
    }
    // Under the dynamic model the reached wheel speeds need not lie in the range of M (wheels
    // slip or fight), so a step above the bound is physics, not a bug.
    if rep.bound_holds || rep.extras.is_some() {
        Ok(())
    } else {
        eprintln!(
            "error: the energy bound failed at {} of {} steps: this is a bug, please report it",
            rep.bound_violations, rep.steps
        );
        Err(Failure::CheckFailed)
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn plot_targets_from_file_or_prefix() {
        use std::path::{Path, PathBuf};
        assert_eq!(
            super::figure_targets(Path::new("a/b.PNG")),
            vec![PathBuf::from("a/b.PNG")]
        );
        assert_eq!(
            super::figure_targets(Path::new("out/run1")),
            vec![PathBuf::from("out/run1.png"), PathBuf::from("out/run1.svg")]
        );
        assert_eq!(
            super::figure_targets(Path::new("run.v2")),
            vec![PathBuf::from("run.v2.png"), PathBuf::from("run.v2.svg")]
        );
    }
}
