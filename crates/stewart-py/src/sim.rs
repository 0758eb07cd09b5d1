//! `stewart.Plant`, `stewart.Disturbance`, `stewart.Sensors` and the batch `simulate`.

use nalgebra::Vector6;
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stewart_core::{CommandKind, Disturbance, Plant, Pose, RateSource, SensorOptions};

use crate::classes::{
    PyController, PyDisturbance, PyJointReference, PyMeasurement, PyPlatform, PyRunOptions,
    PySensors, PyTrajectory,
};
use crate::convert::*;
use crate::errors::IntoPy;
use crate::options::{pairs, resolve};
use crate::result::{contact_events, result_to_py, RunOutcome};

#[pymethods]
impl PyDisturbance {
    /// A step `d(t) = amplitude` for `t ≥ time` (N per leg; a number for all legs). The paper's
    /// "unit step" is `step(0.0, 1.0)`. Put `time` on a control tick.
    #[staticmethod]
    #[pyo3(
        signature = (time=None, amplitude=None),
        text_signature = "(time=0.0, amplitude=None)"
    )]
    fn step(
        py: Python<'_>,
        time: Option<&Bound<'_, PyAny>>,
        amplitude: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let time = opt_finite(time, "time")?.unwrap_or(0.0);
        let a = match amplitude {
            Some(a) => per_leg(a, "amplitude")?,
            None => Vector6::repeat(1.0),
        };
        Ok(PyDisturbance {
            inner: Disturbance::step(time, a).py_err(py)?,
        })
    }

    /// Samples `values` `(N, 6)` (N) at `times` `(N,)` (s), each held until the next.
    #[staticmethod]
    fn series(
        py: Python<'_>,
        times: &Bound<'_, PyAny>,
        values: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let (t, _) = crate::convert::times(times, "times")?;
        let (v, _) = batch6(values, "values")?;
        Ok(PyDisturbance {
            inner: Disturbance::series(t, v).py_err(py)?,
        })
    }

    /// The disturbance (N per leg) at time `t`.
    fn at<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = finite(t, "t")?;
        Ok(py6(py, &self.inner.at(t, 0.0)))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let bytes = stewart_core::registry::to_bytes(&self.inner);
        crate::pickle::reduce(py, "disturbance", &bytes, None)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyDisturbance>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        disturbance_repr(&self.inner)
    }
}

