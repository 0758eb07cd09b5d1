//! `stewart.PlantVector` and `stewart.TaskVector`: many plants stepped in one call, their
//! outputs written in place into NumPy arrays the object owns, with the GIL released.

use nalgebra::Vector6;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use stewart_core::learning::{Randomization, Reference, Reward, Task, TaskOutputs};
use stewart_core::vector::{Member, Outputs};
use stewart_core::{Plant, PlantVector, Platform, RunOptions, TaskVector, Trajectory};

use crate::classes::{PyController, PyDisturbance, PyPlatform, PySensors, PyTrajectory};
use crate::convert::*;
use crate::errors::IntoPy;

/// One item or a sequence of `n` of them, as a vector of `n`.
fn per_plant<T: Clone>(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    name: &str,
    n: Option<usize>,
    one: impl Fn(&Bound<'_, PyAny>) -> Option<T>,
) -> PyResult<Vec<T>> {
    if let Some(x) = one(obj) {
        let n = n.ok_or_else(|| {
            input_error(
                py,
                "n",
                format!("one {name} needs the number of plants `n`"),
            )
        })?;
        return Ok(vec![x; n]);
    }
    let items: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .map_err(|_| input_error(py, name, format!("expected a {name} or a sequence of them")))?
        .collect::<PyResult<_>>()?;
    let out: Vec<T> = items
        .iter()
        .enumerate()
        .map(|(i, x)| {
            one(x).ok_or_else(|| {
                input_error(
                    py,
                    &format!("{name}[{i}]"),
                    format!(
                        "expected a {name}, got {}",
                        x.get_type()
                            .name()
                            .map(|s| s.to_string())
                            .unwrap_or_default()
                    ),
                )
            })
        })
        .collect::<PyResult<_>>()?;
    match n {
        Some(n) if n != out.len() => Err(input_error(
            py,
            "n",
            format!("{n} plants but {} {name}s", out.len()),
        )),
        _ if out.is_empty() => Err(input_error(py, name, "a vector needs at least one plant")),
        _ => Ok(out),
    }
}

/// The plants' options, one per plant: a single `Sensors` gives plant `i` the seed `seed + i`.
#[allow(clippy::too_many_arguments)]
fn plants_options(
    py: Python<'_>,
    n: usize,
    command: Option<&str>,
    control_rate: Option<&Bound<'_, PyAny>>,
    substeps: Option<&Bound<'_, PyAny>>,
    sensors: Option<&Bound<'_, PyAny>>,
    disturbance: Option<PyRef<'_, PyDisturbance>>,
) -> PyResult<(Vec<RunOptions>, f64)> {
    // The options they share, read and checked as `RunOptions` reads them.
    let mut changes = Vec::new();
    if let Some(c) = command {
        changes.push(("command".to_string(), PyString::new(py, c).into_any()));
    }
    for (name, v) in [("control_rate", control_rate), ("substeps", substeps)] {
        if let Some(v) = v {
            changes.push((name.to_string(), v.clone()));
        }
    }
    let mut base = crate::options::run_options(py, None, changes, "")?.inner;
    if let Some(d) = disturbance {
        base.disturbance = d.inner.clone();
    }
    let control_rate = base.control_rate;
    let sensors: Vec<stewart_core::SensorOptions> = match sensors {
        Some(s) if !s.is_none() => {
            if let Ok(one) = s.cast::<PySensors>() {
                let base = one.get().inner.clone();
                (0..n)
                    .map(|i| {
                        let mut o = base.clone();
                        o.seed = base.seed.wrapping_add(i as u64);
                        o
                    })
                    .collect()
            } else {
                per_plant(py, s, "Sensors", Some(n), |x| {
                    x.cast::<PySensors>().ok().map(|s| s.get().inner.clone())
                })?
            }
        }
        _ => vec![Default::default(); n],
    };
    let opts = sensors
        .into_iter()
        .map(|s| RunOptions {
            sensors: s,
            ..base.clone()
        })
        .collect();
    Ok((opts, control_rate))
}

fn platforms_of(
    py: Python<'_>,
    platforms: &Bound<'_, PyAny>,
    n: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<Platform>> {
    let n = opt_count(n, "n", 1)?.map(|n| n as usize);
    per_plant(py, platforms, "Platform", n, |x| {
        x.cast::<PyPlatform>().ok().map(|p| p.get().inner.clone())
    })
}

/// The output arrays a vector owns and writes in place.
struct Arrays {
    q: Py<PyArray2<f64>>,
    qd: Py<PyArray2<f64>>,
    current: Py<PyArray2<f64>>,
    pose: Py<PyArray2<f64>>,
    twist: Py<PyArray2<f64>>,
    time: Py<PyArray1<f64>>,
    status: Py<PyArray1<u8>>,
}

macro_rules! writable {
    ($py:expr, $a:expr, $name:expr) => {
        $a.bind($py).try_readwrite().map_err(|e| {
            input_error(
                $py,
                $name,
                format!("the output array is borrowed elsewhere ({e}); release it first"),
            )
        })?
    };
}

impl Arrays {
    fn new(py: Python<'_>, n: usize) -> Self {
        let rows = || PyArray2::<f64>::zeros(py, [n, 6], false).unbind();
        Arrays {
            q: rows(),
            qd: rows(),
            current: rows(),
            pose: rows(),
            twist: rows(),
            time: PyArray1::<f64>::zeros(py, n, false).unbind(),
            status: PyArray1::<u8>::zeros(py, n, false).unbind(),
        }
    }

    /// Runs `f` on the arrays as [`Outputs`].
    fn with<R>(&self, py: Python<'_>, f: impl FnOnce(&mut Outputs<'_>) -> R) -> PyResult<R> {
        let mut q = writable!(py, self.q, "q");
        let mut qd = writable!(py, self.qd, "qd");
        let mut current = writable!(py, self.current, "current");
        let mut pose = writable!(py, self.pose, "pose");
        let mut twist = writable!(py, self.twist, "twist");
        let mut time = writable!(py, self.time, "time");
        let mut status = writable!(py, self.status, "status");
        let c = |e: numpy::AsSliceError| input_error(py, "outputs", e.to_string());
        let mut out = Outputs {
            q: q.as_slice_mut().map_err(c)?,
            qd: qd.as_slice_mut().map_err(c)?,
            current: current.as_slice_mut().map_err(c)?,
            pose: pose.as_slice_mut().map_err(c)?,
            twist: twist.as_slice_mut().map_err(c)?,
            time: time.as_slice_mut().map_err(c)?,
            status: status.as_slice_mut().map_err(c)?,
        };
        Ok(f(&mut out))
    }
}

/// A `(n, 6)` float64 C-contiguous array's entries (no copy made by NumPy), refusing any
/// other dtype, shape or layout by name.
fn rows_in<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    name: &str,
    n: usize,
) -> PyResult<numpy::PyReadonlyArray2<'py, f64>> {
    let describe = || {
        let dtype = obj
            .getattr("dtype")
            .map(|d| d.to_string())
            .unwrap_or_else(|_| {
                obj.get_type()
                    .name()
                    .map(|s| s.to_string())
                    .unwrap_or_default()
            });
        let shape = obj
            .getattr("shape")
            .map(|d| d.to_string())
            .unwrap_or_else(|_| "?".into());
        format!("dtype {dtype}, shape {shape}")
    };
    let arr = obj.cast::<PyArray2<f64>>().map_err(|_| {
        input_error(
            py,
            name,
            format!(
                "expected a float64 NumPy array of shape ({n}, 6), got {}",
                describe()
            ),
        )
    })?;
    if arr.shape() != [n, 6] {
        return Err(input_error(
            py,
            name,
            format!("expected shape ({n}, 6), got {}", describe()),
        ));
    }
    let r = arr.readonly();
    if !r.is_c_contiguous() {
        return Err(input_error(
            py,
            name,
            "must be C-contiguous (np.ascontiguousarray)",
        ));
    }
    Ok(r)
}

