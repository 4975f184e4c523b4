//! Command-line interface: argument parsing and dispatch only; the work is in the library.
//!
//! Exit codes: 0 ok, 1 a check failed, 2 bad input or usage. The longer help texts (examples,
//! outputs, exit status) are plain text in `help/`, shown after each subcommand's options.

mod aggregate;
mod check;
mod compare;
mod export;
mod optimize;
mod plot;
mod reproduce;
mod simulate;
mod sweep;
mod track_module;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use omniform::command::{self, CommandError, Verdict};
use omniform::io::OutputSet;

/// The branch-and-bound options shared by `optimize` and `sweep`.
#[derive(Debug, clap::Args)]
struct CertifyArgs {
    /// Prove global optimality by branch and bound: each result gets the certified lower bound and
    /// its status (proven or open).
    #[arg(long)]
    certify: bool,
    /// Relative tolerance T of --certify: proven when the certified bound ≥ f·(1 − T).
    #[arg(long, default_value = "1e-9", requires = "certify")]
    certify_tol: f64,
    /// Most boxes --certify splits (per formation) before it stops with status "open"
    /// [default: 200000 in optimize, 20000 per formation in sweep].
    #[arg(long, requires = "certify")]
    certify_limit: Option<u64>,
}

impl CertifyArgs {
    /// The request's (tolerance, box limit), or None without --certify; `limit` is the default.
    fn request(&self, limit: u64) -> Option<(f64, u64)> {
        let tol = self.certify_tol;
        self.certify
            .then(|| (tol, self.certify_limit.unwrap_or(limit)))
    }
}

/// Exit status: a check failed.
pub const EXIT_CHECK_FAILED: u8 = 1;
/// Exit status: bad input or usage.
pub const EXIT_BAD_INPUT: u8 = 2;

const AFTER_HELP: &str = "\
Exit status: 0 ok, 1 a check failed, 2 bad input or usage.
Units: metres, radians, seconds (degrees only in human output, labelled).
Figures (--plot, plot --out): FILE.svg or FILE.png, or a PREFIX without extension for both.
Threads (--threads): 0 means every core. Every output file of a command is written in full or not
at all (sweep's rows stream as they finish, so that --resume can continue them).
Directories: a directory option (aggregate --out, reproduce --out, sweep --results) is created with
its parents when missing; a file option (--out FILE, --plot, --csv, ...): its directory must exist.

Examples:
  omniform optimize formations/rectangle-2x3.json --out rect.result.json --plot rect.png
  omniform check rect.result.json --format junit > check.xml
  omniform plot rect.result.json --out rect.svg
  omniform simulate rect.result.json --trajectory figure8 --plot rect-fig8.png --csv rect-fig8.csv
  omniform compare rect.result.json --trajectory figure8 --plot compare.png
  omniform export rect.result.json --format mjcf --out rect.xml
  omniform sweep polyhex:n=3..8 --out polyhex.csv --summary polyhex.summary.json
  omniform track-module --trajectory circle --radius 0.25 --plot case1.png
  omniform aggregate formations/hexagon-cage.json --object cylinder:radius=0.045 --trajectory figure8 --out run
  omniform reproduce --out study/";

/// The outputs of a run that keeps a time series (`simulate`, `track-module`).
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct RunOutputs {
    /// Write the JSON report here instead of stdout.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Write the time series as CSV: one row per control step, a header naming the columns.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Draw the run: FILE.png or FILE.svg writes that file; a PREFIX without an extension
    /// writes PREFIX.png and PREFIX.svg; any other extension is rejected.
    #[arg(long, value_name = "FILE|PREFIX")]
    pub plot: Option<PathBuf>,
}

impl From<RunOutputs> for command::simulate::RunOutputs {
    fn from(o: RunOutputs) -> Self {
        Self {
            out: o.out,
            csv: o.csv,
            plot: o.plot,
        }
    }
}

/// Optimal wheel headings for modular omnidirectional robot structures.
#[derive(Debug, Parser)]
#[command(name = "omniform", version, about, after_help = AFTER_HELP)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Optimize(optimize::Args),
    Check(check::Args),
    Plot(plot::Args),
    Sweep(sweep::Args),
    Simulate(simulate::Args),
    Compare(compare::Args),
    Export(export::Args),
    Reproduce(reproduce::Args),
    TrackModule(track_module::Args),
    Aggregate(aggregate::Args),
}

/// An error that maps to an exit status.
#[derive(Debug)]
pub(crate) enum Failure {
    /// A check failed (exit 1); the report was already printed.
    CheckFailed,
    /// Bad input (exit 2).
    Bad(anyhow::Error),
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Bad(e)
    }
}

impl From<CommandError> for Failure {
    fn from(e: CommandError) -> Self {
        Failure::Bad(e.into())
    }
}

/// Runs the command line and returns the process exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { EXIT_BAD_INPUT } else { 0 });
        }
    };
    let result = match cli.command {
        Command::Optimize(a) => optimize::run(a),
        Command::Check(a) => check::run(a),
        Command::Plot(a) => plot::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Export(a) => export::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::TrackModule(a) => track_module::run(a),
        Command::Aggregate(a) => aggregate::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::CheckFailed) => ExitCode::from(EXIT_CHECK_FAILED),
        Err(Failure::Bad(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
    }
}

/// Commits a command's staged outputs, prints its summary on stderr and maps its verdict.
pub(crate) fn finish(
    outputs: Result<OutputSet, CommandError>,
    summary: &str,
    verdict: Verdict,
) -> Result<(), Failure> {
    outputs?.commit().map_err(CommandError::from)?;
    eprint!("{summary}");
    match verdict {
        Verdict::Passed => Ok(()),
        Verdict::Failed(why) => {
            if !why.is_empty() {
                eprintln!("error: {why}");
            }
            Err(Failure::CheckFailed)
        }
    }
}

/// The one rule for `--threads` of every subcommand: 0 (every core) to the library's maximum.
pub(crate) fn threads_parser() -> clap::builder::RangedU64ValueParser {
    clap::value_parser!(u64).range(0..=command::MAX_THREADS as u64)
}
