//! Formations: the file model (schema v1), validation, docking topology and generated families.
//!
//! A [`Formation`] is a validated set of n ≥ 3 modules with centers in metres, an optional wheel
//! heading each (radians), the wheel radius R and the docked center distance d. Positions are
//! kept in file coordinates; [`Formation::positions`] gives r_i in the structure frame (origin at
//! the centroid of the module centers unless the file sets `origin`).

pub mod families;
pub mod file;
mod grid;
pub mod ranges;
mod validate;

use std::path::Path;

use serde_json::{Map, Value};

pub use file::{parse_file, Attach, FormationFile, ModuleEntry, SCHEMA_VERSION};
pub use validate::{face_position, infer_docks, infer_docks_brute_force};

/// A module's top linear speed v_max, m/s (paper Table I); ω_max = v_max / R.
pub use crate::params::MAX_LINEAR_SPEED;
/// Default docked center-to-center distance d, metres (paper Table I).
pub use crate::params::MODULE_DIAMETER as DEFAULT_MODULE_DIAMETER;
/// Default omni-wheel radius R, metres (paper Table I).
pub use crate::params::WHEEL_RADIUS as DEFAULT_WHEEL_RADIUS;
/// Relative tolerance on a dock's center distance: |dist − d| ≤ DOCK_TOLERANCE · d.
pub const DOCK_TOLERANCE: f64 = 0.01;
/// Number of faces of a module's contour (a regular 24-gon, one face every 15°).
pub const FACES: i64 = 24;

/// Why a formation could not be read; every variant names the file and, where it applies, the field.
#[derive(Debug, thiserror::Error)]
pub enum FormationError {
    /// The file could not be read.
    #[error("{file}: cannot read")]
    Io {
        /// File name as given (`-` for stdin).
        file: String,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid JSON.
    #[error("{file}: malformed JSON at line {line}, column {column}: {message}")]
    Syntax {
        /// File name as given.
        file: String,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// What the parser said.
        message: String,
    },
    /// A field is missing, of the wrong type, unknown, or has an invalid value.
    #[error("{file}: field `{field}`: {message}")]
    Field {
        /// File name as given.
        file: String,
        /// JSON path of the field, e.g. `modules[2].x`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
}

/// One module of a validated formation.
#[derive(Debug, Clone, PartialEq)]
pub struct Module {
    /// Unique id.
    pub id: String,
    /// Center x in metres, file frame.
    pub x: f64,
    /// Center y in metres, file frame.
    pub y: f64,
    /// Wheel heading in radians (structure frame), if known.
    pub heading: Option<f64>,
}

/// A validated formation of n ≥ 3 docked modules.
#[derive(Debug, Clone, PartialEq)]
pub struct Formation {
    /// Human name.
    pub name: String,
    /// Omni-wheel radius R, metres.
    pub wheel_radius: f64,
    /// Docked center-to-center distance d, metres.
    pub module_diameter: f64,
    /// Structure origin in file coordinates, metres, when the file gives one.
    pub origin: Option<[f64; 2]>,
    /// The modules, in file order.
    pub modules: Vec<Module>,
    /// Docks as index pairs (i < j), declared or inferred.
    pub docks: Vec<(usize, usize)>,
    /// Whether the docks were declared in the file (otherwise inferred from contact distance).
    pub docks_declared: bool,
    /// The `optimization` report carried by a result file, verbatim.
    pub optimization: Option<Map<String, Value>>,
    /// The `energy_check` object carried by a result file, verbatim.
    pub energy_check: Option<Map<String, Value>>,
}

/// A [`FormationError::Field`] for `field` of `file`.
pub(crate) fn field_err(
    file: &str,
    field: impl Into<String>,
    message: impl Into<String>,
) -> FormationError {
    FormationError::Field {
        file: file.to_string(),
        field: field.into(),
        message: message.into(),
    }
}

/// Centroid of the module centers, metres. Each coordinate is summed in ascending order, so the
/// centroid is the same to the last bit whatever order the file lists the modules in.
pub(crate) fn centroid(modules: &[Module]) -> [f64; 2] {
    let n = modules.len() as f64;
    let sorted_sum = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.iter().sum::<f64>()
    };
    let sx = sorted_sum(modules.iter().map(|m| m.x).collect());
    let sy = sorted_sum(modules.iter().map(|m| m.y).collect());
    [sx / n, sy / n]
}

impl Formation {
    /// Reads and validates a formation file; `-` reads standard input.
    pub fn from_path(path: &Path) -> Result<Formation, FormationError> {
        let file = path.display().to_string();
        let text = if file == "-" {
            let mut s = String::new();
            std::io::Read::read_to_string(&mut std::io::stdin(), &mut s).map_err(|source| {
                FormationError::Io {
                    file: file.clone(),
                    source,
                }
            })?;
            s
        } else {
            std::fs::read_to_string(path).map_err(|source| FormationError::Io {
                file: file.clone(),
                source,
            })?
        };
        let stem = if file == "-" {
            "stdin".to_string()
        } else {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "formation".into())
        };
        Self::from_json_str(&text, &file, &stem)
    }