/// Indices as a vector (None: all `n`), each a whole number.
fn indices_of(py: Python<'_>, obj: Option<&Bound<'_, PyAny>>, n: usize) -> PyResult<Vec<usize>> {
    match obj {
        Some(o) if !o.is_none() => {
            let items: Vec<Bound<'_, PyAny>> = o
                .try_iter()
                .map_err(|_| input_error(py, "indices", "expected a sequence of plant indices"))?
                .collect::<PyResult<_>>()?;
            items
                .iter()
                .enumerate()
                .map(|(k, x)| count(x, &format!("indices[{k}]"), 0).map(|i| i as usize))
                .collect()
        }
        _ => Ok((0..n).collect()),
    }
}

/// `(k, 6)` rows from any array-like (a copy: resets are rare), flattened.
fn opt_rows(obj: Option<&Bound<'_, PyAny>>, name: &str, k: usize) -> PyResult<Option<Vec<f64>>> {
    match obj {
        Some(o) if !o.is_none() => {
            let (v, shape) = floats(o, name)?;
            if shape != [k, 6] && !(k == 1 && shape == [6]) {
                return Err(input_error(
                    o.py(),
                    name,
                    format!("expected shape ({k}, 6) for {k} indices, got {shape:?}"),
                ));
            }
            Ok(Some(v))
        }
        _ => Ok(None),
    }
}

