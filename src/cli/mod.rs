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

/// What adds a subcommand's arguments to its (empty) command.
type Augment = fn(clap::Command) -> clap::Command;

/// The subcommands by name, each with the function that adds its arguments (what the derive of
/// [`Command`] calls for it).
const SUBCOMMANDS: [(&str, Augment); 10] = [
    ("optimize", <optimize::Args as clap::Args>::augment_args),
    ("check", <check::Args as clap::Args>::augment_args),
    ("plot", <plot::Args as clap::Args>::augment_args),
    ("sweep", <sweep::Args as clap::Args>::augment_args),
    ("simulate", <simulate::Args as clap::Args>::augment_args),
    ("compare", <compare::Args as clap::Args>::augment_args),
    ("export", <export::Args as clap::Args>::augment_args),
    ("reproduce", <reproduce::Args as clap::Args>::augment_args),
    (
        "track-module",
        <track_module::Args as clap::Args>::augment_args,
    ),
    ("aggregate", <aggregate::Args as clap::Args>::augment_args),
];

/// The command tree for `args`: when the first argument names a subcommand, the top level with
/// only that subcommand (its help, usage and errors are the full tree's); otherwise the full tree
/// (`--help`, `help ...`, a typo to suggest a name for). The derive's tree has all ten
/// subcommands' arguments and help texts: parsing an `optimize` command line took 0.36 M
/// instructions with it and 0.12 M with one subcommand (callgrind), and `check --help` 1.50 ms of
/// CPU against 1.27 ms (medians of 150 processes).
fn command_for(args: &[std::ffi::OsString]) -> clap::Command {
    use clap::CommandFactory;
    let named = args.get(1).and_then(|a| a.to_str());
    match SUBCOMMANDS.iter().find(|(name, _)| Some(*name) == named) {
        Some(&(name, augment)) => Cli::top_level().subcommand(augment(clap::Command::new(name))),
        None => Cli::command(),
    }
}

impl Cli {
    /// The top level of the tree without its subcommands: the derive's settings of [`Cli`].
    fn top_level() -> clap::Command {
        clap::Command::new("omniform")
            .version(env!("CARGO_PKG_VERSION"))
            .about(env!("CARGO_PKG_DESCRIPTION"))
            .after_help(AFTER_HELP)
            .subcommand_required(true)
            .arg_required_else_help(true)
    }

    /// Parses `args` (the program name first) through [`command_for`].
    fn parse_args(args: Vec<std::ffi::OsString>) -> Result<Cli, clap::Error> {
        use clap::FromArgMatches;
        let mut matches = command_for(&args).try_get_matches_from(args)?;
        Cli::from_arg_matches_mut(&mut matches)
    }
}

/// Runs the command line and returns the process exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::parse_args(std::env::args_os().collect()) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// Every subcommand of the derive's tree, rendered as its long help.
    fn helps(mut cmd: clap::Command) -> Vec<(String, String)> {
        cmd.build();
        cmd.get_subcommands_mut()
            .map(|c| (c.get_name().to_string(), c.render_long_help().to_string()))
            .collect()
    }

    #[test]
    fn the_table_names_every_subcommand_and_builds_the_derived_help() {
        let full = helps(Cli::command());
        let names: Vec<&str> = SUBCOMMANDS.iter().map(|(n, _)| *n).collect();
        let mut derived: Vec<&str> = full.iter().map(|(n, _)| n.as_str()).collect();
        derived.retain(|n| *n != "help");
        assert_eq!(derived, names);
        for (name, text) in full.iter().filter(|(n, _)| n != "help") {
            let args = ["omniform".into(), name.into()];
            let partial = helps(command_for(&args));
            assert_eq!(partial.len(), 2, "{name}: {partial:?}");
            assert_eq!(&partial[0], &(name.clone(), text.clone()), "{name}");
        }
        // The top level is the derive's too.
        let mut top = command_for(&["omniform".into(), "plot".into()]);
        let mut derive = Cli::command();
        assert_eq!(top.get_about(), derive.get_about());
        assert_eq!(top.get_version(), derive.get_version());
        assert_eq!(top.get_after_help(), derive.get_after_help());
        assert_eq!(
            top.render_usage().to_string(),
            derive.render_usage().to_string()
        );
        assert!(top.is_subcommand_required_set() && derive.is_subcommand_required_set());
        assert!(top.is_arg_required_else_help_set() && derive.is_arg_required_else_help_set());
    }

    #[test]
    fn a_named_subcommand_parses_as_through_the_full_tree() {
        let line =
            |s: &str| -> Vec<std::ffi::OsString> { s.split_whitespace().map(Into::into).collect() };
        let cases = [
            "omniform optimize formations/triangle.json --seed 7 --threads 1",
            "omniform track-module --trajectory circle --radius 0.25",
            "omniform sweep polyhex:n=3..4 --starts 2",
        ];
        for case in cases {
            let ours = Cli::parse_args(line(case)).unwrap();
            let derive = Cli::try_parse_from(line(case)).unwrap();
            assert_eq!(format!("{ours:?}"), format!("{derive:?}"), "{case}");
        }
        for bad in [
            "omniform optimize",
            "omniform optimize x.json --starts 0",
            "omniform optimise x.json",
            "omniform",
        ] {
            let ours = Cli::parse_args(line(bad)).unwrap_err();
            let derive = Cli::try_parse_from(line(bad)).unwrap_err();
            assert_eq!(ours.kind(), derive.kind(), "{bad}");
            assert_eq!(ours.to_string(), derive.to_string(), "{bad}");
        }
    }
}
