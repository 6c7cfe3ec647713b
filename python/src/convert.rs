//! numpy <-> faer: every matrix argument is copied into a `faer::Mat` (checked finite, named
//! in the error) before the GIL is released, and every result is copied back into a new numpy
//! array. The Python layer (`plumb/_args.py`) has already made each argument a 2-D float64
//! array; these checks repeat the ones that matter for anyone calling `plumb._plumb` directly.

use faer::{c64, Mat};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use plumb_lti::StateSpace;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::errors::{lti_err, raise};

/// A 2-D float64 array as a faer matrix; a NaN or infinity is a `NonFiniteError` naming
/// `name` and the entry.
pub fn mat(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Mat<f64>> {
    let v = a.as_array();
    let (r, c) = v.dim();
    for ((i, j), x) in v.indexed_iter() {
        if !x.is_finite() {
            return Err(raise(
                "NonFiniteError",
                format!("{name} has a non-finite entry {x} at ({i}, {j})"),
            ));
        }
    }
    Ok(Mat::from_fn(r, c, |i, j| v[[i, j]]))
}

/// An optional matrix argument.
pub fn opt_mat(name: &str, a: &Option<PyReadonlyArray2<'_, f64>>) -> PyResult<Option<Mat<f64>>> {
    a.as_ref().map(|a| mat(name, a)).transpose()
}

/// A 1-D float64 array as a vector, checked finite.
pub fn vec1(name: &str, a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    let v = a.as_array();
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(raise(
                "NonFiniteError",
                format!("{name} has a non-finite entry {x} at index {i}"),
            ));
        }
    }
    Ok(v.to_vec())
}

/// A scalar argument that must be finite (and positive when `positive`).
pub fn scalar(name: &str, x: f64, positive: bool) -> PyResult<f64> {
    if !x.is_finite() {
        return Err(raise(
            "NonFiniteError",
            format!("{name} = {x} is not finite"),
        ));
    }
    if positive && x <= 0.0 {
        return Err(raise(
            "InvalidOptionError",
            format!("{name} = {x} must be positive"),
        ));
    }
    Ok(x)
}

/// A new numpy array holding `m`.
pub fn arr<'py>(py: Python<'py>, m: &Mat<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = (m.nrows(), m.ncols());
    Array2::from_shape_fn((r, c), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// A new 1-D numpy array.
pub fn arr1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A 1-D complex numpy array (eigenvalues, poles).
pub fn complex1<'py>(py: Python<'py>, v: &[c64]) -> Bound<'py, PyArray1<numpy::Complex64>> {
    let w: Vec<numpy::Complex64> = v
        .iter()
        .map(|z| numpy::Complex64::new(z.re, z.im))
        .collect();
    PyArray1::from_vec(py, w)
}

/// A system passed from Python as the tuple `(A, B, C, D)` of 2-D float64 arrays, with
/// `name` ("P", "sys", ...) in the errors. Dimensions and finiteness are checked by
/// `StateSpace::new` and by [`mat`].
pub fn system(name: &str, t: &Bound<'_, PyTuple>) -> PyResult<StateSpace> {
    if t.len() != 4 {
        return Err(raise(
            "DimensionError",
            format!(
                "{name} must be the tuple (A, B, C, D), found {} items",
                t.len()
            ),
        ));
    }
    let part = |i: usize, m: &str| -> PyResult<Mat<f64>> {
        let item = t.get_item(i)?;
        let a: PyReadonlyArray2<'_, f64> = item.extract().map_err(|_| {
            raise(
                "DimensionError",
                format!("{name}.{m} must be a 2-D float64 array"),
            )
        })?;
        mat(&format!("{name}.{m}"), &a)
    };
    let (a, b, c, d) = (part(0, "A")?, part(1, "B")?, part(2, "C")?, part(3, "D")?);
    StateSpace::new(a, b, c, d).map_err(|e| lti_err(e, name))
}

/// A system as a dict `{A, B, C, D, input_names, output_names}` for the Python layer.
pub fn system_dict<'py>(py: Python<'py>, s: &StateSpace) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("A", arr(py, &s.a))?;
    d.set_item("B", arr(py, &s.b))?;
    d.set_item("C", arr(py, &s.c))?;
    d.set_item("D", arr(py, &s.d))?;
    d.set_item("input_names", PyList::new(py, &s.input_names)?)?;
    d.set_item("output_names", PyList::new(py, &s.output_names)?)?;
    Ok(d)
}

/// Rows of a list of runs: each run a 2-D float64 array (channels x samples).
pub fn channels(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Vec<f64>>> {
    let v = a.as_array();
    let mut out = Vec::with_capacity(v.nrows());
    for (i, row) in v.rows().into_iter().enumerate() {
        let r: Vec<f64> = row.to_vec();
        if let Some(k) = r.iter().position(|x| !x.is_finite()) {
            return Err(raise(
                "NonFiniteError",
                format!("{name} has a non-finite entry {} at ({i}, {k})", r[k]),
            ));
        }
        out.push(r);
    }
    Ok(out)
}
