//! `sweep`: optimize many formations (files, directories, generated families) in parallel,
//! streaming one row per formation; resumable, shardable and mergeable.
//!
//! The rows are the one output that is not all-or-nothing: they are appended to `out` batch by
//! batch as they finish, so that a killed run keeps its work and `resume` continues it. The
//! summary file and the figures go through an [`OutputSet`] at the end.

use std::collections::{HashMap, HashSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Serialize, Serializer};

use super::{bad, worker_threads, CommandError, Context, Verdict};
use crate::formation::{Formation, DEFAULT_WHEEL_RADIUS};
use crate::io::{FigureName, OutputSet};
use crate::objective::energy_floor;
use crate::optimize::{OptimizeSettings, SolverChoice, DEFAULT_SEED};
use crate::sweep::row::{self, Format, Summary, SweepRow};
use crate::sweep::{plot, run as sweep_run};

/// Default random starts per formation: `optimize`'s 8 (16 floor-polish starts, 4 kink-polish
/// starts), the same search as a single `optimize`.
pub const DEFAULT_STARTS: usize = crate::command::optimize::DEFAULT_STARTS;

/// The inputs and settings of one `sweep` run.
#[derive(Debug, Clone)]
pub struct SweepRequest {
    /// Formation files, directories (recursive *.json) and family specs (e.g. polyhex:n=3..8).
    pub inputs: Vec<String>,
    /// Row output (.csv or .jsonl; None or `-`: CSV on stdout).
    pub out: Option<PathBuf>,
    /// Directory for each formation's result file, NAME.result.json.
    pub results: Option<PathBuf>,
    /// Summary JSON file.
    pub summary: Option<PathBuf>,
    /// Figure of objective − n/(2R²) against n (see [`FigureName`]); also `NAME-best`.
    pub plot: Option<PathBuf>,
    /// Seed of every random choice (per formation).
    pub seed: u64,
    /// Random starts per formation.
    pub starts: usize,
    /// Derivative-free search(es) before the polish, per formation.
    pub solver: SolverChoice,
    /// Worker threads (0 = every core; never changes the rows).
    pub threads: usize,
    /// Continue an interrupted run: keep the rows already in `out`, append the missing ones.
    pub resume: bool,
    /// Process only shard "K/N" (K in 1..=N): inputs i with i % N == K-1.
    pub shard: Option<String>,
    /// Merge these earlier outputs into `out` in input order instead of optimizing.
    pub merge: Vec<PathBuf>,
    /// `--certify`: (relative tolerance T, node limit per formation); adds the
    /// `certified_lower_bound` and `status` columns.
    pub certify: Option<(f64, u64)>,
}

impl Default for SweepRequest {
    fn default() -> Self {
        Self {
            inputs: Vec::new(),
            out: None,
            results: None,
            summary: None,
            plot: None,
            seed: DEFAULT_SEED,
            starts: DEFAULT_STARTS,
            solver: OptimizeSettings::default().solver,
            threads: 0,
            resume: false,
            shard: None,
            merge: Vec::new(),
            certify: None,
        }
    }
}

/// What a sweep tells its caller while it runs (all methods do nothing by default).
pub trait SweepProgress: Sync {
    /// A warning or notice, one line without the final newline.
    fn notice(&self, _text: &str) {}
    /// Optimizing starts: `todo` formations.
    fn start(&self, _todo: usize) {}
    /// One formation is done.
    fn tick(&self) {}
    /// Optimizing is over.
    fn finish(&self) {}
}

/// A progress observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl SweepProgress for Quiet {}

/// The counts of a merge.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MergeCounts {
    /// Inputs with no row in any merged file.
    pub missing: usize,
    /// Rows naming no input (dropped).
    pub unmatched: usize,
}

/// A finished sweep (or merge): its summary, the rows for the figures and the merged text.
#[derive(Debug)]
pub struct SweepReport {
    /// Per-n statistics and failures.
    pub summary: Summary,
    /// Every row (kept for the figures).
    pub rows: Vec<SweepRow>,
    /// The loaded inputs.
    pub items: Vec<Result<Formation, row::Failure>>,
    /// With `merge`: the merged text and its counts.
    pub merged: Option<(String, MergeCounts)>,
    /// Some result file could not be written.
    pub write_failed: bool,
    plot: Option<FigureName>,
}

