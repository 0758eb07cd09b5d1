//! Raising the exception classes of `stewart.errors` from Rust.
//!
//! The tree is defined in Python (so it can be documented, subclassed and
//! pickled like any Python exception) and looked up here by name.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Builds an instance of `stewart.errors.<class_name>(msg)` as a `PyErr`.
///
/// If the module cannot be imported or the name is not an exception class
/// there, the message is kept and raised as a plain `ValueError` instead, so
/// a binding never loses the core's explanation.
pub fn raise(py: Python<'_>, class_name: &str, msg: String) -> PyErr {
    let instance = py
        .import("stewart.errors")
        .and_then(|module| module.getattr(class_name))
        .and_then(|class| class.call1((msg.as_str(),)));
    match instance {
        Ok(value) if value.is_instance_of::<pyo3::exceptions::PyBaseException>() => {
            PyErr::from_value(value)
        }
        _ => PyValueError::new_err(msg),
    }
}

/// The Python exception for a core error: one mapping for every binding.
pub fn to_pyerr(py: Python<'_>, e: &stewart_core::Error) -> PyErr {
    use stewart_core::Error as E;
    let class = match e {
        E::Parameter { .. } => "ParameterError",
        E::InvalidInput { .. } => "InputError",
        E::UnreachablePose { .. } => "UnreachablePoseError",
        E::Singular { .. } => "SingularityError",
        E::ForwardKinematics { .. } => "ConvergenceError",
        E::RecordTooLarge { .. } => "RecordTooLargeError",
        E::Simulation { time, event } => {
            return simulation_error(py, e.to_string(), *time, event);
        }
        _ => "StewartError",
    };
    raise(py, class, e.to_string())
}

/// The fields of an event as keyword arguments of `stewart.events.Event`.
fn event_kwargs<'py>(
    py: Python<'py>,
    time: f64,
    event: &stewart_core::Event,
) -> PyResult<Bound<'py, PyDict>> {
    use stewart_core::Event as Ev;
    let kw = PyDict::new(py);
    kw.set_item("kind", event.kind())?;
    kw.set_item("time", time)?;
    kw.set_item("message", event.to_string())?;
    kw.set_item("leg", event.leg())?;
    match event {
        Ev::StrokeExceeded {
            length, min, max, ..
        } => {
            kw.set_item("length", *length)?;
            kw.set_item("limits", (*min, *max))?;
        }
        Ev::Singular { kappa, limit } => {
            kw.set_item("kappa", *kappa)?;
            kw.set_item("kappa_max", *limit)?;
        }
        Ev::NonFinite { cause } => {
            kw.set_item("cause", cause.as_ref().map(|c| c.to_string()))?;
        }
        Ev::EstimateFailed {
            reason,
            iterations,
            residual,
        } => {
            kw.set_item("failure", reason.to_string())?;
            kw.set_item("iterations", *iterations)?;
            kw.set_item("residual", *residual)?;
        }
        Ev::EndStopContact { depth, .. } => {
            kw.set_item("depth", *depth)?;
        }
        Ev::ModelFailed { cause } => {
            kw.set_item("cause", cause.to_string())?;
        }
        _ => {}
    }
    Ok(kw)
}

/// An event at `time` as a `stewart.events.Event`.
pub fn event_object<'py>(
    py: Python<'py>,
    time: f64,
    event: &stewart_core::Event,
) -> PyResult<Bound<'py, PyAny>> {
    let kw = event_kwargs(py, time, event)?;
    py.import("stewart.events")?
        .getattr("Event")?
        .call((), Some(&kw))
}

/// A `SimulationError` with its `time`, `leg` (1 to 6, or None), `reason` (the event's
/// message) and `event` (a `stewart.events.Event`) attributes.
pub fn simulation_error(
    py: Python<'_>,
    message: String,
    time: f64,
    event: &stewart_core::Event,
) -> PyErr {
    let built = py
        .import("stewart.errors")
        .and_then(|m| m.getattr("SimulationError"))
        .and_then(|cls| {
            let kwargs = PyDict::new(py);
            kwargs.set_item("time", time)?;
            kwargs.set_item("leg", event.leg())?;
            kwargs.set_item("reason", event.to_string())?;
            kwargs.set_item("event", event_object(py, time, event)?)?;
            cls.call((message.as_str(),), Some(&kwargs))
        });
    match built {
        Ok(v) => PyErr::from_value(v),
        Err(_) => pyo3::exceptions::PyRuntimeError::new_err(message),
    }
}

/// The same exception with its message prefixed (`cases[3]: ...`), for errors of one item of
/// a batch; kept as it is if its class cannot be rebuilt from a message.
pub fn prefixed_pyerr(py: Python<'_>, prefix: &str, e: PyErr) -> PyErr {
    let message = format!("{prefix}: {}", e.value(py));
    match e.get_type(py).call1((message,)) {
        Ok(v) if v.is_instance_of::<pyo3::exceptions::PyBaseException>() => PyErr::from_value(v),
        _ => e,
    }
}

/// Shorthand: a core result into a Python result.
pub trait IntoPy<T> {
    fn py_err(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> IntoPy<T> for stewart_core::Result<T> {
    fn py_err(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_pyerr(py, &e))
    }
}