    /// Parses and validates formation JSON; `file` names the source in errors, `stem` is the default name.
    pub fn from_json_str(text: &str, file: &str, stem: &str) -> Result<Formation, FormationError> {
        let raw = parse_file(text, file)?;
        Self::from_file_model(raw, file, stem)
    }

    /// Builds a formation from module centers (metres) with default R and d; docks are inferred.
    pub fn from_centers(name: &str, centers: &[[f64; 2]]) -> Result<Formation, FormationError> {
        Self::from_centers_with(name, centers, DEFAULT_WHEEL_RADIUS, DEFAULT_MODULE_DIAMETER)
    }

    /// Builds a formation from module centers (metres) with the given R and d (metres).
    pub fn from_centers_with(
        name: &str,
        centers: &[[f64; 2]],
        wheel_radius: f64,
        module_diameter: f64,
    ) -> Result<Formation, FormationError> {
        let raw = FormationFile {
            schema_version: None,
            name: Some(name.to_string()),
            wheel_radius: Some(wheel_radius),
            module_diameter: Some(module_diameter),
            origin: None,
            modules: centers
                .iter()
                .map(|c| ModuleEntry {
                    id: None,
                    x: Some(c[0]),
                    y: Some(c[1]),
                    attach: None,
                    heading: None,
                })
                .collect(),
            docks: None,
            optimization: None,
            energy_check: None,
        };
        Self::from_file_model(raw, name, name)
    }

    /// Number of modules n.
    pub fn len(&self) -> usize {
        self.modules.len()
    }

    /// Always false: a validated formation has at least 3 modules.
    pub fn is_empty(&self) -> bool {
        self.modules.is_empty()
    }

    /// Structure origin in file coordinates (metres): the given `origin` or the centroid.
    pub fn origin_point(&self) -> [f64; 2] {
        self.origin.unwrap_or_else(|| centroid(&self.modules))
    }

    /// Module centers r_i in the structure frame, metres.
    pub fn positions(&self) -> Vec<[f64; 2]> {
        let o = self.origin_point();
        self.modules
            .iter()
            .map(|m| [m.x - o[0], m.y - o[1]])
            .collect()
    }

    /// All wheel headings (radians) when every module has one.
    pub fn headings(&self) -> Option<Vec<f64>> {
        self.modules.iter().map(|m| m.heading).collect()
    }

    /// A copy with the given headings (radians) and no report objects.
    pub fn with_headings(&self, headings: &[f64]) -> Formation {
        assert_eq!(headings.len(), self.modules.len(), "one heading per module");
        let mut f = self.clone();
        for (m, &h) in f.modules.iter_mut().zip(headings) {
            m.heading = Some(h);
        }
        f.optimization = None;
        f.energy_check = None;
        f
    }

    /// The file model of this formation: explicit coordinates and docks, headings where known.
    pub fn to_file_model(&self) -> FormationFile {
        FormationFile {
            schema_version: Some(SCHEMA_VERSION),
            name: Some(self.name.clone()),
            wheel_radius: Some(self.wheel_radius),
            module_diameter: Some(self.module_diameter),
            origin: self.origin,
            modules: self
                .modules
                .iter()
                .map(|m| ModuleEntry {
                    id: Some(m.id.clone()),
                    x: Some(m.x),
                    y: Some(m.y),
                    attach: None,
                    heading: m.heading,
                })
                .collect(),
            docks: Some(
                self.docks
                    .iter()
                    .map(|&(i, j)| [self.modules[i].id.clone(), self.modules[j].id.clone()])
                    .collect(),
            ),
            optimization: self.optimization.clone(),
            energy_check: self.energy_check.clone(),
        }
    }

