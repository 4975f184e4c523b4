//! Running a sweep: resolving inputs, sharding, loading, optimizing batches in parallel (rows in
//! input order, whatever the thread count), resuming from an existing output, merging shards.

use std::collections::{HashMap, HashSet};
use std::io::{Read, Seek};
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::row::{self, Format, Summary, SweepRow};
use super::spec::{looks_like_spec, Shape, Spec, SpecError};
use crate::formation::Formation;
use crate::optimize::certify::CertifySettings;
use crate::optimize::{self, OptimizeSettings};
use crate::{report, Objective};

/// Why a sweep cannot start or continue (usage and I/O problems; bad formations are [`row::Failure`]s).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A family spec is malformed.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// An input is neither a file, a directory nor a family spec.
    #[error("{0}: no such file or directory, and not a family spec (e.g. polyhex:n=3..8)")]
    NoSuchInput(String),
    /// A family could not be generated.
    #[error("cannot generate {spec}: {source}")]
    Generate {
        /// The spec.
        spec: String,
        /// Why.
        #[source]
        source: crate::formation::FormationError,
    },
    /// `--shard` is malformed.
    #[error("bad --shard \"{0}\": expected K/N with 1 <= K <= N, e.g. --shard 3/8")]
    Shard(String),
    /// The output file name has no supported extension.
    #[error("{}: unsupported output format (the file name must end in .csv or .jsonl)", .0.display())]
    Format(PathBuf),
    /// A file or directory cannot be read or written.
    #[error("{what} {}", path.display())]
    Io {
        /// What was attempted ("cannot read", "cannot truncate", ...).
        what: &'static str,
        /// The path.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A line of an existing output is not a sweep row.
    #[error("{} line {line}: not a sweep row ({message}); is this the right file?", path.display())]
    NotARow {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// An existing CSV output has rows but no header.
    #[error("{}: no CSV header; is this a sweep output?", .0.display())]
    NoHeader(PathBuf),
}

fn io<'a>(what: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> SweepError + 'a {
    move |source| SweepError::Io {
        what,
        path: path.to_path_buf(),
        source,
    }
}

/// Parses `K/N` with 1 ≤ K ≤ N.
pub fn parse_shard(s: &str) -> Result<(usize, usize), SweepError> {
    let bad = || SweepError::Shard(s.to_string());
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k: usize = k.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if n == 0 || k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The row format of an output path: `.csv` or `.jsonl`; stdout (None or `-`) is CSV.
pub fn format_of(path: Option<&Path>) -> Result<Format, SweepError> {
    match path {
        Some(p) if p.as_os_str() != "-" => {
            match p
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase)
                .as_deref()
            {
                Some("csv") => Ok(Format::Csv),
                Some("jsonl") => Ok(Format::Jsonl),
                _ => Err(SweepError::Format(p.to_path_buf())),
            }
        }
        _ => Ok(Format::Csv),
    }
}

/// All `*.json` files under `dir`, recursively, in sorted path order.
pub fn json_files(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), SweepError> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io("cannot read directory", dir))?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()
        .map_err(io("cannot read directory", dir))?;
    entries.sort();
    for p in entries {
        if p.is_dir() {
            json_files(&p, out)?;
        } else if p
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        {
            out.push(p);
        }
    }
    Ok(())
}

/// Where an input comes from, before loading.
#[derive(Debug)]
pub enum Source {
    /// A formation file (`-` for stdin).
    File(PathBuf),
    /// A generated formation.
    Generated(Box<Formation>),
    /// A generated shape, built into its formation when loaded.
    Shape(Box<Shape>),
}

/// Resolves command-line inputs in order: directories (recursive `*.json`), files, family specs.
pub fn collect_sources(inputs: &[String]) -> Result<Vec<Source>, SweepError> {
    let mut out = Vec::new();
    for input in inputs {
        let path = Path::new(input);
        if path.is_dir() {
            let mut files = Vec::new();
            json_files(path, &mut files)?;
            out.extend(files.into_iter().map(Source::File));
        } else if path.exists() || input == "-" {
            out.push(Source::File(path.to_path_buf()));
        } else if looks_like_spec(input) {
            let spec = Spec::parse(input)?;
            if !spec.expand_shapes(|s| out.push(Source::Shape(Box::new(s)))) {
                spec.expand(|f| out.push(Source::Generated(Box::new(f))))
                    .map_err(|source| SweepError::Generate {
                        spec: input.clone(),
                        source,
                    })?;
            }
        } else {
            return Err(SweepError::NoSuchInput(input.clone()));
        }
    }
    Ok(out)
}

