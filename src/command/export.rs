//! `export`: a structure with its headings as MJCF (MuJoCo) or URDF (ROS 2, Gazebo, Isaac Sim,
//! PyBullet), with the dynamic model's physics settings.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{bad, read_formation, CommandError, Context, Verdict};
use crate::export::{self, Actuator, Format, StructureModel};
use crate::formation::Formation;
use crate::io::OutputSet;
use crate::physics::PhysicsSettings;

/// What to export and how.
#[derive(Debug, Clone, Default)]
pub struct ExportRequest {
    /// A result file of `optimize`, or any formation whose modules all have `heading` (`-`: stdin).
    pub file: PathBuf,
    /// `mjcf` or `urdf`; None: from the extension of `out` (`.xml`/`.mjcf`, `.urdf`).
    pub format: Option<String>,
    /// File to write (None or `-`: stdout).
    pub out: Option<PathBuf>,
    /// Physics settings JSON (the fields of `--model dynamic`'s `--physics`).
    pub physics: Option<PathBuf>,
    /// Physics settings given directly (used when `physics` is None; None: the defaults).
    pub settings: Option<PhysicsSettings>,
    /// `velocity` (default) or `motor`.
    pub actuator: Option<String>,
}

/// The exported file and what it holds.
#[derive(Debug, Clone, Serialize)]
pub struct ExportReport {
    /// Formation name.
    pub name: String,
    /// `mjcf` or `urdf`.
    pub format: &'static str,
    /// `velocity` or `motor`.
    pub actuator: &'static str,
    /// Number of modules (wheel joints and actuators).
    pub modules: usize,
    /// Total mass, kg.
    pub total_mass: f64,
    /// The file's text.
    #[serde(skip)]
    pub text: String,
    #[serde(skip)]
    out: Option<PathBuf>,
}

/// The format of `req`: `--format`, else the extension of `--out`.
fn format_of(req: &ExportRequest) -> Result<Format, CommandError> {
    if let Some(f) = &req.format {
        return Format::parse(f).map_err(|e| bad(format!("--format: {e}")));
    }
    req.out
        .as_deref()
        .and_then(Format::from_extension)
        .ok_or_else(|| {
            bad("--format: required (mjcf or urdf) unless --out ends in .xml, .mjcf or .urdf")
        })
}

/// Reads the file and settings and renders the export.
pub fn run(req: &ExportRequest) -> Result<ExportReport, CommandError> {
    format_of(req)?;
    let formation = read_formation(&req.file)?;
    run_formation(&formation, &display_name(&req.file), req)
}

/// Renders the export of `formation` (read from `file`, which errors name); `req.file` is unused.
pub fn run_formation(
    formation: &Formation,
    file: &str,
    req: &ExportRequest,
) -> Result<ExportReport, CommandError> {
    let format = format_of(req)?;
    let actuator = match &req.actuator {
        Some(a) => Actuator::parse(a).map_err(|e| bad(format!("--actuator: {e}")))?,
        None => Actuator::default(),
    };
    let settings = match &req.physics {
        Some(p) => PhysicsSettings::from_json_file(p).ctx(|| "--physics".to_string())?,
        None => req.settings.clone().unwrap_or_default(),
    };
    settings.validate().ctx(|| "physics settings".to_string())?;
    let model = StructureModel::new(formation, &settings, actuator, format)
        .map_err(|e| bad(format!("{file}: {e}")))?;
    Ok(ExportReport {
        name: model.name.clone(),
        format: format.name(),
        actuator: actuator.name(),
        modules: model.modules.len(),
        total_mass: model.total_mass(),
        text: export::render(&model),
        out: req.out.clone(),
    })
}

/// How errors name an input path (`-` is stdin).
fn display_name(path: &Path) -> String {
    if crate::io::is_stdout(path) {
        "stdin".to_string()
    } else {
        path.display().to_string()
    }
}

impl ExportReport {
    /// Stages the file (or stdout).
    pub fn stage(&self) -> Result<OutputSet, CommandError> {
        let mut set = OutputSet::new();
        set.text(self.out.as_deref(), &self.text)?;
        Ok(set)
    }

    /// One line for stderr.
    pub fn summary(&self) -> String {
        let to = match self.out.as_deref() {
            Some(p) if !crate::io::is_stdout(p) => p.display().to_string(),
            _ => "stdout".to_string(),
        };
        format!(
            "exported {} ({} modules, {:.3} kg, {} actuators) as {} to {to}\n",
            self.name,
            self.modules,
            self.total_mass,
            self.actuator,
            self.format.to_uppercase()
        )
    }

    /// Exporting has no check that can fail.
    pub fn verdict(&self) -> Verdict {
        Verdict::Passed
    }
}
