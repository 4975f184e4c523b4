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

/// A `FormationError` with the library's message and every cause (the OS reason of a missing
/// file, as the command line prints it).
pub fn formation(e: omniform::FormationError) -> PyErr {
    FormationError::new_err(with_causes(&e))
}

/// `e`'s message followed by each of its causes, joined by ": ".
fn with_causes(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

/// A `SimulationError` with the library's message.
pub fn simulation(e: impl std::fmt::Display) -> PyErr {
    SimulationError::new_err(e.to_string())
}

/// The kinds of error a command's failure maps to (a formation error is always a `FormationError`).
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    /// `OmniformError` itself.
    Input,
    /// `SimulationError`.
    Simulation,
    /// `SweepError`.
    Sweep,
}

/// The Python exception of a command's error: its message with every cause (as the command line
/// prints it) and options named by their keyword (`--max-cond` becomes `max_cond`).
pub fn command(e: omniform::command::CommandError, kind: Kind) -> PyErr {
    let text = keyword_names(&with_causes(&e));
    match (&e, kind) {
        (omniform::command::CommandError::Formation(_), _) => FormationError::new_err(text),
        (_, Kind::Input) => OmniformError::new_err(text),
        (_, Kind::Simulation) => SimulationError::new_err(text),
        (_, Kind::Sweep) => SweepError::new_err(text),
    }
}

/// `text` with each command-line option `--name-with-dashes` (at a word's start) written
/// `name_with_dashes`; any other `--` is kept.
fn keyword_names(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("--") {
        let word_start = !out
            .chars()
            .chain(rest[..at].chars())
            .next_back()
            .is_some_and(|c| c.is_alphanumeric());
        out.push_str(&rest[..at]);
        let after = &rest[at + 2..];
        let len = after
            .find(|c: char| !(c.is_ascii_lowercase() || c == '-'))
            .unwrap_or(after.len());
        if word_start && after.starts_with(|c: char| c.is_ascii_lowercase()) {
            out.push_str(&after[..len].replace('-', "_"));
        } else {
            out.push_str(&rest[at..at + 2 + len]);
        }
        rest = &after[len..];
    }
    out.push_str(rest);
    out
}
