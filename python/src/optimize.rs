//! `omniform.optimize` and its `Result`, and `omniform.check`.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyAny;

use crate::errors::{self, Kind};
use crate::formation::{formation_arg, save_text, PyFormation};
use omniform::command::check::check_formation;
use omniform::command::export::{self, ExportRequest};
use omniform::command::optimize::{self as command, OptimizeReport, OptimizeRequest};
use omniform::optimize::DEFAULT_SEED;
use omniform::report;

use omniform::command::optimize::MAX_STARTS;
use omniform::optimize::certify::{DEFAULT_NODE_LIMIT, DEFAULT_TOLERANCE};

/// Optimal headings of a formation and how good they are; `to_dict()` is the CLI's result file.
#[pyclass(name = "Result", module = "omniform", frozen)]
pub struct PyOptimizeResult {
    inner: OptimizeReport,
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

    /// The branch-and-bound certificate as a dict (status, lower_bound, gap, tolerance, nodes,
    /// elapsed_s), or None when `certify` was not asked for.
    #[getter]
    fn certificate<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(c) = &self.inner.solution.certificate else {
            return Ok(None);
        };
        crate::value_to_py(py, &report::certificate_json(c)).map(Some)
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

    /// The structure as `format` ("mjcf" for MuJoCo, "urdf" for ROS 2, Gazebo, Isaac Sim and
    /// PyBullet), as `omniform export` writes it: returns the file's text and writes it to `path`
    /// (atomically) when given. `physics` (a dict or a JSON file's path) sets masses, friction,
    /// wheel and motor constants as for `simulate(model="dynamic")`; `actuator` is "velocity"
    /// (command: wheel speed, rad/s) or "motor" (command: motor voltage, V).
    #[pyo3(signature = (format, path = None, *, physics = None, actuator = "velocity"))]
    fn export(
        &self,
        format: &str,
        path: Option<PathBuf>,
        physics: Option<&Bound<'_, PyAny>>,
        actuator: &str,
    ) -> PyResult<String> {
        let (settings, physics_file) = crate::simulate::physics_arg(physics)?;
        let req = ExportRequest {
            format: Some(format.to_string()),
            physics: physics_file,
            settings,
            actuator: Some(actuator.to_string()),
            ..ExportRequest::default()
        };
        let report = export::run_formation(&self.inner.result, &self.source, &req)
            .map_err(|e| errors::command(e, Kind::Input))?;
        if let Some(p) = path {
            save_text(p, &report.text)?;
        }
        Ok(report.text)
    }

    fn __repr__(&self) -> String {
        let s = &self.inner.solution;
        format!(
            "Result(name={:?}, objective={}, cond={}, gap={:e})",
            self.inner.result.name, s.objective, s.evaluation.cond, s.gap
        )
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

/// The `certify`, `certify_tol` and `certify_limit` keywords as a request's (tolerance, limit).
pub fn certify_arg(
    certify: bool,
    tolerance: f64,
    limit: Option<u64>,
    default_limit: u64,
) -> Option<(f64, u64)> {
    certify.then(|| (tolerance, limit.unwrap_or(default_limit)))
}

/// Optimizes the wheel headings of `formation` (minimize cond(M) + σ_max(M)²), GIL released.
#[pyfunction]
#[pyo3(signature = (formation, *, seed = DEFAULT_SEED, starts = command::DEFAULT_STARTS, solver = "polish", threads = None,
    energy_check = "quick", certify = false, certify_tol = DEFAULT_TOLERANCE, certify_limit = None))]
#[allow(clippy::too_many_arguments)]
pub fn optimize(
    py: Python<'_>,
    formation: &Bound<'_, PyAny>,
    seed: u64,
    starts: usize,
    solver: &str,
    threads: Option<usize>,
    energy_check: &str,
    certify: bool,
    certify_tol: f64,
    certify_limit: Option<u64>,
) -> PyResult<PyOptimizeResult> {
    let f = formation_arg(formation)?;
    let input = |e| errors::command(e, Kind::Input);
    let req = OptimizeRequest {
        solver: command::solver_choice(solver).map_err(input)?,
        starts: starts_arg(starts)?,
        seed,
        threads: threads.unwrap_or(0),
        energy_check: command::energy_check_level(energy_check).map_err(input)?,
        certify: certify_arg(certify, certify_tol, certify_limit, DEFAULT_NODE_LIMIT),
        ..OptimizeRequest::new(&f.source)
    };
    let inner = py
        .detach(|| command::run_on(&req, &f.inner))
        .map_err(|e| errors::command(e, Kind::Simulation))?;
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
    let f = formation_arg(formation)?;
    let row = check_formation(&f.source, &f.inner, headings.as_deref(), max_cond)
        .map_err(|e| errors::command(e, Kind::Input))?;
    crate::value_to_py(py, &report::check_row_json(&row))
}
