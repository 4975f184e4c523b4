//! `omniform check`: full-rank check of M for CI pipelines (text, JSON or JUnit XML).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::ValueEnum;

use super::{read_formation, write_output, Failure};
use omniform::report;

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
  omniform check formations/triangle.json --headings headings.json   # [0.5, 1.6, 2.7] radians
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

fn read_headings(path: &Path) -> anyhow::Result<Vec<f64>> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).with_context(|| format!("{file}: cannot read"))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{file}: malformed JSON"))?;
    if let serde_json::Value::Array(items) = &value {
        return items
            .iter()
            .enumerate()
            .map(|(i, v)| match v.as_f64() {
                Some(x) if x.is_finite() => Ok(x),
                _ => bail!("{file}: field `[{i}]`: must be a finite number of radians"),
            })
            .collect();
    }
    let f = omniform::Formation::from_json_str(&text, &file, "headings")?;
    f.headings()
        .with_context(|| format!("{file}: field `modules`: not every module has a `heading`"))
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    if let Some(c) = args.max_cond {
        if !(c.is_finite() && c >= 1.0) {
            return Err(anyhow::anyhow!("--max-cond must be a number ≥ 1, got {c}").into());
        }
    }
    let given = args.headings.as_deref().map(read_headings).transpose()?;
    let mut rows = Vec::new();
    for path in &args.files {
        let file = path.display().to_string();
        let f = read_formation(path)?;
        let headings = match &given {
            Some(h) if h.len() != f.len() => {
                return Err(anyhow::anyhow!(
                    "{file}: has {} modules but --headings gives {} headings",
                    f.len(),
                    h.len()
                )
                .into())
            }
            Some(h) => h.clone(),
            None => f.headings().with_context(|| {
                format!("{file}: field `modules`: not every module has a `heading` (give --headings FILE)")
            })?,
        };
        rows.push(report::check(&file, &f, &headings, args.max_cond));
    }
    let text = match args.format {
        Format::Text => {
            let mut s = String::new();
            for r in &rows {
                let e = &r.evaluation;
                s +=
                    &format!(
                    "{}: {} (n = {}, rank {}, cond {:.4}, σmin {:.4} 1/m, σmax {:.4} 1/m{}{}){}\n",
                    r.file,
                    if r.failure.is_none() { "PASS" } else { "FAIL" },
                    r.n,
                    e.rank,
                    e.cond,
                    e.sigma_min,
                    e.sigma_max,
                    r.bound_holds.map(|b| format!(", bound_holds {b}")).unwrap_or_default(),
                    report::check_certificate_text(r),
                    r.failure.as_ref().map(|w| format!(": {w}")).unwrap_or_default()
                );
            }
            s
        }
        Format::Json => {
            let v: Vec<serde_json::Value> = rows.iter().map(report::check_row_json).collect();
            let mut s = serde_json::to_string_pretty(&v).context("cannot serialize")?;
            s.push('\n');
            s
        }
        Format::Junit => report::junit_xml(&rows),
    };
    write_output(args.out.as_ref(), &text)?;
    let failed = rows.iter().filter(|r| r.failure.is_some()).count();
    eprintln!(
        "checked {} formation(s): {} passed, {} failed",
        rows.len(),
        rows.len() - failed,
        failed
    );
    if failed > 0 {
        Err(Failure::CheckFailed)
    } else {
        Ok(())
    }
}
