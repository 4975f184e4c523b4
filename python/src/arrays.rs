//! Vectorized M and f over a batch of heading vectors (the GIL is released while computing).

use numpy::ndarray::{Array1, Array3};
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyAny;

use omniform::{kinematics, Objective};

/// A read-only float64 matrix argument.
type Matrix<'py> = PyReadonlyArray2<'py, f64>;

/// A checked batch: module positions r_i (m), k heading vectors of n values (rad, row-major), R (m).
struct Batch {
    positions: Vec<[f64; 2]>,
    headings: Vec<f64>,
    k: usize,
    wheel_radius: f64,
}

/// Checks the (n, 2) positions, the (k, n) headings and R > 0; the error names the argument.
fn batch(positions: &Matrix<'_>, headings: &Matrix<'_>, wheel_radius: f64) -> PyResult<Batch> {
    let (p, h) = (positions.as_array(), headings.as_array());
    if p.ncols() != 2 || p.nrows() == 0 {
        return Err(PyValueError::new_err(format!(
            "positions: expected shape (n, 2) with n ≥ 1, got {:?}",
            p.shape()
        )));
    }
    if h.ncols() != p.nrows() {
        return Err(PyValueError::new_err(format!(
            "headings: expected {} headings per row (one per module), got shape {:?}",
            p.nrows(),
            h.shape()
        )));
    }
    if !(wheel_radius.is_finite() && wheel_radius > 0.0) {
        return Err(PyValueError::new_err(format!(
            "wheel_radius: must be a positive number of metres, got {wheel_radius}"
        )));
    }
    Ok(Batch {
        positions: p.rows().into_iter().map(|r| [r[0], r[1]]).collect(),
        headings: h.iter().copied().collect(),
        k: h.nrows(),
        wheel_radius,
    })
}

/// M (1/m) for each heading vector: (k, n, 3).
fn matrices(b: &Batch) -> Result<Array3<f64>, String> {
    let n = b.positions.len();
    let rows = b
        .headings
        .iter()
        .enumerate()
        .flat_map(|(j, &t)| kinematics::row(b.positions[j % n], t, b.wheel_radius));
    Array3::from_shape_vec((b.k, n, 3), rows.collect()).map_err(|e| e.to_string())
}

/// f = cond(M) + σ_max(M)² for each heading vector (∞ where M is rank-deficient): (k,).
fn objectives(b: &Batch) -> Array1<f64> {
    let objective = Objective::new(&b.positions, b.wheel_radius);
    let thetas: Vec<&[f64]> = b.headings.chunks_exact(b.positions.len()).collect();
    // One batch: four heading vectors at a time where the CPU has AVX2, each value with the
    // bits of `Objective::value`.
    let mut values = Array1::zeros(thetas.len());
    objective.values(
        &thetas,
        values.as_slice_mut().expect("a new array is contiguous"),
    );
    values
}

/// For positions (n, 2) m and a batch of headings (k, n) rad with wheel radius R (m): the
/// matrices M ((k, n, 3), 1/m) when `what` is "matrix", or f ((k,)) when it is "objective".
#[pyfunction]
pub fn evaluate_batch<'py>(
    py: Python<'py>,
    positions: Matrix<'py>,
    headings: Matrix<'py>,
    wheel_radius: f64,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let b = batch(&positions, &headings, wheel_radius)?;
    match what {
        "matrix" => {
            let m = py.detach(|| matrices(&b)).map_err(PyValueError::new_err)?;
            Ok(m.into_pyarray(py).into_any())
        }
        "objective" => Ok(py.detach(|| objectives(&b)).into_pyarray(py).into_any()),
        other => Err(PyValueError::new_err(format!(
            "what: expected \"matrix\" or \"objective\", got \"{other}\""
        ))),
    }
}
