//! `omniform simulate`: the structure controller on a reference trajectory, with the energy check.

use std::path::PathBuf;

use super::Failure;
use omniform::command::simulate::{self, SimOptions, SimulateRequest};
use omniform::command::{parse_triple, CommandError};
use omniform::optimize::DEFAULT_SEED;
use omniform::params::{DEFAULT_DELAY, DEFAULT_DT};

/// The help text after the options: examples, outputs, exit status.
const EXAMPLES: &str = include_str!("help/simulate.txt");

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
    /// Initial pose offset from the reference: x,y,psi (m, m, rad; default 0,0,0).
    #[arg(long, allow_hyphen_values = true)]
    pub offset: Option<String>,
    /// Proportional gains (1/s): one value for all DoF or x,y,psi (default 1).
    #[arg(long)]
    pub kp: Option<String>,
    /// Integral gains (1/s²): one value for all DoF or x,y,psi (default 0.1).
    #[arg(long)]
    pub ki: Option<String>,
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
    /// The library's simulation options for these arguments.
    pub(super) fn options(self) -> Result<SimOptions, CommandError> {
        let d = SimOptions::default();
        let triple = |option, text: Option<String>, single, default| {
            text.map_or(Ok(default), |t| parse_triple(option, &t, single, "x,y,psi"))
        };
        Ok(SimOptions {
            offset: triple("offset", self.offset, false, d.offset)?,
            kp: triple("kp", self.kp, true, d.kp)?,
            ki: triple("ki", self.ki, true, d.ki)?,
            trajectory: self.trajectory,
            duration: self.duration,
            dt: self.dt,
            delay: self.delay,
            noise: self.noise,
            noise_psi: self.noise_psi,
            seed: self.seed,
            saturation: !self.no_saturation,
            max_wheel_speed: self.max_wheel_speed,
            payload: self.payload,
            model: self.model,
            physics: self.physics,
        })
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

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let req = SimulateRequest {
        file: args.file,
        sim: args.sim.options()?,
        outputs: args.outputs.into(),
    };
    let report = simulate::run(&req)?;
    super::finish(
        report.stage(&req.outputs),
        &report.summary(),
        report.verdict(),
    )
}
