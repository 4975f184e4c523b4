//! Command-line interface: argument parsing and dispatch only; the work is in the library.
//!
//! Exit codes: 0 ok, 1 a check failed, 2 bad input or usage.

mod aggregate;
mod check;
mod compare;
mod optimize;
mod plot;
mod reproduce;
mod simulate;
mod sweep;
mod track_module;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};

use omniform::formation::Formation;

/// Exit status: a check failed.
pub const EXIT_CHECK_FAILED: u8 = 1;
/// Exit status: bad input or usage.
pub const EXIT_BAD_INPUT: u8 = 2;

const AFTER_HELP: &str = "\
Exit status: 0 ok, 1 a check failed, 2 bad input or usage.
Units: metres, radians, seconds (degrees only in human output, labelled).

Examples:
  omniform optimize formations/rectangle-2x3.json --out rect.result.json --plot rect.png
  omniform check rect.result.json --format junit > check.xml
  omniform plot rect.result.json --out rect.svg
  omniform simulate rect.result.json --trajectory figure8 --plot rect-fig8.png --csv rect-fig8.csv
  omniform compare rect.result.json --trajectory figure8 --plot compare.png
  omniform sweep polyhex:n=3..8 --out polyhex.csv --summary polyhex.summary.json
  omniform track-module --trajectory circle --radius 0.25 --plot case1.png
  omniform aggregate formations/hexagon-cage.json --object cylinder:radius=0.045 --trajectory figure8 --out run
  omniform reproduce --out study/";

/// Optimal wheel headings for modular omnidirectional robot structures.
/// The outputs of a run that keeps a time series (`simulate`, `track-module`).
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct RunOutputs {
    /// Write the JSON report here instead of stdout.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Write the time series as CSV: one row per control step, a header naming the columns.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Draw the run: FILE.png or FILE.svg writes that file; a PREFIX without either
    /// extension writes PREFIX.png and PREFIX.svg.
    #[arg(long, value_name = "FILE|PREFIX")]
    pub plot: Option<PathBuf>,
}

impl RunOutputs {
    /// Writes the time series made by `csv` to `--csv`, when given.
    pub fn write_csv(&self, csv: impl FnOnce() -> String) -> anyhow::Result<()> {
        if let Some(p) = &self.csv {
            omniform::io::write_atomic(p, csv().as_bytes())
                .with_context(|| format!("cannot write {}", p.display()))?;
        }
        Ok(())
    }

    /// Draws the figure made by `grid` into every target of `--plot`, when given.
    pub fn draw(&self, grid: impl FnOnce() -> omniform::plot::series::Grid) -> anyhow::Result<()> {
        if let Some(p) = &self.plot {
            let grid = grid();
            for target in simulate::figure_targets(p) {
                grid.save(&target)
                    .with_context(|| format!("cannot draw {}", target.display()))?;
            }
        }
        Ok(())
    }

    /// Writes the JSON report to `--out`, or stdout.
    pub fn write_report(
        &self,
        report: serde_json::Map<String, serde_json::Value>,
    ) -> anyhow::Result<()> {
        let text = serde_json::to_string_pretty(&serde_json::Value::Object(report))
            .context("cannot encode the report")?;
        write_output(self.out.as_ref(), &(text + "\n"))
    }
}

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

/// Reads a formation file (`-` = stdin).
pub(crate) fn read_formation(path: &Path) -> anyhow::Result<Formation> {
    Ok(Formation::from_path(path)?)
}

/// Writes `text` to `out` atomically, or to stdout when `out` is None or `-`.
pub(crate) fn write_output(out: Option<&PathBuf>, text: &str) -> anyhow::Result<()> {
    match out {
        Some(p) if p.as_os_str() != "-" => omniform::io::write_atomic(p, text.as_bytes())
            .with_context(|| format!("cannot write {}", p.display())),
        _ => {
            use std::io::Write;
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(text.as_bytes())
                .context("cannot write to stdout")?;
            stdout.flush().context("cannot write to stdout")
        }
    }
}

/// Parses `--OPTION a,b,c` (or a single `a` for all three when `allow_single`) into three finite
/// numbers; `axes` names them in the error (e.g. "x,y,psi").
pub(crate) fn triple(
    option: &str,
    text: &str,
    allow_single: bool,
    axes: &str,
) -> anyhow::Result<[f64; 3]> {
    let nums: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("--{option} {text}: expected numbers separated by commas"))?;
    let out = match nums[..] {
        [a] if allow_single => [a; 3],
        [a, b, c] => [a, b, c],
        _ => anyhow::bail!(
            "--{option} {text}: expected {}three numbers {axes}",
            if allow_single { "one number or " } else { "" }
        ),
    };
    if out.iter().any(|v| !v.is_finite()) {
        anyhow::bail!("--{option} {text}: values must be finite");
    }
    Ok(out)
}

/// The worker-thread count: the option when given, else every core (at least 1).
pub(crate) fn threads(option: Option<usize>) -> usize {
    option
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .max(1)
}

#[cfg(test)]
mod tests {
    use super::triple;

    #[test]
    fn triples_parse_and_reject() {
        assert_eq!(triple("kp", "2", true, "x,y,psi").unwrap(), [2.0; 3]);
        assert_eq!(
            triple("offset", "1,-2,3", false, "x,y,psi").unwrap(),
            [1.0, -2.0, 3.0]
        );
        let e = triple("offset", "1", false, "x,y,theta")
            .unwrap_err()
            .to_string();
        assert!(e.contains("three numbers x,y,theta"), "{e}");
        assert!(triple("kp", "1,x,3", true, "x,y,psi")
            .unwrap_err()
            .to_string()
            .contains("--kp"));
        assert!(triple("kp", "1,NaN,3", true, "x,y,psi")
            .unwrap_err()
            .to_string()
            .contains("finite"));
    }
}
