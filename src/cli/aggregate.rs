//! `omniform aggregate`: lone modules gather around an object, dock, reorient their wheels and
//! carry the object (the paper's Cases 3 and 4).

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::{read_formation, write_output, Failure};
use omniform::aggregate::{
    self, plot, AggregateReport, AggregateSettings, Object, Stage, StartSpec,
};
use omniform::optimize::DEFAULT_SEED;
use omniform::physics::PhysicsSettings;
use omniform::sim::PlantModel;
use omniform::trajectory::Trajectory;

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
    #[arg(long, default_value_t = 0.3)]
    payload: f64,
    /// Transport plant: kinematic (payload lag model) or dynamic (rapier2d rigid bodies, the
    /// object pushed through contacts); approach and reorient stay kinematic.
    #[arg(long, default_value = "kinematic", value_parser = ["kinematic", "dynamic"])]
    model: String,
    /// Physics settings JSON overriding the dynamic model's defaults (needs --model dynamic).
    #[arg(long, value_name = "FILE")]
    physics: Option<PathBuf>,
    /// The object's Coulomb ground friction coefficient under the dynamic model, 1.
    #[arg(long, default_value_t = aggregate::DEFAULT_OBJECT_FRICTION)]
    object_friction: f64,
    /// Transport duration, s (default: the trajectory's natural length).
    #[arg(long)]
    duration: Option<f64>,
    /// Control period of every stage, s.
    #[arg(long, default_value_t = 0.01)]
    dt: f64,
    /// Command delay, s.
    #[arg(long, default_value_t = 0.02)]
    delay: f64,
    /// Clearance the free-space paths keep from other bodies, m.
    #[arg(long, default_value_t = aggregate::SAFETY_MARGIN)]
    margin: f64,
    /// Seed of the heading optimizer (used when the formation has no headings).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Directory for report.json, timeline.json, paths.png/.svg, states.png, assembled.png and aggregation.gif.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Time between frames of timeline.json, s.
    #[arg(long, default_value_t = 0.1)]
    frame_interval: f64,
    /// Number of frames of the animation.
    #[arg(long, default_value_t = 120, value_parser = clap::value_parser!(u64).range(2..=2000))]
    animation_frames: u64,
    /// Skip the animation (it takes a few seconds to encode).
    #[arg(long)]
    no_animation: bool,
}

/// The settings of the run from the command line.
fn settings(args: &Args) -> anyhow::Result<AggregateSettings> {
    let physics = args
        .physics
        .as_deref()
        .map(PhysicsSettings::from_json_file)
        .transpose()
        .context("--physics")?;
    let model = PlantModel::parse(&args.model, physics).map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(AggregateSettings {
        dt: args.dt,
        delay: args.delay,
        payload_mass: args.payload,
        transport_duration: args.duration,
        margin: args.margin,
        optimizer: omniform::optimize::OptimizeSettings {
            seed: args.seed,
            ..omniform::optimize::OptimizeSettings::default()
        },
        seed: args.seed,
        model,
        object_friction: args.object_friction,
        ..AggregateSettings::default()
    })
}

/// Writes `dir`/report.json (`json`), timeline.json, the paths figure, the assembled structure
/// and (unless turned off) the animation.
fn write_files(
    args: &Args,
    dir: &Path,
    outcome: &aggregate::Outcome,
    trajectory: &Trajectory,
    json: &str,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let write = |name: &str, text: &str| -> anyhow::Result<()> {
        let p = dir.join(name);
        omniform::io::write_atomic(&p, text.as_bytes())
            .with_context(|| format!("cannot write {}", p.display()))
    };
    write("report.json", json)?;
    write(
        "timeline.json",
        &outcome.timeline.to_json(args.frame_interval),
    )?;
    let grid = plot::paths_grid(outcome, trajectory);
    for name in ["paths.png", "paths.svg"] {
        let p = dir.join(name);
        grid.save(&p)
            .with_context(|| format!("cannot draw {}", p.display()))?;
    }
    let p = dir.join("states.png");
    plot::states_grid(outcome)
        .save(&p)
        .with_context(|| format!("cannot draw {}", p.display()))?;
    if let Some(st) = outcome.report.span(Stage::Reorient) {
        let p = dir.join("assembled.png");
        plot::snapshot(outcome, st.end, &p)
            .with_context(|| format!("cannot draw {}", p.display()))?;
    }
    if !args.no_animation {
        let p = dir.join("aggregation.gif");
        plot::animate(outcome, &p, args.animation_frames as usize, (480, 480), 100)
            .with_context(|| format!("cannot write {}", p.display()))?;
    }
    Ok(())
}