#[pymethods]
impl PySensors {
    #[new]
    #[pyo3(
        signature = (quantization=None, length_noise=None, rate_noise=None, seed=None, estimate_pose=None, *, bias=None, delay=None, dropout=None, rate_source=None, rate_cutoff=None),
        text_signature = "(quantization=0.0, length_noise=0.0, rate_noise=0.0, seed=0, estimate_pose=False, *, bias=None, delay=0, dropout=0.0, rate_source='true', rate_cutoff=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        quantization: Option<&Bound<'_, PyAny>>,
        length_noise: Option<&Bound<'_, PyAny>>,
        rate_noise: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        estimate_pose: Option<&Bound<'_, PyAny>>,
        bias: Option<&Bound<'_, PyAny>>,
        delay: Option<&Bound<'_, PyAny>>,
        dropout: Option<&Bound<'_, PyAny>>,
        rate_source: Option<&Bound<'_, PyAny>>,
        rate_cutoff: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let estimate_pose = opt_flag(estimate_pose, "estimate_pose", false)?;
        let quantization = opt_finite(quantization, "quantization")?.unwrap_or(0.0);
        let length_noise = opt_finite(length_noise, "length_noise")?.unwrap_or(0.0);
        let rate_noise = opt_finite(rate_noise, "rate_noise")?.unwrap_or(0.0);
        let seed = opt_count(seed, "seed", 0)?.unwrap_or(0);
        let delay = opt_count(delay, "delay", 0)?.unwrap_or(0) as usize;
        let dropout = opt_finite(dropout, "dropout")?.unwrap_or(0.0);
        let rate_cutoff = opt_real(rate_cutoff, "rate_cutoff")?;
        let rate_source = match rate_source {
            Some(r) if !r.is_none() => match r.extract::<String>().ok().as_deref() {
                Some("true") => RateSource::True,
                Some("difference") => RateSource::Difference,
                _ => {
                    return Err(input_error(
                        py,
                        "rate_source",
                        format!(
                            "{}; expected \"true\" or \"difference\"",
                            r.repr().map(|x| x.to_string()).unwrap_or_default()
                        ),
                    ))
                }
            },
            _ => RateSource::True,
        };
        let inner = SensorOptions {
            quantization,
            length_noise,
            rate_noise,
            seed,
            estimate_pose,
            bias: match bias {
                Some(b) if !b.is_none() => per_leg(b, "bias")?,
                _ => Vector6::zeros(),
            },
            delay,
            dropout,
            rate_source,
            rate_cutoff,
        };
        // Every option is checked here, at construction (a plant checks them again).
        inner.validate().py_err(py)?;
        Ok(PySensors { inner })
    }
    /// Bias added to the measured lengths (m, per leg).
    #[getter]
    fn bias<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.inner.bias)
    }
    /// Measurement delay (control ticks).
    #[getter]
    fn delay(&self) -> usize {
        self.inner.delay
    }
    /// Dropout probability per tick.
    #[getter]
    fn dropout(&self) -> f64 {
        self.inner.dropout
    }
    /// `"true"` or `"difference"`.
    #[getter]
    fn rate_source(&self) -> &'static str {
        match self.inner.rate_source {
            RateSource::True => "true",
            RateSource::Difference => "difference",
        }
    }
    /// Cut-off of the difference rates' filter (Hz), or None.
    #[getter]
    fn rate_cutoff(&self) -> Option<f64> {
        self.inner.rate_cutoff
    }
    #[getter]
    fn quantization(&self) -> f64 {
        self.inner.quantization
    }
    #[getter]
    fn length_noise(&self) -> f64 {
        self.inner.length_noise
    }
    #[getter]
    fn rate_noise(&self) -> f64 {
        self.inner.rate_noise
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }
    #[getter]
    fn estimate_pose(&self) -> bool {
        self.inner.estimate_pose
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let bytes = stewart_core::registry::to_bytes(&self.inner);
        crate::pickle::reduce(py, "sensors", &bytes, None)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PySensors>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        sensors_repr(&self.inner)
    }
}

/// The platform as a sampled plant for hardware-in-the-loop style use: `step(command)`
/// advances one control period holding the command (ZOH) and returns the measurement.
///
/// `command` is `"force"` (leg forces, N: applied by ideal actuators, or tracked by the
/// DC motors' own current loop), `"current"` (A) or `"voltage"` (V), DC motors only.
#[pyclass(name = "Plant", module = "stewart._core")]
pub struct PyPlant {
    inner: Plant,
    platform: Py<PyPlatform>,
    options: PyRunOptions,
}

/// The plant's true state at one tick (a snapshot: it does not follow later steps).
#[pyclass(name = "PlantState", module = "stewart._core", frozen)]
pub struct PyPlantState {
    time: f64,
    pose: Vector6<f64>,
    quaternion: [f64; 4],
    twist: Vector6<f64>,
    current: Vector6<f64>,
    q: Vector6<f64>,
    qd: Vector6<f64>,
}

#[pymethods]
impl PyPlantState {
    /// Time of the tick (s).
    #[getter]
    fn time(&self) -> f64 {
        self.time
    }
    /// True pose `[px, py, pz, roll, pitch, yaw]` (m, rad).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.pose)
    }
    /// Orientation as a unit quaternion `[w, x, y, z]` (scalar first), the integrated state.
    #[getter]
    fn quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_vec(self.quaternion.to_vec()).into_pyarray(py)
    }
    /// True twist `[v; w]` in the base frame (m/s, rad/s).
    #[getter]
    fn twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.twist)
    }
    /// Armature currents (A); zeros with ideal actuators.
    #[getter]
    fn current<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.current)
    }
    /// True leg lengths (m).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.q)
    }
    /// True leg rates (m/s).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.qd)
    }
    fn __repr__(&self) -> String {
        format!(
            "PlantState(time={}, pose={:?})",
            self.time,
            self.pose.as_slice()
        )
    }
}

