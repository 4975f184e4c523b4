//! `omniform sweep`: optimize many formations (files, directories, generated families) in parallel,
//! streaming one row per formation; resumable and shardable.

use std::path::PathBuf;

use super::Failure;
use omniform::command::optimize::MAX_STARTS;
use omniform::command::sweep::{self, SweepProgress, SweepRequest, DEFAULT_STARTS};
use omniform::optimize::DEFAULT_SEED;

/// The help text after the options: examples, outputs, exit status.
const EXAMPLES: &str = include_str!("help/sweep.txt");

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
    /// Also write each result file (as `optimize` does) as NAME.result.json into this directory
    /// (created with its parents if missing).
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
    /// Random starts per formation (as in `optimize`: 2× as many floor-polish starts, half as many
    /// kink-polish starts, as many Nelder-Mead starts with --solver).
    #[arg(long, default_value_t = DEFAULT_STARTS as u64, value_parser = clap::value_parser!(u64).range(1..=MAX_STARTS as u64))]
    starts: u64,
    /// Derivative-free search(es) before the polish, as in `optimize`.
    #[arg(long, value_enum, default_value_t = super::optimize::Solver::Polish)]
    solver: super::optimize::Solver,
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
        solver: args.solver.choice(),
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
