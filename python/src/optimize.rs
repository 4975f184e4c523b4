//! `omniform.optimize` and its `Result`, and `omniform.check`.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyAny;

use crate::errors;
use crate::formation::{formation_arg, save_text, PyFormation};
use omniform::api::{self, Optimized};
use omniform::optimize::{OptimizeSettings, SolverChoice, DEFAULT_SEED};
use omniform::report;

/// The largest number of random starts `optimize` accepts (as the command line).
const MAX_STARTS: usize = 100_000;

/// Optimal headings of a formation and how good they are; `to_dict()` is the CLI's result file.
#[pyclass(name = "Result", module = "omniform", frozen)]
pub struct PyOptimizeResult {
    inner: Optimized,
    source: String,
}

impl PyOptimizeResult {
    /// The result formation (headings and reports), as a `Formation`.
    pub fn formation(&self) -> PyFormation {
        PyFormation {
            inner: self.inner.result.clone(),
            source: self.source.clone(),
        }
    }
}

#[pymethods]
impl PyOptimizeResult {
    /// Optimal headings θ_i (n,), rad, canonical in [0, π).
    #[getter]
    fn headings<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.solution.headings.clone())
    }

    /// f = cond(M) + σ_max(M)² at the headings (σ in 1/m).
    #[getter]
    fn objective(&self) -> f64 {
        self.inner.solution.objective
    }

    /// Condition number σ_max / σ_min of M.
    #[getter]
    fn cond(&self) -> f64 {
        self.inner.solution.evaluation.cond
    }

    /// Largest singular value of M, 1/m.
    #[getter]
    fn sigma_max(&self) -> f64 {
        self.inner.solution.evaluation.sigma_max
    }

    /// Smallest singular value of M, 1/m.
    #[getter]
    fn sigma_min(&self) -> f64 {
        self.inner.solution.evaluation.sigma_min
    }

    /// Numerical rank of M (3 when full).
    #[getter]
    fn rank(&self) -> usize {
        self.inner.solution.evaluation.rank
    }

    /// Certified lower bound on f over all headings.
    #[getter]
    fn lower_bound(&self) -> f64 {
        self.inner.solution.lower_bound
    }

    /// objective − lower_bound (0 proves global optimality).
    #[getter]
    fn gap(&self) -> f64 {
        self.inner.solution.gap
    }

    /// Whether the floor's dual certifies the result optimal among floor points.
    #[getter]
    fn dual_certified(&self) -> bool {
        self.inner.solution.dual_certified
    }

    /// Wall-clock time of the optimization, s.
    #[getter]
    fn elapsed_s(&self) -> f64 {
        self.inner.solution.elapsed_s
    }

    /// The result formation (the input with the optimal headings).
    #[getter(formation)]
    fn formation_py(&self) -> PyFormation {
        self.formation()
    }

    /// The recorded energy check as a dict (None with energy_check="none").
    #[getter]
    fn energy_check<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(check) = &self.inner.result.energy_check else {
            return Ok(None);
        };
        let value = serde_json::Value::Object(check.clone());
        crate::value_to_py(py, &value).map(Some)
    }

    /// The result file `omniform optimize` writes, as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::json_to_py(py, &self.inner.result.to_json_string())
    }

    /// The result file's JSON text, byte for byte as `omniform optimize --out` writes it.
    fn to_json(&self) -> String {
        self.inner.result.to_json_string()
    }

    /// Writes the result file to `path` (atomically).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        save_text(path, &self.inner.result.to_json_string())
    }

    fn __repr__(&self) -> String {
        let s = &self.inner.solution;
        format!(
            "Result(name={:?}, objective={}, cond={}, gap={:e})",
            self.inner.result.name, s.objective, s.evaluation.cond, s.gap
        )
    }
}

fn solver_choice(name: &str) -> PyResult<SolverChoice> {
    match name {
        "both" => Ok(SolverChoice::Both),
        "nelder-mead" => Ok(SolverChoice::NelderMead),
        "pso" => Ok(SolverChoice::Pso),
        other => Err(PyValueError::new_err(format!(
            "solver: unknown solver \"{other}\" (expected both, nelder-mead or pso)"
        ))),
    }
}

/// Checked random-start count (1 ..= 100,000, as the command line).
pub fn starts_arg(starts: usize) -> PyResult<usize> {
    if (1..=MAX_STARTS).contains(&starts) {
        Ok(starts)
    } else {
        Err(PyValueError::new_err(format!(
            "starts: {starts} is not in 1..={MAX_STARTS}"
        )))
    }
}

/// Optimizes the wheel headings of `formation` (minimize cond(M) + σ_max(M)²), GIL released.
#[pyfunction]
#[pyo3(signature = (formation, *, seed = DEFAULT_SEED, starts = 8, solver = "both", threads = None,
    energy_check = "quick"))]
pub fn optimize(
    py: Python<'_>,
    formation: &Bound<'_, PyAny>,
    seed: u64,
    starts: usize,
    solver: &str,
    threads: Option<usize>,
    energy_check: &str,
) -> PyResult<PyOptimizeResult> {
    let f = formation_arg(formation)?;
    let settings = OptimizeSettings {
        solver: solver_choice(solver)?,
        starts: starts_arg(starts)?,
        seed,
        threads: crate::thread_count(threads),
        polish: true,
    };
    let level = api::energy_check_level(energy_check)
        .map_err(|e| PyValueError::new_err(format!("energy_check: {e}")))?;
    let inner = py
        .detach(|| api::optimize_formation(&f.inner, &settings, level))
        .map_err(|e| errors::simulation(format!("energy check: {e}")))?;
    Ok(PyOptimizeResult {
        inner,
        source: f.source,
    })
}

/// Full-rank check of M (and cond ≤ `max_cond`) at `headings` (rad; default the formation's own).
#[pyfunction]
#[pyo3(signature = (formation, headings = None, max_cond = None))]
pub fn check<'py>(
    py: Python<'py>,
    formation: &Bound<'py, PyAny>,
    headings: Option<Vec<f64>>,
    max_cond: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some(c) = max_cond.filter(|c| !(c.is_finite() && *c >= 1.0)) {
        return Err(PyValueError::new_err(format!(
            "max_cond must be a number ≥ 1, got {c}"
        )));
    }
    let f = formation_arg(formation)?;
    let n = f.inner.len();
    let headings = match headings {
        Some(h) if h.len() != n => {
            return Err(PyValueError::new_err(format!(
                "{}: has {n} modules but headings gives {} headings",
                f.source,
                h.len()
            )))
        }
        Some(h) => h,
        None => f.inner.headings().ok_or_else(|| {
            errors::FormationError::new_err(format!(
                "{}: field `modules`: not every module has a `heading` (give headings=...)",
                f.source
            ))
        })?,
    };
    let row = report::check(&f.source, &f.inner, &headings, max_cond);
    crate::value_to_py(py, &report::check_row_json(&row))
}
