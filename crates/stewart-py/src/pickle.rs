//! Pickling of the core objects: each `__reduce__` returns `(_core._restore, (kind, bytes))`
//! (and the platform, for a measurement), with `bytes` the core object's serde bytes, so a
//! round trip is exact and the objects cross process and machine boundaries (process pools,
//! Dask). Laws are restored through the core's registry; every object is checked as its
//! constructor checks it.

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use stewart_core::registry::from_bytes;
use stewart_core::restore_law;
use stewart_core::{Disturbance, JointReference, Measurement, SensorOptions, Trajectory};

use crate::classes::{
    PyController, PyDisturbance, PyJointReference, PyMeasurement, PyPlatform, PySensors,
    PyTrajectory,
};
use crate::convert::input_error;
use crate::errors::IntoPy;

/// `(restore, (kind, bytes[, extra]))` for `__reduce__`.
pub fn reduce<'py>(
    py: Python<'py>,
    kind: &str,
    bytes: &[u8],
    extra: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let restore = py.import("stewart._core")?.getattr("_restore")?;
    let mut args = vec![
        kind.into_pyobject(py)?.into_any(),
        PyBytes::new(py, bytes).into_any(),
    ];
    args.extend(extra);
    let args = PyTuple::new(py, args)?;
    PyTuple::new(py, [restore, args.into_any()])
}

/// Rebuilds a pickled core object from `(kind, bytes)` (and the platform of a measurement).
#[pyfunction]
#[pyo3(name = "_restore", signature = (kind, state, platform=None))]
pub fn restore<'py>(
    py: Python<'py>,
    kind: &str,
    state: &[u8],
    platform: Option<Py<PyPlatform>>,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(match kind {
        "trajectory" => {
            let inner = from_bytes::<Trajectory>(kind, state)
                .and_then(Trajectory::validated)
                .py_err(py)?;
            Bound::new(py, PyTrajectory { inner })?.into_any()
        }
        "controller" => {
            let law = restore_law(state).py_err(py)?;
            Bound::new(py, PyController { law })?.into_any()
        }
        "disturbance" => {
            let inner = from_bytes::<Disturbance>(kind, state)
                .and_then(Disturbance::validated)
                .py_err(py)?;
            Bound::new(py, PyDisturbance { inner })?.into_any()
        }
        "sensors" => {
            let inner = from_bytes::<SensorOptions>(kind, state).py_err(py)?;
            Bound::new(py, PySensors { inner })?.into_any()
        }
        "joint_reference" => {
            let inner = from_bytes::<JointReference>(kind, state).py_err(py)?;
            Bound::new(py, PyJointReference { inner })?.into_any()
        }
        "measurement" => {
            let inner = from_bytes::<Measurement>(kind, state).py_err(py)?;
            let platform = platform
                .ok_or_else(|| input_error(py, "platform", "a measurement needs its platform"))?;
            Bound::new(py, PyMeasurement { inner, platform })?.into_any()
        }
        other => {
            return Err(input_error(
                py,
                "kind",
                format!("{other:?} is not a pickled stewart object"),
            ))
        }
    })
}
