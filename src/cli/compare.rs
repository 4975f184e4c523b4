//! `omniform compare`: one task under several heading configurations (the paper's Fig. 4 study).

use std::path::PathBuf;

use super::simulate::SimArgs;
use super::Failure;
use omniform::command::compare::{self, CompareRequest};

const EXAMPLES: &str = "\
Examples:
  omniform compare formations/rectangle-2x3.json --trajectory figure8
  omniform compare rect.result.json --trajectory figure8 --plot compare.png --json > compare.json
  omniform compare formations/hexagon-cage.json --trajectory line:direction=0 --headings examples/hexagon-cage-skewed.json
  omniform compare rect.result.json --trajectory s-curve --no-alternatives

Configurations: `optimized` (the file's headings when it is a result of `optimize`, else optimized
now with the default settings), the files given with --headings, and unless --no-alternatives:
tangential, parallel+rotated (all 0 with every third wheel at 90°), alternating 0/90°, random
(seeded). Rank-deficient configurations are listed as skipped: they cannot follow a 3-DoF path.
A configuration whose headings equal the optimized ones (modulo π, within 1e-9 rad) is marked
\"= optimized\" in the table, listed in the JSON's same_as_optimized and drawn dashed in --plot.

Columns: cond(M); σmax² (1/m², the worst-case Σω² per unit twist); energy on the task (rad²/s);
RMS position and heading error; saturated share; worst_tr = max over directions of Σω² at unit
translation speed, mean_tr its mean over 360 directions, rot = Σω² at unit rotation rate.
The optimum bounds the worst case, not every path: a configuration specialised to one direction
can use less energy on a straight line in that direction, and the table shows it when it happens.
When the optimum sits on the energy floor n/(2R²) (σmax² = n/(2R²): most formations), no
configuration can have a lower worst-case translation energy; a kink optimum lies above the floor
(it trades worst-case energy for cond), and the verdict then names what beats it.
Exit status: 0 ok, 1 a configuration beat an optimum on the floor or an energy bound failed
(neither can happen without a bug), 2 bad input.";

/// Compare heading configurations on one trajectory.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Formation or result file; `-` reads stdin.
    formation: PathBuf,
    #[command(flatten)]
    sim: SimArgs,
    /// Further configurations: files with every module's heading (result files).
    #[arg(long, num_args = 1..)]
    headings: Vec<PathBuf>,
    /// Do not add the hand-designed alternatives.
    #[arg(long)]
    no_alternatives: bool,
    /// Print JSON on stdout instead of the table (the table then goes to stderr).
    #[arg(long)]
    json: bool,
    /// Also write the JSON here.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Draw cumulative energy per configuration and energy vs direction: FILE.png, FILE.svg,
    /// or a PREFIX without extension for both.
    #[arg(long, value_name = "FILE|PREFIX")]
    plot: Option<PathBuf>,
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let req = CompareRequest {
        formation: args.formation,
        sim: args.sim.options()?,
        headings: args.headings,
        no_alternatives: args.no_alternatives,
        json: args.json,
        out: args.out,
        plot: args.plot,
    };
    let report = compare::run(&req)?;
    super::finish(report.stage(&req), &report.summary(&req), report.verdict())
}