/// N plants stepped in lockstep from one call, on a rayon pool with the GIL released.
///
/// `platforms` is one `Platform` (with `n`) or a sequence of them; `sensors` one `Sensors`
/// (plant `i` gets the seed `seed + i`) or one per plant; `controller` (optional) runs in
/// every plant on its `trajectory` (one, or one per plant; default: hold the home pose), and
/// the commands of `step` are added to its command (a residual). The outputs are NumPy arrays
/// the vector owns and overwrites at every `reset` and `step`: `q`, `qd`, `current`, `pose`,
/// `twist` `(N, 6)`, `time` `(N,)` and `status` `(N,)` (`uint8`: 0 running, else why the
/// plant stopped; `status_name` names them). `control_rate=None` is
/// `stewart.DEFAULT_CONTROL_RATE`.
#[pyclass(name = "PlantVector", module = "stewart._core")]
pub struct PyPlantVector {
    inner: PlantVector,
    arrays: Arrays,
    control_rate: f64,
}

#[pymethods]
impl PyPlantVector {
    #[new]
    #[pyo3(
        signature = (platforms, n=None, *, controller=None, trajectory=None, command=None, control_rate=None, substeps=None, sensors=None, disturbance=None, threads=None),
        text_signature = "(platforms, n=None, *, controller=None, trajectory=None, command='force', control_rate=None, substeps=None, sensors=None, disturbance=None, threads=0)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        platforms: &Bound<'_, PyAny>,
        n: Option<&Bound<'_, PyAny>>,
        controller: Option<PyRef<'_, PyController>>,
        trajectory: Option<&Bound<'_, PyAny>>,
        command: Option<String>,
        control_rate: Option<&Bound<'_, PyAny>>,
        substeps: Option<&Bound<'_, PyAny>>,
        sensors: Option<&Bound<'_, PyAny>>,
        disturbance: Option<PyRef<'_, PyDisturbance>>,
        threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let platforms = platforms_of(py, platforms, n)?;
        let n = platforms.len();
        let (opts, control_rate) = plants_options(
            py,
            n,
            command.as_deref(),
            control_rate,
            substeps,
            sensors,
            disturbance,
        )?;
        let trajectories: Vec<Option<Trajectory>> = match trajectory {
            Some(t) if !t.is_none() => per_plant(py, t, "Trajectory", Some(n), |x| {
                x.cast::<PyTrajectory>().ok().map(|t| t.get().inner.clone())
            })?
            .into_iter()
            .map(Some)
            .collect(),
            _ => vec![None; n],
        };
        let threads = opt_count(threads, "threads", 0)?.unwrap_or(0) as usize;
        let mut members = Vec::with_capacity(n);
        for (i, ((p, o), t)) in platforms
            .into_iter()
            .zip(opts)
            .zip(trajectories)
            .enumerate()
        {
            let t = t.unwrap_or(Trajectory::Hold(p.home_pose));
            let law = controller.as_ref().map(|c| c.law.clone().into_shared());
            let member = Plant::new(p, o)
                .and_then(|plant| Member::new(plant, law, t))
                .map_err(|e| {
                    crate::errors::prefixed_pyerr(
                        py,
                        &format!("plant {i}"),
                        crate::errors::to_pyerr(py, &e),
                    )
                })?;
            members.push(member);
        }
        let inner = PlantVector::new(members)
            .and_then(|v| v.with_threads(threads))
            .py_err(py)?;
        let arrays = Arrays::new(py, n);
        arrays.with(py, |out| inner.read(out))?.py_err(py)?;
        Ok(PyPlantVector {
            inner,
            arrays,
            control_rate,
        })
    }

    /// Puts the plants `indices` (default all) at `poses` `(k, 6)` (default each home) with
    /// `twists` `(k, 6)` (default rest) at time 0 and writes their rows of the outputs. An
    /// index out of range or a non-finite value is refused before anything is reset; a pose a
    /// plant cannot take leaves it stopped with status `unreachable` (`reason(i)` says why).
    #[pyo3(signature = (indices=None, poses=None, twists=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        indices: Option<&Bound<'_, PyAny>>,
        poses: Option<&Bound<'_, PyAny>>,
        twists: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let indices = indices_of(py, indices, self.inner.len())?;
        let poses = opt_rows(poses, "poses", indices.len())?;
        let twists = opt_rows(twists, "twists", indices.len())?;
        let v = &mut self.inner;
        self.arrays
            .with(py, |out| {
                py.detach(|| v.reset(&indices, poses.as_deref(), twists.as_deref(), out))
            })?
            .py_err(py)
    }

    /// One control period of every running plant under `commands` (a C-contiguous float64
    /// array `(N, 6)`, read in place; added to the controller's command when there is one),
    /// writing the outputs in place. A non-finite command is refused, naming the plant, and
    /// nothing is stepped; a plant an event stops keeps its last state and its status says why.
    fn step(&mut self, py: Python<'_>, commands: &Bound<'_, PyAny>) -> PyResult<()> {
        let c = rows_in(py, commands, "commands", self.inner.len())?;
        let c = c
            .as_slice()
            .map_err(|e| input_error(py, "commands", e.to_string()))?;
        let v = &mut self.inner;
        self.arrays
            .with(py, |out| py.detach(|| v.step(c, out)))?
            .py_err(py)
    }

    /// Why plant `i` stopped (the event with its time, or the refused reset), None if it runs.
    fn reason(&self, py: Python<'_>, i: &Bound<'_, PyAny>) -> PyResult<Option<String>> {
        let i = count(i, "i", 0)? as usize;
        let m = self.inner.members().get(i).ok_or_else(|| {
            input_error(
                py,
                "i",
                format!("{i} is out of range for {} plants", self.inner.len()),
            )
        })?;
        Ok(m.stop().map(|e| e.to_string()))
    }

    /// The name of a status code (`running`, `stroke_exceeded`, ..., `unreachable`).
    #[staticmethod]
    fn status_name(py: Python<'_>, code: &Bound<'_, PyAny>) -> PyResult<&'static str> {
        let c = count(code, "code", 0)? as usize;
        stewart_core::Status::ALL
            .get(c)
            .map(|s| s.name())
            .ok_or_else(|| input_error(py, "code", format!("{c} is not a status code")))
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }
    /// Threads a step runs on.
    #[getter]
    fn threads(&self) -> usize {
        self.inner.threads()
    }
    /// Control rate (Hz).
    #[getter]
    fn control_rate(&self) -> f64 {
        self.control_rate
    }
    /// Measured leg lengths `(N, 6)` (m), overwritten in place.
    #[getter]
    fn q(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.arrays.q.clone_ref(py)
    }
    /// Measured leg rates `(N, 6)` (m/s), overwritten in place.
    #[getter]
    fn qd(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.arrays.qd.clone_ref(py)
    }
    /// Measured currents `(N, 6)` (A; zero with ideal actuators), overwritten in place.
    #[getter]
    fn current(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.arrays.current.clone_ref(py)
    }
    /// The pose the controller uses `(N, 6)` (m, rad), overwritten in place.
    #[getter]
    fn pose(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.arrays.pose.clone_ref(py)
    }
    /// The true twist `(N, 6)` (m/s, rad/s), overwritten in place.
    #[getter]
    fn twist(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.arrays.twist.clone_ref(py)
    }
    /// Each plant's time `(N,)` (s), overwritten in place.
    #[getter]
    fn time(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.arrays.time.clone_ref(py)
    }
    /// Status codes `(N,)` (`uint8`), overwritten in place.
    #[getter]
    fn status(&self, py: Python<'_>) -> Py<PyArray1<u8>> {
        self.arrays.status.clone_ref(py)
    }
}

