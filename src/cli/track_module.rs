//! `omniform track-module`: one lone module tracking a reference path with the module controller
//! (the paper's Case 1).

use super::Failure;
use omniform::command::parse_triple;
use omniform::command::track_module::{self, TrackModuleRequest, DEFAULT_OFFSET};
use omniform::optimize::DEFAULT_SEED;
use omniform::params::{DEFAULT_DELAY, DEFAULT_DT};

const EXAMPLES: &str = "\
Examples:
  omniform track-module --trajectory circle --radius 0.25
  omniform track-module --trajectory circle:radius=0.25 --offset 0.05,-0.05,0.4 --plot case1.png
  omniform track-module --trajectory figure8 --delay 0.02 --noise 0.001 --seed 7 --out fig8.json
  omniform track-module --trajectory s-curve --plot s-curve   # s-curve.png and s-curve.svg

A lone module is a unicycle (wheel speed v = ωR and steering rate of the wheel heading θ): it
follows the trajectory's path with the path tangent as heading (the trajectory's ψ is not used),
with Kanayama's law v = v_r cos e_θ + k1 e_x, θ̇ = θ̇_r + k2 v_r e_y + (k3 v_r + k4) sin e_θ, errors
in the module frame, |v| ≤ 0.073 m/s and |θ̇| ≤ 1.5 rad/s. Trajectories: line, circle, figure8,
s-curve, spin-translate (its path), waypoints:FILE.

The JSON report (stdout or --out) holds rms_error and max_error {x, y (m), heading (rad)} over the
run after the first 20 % (the transient), final_error, initial_error, max_speed (m/s),
max_steering_rate (rad/s) and saturated_fraction. --plot draws the reference (dashed) and the path
(solid) with equal axes and the x, y, θ errors against time (the paper's Fig. 5).
Exit status: 0 ok, 2 bad input.";

/// Simulate one lone module tracking a path with the module controller (paper Case 1).
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Reference: NAME[:key=value,...] or waypoints:FILE (as for `simulate`).
    #[arg(long, short, default_value = "circle")]
    trajectory: String,
    /// Circle radius, m (shortcut for circle:radius=R).
    #[arg(long)]
    radius: Option<f64>,
    /// Simulated time, s (default: the trajectory's natural length, one lap for a circle).
    #[arg(long)]
    duration: Option<f64>,
    /// Control period, s.
    #[arg(long, default_value_t = DEFAULT_DT)]
    dt: f64,
    /// Command delay, s (rounded to whole control periods).
    #[arg(long, default_value_t = DEFAULT_DELAY)]
    delay: f64,
    /// Initial pose minus the reference's initial pose: x,y,theta (m, m, rad; default
    /// 0.05,-0.05,0.4).
    #[arg(long, allow_hyphen_values = true)]
    offset: Option<String>,
    /// Standard deviation of the measured position noise, m.
    #[arg(long, default_value_t = 0.0)]
    noise: f64,
    /// Standard deviation of the measured heading noise, rad.
    #[arg(long, default_value_t = 0.0)]
    noise_theta: f64,
    /// Seed of the noise.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    #[command(flatten)]
    outputs: super::RunOutputs,
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let req = TrackModuleRequest {
        trajectory: args.trajectory,
        radius: args.radius,
        duration: args.duration,
        dt: args.dt,
        delay: args.delay,
        offset: match &args.offset {
            Some(t) => parse_triple("offset", t, false, "x,y,theta")?,
            None => DEFAULT_OFFSET,
        },
        noise: args.noise,
        noise_theta: args.noise_theta,
        seed: args.seed,
        outputs: args.outputs.into(),
    };
    let report = track_module::run(&req)?;
    super::finish(
        report.stage(&req.outputs),
        &report.summary(),
        report.verdict(),
    )
}
