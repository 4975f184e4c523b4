//! Vectorized M and f over a batch of heading vectors (the GIL is released while computing).

use numpy::ndarray::{Array1, Array3, ArrayView2};
use numpy::{IntoPyArray, PyArray1, PyArray3, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use omniform::{kinematics, Objective};

/// Positions as r_i pairs (m), checking the (n, 2) shape, the batch's (k, n) shape and R (m).
fn inputs(
    positions: &ArrayView2<'_, f64>,
    headings: &ArrayView2<'_, f64>,
    wheel_radius: f64,
) -> PyResult<Vec<[f64; 2]>> {
    if positions.ncols() != 2 || positions.nrows() == 0 {
        return Err(PyValueError::new_err(format!(
            "positions: expected shape (n, 2) with n ≥ 1, got {:?}",
            positions.shape()
        )));
    }
    if headings.ncols() != positions.nrows() {
        return Err(PyValueError::new_err(format!(
            "headings: expected {} headings per row (one per module), got shape {:?}",
            positions.nrows(),
            headings.shape()
        )));
    }
    if !(wheel_radius.is_finite() && wheel_radius > 0.0) {
        return Err(PyValueError::new_err(format!(
            "wheel_radius: must be a positive number of metres, got {wheel_radius}"
        )));
    }
    Ok(positions.rows().into_iter().map(|r| [r[0], r[1]]).collect())
}

/// M (1/m) for each of k heading vectors: positions (n, 2) m, headings (k, n) rad → (k, n, 3).
#[pyfunction]
pub fn kinematic_matrix_batch<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    headings: PyReadonlyArray2<'py, f64>,
    wheel_radius: f64,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let (p, h) = (positions.as_array(), headings.as_array());
    let r = inputs(&p, &h, wheel_radius)?;
    let (k, n) = (h.nrows(), h.ncols());
    let batch = h.to_owned();
    let out = py.detach(|| {
        let mut out = Array3::<f64>::zeros((k, n, 3));
        for (j, theta) in batch.rows().into_iter().enumerate() {
            for (i, (&t, &ri)) in theta.iter().zip(&r).enumerate() {
                let row = kinematics::row(ri, t, wheel_radius);
                for (c, v) in row.into_iter().enumerate() {
                    out[[j, i, c]] = v;
                }
            }
        }
        out
    });
    Ok(out.into_pyarray(py))
}

/// f = cond(M) + σ_max(M)² for each of k heading vectors (∞ where M is rank-deficient).
#[pyfunction]
pub fn objective_batch<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    headings: PyReadonlyArray2<'py, f64>,
    wheel_radius: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (p, h) = (positions.as_array(), headings.as_array());
    let r = inputs(&p, &h, wheel_radius)?;
    let flat: Vec<f64> = h.iter().copied().collect();
    let out = py.detach(|| {
        let objective = Objective::new(&r, wheel_radius);
        let values = flat.chunks_exact(r.len()).map(|t| objective.value(t));
        Array1::from_iter(values)
    });
    Ok(out.into_pyarray(py))
}