#[pymethods]
impl PyPlant {
    #[new]
    #[pyo3(signature = (platform, command=None, *, options=None, **changes))]
    fn new(
        py: Python<'_>,
        platform: Py<PyPlatform>,
        command: Option<&Bound<'_, PyAny>>,
        options: Option<PyRef<'_, PyRunOptions>>,
        changes: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut changes = pairs(changes)?;
        if let Some(c) = command {
            changes.push(("command".to_string(), c.clone()));
        }
        let options = resolve(py, options.as_deref(), changes, "")?;
        let mut plant = Plant::new(platform.get().inner.clone(), &options.inner).py_err(py)?;
        plant.set_model(options.inner.model.clone()).py_err(py)?;
        Ok(PyPlant {
            inner: plant,
            platform,
            options,
        })
    }

    /// Puts the plant at `pose` (default home) with `twist` (default rest) at time 0 and
    /// returns the first measurement. DC-motor currents start at their gravity-holding values.
    #[pyo3(signature = (pose=None, twist=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        pose: Option<&Bound<'_, PyAny>>,
        twist: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyMeasurement> {
        let x = opt_vec6(pose, "pose")?.unwrap_or(self.inner.platform().home_pose);
        let t = opt_vec6(twist, "twist")?.unwrap_or_else(Vector6::zeros);
        let m = self.inner.reset(&Pose::from_vector(&x), &t).py_err(py)?;
        Ok(self.wrap(py, m))
    }

    /// Advances one control period holding `command` (6,) and returns the measurement at
    /// the next tick. An event raises `SimulationError` with its time and leg; the plant then
    /// keeps its last valid state.
    fn step(&mut self, py: Python<'_>, command: &Bound<'_, PyAny>) -> PyResult<PyMeasurement> {
        let u = vec6(command, "command")?;
        let m = self.inner.step(&u).py_err(py)?;
        Ok(self.wrap(py, m))
    }

    /// A fresh sensor reading now, without advancing time.
    fn measure(&mut self, py: Python<'_>) -> PyResult<PyMeasurement> {
        let m = self.inner.measure().py_err(py)?;
        Ok(self.wrap(py, m))
    }

