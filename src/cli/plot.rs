//! `omniform plot`: draw a formation or result file (SVG or PNG).

use std::path::PathBuf;

use super::Failure;
use omniform::command::plot::{self, PlotRequest};

const EXAMPLES: &str = "\
Examples:
  omniform plot formations/hexagon-cage.json --out cage.svg
  omniform plot rect.result.json --out rect.png

Draws each module's 24-gon to scale with its id, the docks, the wheel headings as arrows, the
structure origin and axes, and (when every module has a heading) objective, cond, σmax and gap.
Exit status: 0 ok, 2 bad input.";

/// Draw a formation or result file.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Formation or result file (`-` reads stdin).
    file: PathBuf,
    /// Figure to write: FILE.svg, FILE.png, or a PREFIX without extension for both.
    #[arg(long, short, value_name = "FILE|PREFIX")]
    out: PathBuf,
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let req = PlotRequest {
        file: args.file,
        out: args.out,
    };
    let report = plot::run(&req)?;
    super::finish(report.stage(), &report.summary(), report.verdict())
}
