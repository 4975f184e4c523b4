//! `omniform sweep`: optimize many formations (files, directories, generated families) in parallel,
//! streaming one row per formation; resumable and shardable.

use std::collections::HashSet;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context};

use super::Failure;
use omniform::formation::Formation;
use omniform::optimize::{certify, OptimizeSettings, DEFAULT_SEED};
use omniform::sweep::row::{self, Format, Summary, SweepRow};
use omniform::sweep::run;

const EXAMPLES: &str = "\
Inputs are any mix of formation files, directories (searched recursively for *.json, in sorted
path order) and generated family specs:
  ring:n=3..24   line:n=3..10   grid:2x3   grid:rows=1..4,cols=1..6   hexdisc:radius=1..3
  polyhex:n=3..10     every free polyhex (triangular lattice, 60° docks), OEIS A000228
  polyomino:n=3..10   every free polyomino (square grid, 90° docks), OEIS A000105
Generated shapes are named like polyhex-5-0007 (shape number within n, from 1).

Output: one row per formation, in input order whatever --threads is, written as whole lines and
flushed as each batch finishes. Columns (CSV header / JSONL keys):
  name,n,objective,cond,sigma_max,sigma_min,lower_bound,gap,rank,headings,evaluations,elapsed_s
headings in radians ([0, π); space-separated in CSV, an array in JSONL); format by the --out
extension (.csv or .jsonl), stdout is CSV. A summary (per n: best and worst shape, gap min/mean/max)
goes to stderr, and to --summary FILE.json.

Examples:
  omniform sweep polyhex:n=3..8 --out polyhex.csv --summary polyhex.summary.json
  omniform sweep formations/ my-shapes/ ring:n=3..12 --out all.jsonl --results results/
  omniform sweep polyhex:n=3..10 --out ph.csv --resume      # restart a killed run: nothing lost

Long runs and clusters:
  --resume reads the existing --out file, drops a trailing partial line, skips every formation whose
  name already has a row and appends the rest (same arguments as the first run).
  --shard K/N processes only inputs number i (from 0, over all inputs in order) with i % N == K-1,
  so the same command runs as a job array. With Slurm:
    #SBATCH --array=1-8
    omniform sweep polyhex:n=3..10 --shard ${SLURM_ARRAY_TASK_ID}/8 \\
        --out ph.${SLURM_ARRAY_TASK_ID}.csv --resume
  Merge the shards: same inputs, then --merge with the shard outputs (nothing is optimized; rows
  are re-ordered into input order, one CSV header; equal to one unsharded run except elapsed_s):
    omniform sweep polyhex:n=3..10 --merge ph.*.csv --out ph.csv
  (`cat` also works for the rows, but keeps each shard's header and the shards' interleaving.)

Exit status: 0 ok, 1 some formation failed (bad file in a directory; each is reported on stderr
with its reason, the others are still swept), 2 bad usage (bad spec, bad --shard, ...).";

/// Optimize many formations: files, directories and generated families (polyhex, polyomino, ...).
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Formation files, directories (recursive *.json) and family specs (e.g. polyhex:n=3..8).
    #[arg(required = true)]
    inputs: Vec<String>,
    /// Write rows here (.csv or .jsonl) instead of stdout (CSV).
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Also write each result file (as `optimize` does) into this directory, as NAME.result.json.
    #[arg(long)]
    results: Option<PathBuf>,
    /// Write the summary as JSON here.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Draw objective − n/(2R²) against n, best per n highlighted (.svg or .png); also writes
    /// FILE-best.svg/.png: the best shape of each n with its wheel headings.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Seed of every random choice (per formation; same seed, same rows).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Random starts per formation (half of `optimize`'s 8: on all 1,895 polyhexes n = 3..8 and
    /// 763 sampled n = 10 ones, 4 starts found the same optimum as 8, to 1e-6).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    starts: u64,
    /// Worker threads (default: all cores; never changes the rows).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=4096))]
    threads: Option<u64>,
    /// Continue an interrupted run: keep the rows already in --out, append the missing ones.
    #[arg(long)]
    resume: bool,
    /// Process only shard K of N (K in 1..=N): inputs i with i % N == K-1.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Merge earlier outputs (e.g. shards) into --out in input order instead of optimizing.
    #[arg(long, num_args = 1.., value_name = "FILES")]
    merge: Vec<PathBuf>,
    /// Certify every result by branch and bound: adds `certified_lower_bound` and `status` columns.
    #[arg(long)]
    certify: bool,
    /// Relative tolerance T of --certify (proven when the certified bound ≥ f·(1 − T)).
    #[arg(long, default_value_t = certify::DEFAULT_TOLERANCE, requires = "certify")]
    certify_tol: f64,
    /// Most boxes --certify splits per formation before it stops with status "open".
    #[arg(long, default_value_t = 20_000, requires = "certify")]
    certify_limit: u64,
}