impl Serialize for SweepReport {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.summary.to_json().serialize(s)
    }
}

/// Runs `sweep`, telling `progress` as it goes.
pub fn run(req: &SweepRequest, progress: &dyn SweepProgress) -> Result<SweepReport, CommandError> {
    let format = sweep_run::format_of(req.out.as_deref()).map_err(super::other)?;
    let shard = req.shard.as_deref().map(sweep_run::parse_shard);
    let shard = shard.transpose().map_err(super::other)?;
    if req.resume && req.out.as_deref().is_none_or(crate::io::is_stdout) {
        return Err(bad("--resume needs --out FILE (the output to continue)"));
    }
    let plot = req.plot.as_deref().map(FigureName::parse).transpose()?;
    let threads = worker_threads(req.threads)?;
    let pool = thread_pool(threads)?;
    let items = load_inputs(req, &pool, shard)?;
    let mut report = SweepReport {
        summary: Summary::new(),
        rows: Vec::new(),
        items: Vec::new(),
        merged: None,
        write_failed: false,
        plot,
    };
    if !req.merge.is_empty() {
        let m = sweep_run::merge(&req.merge, format, &items).map_err(super::other)?;
        report.summary = m.summary;
        let counts = MergeCounts {
            missing: m.missing,
            unmatched: m.unmatched,
        };
        report.merged = Some((m.text, counts));
    } else {
        let chunk = (threads * 256).max(256);
        optimize_all(req, format, &pool, chunk, &items, &mut report, progress)?;
    }
    report.items = items;
    Ok(report)
}

/// A pool of `threads` worker threads.
fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, CommandError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .ctx(|| "cannot start the worker threads".to_string())
}

/// The inputs of `req` (only those of `shard`) loaded on `pool`, in input order.
fn load_inputs(
    req: &SweepRequest,
    pool: &rayon::ThreadPool,
    shard: Option<(usize, usize)>,
) -> Result<Vec<Result<Formation, row::Failure>>, CommandError> {
    let sources = sweep_run::collect_sources(&req.inputs).map_err(super::other)?;
    Ok(sweep_run::load(pool, sweep_run::shard(sources, shard)))
}

impl SweepRequest {
    /// The optimizer settings of every formation (one thread each: the pool runs formations).
    pub fn optimize_settings(&self) -> OptimizeSettings {
        OptimizeSettings {
            starts: self.starts,
            solver: self.solver,
            seed: self.seed,
            threads: 1,
            ..OptimizeSettings::default()
        }
    }
}

/// A sweep's rows computed on demand, batch by batch, with nothing written: for front ends that
/// hand rows to their caller as they come (the Python iterator). Rows equal `run`'s, in input order.
#[derive(Debug)]
pub struct SweepRows {
    formations: Vec<Formation>,
    failures: Vec<row::Failure>,
    next: usize,
    threads: usize,
    pool: rayon::ThreadPool,
    options: OptimizeSettings,
    certify: Option<crate::optimize::certify::CertifySettings>,
}

/// Loads the inputs of `req` for [`SweepRows`]: `inputs`, `shard`, `seed`, `starts`, `threads`
/// and `certify` are used; the outputs, `resume` and `merge` are not.
pub fn rows(req: &SweepRequest) -> Result<SweepRows, CommandError> {
    let shard = req.shard.as_deref().map(sweep_run::parse_shard);
    let shard = shard.transpose().map_err(super::other)?;
    super::optimize::check_starts(req.starts)?;
    let certify = super::certify_settings(req.certify)?;
    let threads = worker_threads(req.threads)?;
    let pool = thread_pool(threads)?;
    let (mut formations, mut failures) = (Vec::new(), Vec::new());
    for item in load_inputs(req, &pool, shard)? {
        match item {
            Ok(f) => formations.push(f),
            Err(e) => failures.push(e),
        }
    }
    Ok(SweepRows {
        formations,
        failures,
        next: 0,
        threads,
        pool,
        options: req.optimize_settings(),
        certify,
    })
}

impl SweepRows {
    /// Number of formations to optimize (inputs that failed to load are in `failures`).
    pub fn len(&self) -> usize {
        self.formations.len()
    }

    /// Whether there is no formation to optimize.
    pub fn is_empty(&self) -> bool {
        self.formations.is_empty()
    }

    /// Whether every row has been computed.
    pub fn is_done(&self) -> bool {
        self.next >= self.formations.len()
    }

