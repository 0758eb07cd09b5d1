//! The linearization functions behind `stewart.linearize` (private `_core` functions; the
//! public API is `python/stewart/linearize.py`).

use nalgebra::{DMatrix, Matrix6, Vector6};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stewart_core::actuator::DEFAULT_CURRENT_BANDWIDTH;
use stewart_core::{linearize, Pose};

use crate::classes::{PyController, PyPlatform};
use crate::convert::*;
use crate::errors::IntoPy;

fn dmat<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

fn smat<'py>(py: Python<'py>, m: &Matrix6<f64>) -> Bound<'py, PyArray2<f64>> {
    py_mat6(py, m)
}

fn from_py(a: &PyReadonlyArray2<'_, f64>) -> DMatrix<f64> {
    let v = a.as_array();
    DMatrix::from_fn(v.nrows(), v.ncols(), |i, j| v[(i, j)])
}

/// The plant's exact linearization at a pose (and twist) as a dict of arrays.
///
/// `voltage` selects armature-voltage inputs for DC motors (18 states) instead of the drive's
/// current loop (24 states); ideal actuators give 12 states.
#[pyfunction]
#[pyo3(name = "_linearize", signature = (platform, pose, twist=None, forces=None, voltage=false, current_bandwidth=None, kappa_max=None))]
#[allow(clippy::too_many_arguments)]
pub fn linearize_plant<'py>(
    py: Python<'py>,
    platform: &PyPlatform,
    pose: &Bound<'py, PyAny>,
    twist: Option<&Bound<'py, PyAny>>,
    forces: Option<&Bound<'py, PyAny>>,
    voltage: bool,
    current_bandwidth: Option<&Bound<'py, PyAny>>,
    kappa_max: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let x = vec6(pose, "pose")?;
    let current_bandwidth = opt_finite(current_bandwidth, "current_bandwidth")?;
    let kappa_max = opt_real(kappa_max, "kappa_max")?.unwrap_or(stewart_core::defaults::KAPPA_MAX);
    let t = opt_vec6(twist, "twist")?.unwrap_or_else(Vector6::zeros);
    let f = opt_vec6(forces, "forces")?;
    if kappa_max.is_nan() || kappa_max <= 1.0 {
        return Err(input_error(
            py,
            "kappa_max",
            format!("{kappa_max} must exceed 1"),
        ));
    }
    let p = &platform.inner;
    let act = p.actuation(
        voltage,
        current_bandwidth.unwrap_or(DEFAULT_CURRENT_BANDWIDTH),
    );
    let lin = py
        .detach(|| p.linearize(&Pose::from_vector(&x), &t, f.as_ref(), act, kappa_max))
        .py_err(py)?;
    let d = PyDict::new(py);
    d.set_item("a", dmat(py, &lin.a))?;
    d.set_item("b_command", dmat(py, &lin.b_command))?;
    d.set_item("b_disturbance", dmat(py, &lin.b_disturbance))?;
    d.set_item("b_wrench", dmat(py, &lin.b_wrench))?;
    d.set_item("c_q", dmat(py, &lin.c_q))?;
    d.set_item("c_qd", dmat(py, &lin.c_qd))?;
    d.set_item("jacobian", smat(py, &lin.jacobian))?;
    d.set_item("mass", smat(py, &lin.mass))?;
    d.set_item("gravity_q", py6(py, &lin.gravity_q))?;
    d.set_item("d_gravity_q", smat(py, &lin.d_gravity_q))?;
    d.set_item("forces", py6(py, &lin.op.forces))?;
    d.set_item("accel", py6(py, &lin.op.accel))?;
    d.set_item("q", py6(py, &lin.op.q))?;
    d.set_item("current", py6(py, &lin.op.current))?;
    d.set_item("voltage", py6(py, &lin.op.voltage))?;
    // What the command is ("force", "voltage" or "current", the drive's reference) and the
    // leg force per unit of it at rest (N k_T for a current reference).
    d.set_item("command", lin.block.command)?;
    d.set_item("force_per_command", lin.block.force_per_command)?;
    Ok(d)
}

