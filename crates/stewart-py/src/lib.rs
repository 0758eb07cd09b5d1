//! PyO3 glue for `stewart-core`: the extension module `stewart._core`.
//!
//! Every function here converts its inputs, calls the core and converts the
//! result back; the physics lives in `stewart-core`.

mod batch;
// The shared #[pyclass] structs (a leaf: no binding imports).
mod classes;
mod control;
mod convert;
// Motion cueing: washout, limiter, vestibular models.
mod cueing;
pub mod errors;
mod pickle;
// Hardware-in-the-loop server.
mod hil;
mod linearize;
mod options;
// Registry parameters to and from Python values.
mod params;
mod platform;
mod regressor;
// A run's result as Python values (simulate, batch, HIL).
mod result;
mod sim;
mod trajectory;
mod vector;
// Workspace: pose and trajectory checks, maps.
mod workspace;

use pyo3::prelude::*;

/// Answers `"pong"`: a cheap call that proves the extension loaded and runs.
#[pyfunction]
#[pyo3(name = "_ping")]
fn ping() -> &'static str {
    "pong"
}

/// The core's named defaults as `DEFAULT_*` attributes (`stewart.DEFAULT_KAPPA_MAX`, ...).
fn add_defaults(m: &Bound<'_, PyModule>) -> PyResult<()> {
    use stewart_core::defaults as d;
    m.add("DEFAULT_KAPPA_MAX", d::KAPPA_MAX)?;
    m.add("DEFAULT_CONTROL_RATE", d::CONTROL_RATE)?;
    m.add("DEFAULT_CONTROL_PERIOD", d::CONTROL_PERIOD)?;
    m.add("DEFAULT_SUBSTEPS_IDEAL", d::SUBSTEPS_IDEAL)?;
    m.add("DEFAULT_SUBSTEPS_DC_MOTOR", d::SUBSTEPS_DC_MOTOR)?;
    m.add("DEFAULT_MAX_SUBSTEPS", d::MAX_SUBSTEPS)?;
    m.add("DEFAULT_KAPPA_CHECK_EVERY", d::KAPPA_CHECK_EVERY)?;
    m.add("DEFAULT_CURRENT_BANDWIDTH", d::CURRENT_BANDWIDTH)?;
    m.add("DEFAULT_HIL_BUSY_POLL", d::HIL_BUSY_POLL)?;
    m.add(
        "DEFAULT_HIL_BRAKE_TIME_CONSTANT",
        d::HIL_BRAKE_TIME_CONSTANT,
    )?;
    m.add("DEFAULT_HIL_BRAKE_RAMP", d::HIL_BRAKE_RAMP)?;
    m.add("DEFAULT_FK_TOLERANCE", d::FK_TOLERANCE)?;
    m.add("DEFAULT_FK_MAX_ITERATIONS", d::FK_MAX_ITERATIONS)?;
    Ok(())
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The exception classes, resolved once: a missing one fails the import.
    errors::init(m.py())?;
    add_defaults(m)?;
    m.add_function(wrap_pyfunction!(ping, m)?)?;
    m.add_class::<classes::PyPlatform>()?;
    m.add_class::<classes::PyTrajectory>()?;
    m.add_class::<classes::PyJointReference>()?;
    m.add_class::<classes::PyController>()?;
    m.add_class::<classes::PyMeasurement>()?;
    m.add_class::<classes::PyRunOptions>()?;
    m.add_class::<sim::PyPlant>()?;
    m.add_class::<sim::PyPlantState>()?;
    m.add_class::<classes::PyDisturbance>()?;
    m.add_class::<classes::PySensors>()?;
    m.add_class::<vector::PyPlantVector>()?;
    m.add_class::<vector::PyTaskVector>()?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    // Batches and pickling.
    m.add_function(wrap_pyfunction!(batch::simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(pickle::restore, m)?)?;
    m.add_function(wrap_pyfunction!(platform::rotation_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(platform::euler_angles, m)?)?;
    m.add_function(wrap_pyfunction!(
        platform::euler_rates_to_angular_velocity,
        m
    )?)?;
    m.add_function(wrap_pyfunction!(
        platform::angular_velocity_to_euler_rates,
        m
    )?)?;
    // Workspace: pose and trajectory checks, maps.
    workspace::register(m)?;
    // Motion cueing.
    cueing::register(m)?;
    // Hardware-in-the-loop server and protocol.
    m.add_class::<hil::PyHilServer>()?;
    m.add_function(wrap_pyfunction!(hil::hil_auto_busy_poll, m)?)?;
    m.add_function(wrap_pyfunction!(hil::hil_layout, m)?)?;
    m.add_function(wrap_pyfunction!(hil::hil_encode, m)?)?;
    m.add_function(wrap_pyfunction!(hil::hil_decode, m)?)?;
    m.add_function(wrap_pyfunction!(hil::hil_measurement, m)?)?;
    // Linearization (python/stewart/linearize.py).
    m.add_function(wrap_pyfunction!(linearize::linearize_plant, m)?)?;
    m.add_function(wrap_pyfunction!(linearize::linearize_period, m)?)?;
    m.add_function(wrap_pyfunction!(linearize::law_jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(linearize::zoh, m)?)?;
    Ok(())
}