/// A learning task on a vector of plants (docs/learning.md): episodes drawn from per-plant
/// seeds, actions in `[-1, 1]` scaled to leg forces (a residual on `controller`), observation
/// `(N, 24)` and reward `(N,)` computed in Rust, `terminated` on an event, `truncated` at the
/// horizon, and the next-step autoreset. `control_rate=None` is `stewart.DEFAULT_CONTROL_RATE`.
#[pyclass(name = "TaskVector", module = "stewart._core")]
pub struct PyTaskVector {
    inner: TaskVector,
    arrays: Arrays,
    observation: Py<PyArray2<f64>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    control_rate: f64,
}

fn dict_keys<'py>(
    py: Python<'py>,
    obj: Option<&Bound<'py, PyAny>>,
    name: &str,
    known: &[&str],
) -> PyResult<Option<Bound<'py, PyDict>>> {
    match obj {
        Some(o) if !o.is_none() => {
            let d = o
                .cast::<PyDict>()
                .map_err(|_| input_error(py, name, "expected a dict"))?;
            for k in d.keys() {
                let k: String = k.extract()?;
                if !known.contains(&k.as_str()) {
                    return Err(input_error(
                        py,
                        &format!("{name}[{k:?}]"),
                        format!("unknown key; known keys: {}", known.join(", ")),
                    ));
                }
            }
            Ok(Some(d.clone()))
        }
        _ => Ok(None),
    }
}

