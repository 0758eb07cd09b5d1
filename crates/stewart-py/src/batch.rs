//! `stewart._core.simulate_batch`: many runs on a rayon pool with the GIL released (each
//! run's result converted by `crate::result`).

use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use stewart_core::{run_batch, BatchControl, Case, CaseOutcome, RunSummary};

use crate::classes::{PyController, PyPlatform, PyRunOptions, PyTrajectory};
use crate::convert::*;
use crate::errors::prefixed_pyerr;
use crate::options::resolve;
use crate::result::{result_to_py, summary_dict, RunOutcome};

/// A core case from a dict with `platform`, `trajectory`, `controller`, `options` (a
/// `RunOptions` or None) and any further run options by name, applied on `options` and
/// checked once; errors name `cases[i].key`.
fn case_from_dict(py: Python<'_>, i: usize, d: &Bound<'_, PyDict>) -> PyResult<(Case, f64)> {
    let name = |key: &str| format!("cases[{i}].{key}");
    let prefix = format!("cases[{i}]");
    fn typed<'py, T: pyo3::PyClass>(
        py: Python<'py>,
        v: Option<Bound<'py, PyAny>>,
        what: &str,
        class: &str,
    ) -> PyResult<Bound<'py, T>> {
        let v = v
            .filter(|v| !v.is_none())
            .ok_or_else(|| input_error(py, what, "missing; it is required"))?;
        v.cast::<T>().cloned().map_err(|_| {
            input_error(
                py,
                what,
                format!(
                    "expected a stewart.{class}, got {}",
                    v.get_type()
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_default()
                ),
            )
        })
    }
    let mut parts: [Option<Bound<'_, PyAny>>; 4] = [None, None, None, None];
    let mut changes = Vec::new();
    for (k, v) in d.iter() {
        let k: String = k
            .extract()
            .map_err(|_| input_error(py, &prefix, "keys must be strings"))?;
        match k.as_str() {
            "platform" => parts[0] = Some(v),
            "trajectory" => parts[1] = Some(v),
            "controller" => parts[2] = Some(v),
            "options" => parts[3] = Some(v),
            _ => changes.push((k, v)),
        }
    }
    let [platform, trajectory, controller, options] = parts;
    let platform = typed::<PyPlatform>(py, platform, &name("platform"), "Platform")?
        .get()
        .inner
        .clone();
    let trajectory = typed::<PyTrajectory>(py, trajectory, &name("trajectory"), "Trajectory")?
        .get()
        .inner
        .clone();
    let law = typed::<PyController>(py, controller, &name("controller"), "Controller")?
        .borrow()
        .law
        .clone();
    let base = match options.filter(|o| !o.is_none()) {
        None => None,
        Some(o) => Some(typed::<PyRunOptions>(
            py,
            Some(o),
            &name("options"),
            "RunOptions",
        )?),
    };
    let options = resolve(
        py,
        base.as_ref().map(|b| b.get()),
        changes,
        &format!("{prefix}."),
    )?
    .inner;
    let duration = options.duration;
    let case = Case {
        platform,
        trajectory,
        controller: law.into_boxed(),
        options,
    };
    case.validate()
        .map_err(|e| prefixed_pyerr(py, &prefix, crate::errors::to_pyerr(py, &e)))?;
    Ok((case, duration))
}

/// Runs `cases` (dicts of `simulate`'s arguments, with `record`, `record_every` and
/// `summary_window`) on `threads` threads (default: one per core) with the GIL released, and
/// returns one `(arrays, status, summary)` per case in input order. Every case is checked
/// before any runs; an error names the case's index and the argument. `progress(done, total)`
/// is called from the calling thread as cases finish. Ctrl-C (or a `progress` that raises)
/// cancels the batch within `poll` s plus 50 ticks and raises with the outcomes so far in the
/// exception's `results` attribute.
#[pyfunction]
#[pyo3(signature = (cases, threads=None, progress=None, check_signals=true, poll=0.02))]
pub fn simulate_batch<'py>(
    py: Python<'py>,
    cases: &Bound<'py, PyAny>,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
    check_signals: bool,
    poll: f64,
) -> PyResult<Bound<'py, PyList>> {
    if threads == Some(0) {
        return Err(input_error(
            py,
            "threads",
            "0; give at least 1 (or None for all cores)",
        ));
    }
    if !(poll.is_finite() && poll > 0.0 && poll <= 1.0) {
        return Err(input_error(
            py,
            "poll",
            format!("{poll} must be in (0, 1] s"),
        ));
    }
    let mut core_cases = Vec::new();
    let mut durations = Vec::new();
    for (i, item) in cases.try_iter()?.enumerate() {
        let item = item?;
        let d = item.cast::<PyDict>().map_err(|_| {
            input_error(
                py,
                &format!("cases[{i}]"),
                "expected a dict of simulate's arguments",
            )
        })?;
        let (c, duration) = case_from_dict(py, i, d)?;
        core_cases.push(c);
        durations.push(duration);
    }
    let total = core_cases.len();
    let control = BatchControl::new();
    let mut pending: Option<PyErr> = None;
    let poll = Duration::from_secs_f64(poll);
    let outcomes = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel::<()>();
            let cases = &mut core_cases;
            let control = &control;
            let worker = s.spawn(move || {
                let out = run_batch(cases, threads.unwrap_or(0), control);
                let _ = tx.send(());
                out
            });
            let mut reported = usize::MAX;
            while let Err(mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(poll) {
                if !check_signals && progress.is_none() {
                    continue;
                }
                Python::attach(|py| {
                    if check_signals && pending.is_none() {
                        if let Err(e) = py.check_signals() {
                            pending = Some(e);
                            control.cancel();
                        }
                    }
                    let done = control.done();
                    if let (Some(cb), None) = (&progress, &pending) {
                        if done != reported {
                            reported = done;
                            if let Err(e) = cb.call1(py, (done, total)) {
                                pending = Some(e);
                                control.cancel();
                            }
                        }
                    }
                });
            }
            worker.join()
        })
    });
    let outcomes = match outcomes {
        Ok(Ok(o)) => o,
        Ok(Err(e)) => return Err(crate::errors::to_pyerr(py, &e)),
        Err(_) => {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(
                "the batch's thread pool panicked",
            ))
        }
    };
    let list = PyList::empty(py);
    for (o, duration) in outcomes.into_iter().zip(durations) {
        let item = match o {
            CaseOutcome::Ran(r) => {
                let (a, s, m) = result_to_py(py, *r, duration)?;
                PyTuple::new(
                    py,
                    [a.into_any(), s.into_pyobject(py)?.into_any(), m.into_any()],
                )?
            }
            CaseOutcome::Failed(reason) => failed(py, "failed", reason)?,
            CaseOutcome::NotRun => failed(py, "not_run", "the batch was cancelled first".into())?,
        };
        list.append(item)?;
    }
    if let Some(e) = pending {
        if let Some(progress) = &progress {
            let _ = progress.call1(py, (control.done(), total));
        }
        e.value(py).setattr("results", &list)?;
        return Err(e);
    }
    if let Some(progress) = &progress {
        progress.call1(py, (total, total))?;
    }
    Ok(list)
}

fn failed<'py>(py: Python<'py>, kind: &str, reason: String) -> PyResult<Bound<'py, PyTuple>> {
    let status: RunOutcome<'py> = (kind.to_string(), f64::NAN, None, reason);
    PyTuple::new(
        py,
        [
            py.None().into_bound(py),
            status.into_pyobject(py)?.into_any(),
            summary_dict(py, &RunSummary::default())?.into_any(),
        ],
    )
}
