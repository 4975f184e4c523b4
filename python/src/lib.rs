//! The `omniform._omniform` extension module: Python types and functions over the omniform library.
//!
//! A thin layer: every number comes from a library call (`omniform::api`, `report`, `kinematics`,
//! `objective`, `sweep`); this crate converts arguments, releases the GIL around long work and maps
//! library errors to Python exceptions with the library's messages. The pure-Python package
//! `omniform` (python/omniform) re-exports it with array coercion and typed signatures.

mod arrays;
mod errors;
mod formation;
mod optimize;
mod simulate;
mod sweep;

use pyo3::prelude::*;
use pyo3::types::PyAny;

/// The Python value of JSON text (via the standard `json` module, so floats round-trip exactly).
pub(crate) fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// The Python value of a JSON value.
pub(crate) fn value_to_py<'py>(
    py: Python<'py>,
    value: &serde_json::Value,
) -> PyResult<Bound<'py, PyAny>> {
    json_to_py(py, &value.to_string())
}

/// JSON text of a Python value (via `json.dumps`).
pub(crate) fn py_to_json(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    obj.py()
        .import("json")?
        .call_method1("dumps", (obj,))?
        .extract()
}

/// Worker threads: the given count, else every core (never changes a result).
pub(crate) fn thread_count(threads: Option<usize>) -> usize {
    threads
        .or_else(|| std::thread::available_parallelism().ok().map(|n| n.get()))
        .unwrap_or(1)
        .max(1)
}

#[pymodule]
fn _omniform(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<formation::PyFormation>()?;
    m.add_class::<optimize::PyOptimizeResult>()?;
    m.add_class::<sweep::PySweep>()?;
    m.add_function(wrap_pyfunction!(optimize::optimize, m)?)?;
    m.add_function(wrap_pyfunction!(optimize::check, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::kinematic_matrix_batch, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::objective_batch, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add("DEFAULT_SEED", omniform::optimize::DEFAULT_SEED)?;
    m.add("WHEEL_RADIUS", omniform::params::WHEEL_RADIUS)?;
    m.add("MODULE_DIAMETER", omniform::params::MODULE_DIAMETER)?;
    m.add("MAX_LINEAR_SPEED", omniform::params::MAX_LINEAR_SPEED)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