    /// The worker threads the rows are computed on.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Inputs that could not be loaded, with the reason.
    pub fn failures(&self) -> &[row::Failure] {
        &self.failures
    }

    /// The rows of the next `count` formations, computed in parallel (a formation whose optimum
    /// has a non-finite figure has none, as `run` counts it a failure); empty when done.
    pub fn next_batch(&mut self, count: usize) -> Vec<SweepRow> {
        let end = self
            .next
            .saturating_add(count.max(1))
            .min(self.formations.len());
        let todo: Vec<&Formation> = self.formations[self.next..end].iter().collect();
        let certify = self.certify.as_ref();
        let outcomes =
            sweep_run::optimize_batch(&self.pool, &todo, &self.options, certify, None, &|| {});
        self.next = end;
        outcomes.into_iter().filter_map(|o| o.row).collect()
    }
}

/// Opens the row output: a new file with its CSV header, the file to resume (its rows go into
/// `report`, their names are returned), or stdout.
fn open_output(
    req: &SweepRequest,
    format: Format,
    report: &mut SweepReport,
    progress: &dyn SweepProgress,
) -> Result<(Box<dyn Write>, HashSet<String>), CommandError> {
    let mut done = HashSet::new();
    let header = |w: &mut dyn Write, p: &Path| {
        w.write_all(row::csv_header_for(req.certify.is_some()).as_bytes())
            .ctx(|| format!("cannot write {}", p.display()))
    };
    let p = match req.out.as_deref() {
        Some(p) if !crate::io::is_stdout(p) => p,
        _ => {
            let mut out = std::io::stdout();
            header(&mut out, Path::new("stdout")).map_err(|_| bad("cannot write to stdout"))?;
            return Ok((Box::new(out), done));
        }
    };
    if !(req.resume && p.exists()) {
        let mut f = std::fs::File::create(p).ctx(|| format!("cannot create {}", p.display()))?;
        if format == Format::Csv {
            header(&mut f, p)?;
        }
        return Ok((Box::new(f), done));
    }
    let existing = sweep_run::read_rows(p, format, true).map_err(super::other)?;
    if existing.partial_bytes > 0 {
        progress.notice(&format!(
            "sweep: {}: dropped a trailing partial line ({} bytes)",
            p.display(),
            existing.partial_bytes
        ));
    }
    for r in &existing.rows {
        report.summary.add(r);
        done.insert(r.name.clone());
    }
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(p)
        .ctx(|| format!("cannot append to {}", p.display()))?;
    if format == Format::Csv && !existing.header {
        header(&mut f, p)?;
    }
    progress.notice(&format!(
        "sweep: resuming {}: {} rows already there",
        p.display(),
        existing.rows.len()
    ));
    if report.plot.is_some() {
        report.rows.extend(existing.rows);
    }
    Ok((Box::new(f), done))
}

/// Optimizes every input without a row yet, in batches of `chunk`, appending rows as they finish.
fn optimize_all(
    req: &SweepRequest,
    format: Format,
    pool: &rayon::ThreadPool,
    chunk: usize,
    items: &[Result<Formation, row::Failure>],
    report: &mut SweepReport,
    progress: &dyn SweepProgress,
) -> Result<(), CommandError> {
    let (mut writer, done) = open_output(req, format, report, progress)?;
    if let Some(dir) = &req.results {
        std::fs::create_dir_all(dir)
            .ctx(|| format!("cannot create directory {}", dir.display()))?;
    }
    let plan = sweep_run::plan(items, &done);
    for name in &plan.duplicate_names {
        progress.notice(&format!(
            "sweep: warning: the name \"{name}\" appears more than once (--resume keys on names)"
        ));
    }
    for e in plan.failures {
        progress.notice(&format!("sweep: skipped {}: {}", e.source, e.reason));
        report.summary.fail(e);
    }
    let options = req.optimize_settings();
    let certify = super::certify_settings(req.certify)?;
    progress.start(plan.todo.len());
    let tick = || progress.tick();
    let names: Vec<&str> = plan.todo.iter().map(|f| f.name.as_str()).collect();
    let files = sweep_run::result_file_names(&names);
    for (batch, files) in plan.todo.chunks(chunk).zip(files.chunks(chunk)) {
        let results = req.results.as_deref().map(|dir| (dir, files));
        let certify = certify.as_ref();
        let outcomes = sweep_run::optimize_batch(pool, batch, &options, certify, results, &tick);
        let text = report.record(outcomes, format);
        writer
            .write_all(text.as_bytes())
            .and_then(|_| writer.flush())
            .ctx(|| "cannot write the sweep output".to_string())?;
    }
    progress.finish();
    if report.write_failed {
        progress.notice("sweep: some result files could not be written (see the summary)");
    }
    Ok(())
}

