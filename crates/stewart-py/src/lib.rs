//! PyO3 glue for `stewart-core`: the extension module `stewart._core`.
//!
//! Every function here converts its inputs, calls the core and converts the
//! result back; the physics lives in `stewart-core`.

mod batch;
mod control;
mod convert;
pub mod errors;
mod pickle;
mod platform;
mod sim;
mod trajectory;

use pyo3::prelude::*;

/// Answers `"pong"`: a cheap call that proves the extension loaded and runs.
#[pyfunction]
#[pyo3(name = "_ping")]
fn ping() -> &'static str {
    "pong"
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(ping, m)?)?;
    m.add_class::<platform::PyPlatform>()?;
    m.add_class::<trajectory::PyTrajectory>()?;
    m.add_class::<trajectory::PyJointReference>()?;
    m.add_class::<control::PyController>()?;
    m.add_class::<control::PyMeasurement>()?;
    m.add_class::<sim::PyPlant>()?;
    m.add_class::<sim::PyPlantState>()?;
    m.add_class::<sim::PyDisturbance>()?;
    m.add_class::<sim::PySensors>()?;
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
    Ok(())
}
