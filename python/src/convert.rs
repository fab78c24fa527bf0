//! numpy in and out: checked vectors and trajectories from anything numpy
//! reads as float64, and float64 arrays back.

use crocus::linalg::Mat;
use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyList;

/// `what` as a vector of length `n` (any array-like of numbers), finite.
pub fn vector(what: &str, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    let arr: PyArrayLike1<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{what}: expected a 1-D array of {n} numbers, got {}",
            describe(obj)
        ))
    })?;
    let view = arr.as_array();
    if view.len() != n {
        return Err(PyValueError::new_err(format!(
            "{what}: expected {n} numbers, got {}",
            view.len()
        )));
    }
    let v: Vec<f64> = view.iter().copied().collect();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}[{i}] is {}, not a finite number",
            v[i]
        )));
    }
    Ok(v)
}

/// `what` as `count` vectors of lengths `len(t)` (a list of arrays, or a 2-D array).
pub fn trajectory(
    what: &str,
    obj: &Bound<'_, PyAny>,
    count: usize,
    len: impl Fn(usize) -> usize,
) -> PyResult<Vec<Vec<f64>>> {
    let n = obj.len().map_err(|_| {
        PyValueError::new_err(format!(
            "{what}: expected a list of {count} arrays, got {}",
            describe(obj)
        ))
    })?;
    if n != count {
        return Err(PyValueError::new_err(format!(
            "{what}: expected {count} arrays, got {n}"
        )));
    }
    (0..n)
        .map(|t| vector(&format!("{what}[{t}]"), &obj.get_item(t)?, len(t)))
        .collect()
}

/// A short description of a Python value for error messages.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    let ty = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    match obj.getattr("shape") {
        Ok(shape) => format!("{ty} of shape {shape}"),
        Err(_) => ty,
    }
}

/// A new 1-D array.
pub fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A new 2-D array from crocus's column-major matrix.
pub fn array2<'py>(py: Python<'py>, m: &Mat<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = (m.nrows(), m.ncols());
    Array2::from_shape_fn((r, c), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// A list of new 1-D arrays.
pub fn list1<'py>(py: Python<'py>, vs: &[Vec<f64>]) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, vs.iter().map(|v| Array1::from(v.clone()).into_pyarray(py)))
}

/// A list of new 2-D arrays.
pub fn list2<'py>(py: Python<'py>, ms: &[Mat<f64>]) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, ms.iter().map(|m| array2(py, m)))
}