impl SweepReport {
    /// Adds a batch's outcomes to the summary (and to the plotted rows with `--plot`); returns
    /// their output lines in batch order.
    fn record(&mut self, outcomes: Vec<sweep_run::Outcome>, format: Format) -> String {
        let mut text = String::new();
        for o in outcomes {
            if let Some(e) = o.write_error {
                self.write_failed = true;
                self.summary.fail(row::Failure {
                    source: o.name,
                    reason: e,
                });
            }
            let Some(r) = o.row else { continue };
            text.push_str(&r.line(format));
            self.summary.add(&r);
            if self.plot.is_some() {
                self.rows.push(r);
            }
        }
        text
    }

    /// Stages the merged rows (with `merge`), the summary file and the figures.
    pub fn stage(&self, req: &SweepRequest) -> Result<OutputSet, CommandError> {
        let mut set = OutputSet::new();
        if let Some((text, _)) = &self.merged {
            set.text(req.out.as_deref(), text)?;
        }
        if let Some(p) = &req.summary {
            set.file(p, super::pretty(self))?;
        }
        if let Some(name) = &self.plot {
            self.stage_plots(name, &mut set)?;
        }
        Ok(set)
    }

    /// The objective-against-n figure, and NAME-best with the best shape per n.
    fn stage_plots(&self, name: &FigureName, set: &mut OutputSet) -> Result<(), CommandError> {
        let by_name: HashMap<&str, &Formation> = self
            .items
            .iter()
            .flatten()
            .map(|f| (f.name.as_str(), f))
            .collect();
        let points: Vec<(usize, f64, String)> = self
            .rows
            .iter()
            .map(|r| {
                let wr = by_name
                    .get(r.name.as_str())
                    .map_or(DEFAULT_WHEEL_RADIUS, |f| f.wheel_radius);
                (r.n, r.objective - energy_floor(r.n, wr), r.name.clone())
            })
            .collect();
        name.stage(set, |p: &Path| plot::draw(&points, p))?;
        let rows: HashMap<&str, &SweepRow> =
            self.rows.iter().map(|r| (r.name.as_str(), r)).collect();
        let shapes: Vec<plot::Shape> = plot::best_per_n(&points)
            .iter()
            .filter_map(|(n, y, shape)| {
                let f = by_name.get(shape.as_str())?;
                Some(plot::Shape {
                    title: format!("n={n}: {shape}, f−n/(2R²) = {y:.4}"),
                    positions: f.positions(),
                    headings: rows.get(shape.as_str())?.headings.clone(),
                    diameter: f.module_diameter,
                })
            })
            .collect();
        if !shapes.is_empty() {
            name.with_suffix("best")
                .stage(set, |p: &Path| plot::draw_shapes(&shapes, p))?;
        }
        Ok(())
    }

    /// The human summary (stderr): the statistics, and a merge's counts.
    pub fn summary(&self) -> String {
        let mut s = self.summary.to_text();
        if let Some((_, m)) = &self.merged {
            if m.missing > 0 {
                s.push_str(&format!(
                    "sweep: merge: {} inputs have no row in the merged files\n",
                    m.missing
                ));
            }
            if m.unmatched > 0 {
                s.push_str(&format!(
                    "sweep: merge: {} rows name no input and were dropped\n",
                    m.unmatched
                ));
            }
        }
        s
    }

