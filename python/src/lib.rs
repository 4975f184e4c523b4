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
use pyo3::types::{PyAny, PyBool, PyDict, PyFloat, PyList, PyString};

/// The Python value of JSON text (dicts keep the key order; numbers parse to the same floats).
pub(crate) fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    let value: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("internal JSON: {e}")))?;
    value_to_py(py, &value)
}

/// The Python value of a JSON value, built natively (no Python code runs).
pub(crate) fn value_to_py<'py>(
    py: Python<'py>,
    value: &serde_json::Value,
) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(x) => match (x.as_u64(), x.as_i64()) {
            (Some(u), _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i)) => i.into_pyobject(py)?.into_any(),
            _ => PyFloat::new(py, x.as_f64().unwrap_or(f64::NAN)).into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for v in items {
                list.append(value_to_py(py, v)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, value_to_py(py, v)?)?;
            }
            dict.into_any()
        }
    })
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
    m.add_function(wrap_pyfunction!(arrays::evaluate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add("DEFAULT_SEED", omniform::optimize::DEFAULT_SEED)?;
    m.add("WHEEL_RADIUS", omniform::params::WHEEL_RADIUS)?;
    m.add("MODULE_DIAMETER", omniform::params::MODULE_DIAMETER)?;
    m.add("MAX_LINEAR_SPEED", omniform::params::MAX_LINEAR_SPEED)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
