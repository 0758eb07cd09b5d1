//! `stewart.Controller` and `stewart.Measurement`.

use nalgebra::Vector6;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;
use stewart_core::law_entry;
use stewart_core::registry::{to_bytes, Extended};
use stewart_core::{AnyLaw, ControlInput, FkOptions, Measurement, Pose, Shape, SlotineLi, LAWS};

use crate::classes::{PyController, PyJointReference, PyMeasurement, PyPlatform};
use crate::convert::*;
use crate::errors::IntoPy;
use crate::params::{kwargs, no_trajectory, params_to_json, params_to_py};

impl PyController {
    /// The registered law `kind` from Python keyword values, each converted by its shape.
    fn from_keywords(
        py: Python<'_>,
        kind: &str,
        params: &[(&str, Option<&Bound<'_, PyAny>>)],
    ) -> PyResult<Self> {
        let entry = law_entry(kind).py_err(py)?;
        let params = params_to_json(py, entry.name, entry.params, params, &no_trajectory)?;
        Ok(PyController {
            law: entry.build(&params).py_err(py)?,
        })
    }
}

#[pymethods]
impl PyMeasurement {
    /// A measurement from outside (a rig): leg lengths `q` (m), rates `qd` (m/s), and the pose
    /// (6,) if known; without it the pose comes from forward kinematics of `q`, started from
    /// `guess` (default home).
    #[new]
    #[pyo3(
        signature = (platform, q, qd, pose=None, time=None, guess=None),
        text_signature = "(platform, q, qd, pose=None, time=0.0, guess=None)"
    )]
    fn new(
        py: Python<'_>,
        platform: Py<PyPlatform>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        pose: Option<&Bound<'_, PyAny>>,
        time: Option<&Bound<'_, PyAny>>,
        guess: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let time = opt_finite(time, "time")?.unwrap_or(0.0);
        let qv = vec6(q, "q")?;
        let qd = vec6(qd, "qd")?;
        let p = &platform.get().inner;
        let (pose, iterations) = match opt_vec6(pose, "pose")? {
            Some(x) => (Pose::from_vector(&x), 0),
            None => {
                let g = opt_vec6(guess, "guess")?.unwrap_or(p.home_pose);
                let sol = p.forward_kinematics(&qv, &Pose::from_vector(&g), &FkOptions::default());
                let it = sol.iterations;
                (sol.into_result().py_err(py)?, it)
            }
        };
        Ok(PyMeasurement {
            inner: Measurement {
                time,
                q: qv,
                qd,
                pose,
                current: Vector6::zeros(),
                fk_iterations: iterations,
            },
            platform,
        })
    }
    /// Time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time
    }
    /// Measured leg lengths (m).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.inner.q)
    }
    /// Measured leg rates (m/s).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.inner.qd)
    }
    /// The pose the controller uses (true, or estimated by forward kinematics).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.inner.pose.to_vector())
    }
    /// Armature currents (A); zeros with ideal actuators.
    #[getter]
    fn current<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.inner.current)
    }
    /// Forward-kinematics iterations of the pose estimate (0 when not estimated).
    #[getter]
    fn fk_iterations(&self) -> usize {
        self.inner.fk_iterations
    }
    /// The platform measured.
    #[getter]
    fn platform(&self, py: Python<'_>) -> Py<PyPlatform> {
        self.platform.clone_ref(py)
    }
    /// The twist `[v; w]` (base frame, m/s and rad/s) that the measured leg rates give at the
    /// measurement's pose: `J(pose)⁻¹ qd`. With the true pose and exact rates it is the true
    /// twist; with an estimated pose or noisy rates it carries their errors. Raises
    /// `SingularityError` where `J` cannot be inverted.
    #[getter]
    fn twist<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = &self.platform.get().inner;
        let legs = p.inverse_kinematics(&self.inner.pose).py_err(py)?;
        match legs.jacobian.lu().solve(&self.inner.qd) {
            Some(t) if t.iter().all(|v| v.is_finite()) => Ok(py6(py, &t)),
            _ => Err(crate::errors::raise(
                py,
                crate::errors::Exc::Singularity,
                "the Jacobian is singular at the measurement's pose: no twist".to_string(),
            )),
        }
    }
    fn __repr__(&self) -> String {
        format!(
            "Measurement(time={}, q={:?})",
            self.inner.time,
            self.inner.q.as_slice()
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let platform = self.platform.clone_ref(py).into_bound(py).into_any();
        crate::pickle::reduce(py, "measurement", &to_bytes(&self.inner), Some(platform))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyMeasurement>().is_ok_and(|o| {
            let o = o.get();
            o.inner == self.inner && o.platform.get().inner == self.platform.get().inner
        })
    }
}

