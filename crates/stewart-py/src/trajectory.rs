//! `stewart.Trajectory` and `stewart.JointReference`.

use nalgebra::Vector6;
use numpy::PyArray1;
use pyo3::prelude::*;
use stewart_core::{HermiteTrajectory, JointReference, SampledTrajectory, Trajectory};

use crate::classes::{PyJointReference, PyPlatform, PyTrajectory};
use crate::convert::*;
use crate::errors::IntoPy;
use crate::params::{kwargs, params_to_json, params_to_py};
use pyo3::types::{PyDict, PyList};

#[pymethods]
impl PyJointReference {
    #[new]
    fn new(q: &Bound<'_, PyAny>, qd: &Bound<'_, PyAny>, qdd: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(PyJointReference {
            inner: JointReference {
                q: vec6(q, "q")?,
                qd: vec6(qd, "qd")?,
                qdd: vec6(qdd, "qdd")?,
            },
        })
    }
    /// Desired leg lengths (m).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.inner.q)
    }
    /// Desired leg rates (m/s).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.inner.qd)
    }
    /// Desired leg accelerations (m/s²).
    #[getter]
    fn qdd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.inner.qdd)
    }
    fn __repr__(&self) -> String {
        format!("JointReference(q={:?})", self.inner.q.as_slice())
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let bytes = stewart_core::registry::to_bytes(&self.inner);
        crate::pickle::reduce(py, "joint_reference", &bytes, None)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyJointReference>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }
}

impl PyJointReference {
    /// A `JointReference`, or a tuple `(q, qd, qdd)`.
    pub fn from_any(obj: &Bound<'_, PyAny>) -> PyResult<JointReference> {
        if let Ok(r) = obj.cast::<PyJointReference>() {
            return Ok(r.get().inner);
        }
        let (q, qd, qdd): (Bound<'_, PyAny>, Bound<'_, PyAny>, Bound<'_, PyAny>) =
            obj.extract().map_err(|_| {
                input_error(
                    obj.py(),
                    "reference",
                    "expected a JointReference or a tuple (q, qd, qdd)",
                )
            })?;
        Ok(JointReference {
            q: vec6(&q, "reference.q")?,
            qd: vec6(&qd, "reference.qd")?,
            qdd: vec6(&qdd, "reference.qdd")?,
        })
    }
}

/// A home pose from `name`: a `Platform` (its home pose), six values, or the default
/// platform's home when absent.
fn home_or(p: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Vector6<f64>> {
    if let Some(platform) = p.and_then(|p| p.cast::<PyPlatform>().ok()) {
        return Ok(platform.borrow().inner.home_pose);
    }
    Ok(opt_vec6(p, name)?.unwrap_or(stewart_core::Platform::default().home_pose))
}

#[pymethods]
impl PyTrajectory {
    /// Kane's transition (the paper's eq. 5, cycloidal) from `start` at `t0` to `end` at `tf`.
    #[staticmethod]
    #[pyo3(
        signature = (start, end, t0=None, tf=None),
        text_signature = "(start, end, t0=0.0, tf=1.0)"
    )]
    fn kane(
        py: Python<'_>,
        start: &Bound<'_, PyAny>,
        end: &Bound<'_, PyAny>,
        t0: Option<&Bound<'_, PyAny>>,
        tf: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let t0 = opt_finite(t0, "t0")?.unwrap_or(0.0);
        let tf = opt_finite(tf, "tf")?.unwrap_or(1.0);
        let t = Trajectory::kane(vec6(start, "start")?, vec6(end, "end")?, t0, tf).py_err(py)?;
        Ok(PyTrajectory { inner: t })
    }

    /// A constant pose (a set point).
    #[staticmethod]
    fn hold(pose: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(PyTrajectory {
            inner: Trajectory::Hold(vec6(pose, "pose")?),
        })
    }

