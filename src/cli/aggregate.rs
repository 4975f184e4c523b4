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

const EXAMPLES: &str = "\
Examples:
  omniform aggregate formations/hexagon-cage.json --object cylinder:radius=0.04 --start random:seed=1 \\
      --trajectory circle --out cage-run
  omniform aggregate formations/hexagon-cage.json --object cylinder:radius=0.05 --start starts.json \\
      --trajectory s-curve --payload 1.2 --out heavy
  omniform aggregate formations/hexagon-cage.json --object polygon:0.03,0.03,-0.03,0.03,-0.03,-0.03,0.03,-0.03 \\
      --start random:seed=4,n=8 --trajectory line --duration 20

Stages: the formation (headings from the file, or optimized when it has none) is placed with its
origin on the object at the trajectory's initial pose; modules are assigned to slots (Hungarian
method on travel distance), drive there one at a time on collision-free paths (the final 6 cm
straight in along the docking face normal; each docks to one already in place), turn their wheels
to the optimized headings without moving, then the structure carries the object along the
trajectory (structure controller; --payload kg).

Models (--model): kinematic (default) carries the object at the structure origin and applies the
payload lag model (a modelled first-order lag and speed loss growing with --payload, not
physics). dynamic runs the transport on the rapier2d plant (wheel slip, DC motors, magnetic
docks; --physics FILE overrides its constants) with the object as a free rigid body of mass
--payload and ground friction --object-friction, pushed by the modules through contacts; the
report's transport section then adds model, object_escaped (its centre went farther from the
structure origin than the cage's inner clearance radius, or outside the polygon of module
centres), object_max_offset (m), escape_distance (m), dock_failures, electrical_energy (J),
copper_loss (J) and slip_fraction, and timeline.json holds the object's simulated pose. The
approach and reorient stages are kinematic under both models (lone modules are unicycles).

Objects: cylinder:radius=R, polygon:x1,y1,x2,y2,x3,y3,... (metres, around the reference point).
Start: a JSON file {\"modules\": [{\"id\": \"r0\", \"x\": 0.6, \"y\": 0.1, \"theta\": 0.0}, ...]} (world
frame, m and rad), or random:seed=S[,n=N] (N defaults to the number of slots).

The JSON report (stdout) holds min_clearance (m, over all module pairs and module–object, every
step of every stage), min_clearance_undocked, overlap_free, caged and the cage check (clearance,
escape_gap), stages [{name, start, end}] (s), the assignment, the docking order and the transport
tracking errors (x, y m; psi rad) and energy. --out DIR also writes DIR/report.json,
DIR/timeline.json (every module's pose, --frame-interval apart), DIR/paths.png and .svg (every
path coloured by stage, the paper's Fig. 7), DIR/states.png (every module's x, y and wheel heading
against time, the paper's Fig. 7b), DIR/assembled.png (the structure once the wheels are turned)
and DIR/aggregation.gif (the animation).
Exit status: 0 ok, 1 two bodies overlapped during the run, 2 bad input (object not caged, bad
start file, overlapping starts, too few modules, unreachable slot, ...).";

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
    /// Directory for report.json, timeline.json, paths.png/.svg, states.png, assembled.png and aggregation.gif.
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
