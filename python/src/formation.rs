//! `omniform.Formation`: a validated formation (module centers in metres, docks, headings in rad).

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyAny;

use crate::errors;
use crate::optimize::PyOptimizeResult;
use omniform::Formation;

/// A validated formation of n ≥ 3 docked modules (positions in m, headings in rad).
#[pyclass(name = "Formation", module = "omniform", frozen)]
#[derive(Clone)]
pub struct PyFormation {
    /// The library's formation.
    pub inner: Formation,
    /// Where it came from: the file as given, `<dict>` or `<positions>`; named in errors and checks.
    pub source: String,
}

/// The formation an argument names: a `Formation`, a `Result` (its result formation) or a path.
pub fn formation_arg(obj: &Bound<'_, PyAny>) -> PyResult<PyFormation> {
    if let Ok(f) = obj.cast::<PyFormation>() {
        return Ok(f.get().clone());
    }
    if let Ok(r) = obj.cast::<PyOptimizeResult>() {
        return Ok(r.get().formation());
    }
    match obj.extract::<PathBuf>() {
        Ok(path) => PyFormation::load(path),
        Err(_) => Err(PyValueError::new_err(
            "expected a Formation, a Result or the path of a formation file",
        )),
    }
}

/// Writes `text` to `path` atomically, naming the file in the error.
pub fn save_text(path: PathBuf, text: &str) -> PyResult<()> {
    omniform::io::write_atomic(&path, text.as_bytes()).map_err(|e| {
        pyo3::exceptions::PyOSError::new_err(format!("cannot write {}: {e}", path.display()))
    })
}

#[pymethods]
impl PyFormation {
    /// Reads and validates a formation or result file (JSON, schema v1); errors name file and field.
    #[staticmethod]
    pub fn load(path: PathBuf) -> PyResult<PyFormation> {
        let inner = Formation::from_path(&path).map_err(errors::formation)?;
        Ok(PyFormation {
            inner,
            source: path.display().to_string(),
        })
    }

    /// Validates a formation given as a dict in the file schema (`modules`, `docks`, ...).
    #[staticmethod]
    #[pyo3(signature = (d, name = "formation"))]
    fn from_dict(d: &Bound<'_, PyAny>, name: &str) -> PyResult<PyFormation> {
        let text = crate::py_to_json(d)?;
        let source = "<dict>".to_string();
        let inner = Formation::from_json_str(&text, &source, name).map_err(errors::formation)?;
        Ok(PyFormation { inner, source })
    }

    /// A formation from module centers `xy` ((n, 2), m) with wheel radius and module diameter in m;
    /// docks are inferred from contact distance.
    #[staticmethod]
    #[pyo3(signature = (xy, wheel_radius = omniform::params::WHEEL_RADIUS, *, name = "formation",
        module_diameter = omniform::params::MODULE_DIAMETER))]
    fn from_positions(
        xy: Vec<[f64; 2]>,
        wheel_radius: f64,
        name: &str,
        module_diameter: f64,
    ) -> PyResult<PyFormation> {
        let inner = Formation::from_centers_with(name, &xy, wheel_radius, module_diameter)
            .map_err(errors::formation)?;
        Ok(PyFormation {
            inner,
            source: "<positions>".into(),
        })
    }

    /// The formation in the file schema, as a dict (a result file's dict when optimized).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::json_to_py(py, &self.inner.to_json_string())
    }

    /// The formation file's JSON text (pretty, newline-terminated).
    fn to_json(&self) -> String {
        self.inner.to_json_string()
    }

    /// Writes the formation file to `path` (atomically).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        save_text(path, &self.inner.to_json_string())
    }

    /// A copy with the given wheel headings (n values, rad).
    fn with_headings(&self, headings: Vec<f64>) -> PyResult<PyFormation> {
        if headings.len() != self.inner.len() {
            return Err(PyValueError::new_err(format!(
                "{}: has {} modules but {} headings were given",
                self.source,
                self.inner.len(),
                headings.len()
            )));
        }
        Ok(PyFormation {
            inner: self.inner.with_headings(&headings),
            source: self.source.clone(),
        })
    }

    /// Module centers r_i in the structure frame, (n, 2) array, m.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self.inner.positions().iter().map(|p| p.to_vec()).collect();
        Ok(PyArray2::from_vec2(py, &rows)?)
    }

    /// Docks as pairs of module indices (i < j).
    #[getter]
    fn docks(&self) -> Vec<(usize, usize)> {
        self.inner.docks.clone()
    }

    /// Module ids, in file order.
    #[getter]
    fn ids(&self) -> Vec<String> {
        self.inner.modules.iter().map(|m| m.id.clone()).collect()
    }

    /// Wheel headings (n,), rad, when every module has one; else None.
    #[getter]
    fn headings<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.headings().map(|h| PyArray1::from_vec(py, h))
    }

    /// The formation's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Omni-wheel radius R, m.
    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.inner.wheel_radius
    }

    /// Docked center-to-center distance d, m.
    #[getter]
    fn module_diameter(&self) -> f64 {
        self.inner.module_diameter
    }

    /// Where the formation came from (file as given, `<dict>` or `<positions>`).
    #[getter]
    fn source(&self) -> String {
        self.source.clone()
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Formation(name={:?}, n={}, docks={}, wheel_radius={})",
            self.inner.name,
            self.inner.len(),
            self.inner.docks.len(),
            self.inner.wheel_radius
        )
    }
}