/// The one-line summary printed on stderr (`out`: the output directory, if any).
fn summary_line(report: &AggregateReport, out: Option<&Path>) -> String {
    let tr = &report.transport;
    format!(
        "{}: {} of {} modules docked around {} in {:.1} s (approach; assignment {:.3} m in all), wheels \
         reoriented in {:.1} s ({} headings), transport on {} for {:.1} s with {} kg: RMS error x {:.2} mm, \
         y {:.2} mm, psi {:.2} deg, energy {:.2} rad²/s; min clearance {:.2} mm between {} and {} \
         (undocked), {}; {} steps in {:.2} s{}.",
        report.formation,
        report.slots,
        report.modules,
        report.object,
        report.stage_duration(Stage::Approach),
        report.assignment_distance,
        report.stage_duration(Stage::Reorient),
        report.headings_source,
        tr.trajectory,
        tr.duration,
        tr.payload_mass,
        tr.rms_error[0] * 1e3,
        tr.rms_error[1] * 1e3,
        tr.rms_error[2].to_degrees(),
        tr.energy,
        report.min_clearance_undocked.clearance * 1e3,
        report.min_clearance_undocked.between[0],
        report.min_clearance_undocked.between[1],
        if report.overlap_free {
            "no overlap at any step".to_string()
        } else {
            format!("OVERLAP: min clearance {:.3} mm", report.min_clearance * 1e3)
        },
        report.steps,
        report.elapsed_s,
        match out {
            Some(d) => format!("; wrote {}", d.display()),
            None => String::new(),
        }
    )
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let formation = read_formation(&args.formation)?;
    let object = Object::parse(&args.object).context("--object")?;
    let trajectory = Trajectory::parse(&args.trajectory).context("--trajectory")?;
    if !(args.frame_interval.is_finite() && args.frame_interval > 0.0) {
        return Err(anyhow::anyhow!(
            "--frame-interval {}: must be a finite number > 0 (s)",
            args.frame_interval
        )
        .into());
    }
    let spec = StartSpec::parse(&args.start).context("--start")?;
    let starts = aggregate::resolve_start(&spec, &formation, &trajectory).context("--start")?;
    let settings = settings(&args)?;
    let outcome = aggregate::run(&formation, &object, &starts, &trajectory, &settings).map_err(
        |e| match e {
            aggregate::AggregateError::Config { field, message } => {
                anyhow::anyhow!("--{field}: {message}")
            }
            other => anyhow::Error::from(other).context(format!("{}", args.formation.display())),
        },
    )?;
    let report = &outcome.report;
    let json = serde_json::to_string_pretty(report).context("cannot encode the report")? + "\n";
    if let Some(dir) = &args.out {
        write_files(&args, dir, &outcome, &trajectory, &json)?;
    }
    write_output(None, &json)?;
    eprintln!("{}", summary_line(report, args.out.as_deref()));
    if let Some(p) = &report.transport.physics {
        eprintln!(
            "dynamic transport: object {} (max offset {:.2} mm, escape beyond {:.1} mm), {} dock \
             failures, electrical {:.3} J, copper loss {:.3} J, slip {:.2} %.",
            if p.object_escaped {
                "ESCAPED"
            } else {
                "stayed caged"
            },
            p.object_max_offset * 1e3,
            p.escape_distance * 1e3,
            p.dock_failures,
            p.electrical_energy,
            p.copper_loss,
            p.slip_fraction * 100.0
        );
    }
    if report.overlap_free {
        Ok(())
    } else {
        Err(Failure::CheckFailed)
    }
}