    /// `x(t) = base + a t − b sin(omega t)` per pose coordinate (m, rad; `omega` in rad/s,
    /// default π). Mind the minus sign: for a heave that starts upwards by 2 cm,
    /// `z = z0 + 0.02 sin(omega t)`, pass `b = [0, 0, -0.02, 0, 0, 0]`. With `a = b omega` the
    /// trajectory starts at rest (the paper's Case 2 law); otherwise it starts at the rate
    /// `a − b omega`, and the plant starts on the reference only if the run starts there.
    #[staticmethod]
    #[pyo3(
        signature = (base, a, b, omega=None),
        text_signature = "(base, a, b, omega=3.141592653589793)"
    )]
    fn ramp_sine(
        py: Python<'_>,
        base: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        omega: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let omega = opt_finite(omega, "omega")?.unwrap_or(std::f64::consts::PI);
        let t = Trajectory::ramp_sine(vec6(base, "base")?, vec6(a, "a")?, vec6(b, "b")?, omega)
            .py_err(py)?;
        Ok(PyTrajectory { inner: t })
    }

    /// `x(t) = offset + amplitude sin(2π frequency t + phase)` per pose coordinate: each of
    /// `amplitude` (m, rad), `frequency` (Hz, >= 0) and `phase` (rad) a number for all six
    /// coordinates or six values; `offset` (6,) is the pose the motion is about: six values or
    /// a `Platform` (its home pose); `home` says the same (give one of the two). Without either
    /// it is the default platform's home pose.
    #[staticmethod]
    #[pyo3(signature = (amplitude, frequency, phase=None, offset=None, *, home=None))]
    fn per_axis_sine(
        py: Python<'_>,
        amplitude: &Bound<'_, PyAny>,
        frequency: &Bound<'_, PyAny>,
        phase: Option<&Bound<'_, PyAny>>,
        offset: Option<&Bound<'_, PyAny>>,
        home: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let phase = match phase {
            Some(p) if !p.is_none() => per_leg(p, "phase")?,
            _ => Vector6::zeros(),
        };
        let given = |x: Option<&Bound<'_, PyAny>>| x.is_some_and(|x| !x.is_none());
        let centre = match (given(offset), given(home)) {
            (true, true) => {
                return Err(input_error(py, "home", "give `offset` or `home`, not both"));
            }
            (true, false) => home_or(offset, "offset")?,
            _ => home_or(home, "home")?,
        };
        let t = Trajectory::per_axis_sine(
            centre,
            per_leg(amplitude, "amplitude")?,
            per_leg(frequency, "frequency")?,
            phase,
        )
        .py_err(py)?;
        Ok(PyTrajectory { inner: t })
    }

    /// The sum of trajectories: poses, rates and accelerations added coordinate by
    /// coordinate (e.g. `hold(home) + per_axis_sine(..., offset=zeros)`). Also `a + b`.
    #[staticmethod]
    fn sum(py: Python<'_>, terms: &Bound<'_, PyAny>) -> PyResult<Self> {
        let list = trajectories(terms, "terms")?;
        Ok(PyTrajectory {
            inner: Trajectory::sum(list).py_err(py)?,
        })
    }

    fn __add__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        let o = other.cast::<PyTrajectory>().map_err(|_| {
            input_error(
                py,
                "other",
                "only a Trajectory can be added to a Trajectory",
            )
        })?;
        Ok(PyTrajectory {
            inner: Trajectory::sum(vec![self.inner.clone(), o.get().inner.clone()]).py_err(py)?,
        })
    }

    /// `segments[0]` until `switch_times[0]`, then `segments[1]`, …: every segment runs on the
    /// global time and must meet the previous one's pose at its switching time (rates may
    /// jump); one switching time fewer than segments, strictly increasing.
    #[staticmethod]
    fn sequence(
        py: Python<'_>,
        segments: &Bound<'_, PyAny>,
        switch_times: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let list = trajectories(segments, "segments")?;
        let (t, shape) = floats(switch_times, "switch_times")?;
        if shape.len() != 1 {
            return Err(input_error(
                py,
                "switch_times",
                format!("expected a 1-D array, got shape {shape:?}"),
            ));
        }
        Ok(PyTrajectory {
            inner: Trajectory::sequence(list, t).py_err(py)?,
        })
    }

    /// Poses `(N, 6)` at strictly increasing `times` `(N,)` with their rates `(N, 6)` and,
    /// optionally, accelerations `(N, 6)`: a cubic Hermite spline through poses and rates, or a
    /// quintic one through all three. The end poses are held at rest outside the span.
    #[staticmethod]
    #[pyo3(signature = (times, poses, rates, accels=None))]
    fn hermite(
        py: Python<'_>,
        times: &Bound<'_, PyAny>,
        poses: &Bound<'_, PyAny>,
        rates: &Bound<'_, PyAny>,
        accels: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (t, batched) = crate::convert::times(times, "times")?;
        if !batched {
            return Err(input_error(py, "times", "expected a 1-D array"));
        }
        let accels = match accels {
            Some(a) if !a.is_none() => Some(batch6(a, "accels")?.0),
            _ => None,
        };
        let h = HermiteTrajectory::new(
            t,
            batch6(poses, "poses")?.0,
            batch6(rates, "rates")?.0,
            accels,
        )
        .py_err(py)?;
        Ok(PyTrajectory {
            inner: Trajectory::Hermite(h),
        })
    }

    /// A trajectory from a Python function, called once per control tick before the run:
    /// `f(t)` at `t = k / rate` for `k = 0 … duration · rate` (a whole number of ticks) returns
    /// a pose (6,) — interpolated by a natural cubic spline — or `(pose, rate)` or
    /// `(pose, rate, accel)` — interpolated by a cubic or quintic Hermite spline. Between the
    /// ticks and for the derivatives the spline is used; `f` is never called during a run.
    /// `rate=None` is `stewart.DEFAULT_CONTROL_RATE`.
    #[staticmethod]
    #[pyo3(signature = (f, duration, rate=None))]
    fn from_function(
        py: Python<'_>,
        f: &Bound<'_, PyAny>,
        duration: &Bound<'_, PyAny>,
        rate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        if !f.is_callable() {
            return Err(input_error(py, "f", "must be callable as f(t)"));
        }
        let duration = finite(duration, "duration")?;
        let rate = opt_finite(rate, "rate")?.unwrap_or(stewart_core::defaults::CONTROL_RATE);
        if rate <= 0.0 {
            return Err(input_error(
                py,
                "rate",
                format!("{rate} Hz must be positive"),
            ));
        }
        let ticks = stewart_core::simulator::whole_periods(duration, 1.0 / rate).py_err(py)?;
        let times: Vec<f64> = (0..=ticks).map(|k| k as f64 / rate).collect();
        let (mut poses, mut rates, mut accels) = (Vec::new(), Vec::new(), Vec::new());
        let mut arity = None;
        for &t in &times {
            let out = f.call1((t,))?;
            let name = format!("f({t})");
            let parts: Vec<Bound<'_, PyAny>> = match out.cast::<pyo3::types::PyTuple>() {
                Ok(tuple) => tuple.iter().collect(),
                Err(_) => vec![out.clone()],
            };
            if !(1..=3).contains(&parts.len()) || *arity.get_or_insert(parts.len()) != parts.len() {
                return Err(input_error(
                    py,
                    &name,
                    "must return a pose (6,), or (pose, rate) or (pose, rate, accel), the same \
                     at every time",
                ));
            }
            poses.push(vec6(&parts[0], &format!("{name} pose"))?);
            if parts.len() > 1 {
                rates.push(vec6(&parts[1], &format!("{name} rate"))?);
            }
            if parts.len() > 2 {
                accels.push(vec6(&parts[2], &format!("{name} accel"))?);
            }
        }
        let inner = match arity {
            Some(1) => Trajectory::Sampled(SampledTrajectory::new(times, poses).py_err(py)?),
            Some(2) => {
                Trajectory::Hermite(HermiteTrajectory::new(times, poses, rates, None).py_err(py)?)
            }
            _ => Trajectory::Hermite(
                HermiteTrajectory::new(times, poses, rates, Some(accels)).py_err(py)?,
            ),
        };
        Ok(PyTrajectory { inner })
    }

    /// Poses sampled at strictly increasing `times` `(N,)`, `poses` `(N, 6)`, interpolated by a
    /// natural cubic spline; the end poses are held outside the sampled span.
    #[staticmethod]
    fn sampled(
        py: Python<'_>,
        times: &Bound<'_, PyAny>,
        poses: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let (t, batched) = crate::convert::times(times, "times")?;
        if !batched {
            return Err(input_error(py, "times", "expected a 1-D array"));
        }
        let (p, _) = batch6(poses, "poses")?;
        let s = SampledTrajectory::new(t, p).py_err(py)?;
        Ok(PyTrajectory {
            inner: Trajectory::Sampled(s),
        })
    }

    /// The paper's Case 2 time law as printed, as offsets from `home`: a `Platform` (its home
    /// pose) or six values (default: the default platform's home pose).
    #[staticmethod]
    #[pyo3(signature = (home=None))]
    fn case2_printed(home: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(PyTrajectory {
            inner: Trajectory::case2_printed(&home_or(home, "home")?),
        })
    }

    /// The exact Kane law that Case 2 rounds: a transition to `home + 2A` over 2 s (`home` as
    /// for `case2_printed`).
    #[staticmethod]
    #[pyo3(signature = (home=None))]
    fn case2_kane(home: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(PyTrajectory {
            inner: Trajectory::case2_kane(&home_or(home, "home")?),
        })
    }

    /// `(pose, rate, accel)` at time `t` (s): pose-space values and their first two time
    /// derivatives (Euler-angle rates, not `w`). Arrays `(N, 6)` for a 1-D `t`.
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (ts, batched) = times(t, "t")?;
        let s = self.samples(py, &ts)?;
        let f = |g: fn(&stewart_core::PoseSample) -> Vector6<f64>| {
            let rows: Vec<_> = s.iter().map(g).collect();
            py_batch(py, &rows, batched)
        };
        Ok((f(|x| x.pose), f(|x| x.rate), f(|x| x.accel)))
    }

    /// `(pose, twist, accel)` at `t`: the pose with the twist `[v; w]` and `[v̇; ẇ]` in B.
    fn task<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (ts, batched) = times(t, "t")?;
        let s = self.samples(py, &ts)?;
        let pose: Vec<_> = s.iter().map(|x| x.pose).collect();
        let task: Vec<_> = s.iter().map(|x| x.to_task()).collect();
        let tw: Vec<_> = task.iter().map(|x| x.twist).collect();
        let ac: Vec<_> = task.iter().map(|x| x.accel).collect();
        Ok((
            py_batch(py, &pose, batched),
            py_batch(py, &tw, batched),
            py_batch(py, &ac, batched),
        ))
    }

    /// The desired leg lengths, rates and accelerations at time `t` on `platform`.
    fn joint_reference(
        &self,
        py: Python<'_>,
        platform: &PyPlatform,
        t: &Bound<'_, PyAny>,
    ) -> PyResult<PyJointReference> {
        let t = finite(t, "t")?;
        let s = self.samples(py, &[t])?;
        let r = platform.inner.joint_reference(&s[0]).py_err(py)?;
        let parts = [r.q.as_slice(), r.qd.as_slice(), r.qdd.as_slice()];
        if !parts.iter().all(|v| v.iter().all(|x| x.is_finite())) {
            finite_output(py, &parts.concat(), || {
                (
                    "Trajectory.joint_reference".to_string(),
                    format!("`t` = {t}"),
                )
            })?;
        }
        Ok(PyJointReference { inner: r })
    }

    /// `(q, qd, qdd)` as `(N, 6)` arrays at the times `(N,)`.
    fn joint_references<'py>(
        &self,
        py: Python<'py>,
        platform: &PyPlatform,
        times: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (ts, _) = crate::convert::times(times, "times")?;
        let refs: stewart_core::Result<Vec<_>> = py.detach(|| {
            ts.iter()
                .map(|&t| platform.inner.joint_reference(&self.inner.sample(t)))
                .collect()
        });
        let refs = refs.py_err(py)?;
        for (r, t) in refs.iter().zip(&ts) {
            let parts = [r.q.as_slice(), r.qd.as_slice(), r.qdd.as_slice()];
            if !parts.iter().all(|v| v.iter().all(|x| x.is_finite())) {
                finite_output(py, &parts.concat(), || {
                    (
                        "Trajectory.joint_references".to_string(),
                        format!("`times` entry {t}"),
                    )
                })?;
            }
        }
        let pick = |g: fn(&JointReference) -> Vector6<f64>| {
            let rows: Vec<_> = refs.iter().map(g).collect();
            py_rows(py, &rows).into_any()
        };
        Ok((pick(|r| r.q), pick(|r| r.qd), pick(|r| r.qdd)))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let bytes = stewart_core::registry::to_bytes(&self.inner);
        crate::pickle::reduce(py, "trajectory", &bytes, None)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyTrajectory>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        match &self.inner {
            Trajectory::Sum(t) => format!("Trajectory.sum(<{} terms>)", t.len()),
            t => format!("Trajectory.{}(...)", t.kind()),
        }
    }

    /// The kind's name (`"kane"`, `"sum"`, ...; `case2_printed` is a `ramp_sine`).
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind()
    }

    /// What the trajectory is, as plain values: `kind` and the constructor's arguments
    /// (poses as lists, times in s). Saved with a result's metadata.
    #[getter]
    fn description<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::params::json_to_py(py, &self.inner.describe())
    }

    /// The trajectory of a registered kind from its parameters as keywords
    /// (`Trajectory.kinds()` lists them with their units and defaults): for example
    /// `Trajectory.build("kane", start=home, end=target, tf=2.0)`.
    #[staticmethod]
    #[pyo3(signature = (kind, /, **params))]
    fn build(py: Python<'_>, kind: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let k = stewart_core::trajectory_kind(kind).py_err(py)?;
        let items = kwargs(params)?;
        let refs: Vec<(&str, Option<&Bound<'_, PyAny>>)> =
            items.iter().map(|(k, v)| (k.as_str(), Some(v))).collect();
        let to_json = |t: &Bound<'_, PyAny>, name: &str| -> PyResult<serde_json::Value> {
            let t = t
                .cast::<PyTrajectory>()
                .map_err(|_| input_error(py, name, "is not a Trajectory"))?;
            serde_json::to_value(&t.get().inner).map_err(|e| input_error(py, name, e))
        };
        let json = params_to_json(py, k.name, k.params, &refs, &to_json)?;
        Ok(PyTrajectory {
            inner: k.build(&json).py_err(py)?,
        })
    }

    /// The trajectory kinds of the registry: for each, a dict with its `name`, `summary` and
    /// `params` (each a dict of `name`, `unit`, `shape`, `required`, `default`, `doc`).
    #[staticmethod]
    fn kinds(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
        let list = PyList::empty(py);
        for k in stewart_core::TRAJECTORIES {
            let d = PyDict::new(py);
            d.set_item("name", k.name)?;
            d.set_item("summary", k.summary)?;
            d.set_item("params", params_to_py(py, k.params)?)?;
            list.append(d)?;
        }
        Ok(list)
    }
}

impl PyTrajectory {
    /// Samples at the times, refusing a non-finite result (finite inputs that overflow).
    fn samples(&self, py: Python<'_>, ts: &[f64]) -> PyResult<Vec<stewart_core::PoseSample>> {
        let s: Vec<_> = ts.iter().map(|&t| self.inner.sample(t)).collect();
        for (x, t) in s.iter().zip(ts) {
            let parts = [x.pose.as_slice(), x.rate.as_slice(), x.accel.as_slice()];
            if !parts.iter().all(|v| v.iter().all(|x| x.is_finite())) {
                finite_output(py, &parts.concat(), || {
                    ("Trajectory.sample".to_string(), format!("`t` = {t}"))
                })?;
            }
        }
        Ok(s)
    }
}

/// A list of trajectories.
fn trajectories(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Trajectory>> {
    let py = obj.py();
    let items: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .map_err(|_| input_error(py, name, "expected a list of Trajectory"))?
        .collect::<PyResult<_>>()?;
    items
        .iter()
        .enumerate()
        .map(|(k, t)| {
            t.cast::<PyTrajectory>()
                .map(|t| t.get().inner.clone())
                .map_err(|_| input_error(py, &format!("{name}[{k}]"), "is not a Trajectory"))
        })
        .collect()
}