    /// Time of the current tick (s).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    fn __repr__(&self) -> String {
        let o = self.inner.options();
        let command = match o.command {
            CommandKind::Force => "force",
            CommandKind::Current => "current",
            CommandKind::Voltage => "voltage",
        };
        let mut parts = vec![
            format!("t={} s", stewart_core::error::num(self.inner.time())),
            format!(
                "pose={}",
                short_vec(self.inner.state().pose().to_vector().as_slice())
            ),
            format!("command={command:?}"),
            format!(
                "actuators={:?}",
                stewart_core::ActuatorModel::name(&self.inner.platform().actuator)
            ),
            format!(
                "control_rate={} Hz",
                stewart_core::error::num(self.options.inner.control_rate)
            ),
        ];
        if self.inner.has_own_model() {
            parts.push("model=own".into());
        }
        if o.disturbance != Disturbance::None {
            parts.push(format!("disturbance={}", disturbance_repr(&o.disturbance)));
        }
        if o.sensors != SensorOptions::default() {
            parts.push(format!("sensors={}", sensors_repr(&o.sensors)));
        }
        format!("Plant({})", parts.join(", "))
    }

    /// RK4 substeps per control period.
    #[getter]
    fn substeps(&self) -> usize {
        self.inner.substeps()
    }

    /// The Runge–Kutta method of the mechanics: `"rk4"` (default) or `"rk3"`.
    #[getter]
    fn integrator(&self) -> &'static str {
        self.inner.options().integrator.name()
    }

    /// Control rate (Hz): the plant advances `1 / control_rate` seconds per `step`.
    #[getter]
    fn control_rate(&self) -> f64 {
        self.options.inner.control_rate
    }

    /// The run options the plant was made with (it reads the plant's own: rate, substeps,
    /// command, drive, condition check, disturbance, sensors, delay, scheme, model).
    #[getter]
    fn options(&self) -> PyRunOptions {
        self.options.clone()
    }

    /// The platform.
    #[getter]
    fn platform(&self, py: Python<'_>) -> Py<PyPlatform> {
        self.platform.clone_ref(py)
    }

    /// The disturbance the plant adds to the leg forces (zero if none was given).
    #[getter]
    fn disturbance(&self) -> PyDisturbance {
        PyDisturbance {
            inner: self.inner.options().disturbance.clone(),
        }
    }

    /// The sensor models of the plant.
    #[getter]
    fn sensors(&self) -> PySensors {
        PySensors {
            inner: self.inner.options().sensors.clone(),
        }
    }

    /// The true state now, as a `PlantState` snapshot.
    #[getter]
    fn state(&self, py: Python<'_>) -> PyResult<PyPlantState> {
        let s = self.inner.state();
        let q = s.orientation.quaternion();
        let (ql, qd) = self.inner.true_joint_state().py_err(py)?;
        Ok(PyPlantState {
            time: self.inner.time(),
            pose: s.pose().to_vector(),
            quaternion: [q.w, q.i, q.j, q.k],
            twist: s.twist,
            current: s.current,
            q: ql,
            qd,
        })
    }

    /// The controller's model (the plant's platform unless `model` was given).
    #[getter]
    fn model(&self, py: Python<'_>) -> PyResult<Py<PyPlatform>> {
        if self.inner.has_own_model() {
            Py::new(
                py,
                PyPlatform {
                    inner: self.inner.model().clone(),
                },
            )
        } else {
            Ok(self.platform.clone_ref(py))
        }
    }

    /// The controller's command for the current measurement: `controller.update` on the
    /// plant's model (its own if given), sharing the plant's pose terms when it may.
    fn control<'py>(
        &mut self,
        py: Python<'py>,
        controller: &mut PyController,
        measurement: &PyMeasurement,
        reference: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let r = PyJointReference::from_any(reference)?;
        let law = controller.law.controller_mut();
        law.check_next().py_err(py)?;
        let (u, _) = self.inner.control(law, &measurement.inner, &r).py_err(py)?;
        Ok(py6(py, &u))
    }

    /// The record's row of the current tick, as `simulate` records it (one definition in the
    /// core): a dict of `simulate`'s array names to this tick's values, with `command` as the
    /// force, `reference` as the joint reference, the desired pose and task-space errors from
    /// `trajectory` at the tick (NaN without one) and `lyapunov` (NaN without it).
    #[pyo3(signature = (measurement, command, reference, trajectory=None, lyapunov=None))]
    fn row<'py>(
        &self,
        py: Python<'py>,
        measurement: &PyMeasurement,
        command: &Bound<'py, PyAny>,
        reference: &Bound<'py, PyAny>,
        trajectory: Option<PyRef<'py, PyTrajectory>>,
        lyapunov: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        use stewart_core::record::{task_errors, Actual, Row};
        let u = vec6(command, "command")?;
        let r = PyJointReference::from_any(reference)?;
        let actual = Actual::of(&self.inner).py_err(py)?;
        let sample = trajectory.map(|t| t.inner.sample(actual.time));
        let errors = sample
            .as_ref()
            .map(|s| task_errors(&s.to_task().pose, &actual.pose));
        let desired = sample.as_ref().zip(errors).map(|(s, e)| (&s.pose, e));
        let row = Row::new(&actual, &measurement.inner, desired, Some(&r), Some(&u)).with(
            self.inner.energy().py_err(py)?,
            lyapunov.unwrap_or(f64::NAN),
            Row::disturbance_at(&self.inner, actual.time),
        );
        let d = PyDict::new(py);
        d.set_item("time", row.time)?;
        for (name, v) in [
            ("pose", &row.pose),
            ("twist", &row.twist),
            ("pose_desired", &row.pose_desired),
            ("pose_measured", &row.pose_measured),
            ("q_desired", &row.q_desired),
            ("qd_desired", &row.qd_desired),
            ("qdd_desired", &row.qdd_desired),
            ("q", &row.q),
            ("qd", &row.qd),
            ("q_measured", &row.q_measured),
            ("qd_measured", &row.qd_measured),
            ("force", &row.force),
            ("current", &row.current),
            ("voltage", &row.voltage),
            ("disturbance", &row.disturbance),
        ] {
            d.set_item(name, py6(py, v))?;
        }
        for (name, v) in [
            ("position_error", row.position_error),
            ("orientation_error", row.orientation_error),
            ("energy", row.energy),
            ("actuator_energy", row.actuator_energy),
            ("lyapunov", row.lyapunov),
        ] {
            d.set_item(name, v)?;
        }
        Ok(d)
    }

    /// End-stop contacts so far: a list of `stewart.Event` of kind `end_stop_contact` (time of
    /// entry, leg 1–6, deepest signed depth in m).
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        contact_events(py, self.inner.contacts())
    }

    /// Time (s) the drive's current reference spent clamped at `actuator.max_current`.
    #[getter]
    fn time_at_current_limit(&self) -> f64 {
        self.inner.time_at_current_limit()
    }

    /// Mean armature voltage over the last period (V).
    #[getter]
    fn last_voltage<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.inner.last_voltage())
    }

    /// Energy at the true state (J): `kinetic`, `potential` and `total` of platform and legs,
    /// as `Platform.energy(state.pose, state.twist)` gives them, and `actuator`,
    /// the energy stored in the rotors (`½ J_r |q̇|²`) and inductors (`½ L_a |i|²`), 0 with
    /// ideal actuators. The plant's whole stored energy is `total + actuator`.
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        // The same terms, in the same order, as the energy `simulate` records.
        let (p, s) = (self.inner.platform(), self.inner.state());
        let pose = s.pose();
        let d = p.pose_dynamics_of(&pose, *self.inner.legs());
        let kinetic = d.kinetic_energy(&s.twist);
        let potential = p.potential_energy(&pose, &d.legs);
        let (total, actuator) = self.inner.energy_from(&d);
        let d = PyDict::new(py);
        d.set_item("kinetic", kinetic)?;
        d.set_item("potential", potential)?;
        d.set_item("total", total)?;
        d.set_item("actuator", actuator)?;
        Ok(d)
    }
}