fn pair<'py>(d: &Bound<'py, PyDict>, key: &str, name: &str) -> PyResult<Option<[f64; 2]>> {
    match d.get_item(key)? {
        Some(v) => {
            let (x, shape) = floats(&v, name)?;
            if shape != [2] {
                return Err(input_error(d.py(), name, "expected (low, high)"));
            }
            Ok(Some([x[0], x[1]]))
        }
        None => Ok(None),
    }
}

fn task_of(
    py: Python<'_>,
    name: &str,
    reference: Option<&Bound<'_, PyAny>>,
    randomization: Option<&Bound<'_, PyAny>>,
    reward: Option<&Bound<'_, PyAny>>,
    action_scale: Option<&Bound<'_, PyAny>>,
    horizon: Option<&Bound<'_, PyAny>>,
) -> PyResult<Task> {
    let rd = dict_keys(
        py,
        reference,
        "reference",
        &["amplitude", "frequency", "offset"],
    )?;
    let get6 = |key: &str, default: Vector6<f64>| -> PyResult<Vector6<f64>> {
        match rd.as_ref().map(|d| d.get_item(key)).transpose()?.flatten() {
            Some(v) => per_leg(&v, &format!("reference.{key}")),
            None => Ok(default),
        }
    };
    let reference = match name {
        "track_case2" => Reference::Case2,
        "track_random" => Reference::RandomSine {
            amplitude: get6(
                "amplitude",
                Vector6::new(0.01, 0.01, 0.01, 0.03, 0.03, 0.03),
            )?,
            frequency: match &rd {
                Some(d) => pair(d, "frequency", "reference.frequency")?,
                None => None,
            }
            .unwrap_or([0.1, 1.0]),
        },
        "set_point" => Reference::SetPoint {
            offset: get6("offset", Vector6::new(0.01, 0.01, 0.01, 0.03, 0.03, 0.03))?,
        },
        other => {
            return Err(input_error(
                py,
                "task",
                format!("{other:?}; expected \"track_case2\", \"track_random\" or \"set_point\""),
            ))
        }
    };
    let mut r = Randomization::default();
    if let Some(d) = dict_keys(
        py,
        randomization,
        "randomization",
        &["spec", "payload_mass", "command_delay", "start_offset"],
    )? {
        if let Some(spec) = d.get_item("spec")? {
            let json = py
                .import("stewart._params")?
                .call_method1("to_json", (spec,))
                .map_err(|e| input_error(py, "randomization.spec", e.value(py).to_string()))?;
            let text: String = json.extract()?;
            r.spec = stewart_core::perturb::spec_from_json_str(&text).py_err(py)?;
        }
        if let Some(p) = pair(&d, "payload_mass", "randomization.payload_mass")? {
            r.payload_mass = p;
        }
        if let Some(v) = d.get_item("command_delay")? {
            let t = v
                .cast::<PyTuple>()
                .map(|t| t.as_any().clone())
                .or_else(|_| v.cast::<PyList>().map(|l| l.as_any().clone()))
                .map_err(|_| {
                    input_error(
                        py,
                        "randomization.command_delay",
                        "expected (low, high) ticks",
                    )
                })?;
            let lo = count(&t.get_item(0)?, "randomization.command_delay[0]", 0)? as usize;
            let hi = count(&t.get_item(1)?, "randomization.command_delay[1]", 0)? as usize;
            r.command_delay = [lo, hi];
        }
        if let Some(v) = d.get_item("start_offset")? {
            r.start_offset = per_leg(&v, "randomization.start_offset")?;
        }
    }
    let mut w = Reward::default();
    if let Some(d) = dict_keys(
        py,
        reward,
        "reward",
        &[
            "position_scale",
            "velocity_scale",
            "velocity_weight",
            "action_weight",
            "penalty",
        ],
    )? {
        for (key, slot) in [
            ("position_scale", &mut w.position_scale),
            ("velocity_scale", &mut w.velocity_scale),
            ("velocity_weight", &mut w.velocity_weight),
            ("action_weight", &mut w.action_weight),
            ("penalty", &mut w.penalty),
        ] {
            if let Some(v) = d.get_item(key)? {
                *slot = real(&v, &format!("reward.{key}"))?;
            }
        }
    }
    let action_scale = match action_scale {
        Some(a) if !a.is_none() => per_leg(a, "action_scale")?,
        _ => Vector6::repeat(50.0),
    };
    let horizon = opt_count(horizon, "horizon", 1)?.unwrap_or(1000);
    Ok(Task {
        reference,
        randomization: r,
        reward: w,
        action_scale,
        horizon,
    })
}