/// One control period of the linear plant with the actuators' drive in the loop as the plant
/// runs it (`Platform::linearize_period`): `(F, G_command, G_disturbance, G_wrench)`, or
/// `None` when the drive has no discrete state.
#[pyfunction]
#[pyo3(name = "_linearize_period", signature = (platform, pose, period, twist=None, forces=None, substeps=None, current_bandwidth=None, kappa_max=None))]
#[allow(clippy::too_many_arguments)]
pub fn linearize_period<'py>(
    py: Python<'py>,
    platform: &PyPlatform,
    pose: &Bound<'py, PyAny>,
    period: &Bound<'py, PyAny>,
    twist: Option<&Bound<'py, PyAny>>,
    forces: Option<&Bound<'py, PyAny>>,
    substeps: Option<usize>,
    current_bandwidth: Option<&Bound<'py, PyAny>>,
    kappa_max: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<PeriodMaps<'py>>> {
    let x = vec6(pose, "pose")?;
    let period = real(period, "period")?;
    let current_bandwidth = opt_finite(current_bandwidth, "current_bandwidth")?;
    let kappa_max = opt_real(kappa_max, "kappa_max")?.unwrap_or(stewart_core::defaults::KAPPA_MAX);
    let t = opt_vec6(twist, "twist")?.unwrap_or_else(Vector6::zeros);
    let f = opt_vec6(forces, "forces")?;
    if kappa_max.is_nan() || kappa_max <= 1.0 {
        return Err(input_error(
            py,
            "kappa_max",
            format!("{kappa_max} must exceed 1"),
        ));
    }
    let p = &platform.inner;
    let maps = py
        .detach(|| {
            p.linearize_period(
                &Pose::from_vector(&x),
                &t,
                f.as_ref(),
                current_bandwidth.unwrap_or(DEFAULT_CURRENT_BANDWIDTH),
                period,
                substeps,
                kappa_max,
            )
        })
        .py_err(py)?;
    Ok(maps.map(|[f, g, gd, gw]| (dmat(py, &f), dmat(py, &g), dmat(py, &gd), dmat(py, &gw))))
}

/// Four 2-D arrays.
type PeriodMaps<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
);

/// The derivative of a controller's law at rest at `pose` (`platform` is the controller's
/// model), the reference held at the pose's legs or at `reference`: a dict with `force`,
/// `d_q`, `d_qd`, `d_ref` and, with `model_derivative`, `d_model` (the law's derivative in the
/// pose its model is built at).
#[pyfunction]
#[pyo3(name = "_law_jacobian", signature = (platform, controller, pose, reference=None, model_derivative=false))]
pub fn law_jacobian<'py>(
    py: Python<'py>,
    platform: &PyPlatform,
    controller: &PyController,
    pose: &Bound<'py, PyAny>,
    reference: Option<&Bound<'py, PyAny>>,
    model_derivative: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let x = vec6(pose, "pose")?;
    let r = opt_vec6(reference, "reference")?;
    let mut law = controller.law.clone();
    let pose = Pose::from_vector(&x);
    let p = &platform.inner;
    let lj = p
        .law_jacobian_at(law.controller_mut(), &pose, r.as_ref())
        .py_err(py)?;
    let d = PyDict::new(py);
    d.set_item("force", py6(py, &lj.force))?;
    d.set_item("d_q", smat(py, &lj.d_q))?;
    d.set_item("d_qd", smat(py, &lj.d_qd))?;
    d.set_item("d_ref", smat(py, &lj.d_ref))?;
    if model_derivative {
        let held = match r {
            Some(r) => r,
            None => p.leg_lengths(&pose).py_err(py)?,
        };
        let dm = p
            .law_model_derivative(law.controller_mut(), &pose, &held)
            .py_err(py)?;
        d.set_item("d_model", smat(py, &dm))?;
    }
    Ok(d)
}

/// A pair of 2-D arrays.
type Pair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// Zero-order-hold discretisation `(Φ, Γ)` of `(A, B)` over `period` (s).
#[pyfunction]
#[pyo3(name = "_zoh")]
pub fn zoh<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    period: &Bound<'py, PyAny>,
) -> PyResult<Pair<'py>> {
    let period = real(period, "period")?;
    let (a, b) = (from_py(&a), from_py(&b));
    if a.iter().chain(b.iter()).any(|x| !x.is_finite()) {
        return Err(input_error(py, "a", "A and B must be finite"));
    }
    let (phi, gamma) = py.detach(|| linearize::zoh(&a, &b, period)).py_err(py)?;
    Ok((dmat(py, &phi), dmat(py, &gamma)))
}