impl From<run::SweepError> for Failure {
    fn from(e: run::SweepError) -> Self {
        Failure::Bad(e.into())
    }
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let format = run::format_of(args.out.as_deref())?;
    let shard = args.shard.as_deref().map(run::parse_shard).transpose()?;
    if args.resume && args.out.as_ref().is_none_or(|p| p.as_os_str() == "-") {
        return Err(anyhow!("--resume needs --out FILE (the output to continue)").into());
    }
    if let Some(p) = &args.plot {
        check_figure_path(p)?;
    }
    let threads = super::threads(args.threads.map(|t| t as usize));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;

    let sources = run::shard(run::collect_sources(&args.inputs)?, shard);
    let items = run::load(&pool, sources);

    if !args.merge.is_empty() {
        return merge(&args, format, &items);
    }

    let mut summary = Summary::new();
    let mut plot_rows: Vec<SweepRow> = Vec::new();
    let mut done: HashSet<String> = HashSet::new();
    let mut writer = open_output(&args, format, &mut summary, &mut done, &mut plot_rows)?;
    if let Some(dir) = &args.results {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create directory {}", dir.display()))?;
    }

    // Report bad inputs, collect the work.
    let plan = run::plan(&items, &done);
    for name in &plan.duplicate_names {
        eprintln!(
            "sweep: warning: the name \"{name}\" appears more than once (--resume keys on names)"
        );
    }
    for e in plan.failures {
        eprintln!("sweep: skipped {}: {}", e.source, e.reason);
        summary.fail(e);
    }

    let options = OptimizeSettings {
        starts: args.starts as usize,
        seed: args.seed,
        threads: 1,
        ..OptimizeSettings::default()
    };
    let certify_settings = args
        .certify
        .then(|| certify::CertifySettings::new(args.certify_tol, args.certify_limit))
        .transpose()
        .context("--certify-tol")?;
    let bar = progress_bar(plan.todo.len());
    let tick = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let mut write_failed = false;
    // Big enough that the threads rarely idle at a batch end (shapes differ in cost), small
    // enough that rows still stream out every second or so.
    let chunk = (threads * 256).max(256);
    for batch in plan.todo.chunks(chunk) {
        let outcomes = run::optimize_batch(
            &pool,
            batch,
            &options,
            certify_settings.as_ref(),
            args.results.as_deref(),
            &tick,
        );
        let mut text = String::new();
        for o in outcomes {
            if let Some(e) = o.write_error {
                write_failed = true;
                summary.fail(row::Failure {
                    source: o.row.name.clone(),
                    reason: e,
                });
            }
            text.push_str(&o.row.line(format));
            summary.add(&o.row);
            if args.plot.is_some() {
                plot_rows.push(o.row);
            }
        }
        writer
            .write_all(text.as_bytes())
            .and_then(|_| writer.flush())
            .context("cannot write the sweep output")?;
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if write_failed {
        eprintln!("sweep: some result files could not be written (see the summary)");
    }
    eprint!("{}", summary.to_text());
    if let Some(p) = &args.summary {
        write_summary(p, &summary)?;
    }
    if let Some(p) = &args.plot {
        draw_plots(&plot_rows, &items, p)?;
    }
    if summary.failures.is_empty() {
        Ok(())
    } else {
        Err(Failure::CheckFailed)
    }
}

/// Errors unless the figure file name ends in .svg or .png.
fn check_figure_path(p: &Path) -> anyhow::Result<()> {
    let ext = p
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("svg") | Some("png")) {
        return Err(anyhow!(
            "{}: unsupported figure format (the file name must end in .svg or .png)",
            p.display()
        ));
    }
    Ok(())
}

