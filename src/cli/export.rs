//! `omniform export`: a structure with its headings as MJCF (MuJoCo) or URDF (ROS 2, Gazebo,
//! Isaac Sim, PyBullet).

use std::path::PathBuf;

use clap::ValueEnum;

use super::Failure;
use omniform::command::export::{self, ExportRequest};

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Format {
    Mjcf,
    Urdf,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Actuator {
    Velocity,
    Motor,
}

const EXAMPLES: &str = "\
Examples:
  omniform optimize formations/rectangle-2x3.json --out rect.result.json
  omniform export rect.result.json --format mjcf --out rect.xml
  omniform export rect.result.json --format urdf --out rect.urdf
  omniform optimize formations/triangle.json | omniform export - --format urdf --actuator motor > tri.urdf

The structure frame (the formation's origin, x along its x) is the chassis frame. Joint and
actuator ID_wheel drive module ID's omni-wheel; a positive command rolls it along
(cos θ_i, sin θ_i), as in Ω = M V. Each wheel has 24 passive rollers, so it rolls freely across
its drive direction in every consumer. Masses, friction, wheel and motor constants are those of
`simulate --model dynamic` (override them with --physics FILE, the same JSON).
--actuator velocity: command = wheel speed (rad/s); motor: command = motor voltage (V).
Exit status: 0 ok, 2 bad input (a module without heading, an unknown format, an unwritable path).";

/// Export a structure with its headings to MJCF or URDF.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Result file of `optimize`, or a formation whose modules all have `heading` (`-` reads stdin).
    file: PathBuf,
    /// File format [default: from --out's extension: .xml/.mjcf → mjcf, .urdf → urdf].
    #[arg(long, value_enum)]
    format: Option<Format>,
    /// Write the file here instead of stdout.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Physics settings JSON (the same fields as `simulate --model dynamic --physics`).
    #[arg(long)]
    physics: Option<PathBuf>,
    /// What drives each wheel joint: a velocity servo or the DC motor (voltage).
    #[arg(long, value_enum, default_value_t = Actuator::Velocity)]
    actuator: Actuator,
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let req = ExportRequest {
        file: args.file,
        format: args.format.map(|f| {
            match f {
                Format::Mjcf => "mjcf",
                Format::Urdf => "urdf",
            }
            .to_string()
        }),
        out: args.out,
        physics: args.physics,
        settings: None,
        actuator: Some(
            match args.actuator {
                Actuator::Velocity => "velocity",
                Actuator::Motor => "motor",
            }
            .to_string(),
        ),
    };
    let report = export::run(&req)?;
    super::finish(report.stage(), &report.summary(), report.verdict())
}
