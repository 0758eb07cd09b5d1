//! Conversions between Python objects (numpy arrays, lists, scalars) and nalgebra values.
//! Every failure names the argument it came from.

use nalgebra::{Matrix6, SVector, Vector3, Vector6};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods};
use numpy::{PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::{raise, Exc};

/// An `InputError` naming the argument.
pub fn input_error(py: Python<'_>, name: &str, reason: impl std::fmt::Display) -> PyErr {
    raise(py, Exc::Input, format!("invalid `{name}`: {reason}"))
}

/// A short description of a Python value for error messages.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    let type_name = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    let mut repr = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    if repr.chars().count() > 60 {
        repr = repr.chars().take(57).collect::<String>() + "...";
    }
    format!("{type_name} {repr}")
}

/// The values of an array-like argument, its shape, refusing NaN and inf.
///
/// Numbers must be real numbers: Python or NumPy integers and floats. Strings, booleans,
/// complex numbers, `None` and other objects are refused, naming the argument.
pub fn floats(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    numbers(obj, name, true)
}

/// As [`floats`], but infinities pass (bounds); NaN is refused.
pub fn reals(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    numbers(obj, name, false)
}

fn numbers(obj: &Bound<'_, PyAny>, name: &str, finite: bool) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let py = obj.py();
    // Fast path: a float64 array needs no conversion.
    if let Ok(arr) = obj.cast::<PyArrayDyn<f64>>() {
        let ro = arr
            .try_readonly()
            .map_err(|e| input_error(py, name, format!("cannot be read ({e})")))?;
        let view = ro.as_array();
        return checked_values(
            py,
            name,
            view.shape().to_vec(),
            view.iter().copied().collect(),
            finite,
        );
    }
    // Fast path: a flat list or tuple of Python floats and ints (not bools).
    if let Some(v) = flat_numbers(obj) {
        let n = v.len();
        return checked_values(py, name, vec![n], v, finite);
    }
    if obj.is_none() {
        return Err(input_error(py, name, "expected numbers, got None"));
    }
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(input_error(
            py,
            name,
            format!(
                "expected numbers, got the string {} (numbers are not parsed from text)",
                describe(obj)
            ),
        ));
    }
    // Anything else goes through numpy.asarray, and its kind decides.
    let arr = if let Ok(a) = obj.cast::<PyUntypedArray>() {
        a.clone()
    } else {
        py.import("numpy")?
            .call_method1("asarray", (obj,))
            .and_then(|a| Ok(a.cast_into::<PyUntypedArray>()?))
            .map_err(|e| input_error(py, name, format!("not an array of numbers ({e})")))?
    };
    let kind = arr.dtype().kind();
    let refused = match kind {
        b'f' | b'i' | b'u' => None,
        b'b' => Some("booleans are not numbers"),
        b'c' => Some("complex values are not accepted"),
        b'U' | b'S' => Some("strings are not numbers (numbers are not parsed from text)"),
        b'O' => Some("not all elements are numbers (None, or an object?)"),
        _ => Some("not an array of real numbers"),
    };
    if let Some(why) = refused {
        return Err(input_error(
            py,
            name,
            format!("{why}: got {}", describe(obj)),
        ));
    }
    let as_f64 = arr
        .call_method1("astype", ("float64",))
        .map_err(|e| input_error(py, name, format!("cannot be converted to float ({e})")))?;
    let arr = as_f64
        .cast::<PyArrayDyn<f64>>()
        .map_err(|e| input_error(py, name, format!("cannot be converted to float ({e})")))?;
    let ro = arr
        .try_readonly()
        .map_err(|e| input_error(py, name, format!("cannot be read ({e})")))?;
    let view = ro.as_array();
    checked_values(
        py,
        name,
        view.shape().to_vec(),
        view.iter().copied().collect(),
        finite,
    )
}

/// The values of a list or tuple whose items are all exact Python floats or ints, else `None`
/// (the general path then decides).
fn flat_numbers(obj: &Bound<'_, PyAny>) -> Option<Vec<f64>> {
    let items: Vec<Bound<'_, PyAny>> = if let Ok(l) = obj.cast::<PyList>() {
        l.iter().collect()
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        t.iter().collect()
    } else {
        return None;
    };
    items
        .iter()
        .map(|x| {
            if let Ok(f) = x.cast_exact::<PyFloat>() {
                Some(f.value())
            } else if let Ok(i) = x.cast_exact::<PyInt>() {
                i.extract::<f64>().ok()
            } else {
                None
            }
        })
        .collect()
}

/// A real number argument (a Python or NumPy int or float, or a 0-d array): refuses strings,
/// booleans, complex numbers, `None` and NaN. Infinities pass; see [`finite`].
pub fn real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    // Fast paths: an exact float or int.
    if let Ok(f) = obj.cast_exact::<PyFloat>() {
        let v = f.value();
        if v.is_nan() {
            return Err(input_error(obj.py(), name, "is NaN (must be a number)"));
        }
        return Ok(v);
    }
    if obj.is_instance_of::<PyBool>() {
        return Err(input_error(
            obj.py(),
            name,
            format!("expected a real number, got {}", describe(obj)),
        ));
    }
    if let Ok(i) = obj.cast_exact::<PyInt>() {
        return i
            .extract::<f64>()
            .map_err(|e| input_error(obj.py(), name, e));
    }
    // NumPy scalars and 0-d arrays; strings, None and the rest are refused by `floats`.
    let (v, shape) = match floats(obj, name) {
        Ok(x) => x,
        // `floats` refuses non-finite values; a scalar may be infinite.
        Err(e) => match obj.extract::<f64>() {
            Ok(x) if x.is_infinite() && !obj.is_instance_of::<PyString>() => return Ok(x),
            _ => return Err(e),
        },
    };
    if !shape.is_empty() {
        return Err(input_error(
            obj.py(),
            name,
            format!("expected a number, got an array of shape {shape:?}"),
        ));
    }
    Ok(v[0])
}

