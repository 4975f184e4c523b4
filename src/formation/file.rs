//! The on-disk model of a formation file (schema version 1, docs/design.md#the-formation-file)
//! and its JSON parsing.
//!
//! These types mirror the JSON one to one; [`super::Formation`] is the validated form.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use super::{field_err, FormationError};

/// Schema version this crate reads and writes.
pub const SCHEMA_VERSION: u64 = 1;

/// A formation file as written on disk, before validation.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FormationFile {
    /// Schema version; only 1 is understood (optional on input).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schema_version: Option<u64>,
    /// Human name of the formation; defaults to the file stem.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Omni-wheel radius R in metres (default 0.028).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_radius: Option<f64>,
    /// Docked center-to-center distance d in metres (default 0.100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub module_diameter: Option<f64>,
    /// Structure origin in file coordinates, metres; default: centroid of module centers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 2]>,
    /// The modules (n ≥ 3).
    pub modules: Vec<ModuleEntry>,
    /// Declared docks as pairs of module ids; inferred from contact distance when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub docks: Option<Vec<[String; 2]>>,
    /// Report written by `optimize` (kept verbatim when read back).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimization: Option<Map<String, Value>>,
    /// Kinematic energy check written by `optimize` (kept verbatim when read back).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_check: Option<Map<String, Value>>,
}

/// One module entry: either coordinates (`x`, `y`) or a placement on a face of another module.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModuleEntry {
    /// Module id; defaults to its index ("0", "1", ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    /// Center x in metres (file frame).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<f64>,
    /// Center y in metres (file frame).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    /// Place this module docked on a face of an earlier module instead of giving `x`, `y`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attach: Option<Attach>,
    /// Wheel heading θ_i in radians, structure frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading: Option<f64>,
}

/// Placement of a module on face `face` (0..24, every 15° counter-clockwise from +x) of module `to`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Attach {
    /// Id of an earlier module in the list.
    pub to: String,
    /// Face index k: the new center is at `to` + d·(cos 15k°, sin 15k°).
    pub face: i64,
}

/// Parses formation JSON into the file model, naming the field of any type error.
///
/// Two phases: the text is parsed as JSON (syntax errors carry line and column), then the
/// shape is checked (objects where the schema has objects: serde would otherwise accept a
/// positional array for a struct) and the value is deserialized with the path of any error.
pub fn parse_file(text: &str, file: &str) -> Result<FormationFile, FormationError> {
    let value: Value = serde_json::from_str(text).map_err(|e| json_error(file, ".", e))?;
    require_objects(&value, file)?;
    serde_path_to_error::deserialize(&value).map_err(|e| {
        let path = e.path().to_string();
        json_error(file, &path, e.into_inner())
    })
}

/// The schema's objects must be JSON objects: the top level, each module and each `attach`.
fn require_objects(value: &Value, file: &str) -> Result<(), FormationError> {
    let kind = |v: &Value| match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    };
    let Value::Object(top) = value else {
        return Err(field_err(
            file,
            "(top level)",
            format!("a formation must be a JSON object, found {}", kind(value)),
        ));
    };
    if let Some(Value::Array(modules)) = top.get("modules") {
        for (i, m) in modules.iter().enumerate() {
            match m {
                Value::Object(fields) => {
                    if let Some(a) = fields.get("attach") {
                        if !a.is_object() {
                            return Err(field_err(
                                file,
                                format!("modules[{i}].attach"),
                                format!(
                                    "must be an object {{\"to\": id, \"face\": k}}, found {}",
                                    kind(a)
                                ),
                            ));
                        }
                    }
                }
                other => {
                    return Err(field_err(
                        file,
                        format!("modules[{i}]"),
                        format!(
                            "a module must be an object with `x`, `y` (or `attach`), found {}",
                            kind(other)
                        ),
                    ))
                }
            }
        }
    }
    Ok(())
}

fn json_error(file: &str, path: &str, e: serde_json::Error) -> FormationError {
    use serde_json::error::Category;
    match e.classify() {
        Category::Syntax | Category::Eof | Category::Io => FormationError::Syntax {
            file: file.to_string(),
            line: e.line(),
            column: e.column(),
            message: strip_position(&e.to_string()),
        },
        Category::Data => {
            let field = if path == "." || path.is_empty() {
                "(top level)".to_string()
            } else {
                path.to_string()
            };
            field_err(file, field, strip_position(&e.to_string()))
        }
    }
}

fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(k) => msg[..k].to_string(),
        None => msg.to_string(),
    }
}
