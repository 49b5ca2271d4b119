//! The controllers' options and names, and the Riccati solvers.

use nalgebra::DMatrix;
use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::{overrides_from_dict, to_py_err};
use crate::control::ControllerOptions;

type Matrix<'py> = Bound<'py, PyArray2<f64>>;

fn matrix(a: &PyReadonlyArray2<'_, f64>) -> DMatrix<f64> {
    let v = a.as_array();
    DMatrix::from_fn(v.nrows(), v.ncols(), |i, j| v[(i, j)])
}

fn to_numpy<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<Vec<f64>> = (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect();
    PyArray2::from_vec2(py, &rows).expect("rectangular by construction")
}

/// Solves the discrete algebraic Riccati equation A'PA − P − A'PB(B'PB+R)⁻¹B'PA + Q = 0.
#[pyfunction]
pub fn dare<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, b, q, r) = (matrix(&a), matrix(&b), matrix(&q), matrix(&r));
    let p = py
        .detach(|| crate::control::dare(&a, &b, &q, &r))
        .map_err(to_py_err)?;
    Ok(to_numpy(py, &p))
}

/// The discrete LQR gain K (u = −K x) and the Riccati solution P.
#[pyfunction]
pub fn lqr<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
) -> PyResult<(Matrix<'py>, Matrix<'py>)> {
    let (a, b, q, r) = (matrix(&a), matrix(&b), matrix(&q), matrix(&r));
    let (k, p) = py
        .detach(|| crate::control::lqr(&a, &b, &q, &r))
        .map_err(to_py_err)?;
    Ok((to_numpy(py, &k), to_numpy(py, &p)))
}

/// Expert keywords (`CONTROLLER_OPTIONS`) read into the core's options.
pub(super) fn options(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<ControllerOptions> {
    ControllerOptions::from_overrides(&overrides_from_dict(kwargs)?).map_err(to_py_err)
}

/// Adds the controller names and options and the Riccati solvers to the module.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dare, m)?)?;
    m.add_function(wrap_pyfunction!(lqr, m)?)?;
    m.add("CONTROLLERS", crate::control::CONTROLLER_NAMES.to_vec())?;
    m.add(
        "CONTROLLER_OPTIONS",
        crate::control::CONTROLLER_KEYWORDS.to_vec(),
    )?;
    Ok(())
}