impl PyPlant {
    fn wrap(&self, py: Python<'_>, m: stewart_core::Measurement) -> PyMeasurement {
        PyMeasurement {
            inner: m,
            platform: self.platform.clone_ref(py),
        }
    }
}

/// Runs the closed loop wholly in Rust with the GIL released and returns
/// `(arrays, status, summary)`: a dict of numpy arrays (empty with `record="summary"`),
/// `(kind, time, event, message)` and the summary metrics. The run's options are `options`
/// (a `RunOptions`; default: the defaults) with `duration` and any further options given by
/// name on top, checked once.
#[pyfunction]
#[pyo3(signature = (platform, trajectory, controller, duration=None, *, options=None, check_signals=true, **changes))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn simulate<'py>(
    py: Python<'py>,
    platform: &PyPlatform,
    trajectory: &PyTrajectory,
    controller: &mut PyController,
    duration: Option<&Bound<'py, PyAny>>,
    options: Option<PyRef<'py, PyRunOptions>>,
    check_signals: bool,
    changes: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyDict>, RunOutcome<'py>, Bound<'py, PyDict>)> {
    let mut changes = pairs(changes)?;
    if let Some(d) = duration {
        changes.push(("duration".to_string(), d.clone()));
    }
    let options = resolve(py, options.as_deref(), changes, "")?.inner;
    let duration = options.duration;
    let p = &platform.inner;
    let t = &trajectory.inner;
    let law = controller.law.controller_mut();
    let mut pending: Option<PyErr> = None;
    // Ctrl-C: at most every 20 ms of wall time the loop takes the GIL for a moment so that
    // Python sees signals. Only the main thread receives them, so elsewhere it never does.
    let mut last = std::time::Instant::now();
    let result = py.detach(|| {
        let mut interrupt = |_t: f64| {
            if !check_signals || last.elapsed() < std::time::Duration::from_millis(20) {
                return false;
            }
            last = std::time::Instant::now();
            Python::attach(|py| match py.check_signals() {
                Ok(()) => false,
                Err(e) => {
                    pending = Some(e);
                    true
                }
            })
        };
        stewart_core::simulate(p, t, law, &options, &mut interrupt, 50)
    });
    if let Some(e) = pending {
        // The run so far rides on the exception (`partial`), as a batch's results do.
        if let Ok(r) = result {
            e.value(py)
                .setattr("partial", result_to_py(py, r, duration)?)?;
        }
        return Err(e);
    }
    let r = result.py_err(py)?;
    result_to_py(py, r, duration)
}

