//! `omniform.sweep`: many formations optimized in parallel, yielded as row dicts in input order.
//!
//! Rows are computed a small batch at a time with the GIL released; every `__next__` first checks
//! for pending signals, so Ctrl-C stops a long sweep between rows (also under `list(...)`).

use std::collections::VecDeque;
use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

use crate::errors::{self, Kind};
use omniform::command::sweep::{self as command, SweepRequest, SweepRows};
use omniform::optimize::certify::DEFAULT_TOLERANCE;
use omniform::optimize::DEFAULT_SEED;
use omniform::sweep::row::{Format, SweepRow};

/// Formations optimized per thread in one batch (small, so an interrupt is seen soon).
const ROWS_PER_THREAD: usize = 8;

/// An iterator over sweep rows (dicts with the CLI's JSONL keys; `headings` as an array, rad).
#[pyclass(name = "Sweep", module = "omniform")]
pub struct PySweep {
    rows: SweepRows,
    pending: VecDeque<SweepRow>,
    batch: usize,
}

impl PySweep {
    /// Optimizes the next batch of formations into `pending` (GIL released).
    fn fill(&mut self, py: Python<'_>) {
        let (rows, batch) = (&mut self.rows, self.batch);
        let next = py.detach(|| rows.next_batch(batch));
        self.pending.extend(next);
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
        if self.pending.is_empty() && !self.rows.is_done() {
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
        self.rows.len()
    }

    /// Inputs that could not be loaded: dicts with `source` and `reason` (file and field named).
    #[getter]
    fn failures<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.rows
            .failures()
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
#[pyo3(signature = (specs_or_paths, *, starts = command::DEFAULT_STARTS, threads = None, seed = DEFAULT_SEED,
    certify = false, certify_tol = DEFAULT_TOLERANCE, certify_limit = None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    specs_or_paths: &Bound<'_, PyAny>,
    starts: usize,
    threads: Option<usize>,
    seed: u64,
    certify: bool,
    certify_tol: f64,
    certify_limit: Option<u64>,
) -> PyResult<PySweep> {
    let limit = omniform::optimize::certify::SWEEP_NODE_LIMIT;
    let req = SweepRequest {
        inputs: input_list(specs_or_paths)?,
        starts: crate::optimize::starts_arg(starts)?,
        threads: threads.unwrap_or(0),
        seed,
        certify: crate::optimize::certify_arg(certify, certify_tol, certify_limit, limit),
        ..SweepRequest::default()
    };
    let rows = py
        .detach(|| command::rows(&req))
        .map_err(|e| errors::command(e, Kind::Sweep))?;
    let batch = rows.threads() * ROWS_PER_THREAD;
    Ok(PySweep {
        rows,
        pending: VecDeque::new(),
        batch,
    })
}
