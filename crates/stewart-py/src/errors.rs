//! Raising the exception classes of `stewart.errors` from Rust.
//!
//! The tree is defined in Python (so it can be documented, subclassed and pickled like any
//! Python exception). The classes are looked up once, when the extension module is imported
//! ([`init`]): a class missing there fails the import instead of turning later errors into
//! something else, and a binding names a class by the [`Exc`] enum, so a misspelt name does
//! not compile.

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyType};

/// The exception classes of `stewart.errors`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exc {
    Stewart,
    Input,
    Parameter,
    UnreachablePose,
    Singularity,
    Convergence,
    Simulation,
}

impl Exc {
    const ALL: [Exc; 7] = [
        Exc::Stewart,
        Exc::Input,
        Exc::Parameter,
        Exc::UnreachablePose,
        Exc::Singularity,
        Exc::Convergence,
        Exc::Simulation,
    ];

    /// The class's name in `stewart.errors`.
    pub fn class_name(self) -> &'static str {
        match self {
            Exc::Stewart => "StewartError",
            Exc::Input => "InputError",
            Exc::Parameter => "ParameterError",
            Exc::UnreachablePose => "UnreachablePoseError",
            Exc::Singularity => "SingularityError",
            Exc::Convergence => "ConvergenceError",
            Exc::Simulation => "SimulationError",
        }
    }
}

static CLASSES: PyOnceLock<Vec<Py<PyType>>> = PyOnceLock::new();

/// Imports `stewart.errors` and resolves every class of [`Exc`], checking that each derives
/// from `StewartError`. Called once from the module's initialisation.
pub fn init(py: Python<'_>) -> PyResult<()> {
    CLASSES.get_or_try_init(py, || -> PyResult<Vec<Py<PyType>>> {
        let module = py.import("stewart.errors")?;
        let base = module.getattr("StewartError")?.cast_into::<PyType>()?;
        Exc::ALL
            .iter()
            .map(|e| {
                let class = module.getattr(e.class_name())?.cast_into::<PyType>()?;
                if !class.is_subclass(&base)? {
                    return Err(pyo3::exceptions::PyImportError::new_err(format!(
                        "stewart.errors.{} does not derive from StewartError",
                        e.class_name()
                    )));
                }
                Ok(class.unbind())
            })
            .collect()
    })?;
    Ok(())
}

fn class<'py>(py: Python<'py>, exc: Exc) -> PyResult<Bound<'py, PyType>> {
    init(py)?;
    let classes = CLASSES.get(py).expect("initialised above");
    let i = Exc::ALL
        .iter()
        .position(|e| *e == exc)
        .expect("every Exc is in ALL");
    Ok(classes[i].bind(py).clone())
}

/// An instance of `stewart.errors.<exc>(msg)` as a `PyErr`. Should the class fail to build
/// (it cannot once the module imported), that failure is raised instead.
pub fn raise(py: Python<'_>, exc: Exc, msg: String) -> PyErr {
    match class(py, exc).and_then(|c| c.call1((msg,))) {
        Ok(value) => PyErr::from_value(value),
        Err(e) => e,
    }
}

/// The Python exception for a core error: one mapping for every binding.
pub fn to_pyerr(py: Python<'_>, e: &stewart_core::Error) -> PyErr {
    use stewart_core::Error as E;
    let class = match e {
        E::Parameter { .. } => Exc::Parameter,
        E::InvalidInput { .. } => Exc::Input,
        E::UnreachablePose { .. } => Exc::UnreachablePose,
        E::Singular { .. } => Exc::Singularity,
        E::ForwardKinematics { .. } => Exc::Convergence,
        E::Simulation { time, event } => {
            return simulation_error(py, e.to_string(), *time, event);
        }
        _ => Exc::Stewart,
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
        Ev::ModelFailed { cause } | Ev::NonFiniteSignal { cause, .. } => {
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
    let built = class(py, Exc::Simulation).and_then(|cls| {
        let kwargs = PyDict::new(py);
        kwargs.set_item("time", time)?;
        kwargs.set_item("leg", event.leg())?;
        kwargs.set_item("reason", event.to_string())?;
        kwargs.set_item("event", event_object(py, time, event)?)?;
        cls.call((message.as_str(),), Some(&kwargs))
    });
    match built {
        Ok(v) => PyErr::from_value(v),
        Err(e) => e,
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