/// Keeps the inputs of shard K of N: indices i (from 0) with i % N == K − 1; all when None.
pub fn shard(sources: Vec<Source>, shard: Option<(usize, usize)>) -> Vec<Source> {
    sources
        .into_iter()
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|(k, n)| i % n == k - 1))
        .map(|(_, s)| s)
        .collect()
}

/// Loads and validates the files (in parallel on `pool`, order kept); a bad file is a failure row.
pub fn load(
    pool: &rayon::ThreadPool,
    sources: Vec<Source>,
) -> Vec<Result<Formation, row::Failure>> {
    pool.install(|| {
        sources
            .into_par_iter()
            .map(|s| match s {
                Source::Generated(f) => Ok(*f),
                Source::Shape(s) => s.formation().map_err(|e| row::Failure {
                    source: s.name.clone(),
                    reason: e.to_string(),
                }),
                Source::File(p) => Formation::from_path(&p).map_err(|e| row::Failure {
                    source: p.display().to_string(),
                    reason: e.to_string(),
                }),
            })
            .collect()
    })
}

/// Rows of an existing output file.
#[derive(Debug, Clone, Default)]
pub struct Existing {
    /// The complete rows, in file order.
    pub rows: Vec<SweepRow>,
    /// Whether the file starts with the CSV header.
    pub header: bool,
    /// Bytes of a trailing partial line (cut off when asked to truncate).
    pub partial_bytes: usize,
}

/// Reads the rows of an existing output; with `truncate`, first cuts a trailing partial record off
/// the file (a run killed mid-write), so appending continues on a record boundary. A record is
/// partial when the file ends inside it: JSON Lines without its line feed, CSV without its line
/// feed or inside a quoted name (fewer fields than [`row::COLUMNS`]).
pub fn read_rows(path: &Path, format: Format, truncate: bool) -> Result<Existing, SweepError> {
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(truncate)
        .open(path)
        .map_err(io("cannot open", path))?;
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes)
        .map_err(io("cannot read", path))?;
    let not_a_row = |line: u64, message: String| SweepError::NotARow {
        path: path.to_path_buf(),
        line: line as usize,
        message,
    };
    // A cut may split a multi-byte character at the very end: that tail is partial, not an error.
    let valid = match std::str::from_utf8(&bytes) {
        Ok(_) => bytes.len(),
        Err(e) if e.error_len().is_none() => e.valid_up_to(),
        Err(_) => return Err(not_a_row(0, "the file is not UTF-8 text".into())),
    };
    let (records, keep) = match format {
        Format::Csv => complete_csv(&bytes[..valid]).map_err(|m| not_a_row(0, m))?,
        Format::Jsonl => complete_lines(&bytes[..valid]),
    };
    if truncate && keep < bytes.len() {
        file.set_len(keep as u64)
            .map_err(io("cannot truncate", path))?;
        file.seek(std::io::SeekFrom::End(0))
            .map_err(io("cannot seek in", path))?;
    }
    let mut out = Existing {
        partial_bytes: bytes.len() - keep,
        ..Existing::default()
    };
    for (k, r) in records.into_iter().enumerate() {
        if k == 0 && format == Format::Csv && row::is_csv_header(&r.fields) {
            out.header = true;
            continue;
        }
        let parsed = match format {
            Format::Csv => SweepRow::from_csv_fields(&r.fields),
            Format::Jsonl => SweepRow::parse(&r.fields[0], format),
        };
        out.rows.push(parsed.map_err(|m| not_a_row(r.line, m))?);
    }
    if format == Format::Csv && !out.header && !out.rows.is_empty() {
        return Err(SweepError::NoHeader(path.to_path_buf()));
    }
    Ok(out)
}

