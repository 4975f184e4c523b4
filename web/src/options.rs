//! The options objects the page sends: one field per command-line option (snake_case, SI units),
//! every field optional with the command line's default, unknown fields rejected.

use serde::Deserialize;

use omniform::command::compare::CompareRequest;
use omniform::command::export::ExportRequest;
use omniform::command::optimize::{self as optimize_cmd, OptimizeRequest, DEFAULT_ROS_NODE};
use omniform::command::simulate::SimOptions;
use omniform::optimize::certify::{DEFAULT_NODE_LIMIT, DEFAULT_TOLERANCE};
use omniform::optimize::DEFAULT_SEED;
use omniform::physics::PhysicsSettings;

/// Parses an options object (empty text = `{}`); errors name `options` and the field.
pub fn parse<T: for<'de> Deserialize<'de>>(text: &str, what: &str) -> Result<T, String> {
    let text = if text.trim().is_empty() { "{}" } else { text };
    let mut de = serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." {
            String::new()
        } else {
            format!(" field `{path}`:")
        };
        format!("{what}:{field} {}", e.into_inner())
    })
}

/// `optimize`'s options (`--seed`, `--starts`, `--solver`, `--energy-check`, `--sigma-weight`,
/// `--certify`, `--ros-node`).
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptimizeOptions {
    /// Seed of every random choice.
    pub seed: u64,
    /// Number of random starts.
    pub starts: usize,
    /// `polish`, `both`, `nelder-mead` or `pso`.
    pub solver: String,
    /// `none`, `quick`, `full` or `dynamic`.
    pub energy_check: String,
    /// σ-weight W, m² (1: the paper's f).
    pub sigma_weight: f64,
    /// The branch-and-bound certificate (`--certify`), when present.
    pub certify: Option<CertifyOptions>,
    /// Node name of the ROS 2 parameter file.
    pub ros_node: String,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        let d = OptimizeRequest::default();
        Self {
            seed: DEFAULT_SEED,
            starts: d.starts,
            solver: d.solver.name().into(),
            energy_check: "quick".into(),
            sigma_weight: d.sigma_weight,
            certify: None,
            ros_node: DEFAULT_ROS_NODE.into(),
        }
    }
}

/// `--certify-tol` and `--certify-limit`.
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CertifyOptions {
    /// Relative tolerance of the proof.
    pub tolerance: f64,
    /// Most branch-and-bound boxes to split.
    pub node_limit: u64,
}

impl Default for CertifyOptions {
    fn default() -> Self {
        Self {
            tolerance: DEFAULT_TOLERANCE,
            node_limit: DEFAULT_NODE_LIMIT,
        }
    }
}

impl OptimizeOptions {
    /// The library's request for `source` (one thread: the browser's wasm has none to spare).
    pub fn request(&self, source: &str) -> Result<OptimizeRequest, String> {
        let err = |e: omniform::command::CommandError| e.to_string();
        Ok(OptimizeRequest {
            seed: self.seed,
            starts: self.starts,
            solver: optimize_cmd::solver_choice(&self.solver).map_err(err)?,
            threads: 1,
            energy_check: optimize_cmd::energy_check_level(&self.energy_check).map_err(err)?,
            ros_node: self.ros_node.clone(),
            sigma_weight: self.sigma_weight,
            certify: self.certify.as_ref().map(|c| (c.tolerance, c.node_limit)),
            ..OptimizeRequest::new(source)
        })
    }
}

/// `simulate`'s and `compare`'s options: the library's [`SimOptions`] fields (`trajectory`,
/// `duration`, `dt`, `delay`, `noise`, `noise_psi`, `seed`, `saturation`, `max_wheel_speed`,
/// `offset`, `kp`, `ki`, `payload`, `model`), with `physics` as the settings object itself (the
/// `--physics` file's content, e.g. `{"wheel_friction": 0.5}`) and `no_alternatives` for `compare`.
#[derive(Debug, Clone, Default)]
pub struct SimulationOptions {
    /// The simulation settings.
    pub sim: SimOptions,
    /// The dynamic model's physics settings, when given.
    pub physics: Option<PhysicsSettings>,
    /// `compare` only: leave out the hand-designed alternatives.
    pub no_alternatives: bool,
}

impl SimulationOptions {
    /// Parses the options object (empty text = `{}`); errors name `options` and the field.
    pub fn parse(text: &str) -> Result<SimulationOptions, String> {
        let mut value: serde_json::Value = parse(text, "options")?;
        let Some(map) = value.as_object_mut() else {
            return Err("options: expected a JSON object".into());
        };
        let physics = physics_settings(map.remove("physics"))?;
        let no_alternatives = match map.remove("no_alternatives") {
            None => false,
            Some(serde_json::Value::Bool(b)) => b,
            Some(other) => {
                return Err(format!(
                    "options: field `no_alternatives`: expected true or false, found {other}"
                ))
            }
        };
        let sim: SimOptions = parse(&value.to_string(), "options")?;
        Ok(SimulationOptions {
            sim,
            physics,
            no_alternatives,
        })
    }

    /// `compare`'s request for `source`.
    pub fn compare_request(&self, source: &str) -> CompareRequest {
        CompareRequest {
            formation: source.into(),
            sim: self.sim.clone(),
            no_alternatives: self.no_alternatives,
            json: true,
            ..CompareRequest::default()
        }
    }
}

/// The `physics` field of an options object (the `--physics` file's content), checked.
fn physics_settings(value: Option<serde_json::Value>) -> Result<Option<PhysicsSettings>, String> {
    value
        .map(|v| PhysicsSettings::from_json_str(&v.to_string(), "options.physics"))
        .transpose()
        .map_err(|e| e.to_string())
}

/// `export`'s options (`--format`, `--actuator`, and `physics` as the `--physics` file's content).
#[derive(Debug, Clone, Default)]
pub struct ExportOptions {
    /// `mjcf` or `urdf` (required).
    pub format: String,
    /// `velocity` or `motor` (None: `velocity`).
    pub actuator: Option<String>,
    /// The physics settings (None: the defaults).
    pub physics: Option<PhysicsSettings>,
}

/// The JSON shape of [`ExportOptions`] before the physics settings are checked.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExportOptions {
    format: String,
    #[serde(default)]
    actuator: Option<String>,
    #[serde(default)]
    physics: Option<serde_json::Value>,
}

impl ExportOptions {
    /// Parses the options object; errors name `options` and the field.
    pub fn parse(text: &str) -> Result<ExportOptions, String> {
        let raw: RawExportOptions = parse(text, "options")?;
        Ok(ExportOptions {
            format: raw.format,
            actuator: raw.actuator,
            physics: physics_settings(raw.physics)?,
        })
    }

    /// The library's request for `source`.
    pub fn request(&self, source: &str) -> ExportRequest {
        ExportRequest {
            file: source.into(),
            format: Some(self.format.clone()),
            actuator: self.actuator.clone(),
            settings: self.physics.clone(),
            ..ExportRequest::default()
        }
    }
}
