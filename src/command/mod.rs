//! One request type and one run function per subcommand, shared by every front end.
//!
//! Each submodule holds a plain request struct (settings in SI units, defaults in one place:
//! `Default`), a `run` function that validates the request, does the work and returns a typed
//! report, and that report's outputs: it serializes itself (serde) to the command's JSON,
//! [stages](crate::io::OutputSet) every output file, writes its one-line human summary and says
//! whether a check failed ([`Verdict`]). The command line only maps its arguments onto a request,
//! calls `run`, commits the outputs and maps the verdict onto an exit status.
//!
//! Two rules are shared by every command: figure names follow [`crate::io::FigureName`], and a
//! worker-thread count of 0 means every core ([`worker_threads`]).

pub mod aggregate;
pub mod check;
pub mod compare;
pub mod export;
pub mod optimize;
pub mod plot;
pub mod reproduce;
pub mod simulate;
pub mod sweep;
pub mod track_module;

use std::path::Path;

use crate::formation::{Formation, FormationError};
use crate::io::OutputError;
use crate::physics::PhysicsSettings;
use crate::sim::PlantModel;

/// Largest worker-thread count a request accepts.
pub const MAX_THREADS: usize = 4096;

/// Why a command could not run: bad input (the message names the file, field or option) or an
/// output that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    /// A setting or input is invalid.
    #[error("{0}")]
    Input(String),
    /// A step failed; `context` says which (a file or option), `source` why.
    #[error("{context}")]
    Context {
        /// What was being done (names the file or option).
        context: String,
        /// The underlying error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A formation file is invalid.
    #[error(transparent)]
    Formation(#[from] FormationError),
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A library step failed; its own message says why.
    #[error(transparent)]
    Other(Box<dyn std::error::Error + Send + Sync>),
}

/// Wraps a library error as it is (its message already names what failed).
pub(crate) fn other(e: impl std::error::Error + Send + Sync + 'static) -> CommandError {
    CommandError::Other(Box::new(e))
}

/// Adds a context (file or option name) to an error.
pub(crate) trait Context<T> {
    /// Wraps the error with the context `c()`.
    fn ctx(self, c: impl FnOnce() -> String) -> Result<T, CommandError>;
}

impl<T, E: std::error::Error + Send + Sync + 'static> Context<T> for Result<T, E> {
    fn ctx(self, c: impl FnOnce() -> String) -> Result<T, CommandError> {
        self.map_err(|e| CommandError::Context {
            context: c(),
            source: Box::new(e),
        })
    }
}

/// The branch-and-bound settings of a request's `certify` (relative tolerance, box limit), checked;
/// None without `--certify`.
pub(crate) fn certify_settings(
    certify: Option<(f64, u64)>,
) -> Result<Option<crate::optimize::certify::CertifySettings>, CommandError> {
    certify
        .map(|(tol, limit)| crate::optimize::certify::CertifySettings::new(tol, limit))
        .transpose()
        .ctx(|| "--certify-tol".to_string())
}

/// A bad-input error with `message`.
pub(crate) fn bad(message: impl Into<String>) -> CommandError {
    CommandError::Input(message.into())
}

/// Whether a command's checks passed: [`Verdict::Failed`] maps to exit status 1.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verdict {
    /// Everything held.
    Passed,
    /// A check failed; the message (possibly empty: the report already said it) says which.
    Failed(String),
}

/// The worker-thread count for `requested` (0 = every core, at least 1); above
/// [`MAX_THREADS`] is an error naming `--threads`.
pub fn worker_threads(requested: usize) -> Result<usize, CommandError> {
    if requested > MAX_THREADS {
        return Err(bad(format!(
            "--threads {requested}: must be at most {MAX_THREADS} (0 = every core)"
        )));
    }
    Ok(if requested == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        requested
    })
}

/// Reads a formation file (`-` = stdin).
pub fn read_formation(path: &Path) -> Result<Formation, CommandError> {
    Ok(Formation::from_path(path)?)
}

/// Parses `--OPTION a,b,c` (or a single `a` for all three when `allow_single`) into three finite
/// numbers; `axes` names them in the error (e.g. "x,y,psi").
pub fn parse_triple(
    option: &str,
    text: &str,
    allow_single: bool,
    axes: &str,
) -> Result<[f64; 3], CommandError> {
    let nums: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            bad(format!(
                "--{option} {text}: expected numbers separated by commas"
            ))
        })?;
    let out = match nums[..] {
        [a] if allow_single => [a; 3],
        [a, b, c] => [a, b, c],
        _ => {
            return Err(bad(format!(
                "--{option} {text}: expected {}three numbers {axes}",
                if allow_single { "one number or " } else { "" }
            )))
        }
    };
    if out.iter().any(|v| !v.is_finite()) {
        return Err(bad(format!("--{option} {text}: values must be finite")));
    }
    Ok(out)
}

/// The plant model `model` ("kinematic" or "dynamic"), with `physics` (a settings JSON file)
/// overriding the dynamic model's defaults.
pub fn plant_model(model: &str, physics: Option<&Path>) -> Result<PlantModel, CommandError> {
    let physics = physics
        .map(PhysicsSettings::from_json_file)
        .transpose()
        .ctx(|| "--physics".to_string())?;
    plant_model_with(model, physics)
}

/// The plant model `model` ("kinematic" or "dynamic") with `physics` overriding the dynamic
/// model's defaults.
pub fn plant_model_with(
    model: &str,
    physics: Option<PhysicsSettings>,
) -> Result<PlantModel, CommandError> {
    PlantModel::parse(model, physics).map_err(|e| bad(format!("--model: {e}")))
}

/// Serializes a JSON map as pretty text with a final newline.
pub(crate) fn pretty(value: &impl serde::Serialize) -> String {
    serde_json::to_string_pretty(value).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}")) + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triples_parse_and_reject() {
        assert_eq!(parse_triple("kp", "2", true, "x,y,psi").unwrap(), [2.0; 3]);
        assert_eq!(
            parse_triple("offset", "1,-2,3", false, "x,y,psi").unwrap(),
            [1.0, -2.0, 3.0]
        );
        let e = parse_triple("offset", "1", false, "x,y,theta")
            .unwrap_err()
            .to_string();
        assert!(e.contains("three numbers x,y,theta"), "{e}");
        let e = parse_triple("kp", "1,x,3", true, "x,y,psi").unwrap_err();
        assert!(e.to_string().contains("--kp"));
        let e = parse_triple("kp", "1,NaN,3", true, "x,y,psi").unwrap_err();
        assert!(e.to_string().contains("finite"));
    }

    #[test]
    fn zero_threads_means_every_core_and_too_many_are_rejected() {
        let all = std::thread::available_parallelism().map_or(1, |n| n.get());
        assert_eq!(worker_threads(0).unwrap(), all);
        assert_eq!(worker_threads(3).unwrap(), 3);
        let e = worker_threads(MAX_THREADS + 1).unwrap_err().to_string();
        assert!(e.contains("--threads"), "{e}");
    }
}