/// The largest Λ (1/s) a positional call may give `slotine_li`: its time constant is one
/// period of the default 1 kHz loop. Above it the number is a stiffness more likely than a rate.
const LAMBDA_POSITIONAL_MAX: f64 = 1000.0;

/// Slotine–Li's gains `(Λ, K_D)`, the law's other arguments in the order of its names, and
/// the `TypeError` message for a positional Λ that reads as a stiffness.
type SlotineGains<'py> = (
    Vector6<f64>,
    Vector6<f64>,
    Vec<Option<Bound<'py, PyAny>>>,
    Option<String>,
);

/// The arguments of `Controller.<law>` (a Slotine–Li law) from positional `args` in the order
/// of `names` (`lambda_`, `kd`, then the law's others) or the keywords `given` (in the same
/// order), with `kp` and `kd` for `Λ = K_p / K_D`. Every mix that could be misread raises
/// `TypeError`; a positional Λ that reads as a stiffness comes with the message to raise once
/// the gains are known to be gains.
fn slotine_gains<'py>(
    law: &str,
    names: &[&str],
    args: &Bound<'py, pyo3::types::PyTuple>,
    given: &[Option<&Bound<'py, PyAny>>],
    kp: Option<&Bound<'py, PyAny>>,
) -> PyResult<SlotineGains<'py>> {
    use pyo3::exceptions::PyTypeError;
    let n = args.len();
    if n > names.len() {
        return Err(PyTypeError::new_err(format!(
            "Controller.{law} takes at most {} positional arguments ({}), got {n}",
            names.len(),
            names.join(", ")
        )));
    }
    let mut values = Vec::with_capacity(names.len());
    for (i, (name, kw)) in names.iter().zip(given).enumerate() {
        let kw = kw.filter(|x| !x.is_none()).cloned();
        values.push(match (i < n, kw) {
            (true, Some(_)) => {
                return Err(PyTypeError::new_err(format!(
                    "Controller.{law} got `{name}` both by position and by keyword"
                )))
            }
            (true, None) => Some(args.get_item(i)?),
            (false, kw) => kw,
        });
    }
    let rest = values.split_off(2);
    let (l, d) = (values[0].take(), values[1].take());
    let kp = kp.filter(|x| !x.is_none());
    let kd = match &d {
        Some(d) => per_leg(d, "kd")?,
        None => {
            return Err(PyTypeError::new_err(format!(
                "Controller.{law} needs `kd` (N·s/m): {law}(lambda_, kd, ...) or \
                 {law}(kp=..., kd=..., ...)"
            )))
        }
    };
    let mut ambiguous = None;
    let lambda = match (&l, kp) {
        (Some(_), Some(_)) => {
            return Err(PyTypeError::new_err(format!(
                "Controller.{law} takes `lambda_` or `kp` (Λ = kp/kd), not both"
            )))
        }
        (None, Some(kp)) => per_leg(kp, "kp")?.component_div(&kd),
        (Some(l), None) => {
            let lambda = per_leg(l, "lambda")?;
            if n >= 1 && lambda.amax() > LAMBDA_POSITIONAL_MAX {
                let (a, b) = (lambda.amax(), kd.amax());
                ambiguous = Some(format!(
                    "Controller.{law}({a}, {b}, ...) is ambiguous: its first gain is Λ (1/s), \
                     and {a} 1/s, a time constant under 1 ms, reads as a stiffness K_p \
                     (pd_plus(kp, kd) takes K_p first). Pass gains by keyword: \
                     {law}(kp={a}, kd={b}, ...) for Λ = K_p/K_D = {}, or \
                     {law}(lambda_={a}, kd={b}, ...) to mean Λ = {a} 1/s",
                    a / b
                ));
            }
            lambda
        }
        (None, None) => {
            return Err(PyTypeError::new_err(format!(
                "Controller.{law} needs `lambda_` (1/s) or `kp` (N/m, Λ = kp/kd)"
            )))
        }
    };
    Ok((lambda, kd, rest, ambiguous))
}

