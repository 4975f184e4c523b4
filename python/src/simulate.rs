//! `omniform.simulate`: the structure controller on a trajectory; the CLI's report and CSV columns.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

use crate::errors;
use crate::formation::formation_arg;
use omniform::api::{self, SimOptions};
use omniform::physics::PhysicsSettings;
use omniform::sim::PlantModel;
use omniform::trajectory::Trajectory;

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

/// The plant model named `model`, with physics settings from a dict or a JSON file.
fn plant_model(model: &str, physics: Option<&Bound<'_, PyAny>>) -> PyResult<PlantModel> {
    let settings = match physics {
        None => None,
        Some(p) if p.is_instance_of::<PyDict>() => {
            let text = crate::py_to_json(p)?;
            Some(PhysicsSettings::from_json_str(&text, "physics").map_err(errors::simulation)?)
        }
        Some(p) => {
            let path: PathBuf = p.extract()?;
            Some(PhysicsSettings::from_json_file(&path).map_err(errors::simulation)?)
        }
    };
    PlantModel::parse(model, settings).map_err(|e| errors::simulation(format!("model: {e}")))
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
    let path = Trajectory::parse(trajectory)
        .map_err(|e| errors::simulation(format!("trajectory: {e}")))?;
    let options = SimOptions {
        duration,
        dt,
        delay,
        noise,
        noise_psi,
        seed,
        saturation,
        max_wheel_speed,
        offset,
        kp: gains("kp", kp)?,
        ki: gains("ki", ki)?,
        payload,
        model: Some(plant_model(model, physics)?),
    };
    let settings = options
        .settings(&path, f.inner.wheel_radius)
        .map_err(errors::simulation)?;
    let run = py
        .detach(|| api::simulate_formation(&f.inner, &path, &settings))
        .map_err(|e| errors::simulation(format!("{}: {e}", f.source)))?;
    let series = PyDict::new(py);
    for (name, values) in api::trace_columns(&run.trace) {
        series.set_item(name, PyArray1::from_vec(py, values))?;
    }
    let out = PyDict::new(py);
    let report = serde_json::Value::Object(run.report);
    out.set_item("report", crate::value_to_py(py, &report)?)?;
    out.set_item("series", series)?;
    Ok(out)
}