#[pymethods]
impl PyTaskVector {
    #[new]
    #[pyo3(
        signature = (platforms, n=None, *, task="track_case2", controller=None, reference=None, randomization=None, reward=None, action_scale=None, horizon=None, command=None, control_rate=None, substeps=None, sensors=None, disturbance=None, threads=None),
        text_signature = "(platforms, n=None, *, task='track_case2', controller=None, reference=None, randomization=None, reward=None, action_scale=50.0, horizon=1000, command='force', control_rate=None, substeps=None, sensors=None, disturbance=None, threads=0)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        platforms: &Bound<'_, PyAny>,
        n: Option<&Bound<'_, PyAny>>,
        task: &str,
        controller: Option<PyRef<'_, PyController>>,
        reference: Option<&Bound<'_, PyAny>>,
        randomization: Option<&Bound<'_, PyAny>>,
        reward: Option<&Bound<'_, PyAny>>,
        action_scale: Option<&Bound<'_, PyAny>>,
        horizon: Option<&Bound<'_, PyAny>>,
        command: Option<String>,
        control_rate: Option<&Bound<'_, PyAny>>,
        substeps: Option<&Bound<'_, PyAny>>,
        sensors: Option<&Bound<'_, PyAny>>,
        disturbance: Option<PyRef<'_, PyDisturbance>>,
        threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let platforms = platforms_of(py, platforms, n)?;
        let n = platforms.len();
        let task = task_of(
            py,
            task,
            reference,
            randomization,
            reward,
            action_scale,
            horizon,
        )?;
        let (mut opts, control_rate) = plants_options(
            py,
            n,
            command.as_deref(),
            control_rate,
            substeps,
            sensors,
            disturbance,
        )?;
        let options = opts.swap_remove(0);
        let laws = (0..n)
            .map(|_| controller.as_ref().map(|c| c.law.clone().into_shared()))
            .collect();
        let threads = opt_count(threads, "threads", 0)?.unwrap_or(0) as usize;
        let inner = TaskVector::new(platforms, options, laws, task, threads).py_err(py)?;
        let arrays = Arrays::new(py, n);
        arrays
            .with(py, |out| inner.vector().read(out))?
            .py_err(py)?;
        Ok(PyTaskVector {
            inner,
            arrays,
            observation: PyArray2::<f64>::zeros(
                py,
                [n, stewart_core::learning::OBSERVATION_SIZE],
                false,
            )
            .unbind(),
            reward: PyArray1::<f64>::zeros(py, n, false).unbind(),
            terminated: PyArray1::<bool>::zeros(py, n, false).unbind(),
            truncated: PyArray1::<bool>::zeros(py, n, false).unbind(),
            control_rate,
        })
    }

    /// Starts new episodes for the plants `indices` (default all), plant `indices[k]`'s
    /// stream seeded by `seeds[k]` (whole numbers in [0, 2**64)), and writes their rows.
    #[pyo3(signature = (seeds, indices=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        seeds: &Bound<'_, PyAny>,
        indices: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let indices = indices_of(py, indices, self.inner.vector().len())?;
        let items: Vec<Bound<'_, PyAny>> = seeds
            .try_iter()
            .map_err(|_| input_error(py, "seeds", "expected a sequence of whole numbers"))?
            .collect::<PyResult<_>>()?;
        let seeds: Vec<u64> = items
            .iter()
            .enumerate()
            .map(|(k, s)| count(s, &format!("seeds[{k}]"), 0))
            .collect::<PyResult<_>>()?;
        self.run(py, |t, out| t.reset(&indices, &seeds, out))
    }

    /// One step under `actions` (a C-contiguous float64 array `(N, 6)`, clipped to
    /// `[-1, 1]`): plants whose episode ended at the last step start a new one instead (their
    /// action ignored), the others act.
    fn step(&mut self, py: Python<'_>, actions: &Bound<'_, PyAny>) -> PyResult<()> {
        let a = rows_in(py, actions, "actions", self.inner.vector().len())?;
        let a = a
            .as_slice()
            .map_err(|e| input_error(py, "actions", e.to_string()))?;
        self.run(py, |t, out| t.step(a, out))
    }

    /// The episode plant `i` runs: a dict of its draws (None before its first reset).
    fn episode<'py>(
        &self,
        py: Python<'py>,
        i: &Bound<'py, PyAny>,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let i = count(i, "i", 0)? as usize;
        match self.inner.episode(i) {
            None => Ok(None),
            Some(e) => {
                let d = PyDict::new(py);
                d.set_item("seed", e.seed)?;
                d.set_item("payload_mass", e.payload_mass)?;
                d.set_item("command_delay", e.command_delay)?;
                d.set_item("start", py6(py, &e.start))?;
                Ok(Some(d))
            }
        }
    }

    /// Why plant `i` stopped (the event with its time, or the refused reset), None if it runs.
    fn reason(&self, py: Python<'_>, i: &Bound<'_, PyAny>) -> PyResult<Option<String>> {
        let i = count(i, "i", 0)? as usize;
        let v = self.inner.vector();
        let m = v.members().get(i).ok_or_else(|| {
            input_error(
                py,
                "i",
                format!("{i} is out of range for {} plants", v.len()),
            )
        })?;
        Ok(m.stop().map(|e| e.to_string()))
    }

    fn __len__(&self) -> usize {
        self.inner.vector().len()
    }
    /// Threads a step runs on.
    #[getter]
    fn threads(&self) -> usize {
        self.inner.vector().threads()
    }
    /// Control rate (Hz).
    #[getter]
    fn control_rate(&self) -> f64 {
        self.control_rate
    }
    /// The horizon (control ticks).
    #[getter]
    fn horizon(&self) -> u64 {
        self.inner.task().horizon
    }
    /// Leg force (N) of a unit action per leg.
    #[getter]
    fn action_scale<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.inner.task().action_scale)
    }
    /// Observations `(N, 24)`, overwritten in place.
    #[getter]
    fn observation(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.observation.clone_ref(py)
    }
    /// Rewards `(N,)`, overwritten in place.
    #[getter]
    fn reward(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.reward.clone_ref(py)
    }
    /// `(N,)` bool: an event ended the episode at this step.
    #[getter]
    fn terminated(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.terminated.clone_ref(py)
    }
    /// `(N,)` bool: the horizon ended the episode at this step.
    #[getter]
    fn truncated(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.truncated.clone_ref(py)
    }
    /// Measured leg lengths `(N, 6)` (m).
    #[getter]
    fn q(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.arrays.q.clone_ref(py)
    }
    /// Measured leg rates `(N, 6)` (m/s).
    #[getter]
    fn qd(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.arrays.qd.clone_ref(py)
    }
    /// The pose the controller uses `(N, 6)` (m, rad).
    #[getter]
    fn pose(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.arrays.pose.clone_ref(py)
    }
    /// Each plant's time `(N,)` (s).
    #[getter]
    fn time(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.arrays.time.clone_ref(py)
    }
    /// Status codes `(N,)` (`uint8`, `PlantVector.status_name`).
    #[getter]
    fn status(&self, py: Python<'_>) -> Py<PyArray1<u8>> {
        self.arrays.status.clone_ref(py)
    }
}

