//! `omniform check`: full-rank check of M for CI pipelines (text, JSON or JUnit XML).

use std::path::PathBuf;

use clap::ValueEnum;

use super::Failure;
use omniform::command::check::{self, CheckFormat, CheckRequest};

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Format {
    Text,
    Json,
    Junit,
}

const EXAMPLES: &str = "\
Examples:
  omniform check rect.result.json cage.result.json
  omniform check formations/rectangle-2x3.json --headings rect.result.json
  omniform check formations/triangle.json --headings examples/triangle-headings.json   # [0.5, 1.6, 2.7] rad
  omniform check results/*.json --max-cond 10 --format junit > omniform-check.xml

Exit status: 0 every M is full rank (and cond ≤ --max-cond), 1 some check failed, 2 bad input.";

/// Check that M is full rank for formations with headings (for CI pipelines).
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Formation or result files whose modules carry `heading` (`-` reads stdin).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Take the headings from this result file or plain JSON array of radians.
    #[arg(long)]
    headings: Option<PathBuf>,
    /// Also fail when cond(M) exceeds this.
    #[arg(long)]
    max_cond: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
    /// Write the report here instead of stdout.
    #[arg(long, short)]
    out: Option<PathBuf>,
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let req = CheckRequest {
        files: args.files,
        headings: args.headings,
        max_cond: args.max_cond,
        format: match args.format {
            Format::Text => CheckFormat::Text,
            Format::Json => CheckFormat::Json,
            Format::Junit => CheckFormat::Junit,
        },
        out: args.out,
    };
    let report = check::run(&req)?;
    super::finish(report.stage(&req), &report.summary(), report.verdict())
}
