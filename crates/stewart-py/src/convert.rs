//! Conversions between Python objects (numpy arrays, lists, scalars) and nalgebra values.
//! Every failure names the argument it came from.

use nalgebra::{Matrix6, Vector6};
use numpy::ndarray::{Array1, Array2};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods,
};
use pyo3::prelude::*;

use crate::errors::raise;

/// An `InputError` naming the argument.
pub fn input_error(py: Python<'_>, name: &str, reason: impl std::fmt::Display) -> PyErr {
    raise(py, "InputError", format!("invalid `{name}`: {reason}"))
}

/// The values of an array-like argument, its shape, refusing NaN and inf.
pub fn floats(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let py = obj.py();
    // Fast path: a float64 array needs no conversion and cannot be complex.
    if let Ok(arr) = obj.cast::<PyArrayDyn<f64>>() {
        let ro = arr
            .try_readonly()
            .map_err(|e| input_error(py, name, format!("cannot be read ({e})")))?;
        let view = ro.as_array();
        return finite_values(
            py,
            name,
            view.shape().to_vec(),
            view.iter().copied().collect(),
        );
    }
    // Complex values would lose their imaginary part in the cast: refuse them.
    let complex = match obj.getattr("dtype").and_then(|d| d.getattr("kind")) {
        Ok(kind) => kind.extract::<String>().is_ok_and(|k| k == "c"),
        Err(_) => obj.is_instance_of::<pyo3::types::PyComplex>(),
    };
    if complex {
        return Err(input_error(py, name, "complex values are not accepted"));
    }
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj
        .extract()
        .map_err(|e| input_error(py, name, format!("not an array of numbers ({e})")))?;
    let view = arr.as_array();
    finite_values(
        py,
        name,
        view.shape().to_vec(),
        view.iter().copied().collect(),
    )
}

fn finite_values(
    py: Python<'_>,
    name: &str,
    shape: Vec<usize>,
    values: Vec<f64>,
) -> PyResult<(Vec<f64>, Vec<usize>)> {
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(input_error(
            py,
            name,
            format!("element {i} (flat index) is {} (must be finite)", values[i]),
        ));
    }
    Ok((values, shape))
}

/// A 6-vector.
pub fn vec6(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vector6<f64>> {
    let (v, shape) = floats(obj, name)?;
    if shape != [6] {
        return Err(input_error(
            obj.py(),
            name,
            format!("expected shape (6,), got {shape:?}"),
        ));
    }
    Ok(Vector6::from_column_slice(&v))
}

/// An optional 6-vector (`None` passes through).
pub fn opt_vec6(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<Vector6<f64>>> {
    match obj {
        Some(o) if !o.is_none() => Ok(Some(vec6(o, name)?)),
        _ => Ok(None),
    }
}

/// A scalar broadcast to six legs, or a 6-vector.
pub fn per_leg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vector6<f64>> {
    let (v, shape) = floats(obj, name)?;
    match shape.as_slice() {
        [] => Ok(Vector6::repeat(v[0])),
        [6] => Ok(Vector6::from_column_slice(&v)),
        _ => Err(input_error(
            obj.py(),
            name,
            format!("expected a number or shape (6,), got shape {shape:?}"),
        )),
    }
}

/// Six-vectors, one or a batch: `(6,)` gives one and `false`, `(N, 6)` gives N and `true`.
pub fn batch6(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<Vector6<f64>>, bool)> {
    let (v, shape) = floats(obj, name)?;
    match shape.as_slice() {
        [6] => Ok((vec![Vector6::from_column_slice(&v)], false)),
        [_, 6] => Ok((
            v.chunks_exact(6).map(Vector6::from_column_slice).collect(),
            true,
        )),
        _ => Err(input_error(
            obj.py(),
            name,
            format!("expected shape (6,) or (N, 6), got {shape:?}"),
        )),
    }
}

/// One or N times: a scalar gives one and `false`, a 1-D array N and `true`.
pub fn times(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, bool)> {
    let (v, shape) = floats(obj, name)?;
    match shape.len() {
        0 => Ok((v, false)),
        1 => Ok((v, true)),
        _ => Err(input_error(
            obj.py(),
            name,
            format!("expected a number or a 1-D array, got shape {shape:?}"),
        )),
    }
}

/// Checks that batches agree in length (a single row broadcasts).
pub fn broadcast(py: Python<'_>, sizes: &[(&str, usize)]) -> PyResult<usize> {
    let largest = sizes.iter().map(|s| s.1).max().unwrap_or(1);
    // An empty batch beside single rows gives an empty result.
    let n = if largest <= 1 && sizes.iter().any(|s| s.1 == 0) {
        0
    } else {
        largest
    };
    for (name, s) in sizes {
        if *s != n && *s != 1 {
            return Err(input_error(
                py,
                name,
                format!("has {s} rows where the other arguments have {n}"),
            ));
        }
    }
    Ok(n)
}

/// Row `k` of a batch that may be a single broadcast row.
pub fn row(v: &[Vector6<f64>], k: usize) -> &Vector6<f64> {
    if v.len() == 1 {
        &v[0]
    } else {
        &v[k]
    }
}

/// A 6-vector as a numpy array.
pub fn py6<'py>(py: Python<'py>, v: &Vector6<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from_iter(v.iter().copied()).into_pyarray(py)
}

/// Rows of 6-vectors as an `(N, 6)` numpy array (moved, not copied again).
pub fn py_rows<'py>(py: Python<'py>, rows: &[Vector6<f64>]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = rows.iter().flat_map(|r| r.iter().copied()).collect();
    Array2::from_shape_vec((rows.len(), 6), flat)
        .expect("rows of six")
        .into_pyarray(py)
}

/// One row as `(6,)` or many as `(N, 6)`.
pub fn py_batch<'py>(py: Python<'py>, rows: &[Vector6<f64>], batched: bool) -> Bound<'py, PyAny> {
    if batched {
        py_rows(py, rows).into_any()
    } else {
        py6(py, &rows[0]).into_any()
    }
}

/// A 6×6 matrix as a numpy array.
pub fn py_mat6<'py>(py: Python<'py>, m: &Matrix6<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((6, 6), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// A 3×3 matrix as a numpy array.
pub fn py_mat3<'py>(py: Python<'py>, m: &nalgebra::Matrix3<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((3, 3), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// Stacked 6×6 matrices as `(N, 6, 6)`, or one as `(6, 6)`.
pub fn py_mats6<'py>(py: Python<'py>, ms: &[Matrix6<f64>], batched: bool) -> Bound<'py, PyAny> {
    if !batched {
        return py_mat6(py, &ms[0]).into_any();
    }
    let arr = numpy::ndarray::Array3::from_shape_fn((ms.len(), 6, 6), |(k, i, j)| ms[k][(i, j)]);
    arr.into_pyarray(py).into_any()
}
