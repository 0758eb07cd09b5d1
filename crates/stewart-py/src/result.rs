//! A run's result as Python values: the record's arrays, how the run ended and the summary,
//! shared by `simulate`, the batch and the HIL session so that the three name and shape
//! them alike. Below every module that runs something; it uses only `convert` and `errors`.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stewart_core::{RunStatus, RunSummary as Summary, SimResult};

use crate::convert::rows_into_py;
use crate::errors::event_object;

/// How a run ended: `(kind, time, event, message)`, kind `completed`, `stopped`,
/// `interrupted`, or in a batch `failed` or `not_run`; `event` a `stewart.events.Event`
/// (None unless stopped) and `message` the error's text (empty unless stopped or failed).
pub type RunOutcome<'py> = (String, f64, Option<Bound<'py, PyAny>>, String);

/// The summary metrics as a dict.
pub fn summary_dict<'py>(py: Python<'py>, s: &Summary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("ticks", s.ticks)?;
    d.set_item("window_ticks", s.window_ticks)?;
    d.set_item("max_joint_error", s.max_joint_error)?;
    d.set_item("rms_joint_error", s.rms_joint_error)?;
    d.set_item("max_position_error", s.max_position_error)?;
    d.set_item("max_orientation_error", s.max_orientation_error)?;
    d.set_item("max_force", s.max_force)?;
    d.set_item("max_current", s.max_current)?;
    d.set_item("max_voltage", s.max_voltage)?;
    d.set_item("time_at_voltage_limit", s.time_at_voltage_limit)?;
    d.set_item("time_at_current_limit", s.time_at_current_limit)?;
    d.set_item("end_stop_contacts", s.end_stop_contacts)?;
    Ok(d)
}

/// The record's arrays as NumPy arrays: every per-tick column of `r` (empty with
/// `record="summary"`), without the contacts. The columns move into the arrays (no copy) and
/// `r` keeps empty ones. Shared by `simulate`, the batch and the HIL session, so that the
/// three name and shape their arrays alike.
pub fn record_dict<'py>(py: Python<'py>, r: &mut SimResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time", PyArray1::from_vec(py, std::mem::take(&mut r.time)))?;
    for (name, rows) in [
        ("pose", &mut r.pose),
        ("twist", &mut r.twist),
        ("pose_desired", &mut r.pose_desired),
        ("pose_measured", &mut r.pose_measured),
        ("q_desired", &mut r.q_desired),
        ("qd_desired", &mut r.qd_desired),
        ("qdd_desired", &mut r.qdd_desired),
        ("q", &mut r.q),
        ("qd", &mut r.qd),
        ("q_measured", &mut r.q_measured),
        ("qd_measured", &mut r.qd_measured),
        ("force", &mut r.force),
        ("current", &mut r.current),
        ("voltage", &mut r.voltage),
        ("disturbance", &mut r.disturbance),
    ] {
        d.set_item(name, rows_into_py(py, std::mem::take(rows)))?;
    }
    for (name, v) in [
        ("position_error", &mut r.position_error),
        ("orientation_error", &mut r.orientation_error),
        ("energy", &mut r.energy),
        ("actuator_energy", &mut r.actuator_energy),
        ("lyapunov", &mut r.lyapunov),
    ] {
        d.set_item(name, PyArray1::from_vec(py, std::mem::take(v)))?;
    }
    // An adaptive law's estimate per tick, (rows, n).
    let n = r.estimate_names.len();
    if let Some(rows) = r.theta_hat.len().checked_div(n) {
        let flat = std::mem::take(&mut r.theta_hat);
        let arr = PyArray1::from_vec(py, flat).reshape([rows, n])?;
        d.set_item("theta_hat", arr)?;
    }
    Ok(d)
}

/// How a run ended, as `(kind, time, event, message)`: `t_end` is the time of a completed
/// run and `interrupted` the message of an interrupted one.
pub fn run_outcome<'py>(
    py: Python<'py>,
    status: Option<&RunStatus>,
    t_end: f64,
    interrupted: String,
) -> PyResult<RunOutcome<'py>> {
    Ok(match status.unwrap_or(&RunStatus::Completed) {
        RunStatus::Completed => ("completed".to_string(), t_end, None, String::new()),
        RunStatus::Stopped { time, event } => {
            let message = stewart_core::Error::Simulation {
                time: *time,
                event: event.clone(),
            }
            .to_string();
            let object = event_object(py, *time, event)?;
            ("stopped".to_string(), *time, Some(object), message)
        }
        RunStatus::Interrupted { time } => ("interrupted".to_string(), *time, None, interrupted),
    })
}

/// `(arrays, status, summary)` of a run: the record's arrays (empty with `record="summary"`)
/// and its contacts, how it ended, and the summary metrics.
pub fn result_to_py<'py>(
    py: Python<'py>,
    mut r: SimResult,
    duration: f64,
) -> PyResult<(Bound<'py, PyDict>, RunOutcome<'py>, Bound<'py, PyDict>)> {
    let summary = summary_dict(py, &r.summary)?;
    let d = record_dict(py, &mut r)?;
    d.set_item("contacts", contact_events(py, &r.contacts)?)?;
    let status = run_outcome(py, r.status.as_ref(), duration, String::new())?;
    Ok((d, status, summary))
}

/// The end-stop contacts as `stewart.events.Event` objects.
pub fn contact_events<'py>(
    py: Python<'py>,
    contacts: &[stewart_core::Contact],
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    contacts
        .iter()
        .map(|c| event_object(py, c.time, &c.event()))
        .collect()
}
