//! `omniform sweep`: optimize many formations (files, directories, generated families) in parallel,
//! streaming one row per formation; resumable and shardable.

use std::path::PathBuf;

use super::Failure;
use omniform::command::optimize::MAX_STARTS;
use omniform::command::sweep::{self, SweepProgress, SweepRequest, DEFAULT_STARTS};
use omniform::optimize::DEFAULT_SEED;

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
    /// Draw objective − n/(2R²) against n, best per n highlighted (FILE.svg, FILE.png, or a
    /// PREFIX for both); also FILE-best.EXT: the best shape of each n with its wheel headings.
    #[arg(long, value_name = "FILE|PREFIX")]
    plot: Option<PathBuf>,
    /// Seed of every random choice (per formation; same seed, same rows).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Random starts per formation (half of `optimize`'s 8: on all 1,895 polyhexes n = 3..8 and
    /// 763 sampled n = 10 ones, 4 starts found the same optimum as 8, to 1e-6).
    #[arg(long, default_value_t = DEFAULT_STARTS as u64, value_parser = clap::value_parser!(u64).range(1..=MAX_STARTS as u64))]
    starts: u64,
    /// Worker threads (0, the default: every core; never changes the rows).
    #[arg(long, default_value_t = 0, value_parser = super::threads_parser())]
    threads: u64,
    /// Continue an interrupted run: keep the rows already in --out, append the missing ones.
    #[arg(long)]
    resume: bool,
    /// Process only shard K of N (K in 1..=N): inputs i with i % N == K-1.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Merge earlier outputs (e.g. shards) into --out in input order instead of optimizing.
    #[arg(long, num_args = 1.., value_name = "FILES")]
    merge: Vec<PathBuf>,
    #[command(flatten)]
    certify: super::CertifyArgs,
}

/// Progress on stderr: notices as lines, a bar when stderr is a terminal.
#[derive(Default)]
struct Stderr {
    bar: std::sync::OnceLock<indicatif::ProgressBar>,
}

impl SweepProgress for Stderr {
    fn notice(&self, text: &str) {
        eprintln!("{text}");
    }

    fn start(&self, todo: usize) {
        use std::io::IsTerminal;
        if !std::io::stderr().is_terminal() || todo == 0 {
            return;
        }
        let bar = indicatif::ProgressBar::new(todo as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} formations, {per_sec}, ETA {eta}",
        ) {
            bar.set_style(style);
        }
        let _ = self.bar.set(bar);
    }

    fn tick(&self) {
        if let Some(b) = self.bar.get() {
            b.inc(1);
        }
    }

    fn finish(&self) {
        if let Some(b) = self.bar.get() {
            b.finish_and_clear();
        }
    }
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let req = SweepRequest {
        inputs: args.inputs,
        out: args.out,
        results: args.results,
        summary: args.summary,
        plot: args.plot,
        seed: args.seed,
        starts: args.starts as usize,
        threads: args.threads as usize,
        resume: args.resume,
        shard: args.shard,
        merge: args.merge,
        certify: args
            .certify
            .request(omniform::optimize::certify::SWEEP_NODE_LIMIT),
    };
    let report = sweep::run(&req, &Stderr::default())?;
    super::finish(report.stage(&req), &report.summary(), report.verdict())
}