/// A finite real number argument (see [`real`]).
pub fn finite(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let v = real(obj, name)?;
    if !v.is_finite() {
        return Err(input_error(obj.py(), name, format!("{v} is not finite")));
    }
    Ok(v)
}

/// An optional real number (`None` passes through; see [`real`]).
pub fn opt_real(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<f64>> {
    match obj {
        Some(o) if !o.is_none() => Ok(Some(real(o, name)?)),
        _ => Ok(None),
    }
}

/// An optional finite real number (`None` passes through).
pub fn opt_finite(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<f64>> {
    match obj {
        Some(o) if !o.is_none() => Ok(Some(finite(o, name)?)),
        _ => Ok(None),
    }
}

/// An optional flag: `True` or `False` (Python or NumPy booleans), `default` for `None`;
/// numbers and strings are refused by name (`1` is not `True`, `"no"` would be).
pub fn opt_flag(obj: Option<&Bound<'_, PyAny>>, name: &str, default: bool) -> PyResult<bool> {
    match obj {
        None => Ok(default),
        Some(o) if o.is_none() => Ok(default),
        Some(o) => o.extract::<bool>().map_err(|_| {
            input_error(
                o.py(),
                name,
                format!("expected True or False, got {}", describe(o)),
            )
        }),
    }
}

/// A whole number argument of at least `min`: a Python or NumPy integer (not a bool, not a
/// float), refused with its name otherwise.
pub fn count(obj: &Bound<'_, PyAny>, name: &str, min: u64) -> PyResult<u64> {
    let py = obj.py();
    let bad = || {
        input_error(
            py,
            name,
            format!("expected a whole number >= {min}, got {}", describe(obj)),
        )
    };
    if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyFloat>() {
        return Err(bad());
    }
    // Python ints and anything with `__index__` (NumPy integers).
    let index = obj.call_method0("__index__").map_err(|_| bad())?;
    let v: i128 = index.extract().map_err(|_| bad())?;
    if v < i128::from(min) || v > i128::from(u64::MAX) {
        return Err(bad());
    }
    Ok(v as u64)
}

/// An optional whole number (see [`count`]).
pub fn opt_count(obj: Option<&Bound<'_, PyAny>>, name: &str, min: u64) -> PyResult<Option<u64>> {
    match obj {
        Some(o) if !o.is_none() => Ok(Some(count(o, name, min)?)),
        _ => Ok(None),
    }
}

/// Refuses a non-finite result, naming the function and its inputs as `describe` gives them
/// (called on failure only): a finite input can overflow (a 1e200 rate squared).
pub fn finite_output(
    py: Python<'_>,
    values: &[f64],
    describe: impl FnOnce() -> (String, String),
) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => {
            let (function, inputs) = describe();
            Err(raise(
                py,
                Exc::Input,
                format!(
                    "`{function}` overflowed: element {i} of its result is {} for {inputs} \
                     (the inputs are too large for a finite result)",
                    values[i]
                ),
            ))
        }
    }
}

fn checked_values(
    py: Python<'_>,
    name: &str,
    shape: Vec<usize>,
    values: Vec<f64>,
    finite: bool,
) -> PyResult<(Vec<f64>, Vec<usize>)> {
    if let Some(i) = values
        .iter()
        .position(|v| v.is_nan() || (finite && v.is_infinite()))
    {
        return Err(input_error(
            py,
            name,
            format!("element {i} (flat index) is {} (must be finite)", values[i]),
        ));
    }
    Ok((values, shape))
}

/// A vector of `N` finite numbers.
fn fixed<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<SVector<f64, N>> {
    let (v, shape) = floats(obj, name)?;
    if shape != [N] {
        return Err(input_error(
            obj.py(),
            name,
            format!("expected shape ({N},), got {shape:?}"),
        ));
    }
    Ok(SVector::from_column_slice(&v))
}

/// A 6-vector.
pub fn vec6(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vector6<f64>> {
    fixed(obj, name)
}

/// A 3-vector.
pub fn vec3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vector3<f64>> {
    fixed(obj, name)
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

// `rows_into_py` reinterprets a `Vec<Vector6<f64>>` as six times as many `f64`.
const _: () = assert!(
    std::mem::size_of::<Vector6<f64>>() == 6 * std::mem::size_of::<f64>()
        && std::mem::align_of::<Vector6<f64>>() == std::mem::align_of::<f64>()
);

/// Rows as an `(N, 6)` array that takes over their allocation (no copy).
pub fn rows_into_py(py: Python<'_>, rows: Vec<Vector6<f64>>) -> Bound<'_, PyArray2<f64>> {
    let n = rows.len();
    let mut rows = std::mem::ManuallyDrop::new(rows);
    let (ptr, len, cap) = (rows.as_mut_ptr(), rows.len(), rows.capacity());
    // SAFETY: `Vector6<f64>` is `repr(C)` storage of six `f64` with the alignment of `f64`
    // (asserted above), so the allocation of `cap` rows is one of `6 cap` floats with the
    // same layout, and its first `6 len` are initialised; `rows` is not dropped.
    let flat = unsafe { Vec::from_raw_parts(ptr.cast::<f64>(), len * 6, cap * 6) };
    Array2::from_shape_vec((n, 6), flat)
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