impl PyTaskVector {
    fn run(
        &mut self,
        py: Python<'_>,
        f: impl FnOnce(&mut TaskVector, &mut TaskOutputs<'_>) -> stewart_core::Result<()> + Send,
    ) -> PyResult<()> {
        let mut obs = writable!(py, self.observation, "observation");
        let mut reward = writable!(py, self.reward, "reward");
        let mut term = writable!(py, self.terminated, "terminated");
        let mut trunc = writable!(py, self.truncated, "truncated");
        let c = |e: numpy::AsSliceError| input_error(py, "outputs", e.to_string());
        let (obs, reward, term, trunc) = (
            obs.as_slice_mut().map_err(c)?,
            reward.as_slice_mut().map_err(c)?,
            term.as_slice_mut().map_err(c)?,
            trunc.as_slice_mut().map_err(c)?,
        );
        let t = &mut self.inner;
        self.arrays
            .with(py, |plant| {
                py.detach(|| {
                    let mut out = TaskOutputs {
                        plant: Outputs {
                            q: &mut *plant.q,
                            qd: &mut *plant.qd,
                            current: &mut *plant.current,
                            pose: &mut *plant.pose,
                            twist: &mut *plant.twist,
                            time: &mut *plant.time,
                            status: &mut *plant.status,
                        },
                        observation: obs,
                        reward,
                        terminated: term,
                        truncated: trunc,
                    };
                    f(t, &mut out)
                })
            })?
            .py_err(py)
    }
}
