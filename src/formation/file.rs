//! The on-disk model of a formation file (schema version 1, DESIGN.md §6).
//!
//! These types mirror the JSON one to one; [`super::Formation`] is the validated form.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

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