/// Opens the row output (a new file with its CSV header, the file to resume, or stdout); when
/// resuming, the rows already there go into `summary`, `done` and (with --plot) `plot_rows`.
fn open_output(
    args: &Args,
    format: Format,
    summary: &mut Summary,
    done: &mut HashSet<String>,
    plot_rows: &mut Vec<SweepRow>,
) -> anyhow::Result<Box<dyn Write>> {
    let certified = args.certify;
    let writer: Box<dyn Write> = match &args.out {
        Some(p) if p.as_os_str() != "-" => {
            if args.resume && p.exists() {
                let existing = run::read_rows(p, format, true)?;
                if existing.partial_bytes > 0 {
                    eprintln!(
                        "sweep: {}: dropped a trailing partial line ({} bytes)",
                        p.display(),
                        existing.partial_bytes
                    );
                }
                for r in &existing.rows {
                    summary.add(r);
                    done.insert(r.name.clone());
                }
                if args.plot.is_some() {
                    plot_rows.extend(existing.rows.iter().cloned());
                }
                let mut f = std::fs::OpenOptions::new()
                    .append(true)
                    .open(p)
                    .with_context(|| format!("cannot append to {}", p.display()))?;
                if format == Format::Csv && !existing.header {
                    f.write_all(row::csv_header_for(certified).as_bytes())
                        .with_context(|| format!("cannot write {}", p.display()))?;
                }
                eprintln!(
                    "sweep: resuming {}: {} rows already there",
                    p.display(),
                    existing.rows.len()
                );
                Box::new(f)
            } else {
                let mut f = std::fs::File::create(p)
                    .with_context(|| format!("cannot create {}", p.display()))?;
                if format == Format::Csv {
                    f.write_all(row::csv_header_for(certified).as_bytes())
                        .with_context(|| format!("cannot write {}", p.display()))?;
                }
                Box::new(f)
            }
        }
        _ => {
            let mut out = std::io::stdout();
            out.write_all(row::csv_header_for(certified).as_bytes())
                .context("cannot write to stdout")?;
            Box::new(out)
        }
    };
    Ok(writer)
}

fn write_summary(p: &Path, summary: &Summary) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(&summary.to_json())
        .context("cannot encode the summary")?
        + "\n";
    omniform::io::write_atomic(p, text.as_bytes())
        .with_context(|| format!("cannot write {}", p.display()))
}

/// `--plot FILE`: the objective-against-n figure, and FILE-best.EXT with the best shape per n.
fn draw_plots(
    rows: &[SweepRow],
    items: &[Result<Formation, row::Failure>],
    path: &Path,
) -> anyhow::Result<()> {
    use omniform::sweep::plot;
    let by_name: std::collections::HashMap<&str, &Formation> = items
        .iter()
        .flatten()
        .map(|f| (f.name.as_str(), f))
        .collect();
    let r_of = |name: &str| {
        by_name
            .get(name)
            .map_or(omniform::formation::DEFAULT_WHEEL_RADIUS, |f| {
                f.wheel_radius
            })
    };
    let points: Vec<(usize, f64, String)> = rows
        .iter()
        .map(|r| {
            let wr = r_of(&r.name);
            (
                r.n,
                r.objective - r.n as f64 / (2.0 * wr * wr),
                r.name.clone(),
            )
        })
        .collect();
    plot::draw(&points, path).with_context(|| format!("cannot draw {}", path.display()))?;
    let best = plot::best_per_n(&points);
    let heading_of: std::collections::HashMap<&str, &SweepRow> =
        rows.iter().map(|r| (r.name.as_str(), r)).collect();
    let shapes: Vec<plot::Shape> = best
        .iter()
        .filter_map(|(n, y, name)| {
            let f = by_name.get(name.as_str())?;
            Some(plot::Shape {
                title: format!("n={n}: {name}, f−n/(2R²) = {y:.4}"),
                positions: f.positions(),
                headings: heading_of.get(name.as_str())?.headings.clone(),
                diameter: f.module_diameter,
            })
        })
        .collect();
    if !shapes.is_empty() {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let ext = path
            .extension()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let best_path = path.with_file_name(format!("{stem}-best.{ext}"));
        plot::draw_shapes(&shapes, &best_path)
            .with_context(|| format!("cannot draw {}", best_path.display()))?;
    }
    Ok(())
}

/// `--merge`: rows from earlier outputs, written in input order (only inputs with a row).
fn merge(
    args: &Args,
    format: Format,
    items: &[Result<Formation, row::Failure>],
) -> Result<(), Failure> {
    let merged = run::merge(&args.merge, format, items)?;
    super::write_output(args.out.as_ref(), &merged.text)?;
    eprint!("{}", merged.summary.to_text());
    if merged.missing > 0 {
        eprintln!(
            "sweep: merge: {} inputs have no row in the merged files",
            merged.missing
        );
    }
    if merged.unmatched > 0 {
        eprintln!(
            "sweep: merge: {} rows name no input and were dropped",
            merged.unmatched
        );
    }
    if let Some(p) = &args.summary {
        write_summary(p, &merged.summary)?;
    }
    if merged.missing > 0 {
        Err(Failure::CheckFailed)
    } else {
        Ok(())
    }
}

fn progress_bar(len: usize) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() || len == 0 {
        return None;
    }
    let bar = indicatif::ProgressBar::new(len as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} formations, {per_sec}, ETA {eta}",
    ) {
        bar.set_style(style);
    }
    Some(bar)
}
