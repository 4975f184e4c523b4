//! Python exceptions: `OmniformError(ValueError)` and one subclass per library error kind, each
//! carrying the library's message (the file and the field named), as the command line prints it.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

create_exception!(
    _omniform,
    OmniformError,
    PyValueError,
    "Base of omniform's errors (a ValueError): bad input, with the file and field named."
);
create_exception!(
    _omniform,
    FormationError,
    OmniformError,
    "A formation or result could not be read or is invalid (file and field named)."
);
create_exception!(
    _omniform,
    SimulationError,
    OmniformError,
    "A simulation cannot run: no headings, rank-deficient M, or a setting out of range."
);
create_exception!(
    _omniform,
    SweepError,
    OmniformError,
    "A sweep cannot start: an input is neither a file, a directory nor a family spec."
);

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("OmniformError", py.get_type::<OmniformError>())?;
    m.add("FormationError", py.get_type::<FormationError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("SweepError", py.get_type::<SweepError>())?;
    Ok(())
}

/// A `FormationError` with the library's message.
pub fn formation(e: omniform::FormationError) -> PyErr {
    FormationError::new_err(e.to_string())
}

/// A `SimulationError` with the library's message.
pub fn simulation(e: impl std::fmt::Display) -> PyErr {
    SimulationError::new_err(e.to_string())
}

/// A `SweepError` with the library's message.
pub fn sweep(e: omniform::sweep::run::SweepError) -> PyErr {
    SweepError::new_err(e.to_string())
}