    /// Failed when some formation failed, or a merge misses inputs.
    pub fn verdict(&self) -> Verdict {
        let failed = match &self.merged {
            Some((_, m)) => m.missing > 0,
            None => !self.summary.failures.is_empty(),
        };
        if failed {
            Verdict::Failed(String::new())
        } else {
            Verdict::Passed
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("omniform-cmd-sweep-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn request(out: &Path) -> SweepRequest {
        SweepRequest {
            inputs: vec!["ring:n=3..6".into()],
            out: Some(out.to_path_buf()),
            starts: 1,
            threads: 1,
            ..SweepRequest::default()
        }
    }

    #[test]
    fn resume_keeps_the_rows_and_adds_only_the_missing() {
        let d = dir("resume");
        let out = d.join("r.csv");
        let full = run(&request(&out), &Quiet).unwrap();
        assert_eq!(full.verdict(), Verdict::Passed);
        let text = std::fs::read_to_string(&out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 5, "{text}");
        // Cut the file inside the fourth row: resume drops the partial line and redoes two rows.
        let cut = lines[..3].join("\n").len() + 1 + 5;
        std::fs::write(&out, &text.as_bytes()[..cut]).unwrap();
        let req = SweepRequest {
            resume: true,
            ..request(&out)
        };
        run(&req, &Quiet).unwrap();
        let names = |t: &str| -> Vec<String> {
            t.lines()
                .skip(1)
                .map(|l| l.split(',').next().unwrap().to_string())
                .collect()
        };
        let again = std::fs::read_to_string(&out).unwrap();
        assert_eq!(names(&again), names(&text));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn streamed_rows_equal_the_written_rows() {
        let d = dir("rows");
        let out = d.join("r.jsonl");
        let mut req = request(&out);
        std::fs::write(d.join("bad.json"), "{}").unwrap();
        req.inputs.push(d.join("bad.json").display().to_string());
        run(&req, &Quiet).unwrap();
        // Each row but its wall-clock time.
        let key = |line: &str| line[..line.find("\"elapsed_s\"").unwrap()].to_string();
        let written: Vec<String> = std::fs::read_to_string(&out)
            .unwrap()
            .lines()
            .map(key)
            .collect();
        let mut rows = rows(&SweepRequest { threads: 2, ..req }).unwrap();
        assert_eq!(
            (rows.len(), rows.failures().len(), rows.threads()),
            (4, 1, 2)
        );
        let mut lines = Vec::new();
        while !rows.is_done() {
            let batch = rows.next_batch(3);
            assert!(!batch.is_empty() && batch.len() <= 3);
            lines.extend(batch.iter().map(|r| key(&r.line(Format::Jsonl))));
        }
        assert_eq!(lines, written);
        assert!(rows.next_batch(3).is_empty());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn streamed_rows_carry_the_certificate_when_asked() {
        let d = dir("rows-certified");
        let req = SweepRequest {
            certify: Some((1e-9, 100)),
            ..request(&d.join("r.csv"))
        };
        let mut rows = rows(&req).unwrap();
        let batch = rows.next_batch(8);
        assert_eq!(batch.len(), 4);
        for r in &batch {
            // Rings sit at the closed-form bound: proven with no box split.
            let c = r.certificate.as_ref().expect("a certificate");
            assert!(c.proven, "{}", r.line(Format::Jsonl));
            assert!(r.line(Format::Jsonl).contains("\"status\":\"proven\""));
        }
        let plain = rows_of(&request(&d.join("r.csv")));
        assert!(plain.iter().all(|r| r.certificate.is_none()));
        let bad = SweepRequest {
            certify: Some((-1.0, 100)),
            ..request(&d.join("r.csv"))
        };
        assert!(super::rows(&bad).is_err());
        std::fs::remove_dir_all(&d).unwrap();
    }

    fn rows_of(req: &SweepRequest) -> Vec<SweepRow> {
        let mut r = rows(req).unwrap();
        r.next_batch(usize::MAX)
    }

    #[test]
    fn resume_needs_a_file_and_merge_counts_missing_inputs() {
        let d = dir("merge");
        let req = SweepRequest {
            resume: true,
            out: None,
            ..request(&d.join("x.csv"))
        };
        assert!(run(&req, &Quiet)
            .unwrap_err()
            .to_string()
            .contains("--resume"));
        let part = d.join("part.csv");
        let shard = SweepRequest {
            shard: Some("1/2".into()),
            ..request(&part)
        };
        run(&shard, &Quiet).unwrap();
        let merge = SweepRequest {
            merge: vec![part],
            ..request(&d.join("all.csv"))
        };
        let rep = run(&merge, &Quiet).unwrap();
        let (text, counts) = rep.merged.clone().unwrap();
        assert_eq!(counts.missing, 2);
        assert_eq!(text.lines().count(), 3);
        assert_eq!(rep.verdict(), Verdict::Failed(String::new()));
        std::fs::remove_dir_all(&d).unwrap();
    }
}
