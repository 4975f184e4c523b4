//! `omniform.simulate`: the structure controller on a trajectory; the CLI's report and CSV columns.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

use crate::errors::{self, Kind};
use crate::formation::formation_arg;
use omniform::command::simulate::{self as command, RunOutputs, SimOptions, SimulateRequest};
use omniform::physics::PhysicsSettings;

/// Gains given as one number for all three DoF or as three numbers (x, y, ψ).
fn gains(name: &str, value: Option<&Bound<'_, PyAny>>) -> PyResult<Option<[f64; 3]>> {
    let Some(v) = value else { return Ok(None) };
    if let Ok(g) = v.extract::<f64>() {
        return Ok(Some([g; 3]));
    }
    v.extract::<[f64; 3]>().map(Some).map_err(|_| {
        errors::SimulationError::new_err(format!(
            "{name}: expected one number or three numbers x,y,psi"
        ))
    })
}

/// Physics settings given as a dict (parsed here) or a JSON file's path (read by the command).
pub(crate) fn physics_arg(
    physics: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Option<PhysicsSettings>, Option<PathBuf>)> {
    match physics {
        None => Ok((None, None)),
        Some(p) if p.is_instance_of::<PyDict>() => {
            let text = crate::py_to_json(p)?;
            let settings =
                PhysicsSettings::from_json_str(&text, "physics").map_err(errors::simulation)?;
            Ok((Some(settings), None))
        }
        Some(p) => Ok((None, Some(p.extract()?))),
    }
}

/// Simulates a formation with headings (a `Result`, a `Formation` or a result file's path) under
/// the structure controller; returns {"report": the CLI's JSON report, "series": the CSV columns}.
#[pyfunction]
#[pyo3(signature = (formation, trajectory = "figure8", *, duration = None, dt = None, delay = None,
    noise = None, noise_psi = None, seed = None, saturation = None, max_wheel_speed = None,
    offset = None, kp = None, ki = None, payload = None, model = "kinematic", physics = None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    formation: &Bound<'py, PyAny>,
    trajectory: &str,
    duration: Option<f64>,
    dt: Option<f64>,
    delay: Option<f64>,
    noise: Option<f64>,
    noise_psi: Option<f64>,
    seed: Option<u64>,
    saturation: Option<bool>,
    max_wheel_speed: Option<f64>,
    offset: Option<[f64; 3]>,
    kp: Option<&Bound<'py, PyAny>>,
    ki: Option<&Bound<'py, PyAny>>,
    payload: Option<f64>,
    model: &str,
    physics: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let f = formation_arg(formation)?;
    let (settings, physics_file) = physics_arg(physics)?;
    let d = SimOptions::default();
    let req = SimulateRequest {
        file: PathBuf::from(&f.source),
        sim: SimOptions {
            trajectory: trajectory.to_string(),
            duration,
            dt: dt.unwrap_or(d.dt),
            delay: delay.unwrap_or(d.delay),
            noise: noise.unwrap_or(d.noise),
            noise_psi: noise_psi.unwrap_or(d.noise_psi),
            seed: seed.unwrap_or(d.seed),
            saturation: saturation.unwrap_or(d.saturation),
            max_wheel_speed,
            offset: offset.unwrap_or(d.offset),
            kp: gains("kp", kp)?.unwrap_or(d.kp),
            ki: gains("ki", ki)?.unwrap_or(d.ki),
            payload: payload.unwrap_or(d.payload),
            model: model.to_string(),
            physics: physics_file,
        },
        outputs: RunOutputs::default(),
    };
    let run = py
        .detach(|| command::run_on(&req, f.inner, settings.as_ref()))
        .map_err(|e| errors::command(e, Kind::Simulation))?;
    let series = PyDict::new(py);
    for (name, values) in run.columns() {
        series.set_item(name, PyArray1::from_vec(py, values))?;
    }
    let out = PyDict::new(py);
    let report = serde_json::Value::Object(run.to_map());
    out.set_item("report", crate::value_to_py(py, &report)?)?;
    out.set_item("series", series)?;
    Ok(out)
}