    /// Pretty JSON of this formation (a result file when `optimization` is set), newline-terminated.
    pub fn to_json_string(&self) -> String {
        let mut s =
            serde_json::to_string_pretty(&self.to_file_model()).expect("formation serializes");
        s.push('\n');
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Formation, FormationError> {
        Formation::from_json_str(text, "t.json", "t")
    }

    const TRI: &str =
        r#"{"modules":[{"x":0,"y":0},{"x":0.1,"y":0},{"x":0.05,"y":0.08660254037844387}]}"#;

    #[test]
    fn triangle_reads_with_defaults_and_inferred_docks() {
        let f = parse(TRI).unwrap();
        assert_eq!(f.len(), 3);
        assert_eq!(f.name, "t");
        assert_eq!(f.wheel_radius, DEFAULT_WHEEL_RADIUS);
        assert_eq!(f.docks, vec![(0, 1), (0, 2), (1, 2)]);
        let c: [f64; 2] = f
            .positions()
            .iter()
            .fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
        assert!(c[0].abs() < 1e-15 && c[1].abs() < 1e-15, "centroid origin");
    }

    #[test]
    fn attach_places_on_faces() {
        let f = parse(
            r#"{"modules":[{"id":"a","x":0,"y":0},{"id":"b","attach":{"to":"a","face":0}},
                {"id":"c","attach":{"to":"a","face":4}}]}"#,
        )
        .unwrap();
        assert!((f.modules[1].x - 0.1).abs() < 1e-15);
        let (x, y) = (f.modules[2].x, f.modules[2].y);
        assert!(
            (x - 0.05).abs() < 1e-15
                && (y - 0.1 * (std::f64::consts::PI / 3.0).sin()).abs() < 1e-15
        );
    }

    #[test]
    fn a_file_in_millimetres_gets_a_units_hint() {
        let mm = r#"{"modules":[{"x":0,"y":0},{"x":100,"y":0},{"x":50,"y":86.60254037844387}]}"#;
        let e = parse(mm).unwrap_err().to_string();
        assert!(
            e.contains("not connected") && e.contains("millimetres"),
            "{e}"
        );
        // A merely disconnected file in metres gets no such hint.
        let apart = r#"{"modules":[{"x":0,"y":0},{"x":0.1,"y":0},{"x":0.5,"y":0}]}"#;
        let e = parse(apart).unwrap_err().to_string();
        assert!(
            e.contains("not connected") && !e.contains("millimetres"),
            "{e}"
        );
    }

    fn field_of(e: FormationError) -> String {
        match e {
            FormationError::Field { field, .. } => field,
            other => panic!("expected a field error, got {other}"),
        }
    }

    #[test]
    fn errors_name_the_field() {
        let cases = [
            (r#"{"modules":[{"x":0,"y":0},{"x":0.1,"y":0}]}"#, "modules"),
            (
                r#"{"modules":[{"x":0,"y":0},{"x":0.1,"y":0},{"x":0.2}]}"#,
                "modules[2].y",
            ),
            (
                r#"{"modules":[{"x":0,"y":0},{"x":0.1,"y":0},{"x":0.2,"y":0,"colour":1}]}"#,
                "modules[2]",
            ),
            (r#"{"wheel_radius":-1,"modules":[]}"#, "wheel_radius"),
            (
                r#"{"modules":[{"x":0,"y":0},{"x":0.05,"y":0},{"x":0.2,"y":0}]}"#,
                "modules[1]",
            ),
            (
                r#"{"modules":[{"x":0,"y":0},{"x":0.1,"y":0},{"x":0.3,"y":0}]}"#,
                "docks",
            ),
            (
                r#"{"modules":[{"id":"a","x":0,"y":0},{"id":"a","x":0.1,"y":0},{"x":0.2,"y":0}]}"#,
                "modules[1].id",
            ),
        ];
        for (text, want) in cases {
            let got = field_of(parse(text).unwrap_err());
            assert!(
                got.starts_with(want),
                "{text}: got field {got}, want {want}"
            );
        }
    }

    #[test]
    fn malformed_json_is_a_syntax_error() {
        assert!(matches!(
            parse("{\"modules\": [").unwrap_err(),
            FormationError::Syntax { .. }
        ));
    }

    #[test]
    fn round_trip_keeps_everything() {
        let f = parse(TRI).unwrap().with_headings(&[0.1, 0.2, 0.3]);
        let g = parse(&f.to_json_string()).unwrap();
        assert_eq!(
            f,
            Formation {
                docks_declared: false,
                ..g.clone()
            }
        );
        assert_eq!(g.headings().unwrap(), vec![0.1, 0.2, 0.3]);
    }
}