/// Six numbers in 4 significant digits, for a repr.
fn short_vec(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", items.join(", "))
}

/// `Disturbance.step(...)`, `Disturbance.series(...)` (its size and span, not its samples) or
/// none.
fn disturbance_repr(d: &Disturbance) -> String {
    match d {
        Disturbance::Step { time, amplitude } => format!(
            "Disturbance.step(time={}, amplitude={})",
            stewart_core::error::num(*time),
            short_vec(amplitude.as_slice())
        ),
        Disturbance::Series { times, values } => {
            let peak = values.iter().map(|v| v.amax()).fold(0.0, f64::max);
            format!(
                "Disturbance.series({} samples, t = {} to {} s, |d| <= {} N)",
                times.len(),
                stewart_core::error::num(times.first().copied().unwrap_or(0.0)),
                stewart_core::error::num(times.last().copied().unwrap_or(0.0)),
                stewart_core::error::num(peak)
            )
        }
        Disturbance::None => "Disturbance(none: zero on every leg)".into(),
    }
}

/// `Sensors(...)` with the options that differ from ideal sensors (`Sensors()` for those).
fn sensors_repr(s: &SensorOptions) -> String {
    let d = SensorOptions::default();
    let mut parts = Vec::new();
    let mut number = |name: &str, v: f64, dv: f64| {
        if v != dv {
            parts.push(format!("{name}={}", stewart_core::error::num(v)));
        }
    };
    number("quantization", s.quantization, d.quantization);
    number("length_noise", s.length_noise, d.length_noise);
    number("rate_noise", s.rate_noise, d.rate_noise);
    number("dropout", s.dropout, d.dropout);
    if s.seed != d.seed {
        parts.push(format!("seed={}", s.seed));
    }
    if s.estimate_pose {
        parts.push("estimate_pose=True".into());
    }
    if s.bias != d.bias {
        parts.push(format!("bias={}", short_vec(s.bias.as_slice())));
    }
    if s.delay != d.delay {
        parts.push(format!("delay={}", s.delay));
    }
    if s.rate_source != d.rate_source {
        parts.push("rate_source='difference'".into());
    }
    if let Some(c) = s.rate_cutoff {
        parts.push(format!("rate_cutoff={}", stewart_core::error::num(c)));
    }
    format!("Sensors({})", parts.join(", "))
}
