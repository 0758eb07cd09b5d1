//! The binding's shared Python classes as data: the `#[pyclass]` structs that more than one
//! module names, each a thin wrapper of a core value. Their `#[pymethods]` stay in the module
//! of their topic (`platform`, `trajectory`, `control`, `sim`, `options`); this module
//! imports nothing of the binding, so every other module can name them without a cycle.

use pyo3::prelude::*;
use stewart_core::{
    AnyLaw, Disturbance, JointReference, Measurement, Platform, RunOptions, SensorOptions,
    Trajectory,
};
use toml::Table;

/// A Stewart platform: geometry, bodies, legs, actuators and gravity (SI units).
///
/// Poses are `[px, py, pz, roll, pitch, yaw]` (m, rad) with `R = Rz(yaw) Ry(pitch) Rx(roll)`;
/// twists `[v; w]` are the velocity of the platform frame's origin and the angular velocity,
/// both in the base frame. Arrays of shape `(6,)` give one result; `(N, 6)` give N.
#[pyclass(name = "Platform", module = "stewart._core", frozen)]
#[derive(Clone)]
pub struct PyPlatform {
    pub inner: Platform,
}

/// A reference trajectory in pose space, exact in its first two derivatives.
///
/// Build one with `Trajectory.kane`, `Trajectory.hold`, `Trajectory.ramp_sine`,
/// `Trajectory.per_axis_sine`, `Trajectory.sampled`, `Trajectory.hermite`,
/// `Trajectory.from_function`, `Trajectory.case2_printed` or `Trajectory.case2_kane`, and
/// combine them with `Trajectory.sum` (or `+`) and `Trajectory.sequence`.
#[pyclass(name = "Trajectory", module = "stewart._core", frozen)]
#[derive(Clone)]
pub struct PyTrajectory {
    pub inner: Trajectory,
}

/// Desired leg lengths `q` (m), rates `qd` (m/s) and accelerations `qdd` (m/s²).
#[pyclass(name = "JointReference", module = "stewart._core", frozen)]
#[derive(Clone)]
pub struct PyJointReference {
    pub inner: JointReference,
}

/// A joint-space control law from the core's registry (`Controller.laws()` lists them):
/// PD with gravity compensation, PD+, Slotine–Li, computed torque (docs/equations.md §4) or
/// an open-loop table. Gains are diagonal: a number for all legs or six values.
#[pyclass(name = "Controller", module = "stewart._core")]
#[derive(Clone)]
pub struct PyController {
    pub law: AnyLaw,
}

/// What the sensors report at a control tick.
#[pyclass(name = "Measurement", module = "stewart._core", frozen)]
pub struct PyMeasurement {
    pub inner: Measurement,
    pub platform: Py<PyPlatform>,
}

/// A joint-space disturbance added to the leg forces in the plant only (the controller's
/// model never sees it).
#[pyclass(name = "Disturbance", module = "stewart._core", frozen)]
#[derive(Clone)]
pub struct PyDisturbance {
    pub inner: Disturbance,
}

/// Sensor models: quantization, seeded Gaussian noise and bias of the leg lengths and rates,
/// pose estimation by forward kinematics of the measured lengths, and timing: a measurement
/// `delay` (control ticks), `dropout` (probability per tick of repeating the previous
/// measurement), and rates from a rate sensor (`rate_source="true"`) or from differences of
/// the measured lengths (`"difference"`, optionally low-pass filtered at `rate_cutoff` Hz).
#[pyclass(name = "Sensors", module = "stewart._core", frozen)]
#[derive(Clone)]
pub struct PySensors {
    pub inner: SensorOptions,
}

/// Every option of a run, in one frozen object: `RunOptions(**options)` takes any subset of
/// its fields by name (the rest at the core's defaults; `None` is a field's default) and
/// checks them once, refusing an unknown name or a bad value by the option's name.
#[pyclass(name = "RunOptions", module = "stewart._core", frozen)]
#[derive(Clone)]
pub struct PyRunOptions {
    /// The options, checked.
    pub inner: RunOptions,
    /// The serde values as given, without `model`: [`PyRunOptions::replace`] starts from
    /// these, so that a value is read from what was given, never from a reading of it.
    pub(crate) given: Table,
    /// The serde form of `inner` without `model`: what the attributes return.
    pub(crate) canonical: Table,
}
