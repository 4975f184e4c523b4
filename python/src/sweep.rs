//! `omniform.sweep`: many formations optimized in parallel, yielded as row dicts in input order.
//!
//! Rows are computed a small batch at a time with the GIL released; every `__next__` first checks
//! for pending signals, so Ctrl-C stops a long sweep between rows (also under `list(...)`).

use std::collections::VecDeque;
use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

use crate::errors;
use omniform::formation::Formation;
use omniform::optimize::{OptimizeSettings, DEFAULT_SEED};
use omniform::sweep::row::{Failure, Format, SweepRow};
use omniform::sweep::run;

/// Formations optimized per thread in one batch (small, so an interrupt is seen soon).
const ROWS_PER_THREAD: usize = 8;

/// An iterator over sweep rows (dicts with the CLI's JSONL keys; `headings` as an array, rad).
#[pyclass(name = "Sweep", module = "omniform")]
pub struct PySweep {
    formations: Vec<Formation>,
    failures: Vec<Failure>,
    next: usize,
    pending: VecDeque<SweepRow>,
    pool: rayon::ThreadPool,
    options: OptimizeSettings,
    batch: usize,
}

impl PySweep {
    /// Optimizes the next batch of formations into `pending` (GIL released).
    fn fill(&mut self, py: Python<'_>) {
        let end = (self.next + self.batch).min(self.formations.len());
        let todo: Vec<&Formation> = self.formations[self.next..end].iter().collect();
        let (pool, options) = (&self.pool, &self.options);
        let outcomes = py.detach(|| run::optimize_batch(pool, &todo, options, None, None, &|| {}));
        // A solution with a non-finite figure has no row (the CLI reports it as a failure).
        self.pending
            .extend(outcomes.into_iter().filter_map(|o| o.row));
        self.next = end;
    }
}

/// A row as a dict: the JSONL keys of `omniform sweep`, `headings` as a float array (rad).
fn row_dict<'py>(py: Python<'py>, row: &SweepRow) -> PyResult<Bound<'py, PyAny>> {
    let dict = crate::json_to_py(py, &row.line(Format::Jsonl))?;
    dict.set_item("headings", PyArray1::from_vec(py, row.headings.clone()))?;
    Ok(dict)
}

#[pymethods]
impl PySweep {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        py.check_signals()?;
        if self.pending.is_empty() && self.next < self.formations.len() {
            self.fill(py);
            py.check_signals()?;
        }
        self.pending
            .pop_front()
            .map(|r| row_dict(py, &r))
            .transpose()
    }

    /// Number of formations to sweep (inputs that failed to load are in `failures`).
    fn __len__(&self) -> usize {
        self.formations.len()
    }

    /// Inputs that could not be loaded: dicts with `source` and `reason` (file and field named).
    #[getter]
    fn failures<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.failures
            .iter()
            .map(|f| {
                let d = PyDict::new(py);
                d.set_item("source", &f.source)?;
                d.set_item("reason", &f.reason)?;
                Ok(d)
            })
            .collect()
    }
}

/// The inputs as strings: one path or spec, or a sequence of them.
fn input_list(inputs: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    if let Ok(one) = inputs.extract::<String>() {
        return Ok(vec![one]);
    }
    if let Ok(one) = inputs.extract::<PathBuf>() {
        return Ok(vec![one.display().to_string()]);
    }
    let many: Vec<PathBuf> = inputs.extract()?;
    Ok(many.iter().map(|p| p.display().to_string()).collect())
}

/// Sweeps formation files, directories (`*.json`, recursive) and family specs (e.g.
/// `"polyhex:n=3..8"`); returns an iterator of row dicts in input order, for any thread count.
#[pyfunction]
#[pyo3(signature = (specs_or_paths, *, starts = 4, threads = None, seed = DEFAULT_SEED))]
pub fn sweep(
    py: Python<'_>,
    specs_or_paths: &Bound<'_, PyAny>,
    starts: usize,
    threads: Option<usize>,
    seed: u64,
) -> PyResult<PySweep> {
    let inputs = input_list(specs_or_paths)?;
    let threads = crate::thread_count(threads);
    let options = OptimizeSettings {
        starts: crate::optimize::starts_arg(starts)?,
        seed,
        threads: 1,
        ..OptimizeSettings::default()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start the worker threads: {e}")))?;
    let (formations, failures) = py
        .detach(|| omniform::api::sweep_inputs(&inputs, &pool))
        .map_err(errors::sweep)?;
    Ok(PySweep {
        formations,
        failures,
        next: 0,
        pending: VecDeque::new(),
        pool,
        options,
        batch: threads * ROWS_PER_THREAD,
    })
}