#[pymethods]
impl PyController {
    /// The registered law `kind` from its parameters as keywords (`Controller.laws()` gives
    /// their names, units and defaults): for example
    /// `Controller.build("pd_plus", kp=4000.0, kd=150.0)`.
    #[staticmethod]
    #[pyo3(name = "build", signature = (kind, /, **params))]
    fn build_law(py: Python<'_>, kind: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let items = kwargs(params)?;
        let refs: Vec<(&str, Option<&Bound<'_, PyAny>>)> =
            items.iter().map(|(k, v)| (k.as_str(), Some(v))).collect();
        Self::from_keywords(py, kind, &refs)
    }

    /// The laws of the registry: for each, a dict with its `name`, `label`, `summary`,
    /// whether it has a PD `tuning`, and its `params` (each a dict of `name`, `unit`,
    /// `shape`, `required`, `default`, `doc`).
    #[staticmethod]
    fn laws(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
        let list = PyList::empty(py);
        for e in LAWS {
            let d = PyDict::new(py);
            d.set_item("name", e.name)?;
            d.set_item("label", e.label)?;
            d.set_item("summary", e.summary)?;
            d.set_item("tuning", e.tuned(1.0, 1.0, 1.0).is_some())?;
            d.set_item("params", params_to_py(py, e.params)?)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// The law `kind` tuned like a PD law of stiffness `kp` (N/m) and damping `kd` (N s/m)
    /// on legs of effective mass `mass` (kg) (PD+ and PD + gravity take the gains as they
    /// are, Slotine–Li `Λ = kp/kd` and the same `K_D`, computed torque the gains per unit
    /// mass); None for a law without gains.
    #[staticmethod]
    fn tuned(py: Python<'_>, kind: &str, kp: f64, kd: f64, mass: f64) -> PyResult<Option<Self>> {
        match law_entry(kind).py_err(py)?.tuned(kp, kd, mass) {
            None => Ok(None),
            Some(law) => Ok(Some(PyController {
                law: law.py_err(py)?,
            })),
        }
    }

    /// PD with gravity compensation for a set point (the paper's eq. 14, corrected):
    /// `u = G_q(q) − K_p (q − q*) − K_d q̇`, with `q*` the reference's `q`.
    #[staticmethod]
    #[pyo3(signature = (kp, kd, force_limit=None))]
    fn pd_gravity(
        py: Python<'_>,
        kp: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
        force_limit: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Self::from_keywords(
            py,
            "pd_gravity",
            &[
                ("kp", Some(kp)),
                ("kd", Some(kd)),
                ("force_limit", force_limit),
            ],
        )
    }

    /// PD+ (Paden & Panja), the paper's tracking law:
    /// `u = M q̈_d + C_q(q, q̇) q̇_d + G_q + (c_v + b_r) q̇ − K_p e − K_d ė`.
    #[staticmethod]
    #[pyo3(signature = (kp, kd, force_limit=None))]
    fn pd_plus(
        py: Python<'_>,
        kp: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
        force_limit: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Self::from_keywords(
            py,
            "pd_plus",
            &[
                ("kp", Some(kp)),
                ("kd", Some(kd)),
                ("force_limit", force_limit),
            ],
        )
    }

    /// Slotine–Li: `u = M q̈_r + C_q(q, q̇) q̇_r + G_q + (c_v + b_r) q̇ − K_D s`,
    /// `q̇_r = q̇_d − Λ e`, `s = ė + Λ e`. Gains `(lambda_, kd)` (Λ in 1/s, K_D in N·s/m), or by
    /// keyword `kp=` and `kd=` in PD's units (`Λ = K_p / K_D`). A first positional gain above
    /// 1000 1/s (a time constant under one 1 kHz period: a stiffness `K_p` passed where Λ
    /// goes) raises `TypeError`; by keyword, `lambda_=` takes any value.
    #[staticmethod]
    #[pyo3(
        signature = (*args, lambda_=None, kd=None, force_limit=None, kp=None),
        text_signature = "(lambda_=None, kd=None, force_limit=None, *, kp=None)"
    )]
    fn slotine_li(
        py: Python<'_>,
        args: &Bound<'_, pyo3::types::PyTuple>,
        lambda_: Option<&Bound<'_, PyAny>>,
        kd: Option<&Bound<'_, PyAny>>,
        force_limit: Option<&Bound<'_, PyAny>>,
        kp: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (lambda, kd, rest, ambiguous) = slotine_gains(
            "slotine_li",
            &["lambda_", "kd", "force_limit"],
            args,
            &[lambda_, kd, force_limit],
            kp,
        )?;
        // Gains that are no gains are refused by name first; then an ambiguous call.
        let c =
            SlotineLi::new(lambda, kd, opt_real(rest[0].as_ref(), "force_limit")?).py_err(py)?;
        if let Some(message) = ambiguous {
            return Err(pyo3::exceptions::PyTypeError::new_err(message));
        }
        Ok(PyController {
            law: AnyLaw::new(c),
        })
    }

    /// Computed torque: `u = M (q̈_d − K_d ė − K_p e) + c_q(q, q̇) + G_q + (c_v + b_r) q̇`.
    #[staticmethod]
    #[pyo3(signature = (kp, kd, force_limit=None))]
    fn computed_torque(
        py: Python<'_>,
        kp: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
        force_limit: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Self::from_keywords(
            py,
            "computed_torque",
            &[
                ("kp", Some(kp)),
                ("kd", Some(kd)),
                ("force_limit", force_limit),
            ],
        )
    }

    /// Open loop: the leg forces of the table `commands` (N, 6) (N), row `k` held over the
    /// control tick `[t_k, t_{k+1})` whatever the measurement (docs/plant.md). Each command
    /// (`update`, `Plant.control`, a tick of `simulate`) takes the next row; every run starts
    /// at row 0. A run of `n` ticks needs `n` rows. No force limit, no gains; `lyapunov` is
    /// NaN (an open-loop law has no Lyapunov function).
    #[staticmethod]
    fn open_loop(py: Python<'_>, commands: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::from_keywords(py, "open_loop", &[("commands", Some(commands))])
    }

    /// Adaptive Slotine–Li (docs/adaptive.md): `u = Y(q, q̇, q̇_r, q̈_r) θ̂ − K_D s` with the
    /// estimate updated every tick, `θ̂ ← Π(θ̂ − T_c Γ Yᵀ s)`, from the model's parameters
    /// (`Platform.parameters()`, 17 numbers) at each run's start. `gamma` is `Γ`: a number
    /// (`Γ = γ I`), 17 numbers (diagonal) or a symmetric positive semidefinite (17, 17)
    /// matrix; `lower`, `upper` bound `θ̂` (17 numbers each, ±inf allowed; default none).
    /// With `gamma=0` it is `slotine_li` bit for bit. The gains as for `slotine_li`: `kp=` and
    /// `kd=` by keyword give `Λ = K_p / K_D`, and a first positional gain above 1000 1/s raises
    /// `TypeError`.
    #[staticmethod]
    #[pyo3(
        signature = (*args, lambda_=None, kd=None, gamma=None, lower=None, upper=None, force_limit=None, kp=None),
        text_signature = "(lambda_=None, kd=None, gamma=None, lower=None, upper=None, force_limit=None, *, kp=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn adaptive_slotine_li(
        py: Python<'_>,
        args: &Bound<'_, pyo3::types::PyTuple>,
        lambda_: Option<&Bound<'_, PyAny>>,
        kd: Option<&Bound<'_, PyAny>>,
        gamma: Option<&Bound<'_, PyAny>>,
        lower: Option<&Bound<'_, PyAny>>,
        upper: Option<&Bound<'_, PyAny>>,
        force_limit: Option<&Bound<'_, PyAny>>,
        kp: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (lambda, kd, rest, ambiguous) = slotine_gains(
            "adaptive_slotine_li",
            &["lambda_", "kd", "gamma", "lower", "upper", "force_limit"],
            args,
            &[lambda_, kd, gamma, lower, upper, force_limit],
            kp,
        )?;
        let Some(gamma) = &rest[0] else {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "Controller.adaptive_slotine_li needs `gamma` (Γ, the adaptation gain)",
            ));
        };
        let (lambda, kd) = (py6(py, &lambda).into_any(), py6(py, &kd).into_any());
        // Values that are no gains are refused by name first; then an ambiguous call.
        let law = Self::from_keywords(
            py,
            "adaptive_slotine_li",
            &[
                ("lambda", Some(&lambda)),
                ("kd", Some(&kd)),
                ("gamma", Some(gamma)),
                ("lower", rest[1].as_ref()),
                ("upper", rest[2].as_ref()),
                ("force_limit", rest[3].as_ref()),
            ],
        )?;
        if let Some(message) = ambiguous {
            return Err(pyo3::exceptions::PyTypeError::new_err(message));
        }
        Ok(law)
    }

    /// The names of the law's on-line estimate (an adaptive law's θ, in order), or None for a
    /// law without one.
    #[getter]
    fn parameter_names(&self) -> Option<Vec<String>> {
        let names = self.law.controller().estimate_names();
        (!names.is_empty()).then_some(names)
    }

    /// The law's on-line estimate used by its last command (an adaptive law's `θ̂`, zeros
    /// before any), or None for a law without one.
    #[getter]
    fn theta_hat<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let law = self.law.controller();
        (!law.estimate_names().is_empty()).then(|| PyArray1::from_slice(py, law.estimate()))
    }

    /// Starts the law afresh, as every run does (an adaptive law forgets its estimate: the
    /// next `update` starts from the model's parameters), told first, as a run tells it, the
    /// true platform `plant` if known (the `θ̃` of an adaptive law's Lyapunov function) and
    /// `control_period` (s, default 1 ms; an adaptive law's update period).
    #[pyo3(signature = (plant=None, control_period=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        plant: Option<PyRef<'_, PyPlatform>>,
        control_period: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let period = opt_real(control_period, "control_period")?
            .unwrap_or(stewart_core::defaults::CONTROL_PERIOD);
        if !(period.is_finite() && period > 0.0) {
            return Err(input_error(
                py,
                "control_period",
                format!("{period} must be finite and positive (s)"),
            ));
        }
        let law = self.law.controller_mut();
        law.begin_run(plant.as_ref().map(|p| &p.inner), period);
        law.reset();
        Ok(())
    }

    /// The law's parameters under their registry names (`Controller.laws()`), as
    /// `Controller.build(kind, **params)` takes them: per-leg gains (6,), vectors (n,) (±inf
    /// for no bound), square matrices (n, n), tables (N, 6), numbers or None.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let json = self.law.to_json();
        for p in self.law.params() {
            let v = json.get(p.name).unwrap_or(&Value::Null);
            let obj = match (p.shape, v) {
                (_, Value::Null) => py.None().into_bound(py),
                (Shape::PerLeg | Shape::Six, v) => py6(py, &json_six(v)).into_any(),
                (Shape::Rows, v) => py_rows(py, &json_rows(v)).into_any(),
                (Shape::Vector(_) | Shape::Times, v) => {
                    PyArray1::from_vec(py, json_reals(v)).into_any()
                }
                (Shape::Square(n), v) => {
                    let flat: Vec<f64> = v
                        .as_array()
                        .map_or_else(Vec::new, |rows| rows.iter().flat_map(json_reals).collect());
                    numpy::PyArray1::from_vec(py, flat)
                        .reshape([n, n])?
                        .into_any()
                }
                (_, v) => crate::params::json_to_py(py, v)?,
            };
            d.set_item(p.name, obj)?;
        }
        Ok(d)
    }

    /// The law's table (N, 6) (the open-loop forces, N), or None for a law without one.
    #[getter]
    fn commands<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray2<f64>>> {
        let (_, table) = self.law.params_of_shape(Shape::Rows).into_iter().next()?;
        Some(py_rows(py, &json_rows(&table)))
    }

    /// The law's name: one of `Controller.laws()` (`pd_gravity`, `pd_plus`, `slotine_li`,
    /// `computed_torque`, `open_loop`, ...).
    #[getter]
    fn kind(&self) -> &'static str {
        self.law.name()
    }

    /// The gains (the per-leg parameters) as a dict of `(6,)` arrays.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.law.params_of_shape(Shape::PerLeg) {
            d.set_item(k, py6(py, &json_six(&v)))?;
        }
        Ok(d)
    }

    /// The symmetric force limit (N), or None.
    #[getter]
    fn force_limit(&self) -> Option<f64> {
        self.law.controller().force_limit()
    }

    /// The command (leg forces, N) for a measurement and a reference (`JointReference` or
    /// `(q, qd, qdd)`), on the controller's `model` (default: the measurement's platform);
    /// limited to `force_limit`. The model terms are evaluated at the measurement's pose.
    #[pyo3(signature = (measurement, reference, model=None))]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        measurement: &PyMeasurement,
        reference: &Bound<'py, PyAny>,
        model: Option<PyRef<'py, PyPlatform>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let r = PyJointReference::from_any(reference)?;
        let p = match &model {
            Some(m) => &m.inner,
            None => &measurement.platform.get().inner,
        };
        let law = self.law.controller_mut();
        law.check_next().py_err(py)?;
        let (u, _) = stewart_core::control_step(p, law, &measurement.inner, &r).py_err(py)?;
        Ok(py6(py, &u))
    }

    /// The law's Lyapunov function `V` (J) at a measurement and reference, on `model`
    /// (default: the measurement's platform).
    #[pyo3(signature = (measurement, reference, model=None))]
    fn lyapunov(
        &self,
        py: Python<'_>,
        measurement: &PyMeasurement,
        reference: &Bound<'_, PyAny>,
        model: Option<PyRef<'_, PyPlatform>>,
    ) -> PyResult<f64> {
        let r = PyJointReference::from_any(reference)?;
        let p = match &model {
            Some(m) => &m.inner,
            None => &measurement.platform.get().inner,
        };
        let model = p.joint_dynamics(&measurement.inner.pose).py_err(py)?;
        let input = ControlInput {
            platform: p,
            model: &model,
            q: measurement.inner.q,
            qd: measurement.inner.qd,
            reference: r,
        };
        Ok(self.law.controller().lyapunov(&input))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        crate::pickle::reduce(py, "controller", &self.law.to_bytes(), None)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyController>()
            .is_ok_and(|o| o.borrow().law == self.law)
    }

    fn __repr__(&self) -> String {
        let mut parts: Vec<String> = self
            .law
            .params_of_shape(Shape::PerLeg)
            .iter()
            .map(|(k, v)| format!("{k}={:?}", json_six(v).as_slice()))
            .collect();
        for (_, v) in self.law.params_of_shape(Shape::Rows) {
            parts.push(format!("<{} rows>", v.as_array().map_or(0, Vec::len)));
        }
        for p in self.law.params() {
            if let Shape::Square(n) = p.shape {
                parts.push(format!("{}=<{n}x{n}>", p.name));
            }
        }
        format!("Controller.{}({})", self.kind(), parts.join(", "))
    }
}

fn json_six(v: &Value) -> Vector6<f64> {
    let x: Vec<f64> = v
        .as_array()
        .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
        .unwrap_or_default();
    Vector6::from_iterator(x.into_iter().chain(std::iter::repeat(f64::NAN)))
}

/// Numbers of a serde list, the registry's infinities (`"inf"`, `"-inf"`) included.
fn json_reals(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| {
            a.iter()
                .map(|x| serde_json::from_value::<Extended>(x.clone()).map_or(f64::NAN, |e| e.0))
                .collect()
        })
        .unwrap_or_default()
}

fn json_rows(v: &Value) -> Vec<Vector6<f64>> {
    v.as_array()
        .map(|a| a.iter().map(json_six).collect())
        .unwrap_or_default()
}