/// The complete CSV records of `bytes` and the byte length they span (see [`read_rows`]).
fn complete_csv(bytes: &[u8]) -> Result<(Vec<row::CsvRecord>, usize), String> {
    let mut records = row::csv_records(bytes)?;
    let complete = |r: &row::CsvRecord| {
        r.end > 0 && bytes[r.end - 1] == b'\n' && r.fields.len() >= row::COLUMNS.len()
    };
    if records.last().is_some_and(|r| !complete(r)) {
        records.pop();
    }
    let keep = records.last().map_or(0, |r| r.end);
    Ok((records, keep))
}

/// The complete (line-feed terminated, non-empty) lines of `bytes` as one-field records, and the
/// byte length up to the last line feed.
fn complete_lines(bytes: &[u8]) -> (Vec<row::CsvRecord>, usize) {
    let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let text = String::from_utf8_lossy(&bytes[..keep]);
    let records = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.is_empty())
        .map(|(i, l)| row::CsvRecord {
            fields: vec![l.to_string()],
            line: i as u64 + 1,
            end: 0,
        })
        .collect();
    (records, keep)
}

/// File name of a formation's result in `--results DIR`: `NAME.result.json`, unsafe characters as `_`.
pub fn result_file_name(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{s}.result.json")
}

/// File names for the results of `names` (in input order) in one `--results DIR`: each is
/// [`result_file_name`]; when that is already taken by an earlier formation (compared ignoring
/// case, for case-insensitive file systems), the later one becomes `NAME-2.result.json`,
/// `NAME-3.result.json`, ..., the first suffix not taken. No result file overwrites another.
pub fn result_file_names(names: &[&str]) -> Vec<String> {
    let mut taken: HashSet<String> = HashSet::with_capacity(names.len());
    names
        .iter()
        .map(|name| {
            let first = result_file_name(name);
            let stem = first.trim_end_matches(".result.json").to_string();
            let mut candidate = first;
            let mut k = 2;
            while !taken.insert(candidate.to_lowercase()) {
                candidate = format!("{stem}-{k}.result.json");
                k += 1;
            }
            candidate
        })
        .collect()
}

/// One optimized formation: its row and, if the row or its result file could not be written, why.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Formation name.
    pub name: String,
    /// The output row; None when a figure of the solution is not finite (never written as
    /// `null` or `inf`; `write_error` says which).
    pub row: Option<SweepRow>,
    /// Set when the row was refused or writing the result file failed.
    pub write_error: Option<String>,
}

/// Optimizes `batch` in parallel on `pool` (one thread per formation, deterministic per seed);
/// certifies each result when `certify` is given (`sweep --certify`); when `results` is given,
/// writes formation k's result file into its directory under the k-th file name (from
/// [`result_file_names`]); calls `tick` after each formation. Outcomes are in batch order.
pub fn optimize_batch(
    pool: &rayon::ThreadPool,
    batch: &[&Formation],
    options: &OptimizeSettings,
    certify: Option<&CertifySettings>,
    results: Option<(&Path, &[String])>,
    tick: &(dyn Fn() + Sync),
) -> Vec<Outcome> {
    let options = OptimizeSettings {
        threads: 1,
        ..options.clone()
    };
    pool.install(|| {
        batch
            .par_iter()
            .enumerate()
            .map(|(k, f)| {
                let objective = Objective::new(&f.positions(), f.wheel_radius);
                let mut solution = optimize::optimize(&objective, &options);
                if let Some(c) = certify {
                    optimize::certify_solution(&objective, &mut solution, c);
                }
                if let Some(field) = report::non_finite_field(&solution) {
                    tick();
                    return Outcome {
                        name: f.name.clone(),
                        row: None,
                        write_error: Some(format!("the optimum's `{field}` is not finite")),
                    };
                }
                let mut write_error = None;
                if let Some((dir, names)) = results {
                    let result = report::result_formation(f, &solution, &options);
                    let p = dir.join(&names[k]);
                    if let Err(e) = crate::io::write_atomic(&p, result.to_json_string().as_bytes())
                    {
                        write_error = Some(format!("cannot write {}: {e}", p.display()));
                    }
                }
                tick();
                Outcome {
                    name: f.name.clone(),
                    row: Some(SweepRow::new(&f.name, &solution)),
                    write_error,
                }
            })
            .collect()
    })
}

