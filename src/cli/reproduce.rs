//! `omniform reproduce`: rerun the paper's study and write `report.md` with its figures.

use std::path::PathBuf;

use super::Failure;
use omniform::command::reproduce::{self, ReproduceRequest};
use omniform::optimize::DEFAULT_SEED;

const EXAMPLES: &str = "\
Examples:
  omniform reproduce --out study/
  omniform reproduce --out /tmp/study --quick      # short paths, as CI runs it

Writes DIR/report.md (heading optimization of the hexagon cage and the 2×3 rectangle, the
heading-configuration energy comparison, Cases 1–4 with their figures, a table of tracking
errors, payload 0.3 vs 1.2 kg, and which numbers are the paper's and which are ours), the PNG
figures it links, and DIR/summary.json; prints the summary JSON on stdout.
Exit status: 0 ok, 2 bad usage or a file could not be written.";

/// Rerun the paper's study end to end and write a report.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Directory for report.md and the figures (created with its parents if missing).
    #[arg(long, short, default_value = "reproduce")]
    out: PathBuf,
    /// Short runs (20 s paths, 4 optimizer starts): for CI.
    #[arg(long)]
    quick: bool,
    /// Seed of every random choice.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let req = ReproduceRequest {
        out: args.out,
        quick: args.quick,
        seed: args.seed,
    };
    let report = reproduce::run(&req)?;
    super::finish(report.stage(), &report.summary(), report.verdict())
}
