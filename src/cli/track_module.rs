//! `omniform track-module`: one lone module tracking a reference path with the module controller
//! (the paper's Case 1).

use anyhow::Context;
use serde_json::{json, Value};

use super::{triple, Failure};
use omniform::aggregate::plot::module_tracking_grid;
use omniform::optimize::DEFAULT_SEED;
use omniform::params::{DEFAULT_DELAY, DEFAULT_DT, SETTLING_FRACTION};
use omniform::sim::{simulate_module, ModuleSettings};
use omniform::trajectory::Trajectory;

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
    /// Initial pose minus the reference's initial pose: x,y,theta (m, m, rad).
    #[arg(long, default_value = "0.05,-0.05,0.4", allow_hyphen_values = true)]
    offset: String,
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

/// The trajectory spec with `--radius` folded in.
fn trajectory_spec(spec: &str, radius: Option<f64>) -> anyhow::Result<String> {
    let Some(r) = radius else {
        return Ok(spec.to_string());
    };
    let name = spec.split(':').next().unwrap_or("").trim();
    if name != "circle" {
        anyhow::bail!("--radius applies to the circle trajectory only, not to \"{name}\"");
    }
    Ok(if spec.contains(':') {
        format!("{spec},radius={r}")
    } else {
        format!("circle:radius={r}")
    })
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let spec = trajectory_spec(&args.trajectory, args.radius)?;
    let trajectory = Trajectory::parse(&spec).context("--trajectory")?;
    let settings = ModuleSettings {
        duration: args
            .duration
            .unwrap_or_else(|| trajectory.default_duration()),
        dt: args.dt,
        delay: args.delay,
        initial_offset: triple("offset", &args.offset, false, "x,y,theta")?,
        noise_position: args.noise,
        noise_heading: args.noise_theta,
        seed: args.seed,
        ..ModuleSettings::default()
    };
    let (rep, trace) =
        simulate_module(&trajectory, &settings).map_err(|e| anyhow::anyhow!("--{e}"))?;
    let trace = trace.context("no trace recorded")?;
    args.outputs.write_csv(|| trace.to_csv())?;
    args.outputs.draw(|| {
        let title = format!(
            "lone module, {}: RMS error after {:.0} % x {:.2} mm, y {:.2} mm, θ {:.2}°",
            trajectory.name(),
            100.0 * SETTLING_FRACTION,
            rep.rms_error.x * 1e3,
            rep.rms_error.y * 1e3,
            rep.rms_error.heading.to_degrees()
        );
        module_tracking_grid(&title, &trace)
    })?;
    let c = &settings.controller;
    let mut out = serde_json::Map::new();
    out.insert("trajectory".into(), json!(trajectory.to_string()));
    out.insert("initial_offset".into(), json!(settings.initial_offset));
    out.insert(
        "gains".into(),
        serde_json::to_value(c.gains).context("cannot encode the gains")?,
    );
    out.insert(
        "limits".into(),
        serde_json::to_value(c.limits).context("cannot encode the limits")?,
    );
    out.insert(
        "noise".into(),
        json!({"position": settings.noise_position, "heading": settings.noise_heading, "seed": settings.seed}),
    );
    if let Value::Object(m) = serde_json::to_value(&rep).context("cannot encode the report")? {
        out.extend(m);
    }
    out.insert(
        "units".into(),
        json!({"x": "m", "y": "m", "theta": "rad", "t": "s", "speed": "m/s", "steering_rate": "rad/s"}),
    );
    args.outputs.write_report(out)?;
    eprintln!(
        "lone module on {} ({:.1} s, dt {} s, delay {} s, offset {:?}): after the first {:.0} % RMS error \
         x {:.3} mm, y {:.3} mm, θ {:.3} deg; max x {:.3} mm, y {:.3} mm, θ {:.3} deg; final |e| {:.3} mm; \
         max |v| {:.4} m/s, max |θ̇| {:.3} rad/s, limited {:.1} % of steps.",
        trajectory,
        rep.duration,
        rep.dt,
        rep.delay,
        settings.initial_offset,
        100.0 * SETTLING_FRACTION,
        rep.rms_error.x * 1e3,
        rep.rms_error.y * 1e3,
        rep.rms_error.heading.to_degrees(),
        rep.max_error.x * 1e3,
        rep.max_error.y * 1e3,
        rep.max_error.heading.to_degrees(),
        rep.final_error.x.hypot(rep.final_error.y) * 1e3,
        rep.max_speed,
        rep.max_steering_rate,
        100.0 * rep.saturated_fraction,
    );
    Ok(())
}