/// The work left: formations without a row in `done`, plus the load failures; warns (via the
/// returned list) about names that occur more than once, since resume and merge key on names.
pub struct Plan<'a> {
    /// Formations to optimize, in input order.
    pub todo: Vec<&'a Formation>,
    /// Inputs that failed to load.
    pub failures: Vec<row::Failure>,
    /// Names seen more than once.
    pub duplicate_names: Vec<String>,
}

/// Splits loaded inputs into work, failures and duplicate names, skipping names in `done`.
pub fn plan<'a>(items: &'a [Result<Formation, row::Failure>], done: &HashSet<String>) -> Plan<'a> {
    let mut seen: HashSet<&str> = HashSet::new();
    let mut out = Plan {
        todo: Vec::new(),
        failures: Vec::new(),
        duplicate_names: Vec::new(),
    };
    for item in items {
        match item {
            Ok(f) => {
                if !seen.insert(f.name.as_str()) {
                    out.duplicate_names.push(f.name.clone());
                }
                if !done.contains(&f.name) {
                    out.todo.push(f);
                }
            }
            Err(e) => out.failures.push(e.clone()),
        }
    }
    out
}

/// The result of merging earlier outputs.
#[derive(Debug)]
pub struct Merged {
    /// The merged output text (CSV header first for CSV).
    pub text: String,
    /// Statistics of the merged rows.
    pub summary: Summary,
    /// Inputs with no row in any merged file.
    pub missing: usize,
    /// Rows naming no input (dropped).
    pub unmatched: usize,
}

/// Merges rows of `files` (e.g. shard outputs) into input order: the same text one unsharded run
/// writes (up to `elapsed_s`). The first row of a name wins.
pub fn merge(
    files: &[PathBuf],
    format: Format,
    items: &[Result<Formation, row::Failure>],
) -> Result<Merged, SweepError> {
    let mut by_name = HashMap::new();
    for p in files {
        let existing = read_rows(p, format_of(Some(p))?, false)?;
        for r in existing.rows {
            by_name.entry(r.name.clone()).or_insert(r);
        }
    }
    let certified = by_name.values().any(|r: &SweepRow| r.certificate.is_some());
    let mut text = if format == Format::Csv {
        row::csv_header_for(certified)
    } else {
        String::new()
    };
    let mut summary = Summary::new();
    let mut missing = 0usize;
    for f in items.iter().flatten() {
        match by_name.remove(&f.name) {
            Some(r) => {
                text.push_str(&r.line(format));
                summary.add(&r);
            }
            None => missing += 1,
        }
    }
    Ok(Merged {
        text,
        summary,
        missing,
        unmatched: by_name.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_inputs_in_order() {
        let make = || -> Vec<Source> {
            (0..10)
                .map(|i| Source::File(PathBuf::from(format!("f{i}.json"))))
                .collect()
        };
        let mut all: Vec<String> = Vec::new();
        for k in 1..=3 {
            for s in shard(make(), Some((k, 3))) {
                if let Source::File(p) = s {
                    all.push(p.display().to_string());
                }
            }
        }
        all.sort();
        let mut want: Vec<String> = (0..10).map(|i| format!("f{i}.json")).collect();
        want.sort();
        assert_eq!(all, want);
        assert_eq!(shard(make(), None).len(), 10);
        assert_eq!(parse_shard("2/8").unwrap(), (2, 8));
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            assert!(
                matches!(parse_shard(bad), Err(SweepError::Shard(_))),
                "{bad}"
            );
        }
    }

    #[test]
    fn output_formats_by_extension() {
        assert_eq!(format_of(Some(Path::new("a.CSV"))).unwrap(), Format::Csv);
        assert_eq!(
            format_of(Some(Path::new("a.jsonl"))).unwrap(),
            Format::Jsonl
        );
        assert_eq!(format_of(None).unwrap(), Format::Csv);
        assert!(format_of(Some(Path::new("a.txt"))).is_err());
    }

    #[test]
    fn result_file_names_are_safe() {
        assert_eq!(
            result_file_name("polyhex-5-0007"),
            "polyhex-5-0007.result.json"
        );
        assert_eq!(result_file_name("a/b c"), "a_b_c.result.json");
    }
}
