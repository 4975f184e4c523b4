//! `omniform aggregate`: lone modules gather around an object, dock, reorient their wheels and
//! carry the object (the paper's Cases 3 and 4).

use std::path::PathBuf;

use super::Failure;
use omniform::aggregate::{AggregateSettings, DEFAULT_OBJECT_FRICTION, SAFETY_MARGIN};
use omniform::command::aggregate::{
    self, AggregateRequest, DEFAULT_ANIMATION_FRAMES, DEFAULT_FRAME_INTERVAL,
};
use omniform::optimize::DEFAULT_SEED;
use omniform::params::{DEFAULT_DELAY, DEFAULT_DT};

/// The help text after the options: examples, outputs, exit status.
const EXAMPLES: &str = include_str!("help/aggregate.txt");

/// Gather lone modules around an object, dock, reorient and transport it (paper Cases 3–4).
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Target formation (JSON, schema v1; headings optional); `-` reads stdin.
    formation: PathBuf,
    /// The object to cage: cylinder:radius=R or polygon:x1,y1,x2,y2,... (metres).
    #[arg(long)]
    object: String,
    /// Start poses: a JSON file, or random:seed=S[,n=N].
    #[arg(long, default_value = "random")]
    start: String,
    /// Transport trajectory: NAME[:key=value,...] or waypoints:FILE (as for `simulate`).
    #[arg(long, short)]
    trajectory: String,
    /// Payload mass carried during transport, kg (the paper uses 0.3 and 1.2): kinematic model,
    /// a modelled response lag; dynamic model, the object's own mass.
    #[arg(long, default_value_t = AggregateSettings::default().payload_mass)]
    payload: f64,
    /// Transport plant: kinematic (payload lag model) or dynamic (rapier2d rigid bodies, the
    /// object pushed through contacts); approach and reorient stay kinematic.
    #[arg(long, default_value = "kinematic", value_parser = ["kinematic", "dynamic"])]
    model: String,
    /// Physics settings JSON overriding the dynamic model's defaults (needs --model dynamic).
    #[arg(long, value_name = "FILE")]
    physics: Option<PathBuf>,
    /// The object's Coulomb ground friction coefficient under the dynamic model, 1.
    #[arg(long, default_value_t = DEFAULT_OBJECT_FRICTION)]
    object_friction: f64,
    /// Transport duration, s (default: the trajectory's natural length).
    #[arg(long)]
    duration: Option<f64>,
    /// Control period of every stage, s.
    #[arg(long, default_value_t = DEFAULT_DT)]
    dt: f64,
    /// Command delay, s.
    #[arg(long, default_value_t = DEFAULT_DELAY)]
    delay: f64,
    /// Clearance the free-space paths keep from other bodies, m.
    #[arg(long, default_value_t = SAFETY_MARGIN)]
    margin: f64,
    /// Seed of the heading optimizer (used when the formation has no headings).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Directory (created with its parents if missing) for report.json, timeline.json,
    /// paths.png/.svg, states.png, assembled.png and aggregation.gif.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Time between frames of timeline.json, s.
    #[arg(long, default_value_t = DEFAULT_FRAME_INTERVAL)]
    frame_interval: f64,
    /// Number of frames of the animation.
    #[arg(long, default_value_t = DEFAULT_ANIMATION_FRAMES as u64, value_parser = clap::value_parser!(u64).range(2..=2000))]
    animation_frames: u64,
    /// Skip the animation (it takes a few seconds to encode).
    #[arg(long)]
    no_animation: bool,
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let req = AggregateRequest {
        formation: args.formation,
        object: args.object,
        start: args.start,
        trajectory: args.trajectory,
        payload: args.payload,
        model: args.model,
        physics: args.physics,
        object_friction: args.object_friction,
        duration: args.duration,
        dt: args.dt,
        delay: args.delay,
        margin: args.margin,
        seed: args.seed,
        out: args.out,
        frame_interval: args.frame_interval,
        animation_frames: args.animation_frames as usize,
        animation: !args.no_animation,
    };
    let run = aggregate::run(&req)?;
    let summary = run.summary(req.out.as_deref());
    super::finish(run.stage(&req), &summary, run.verdict())
}
