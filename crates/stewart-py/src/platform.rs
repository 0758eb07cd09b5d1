//! `stewart.Platform`: parameters, kinematics and dynamics.

use nalgebra::{Matrix6, Vector3, Vector6};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stewart_core::{Design, FkOptions, FkStatus, ParameterWarning, Platform, Pose};

use crate::classes::PyPlatform;
use crate::convert::*;
use crate::errors::{raise, Exc, IntoPy};

fn pose_of(x: &Vector6<f64>) -> Pose {
    Pose::from_vector(x)
}

impl PyPlatform {
    /// Applies `f(pose, rows)` over broadcast batches of 6-vector arguments, the first of
    /// which is the pose: `(6,)` arguments broadcast against `(N, 6)` ones.
    fn map_rows<F, const K: usize>(
        &self,
        py: Python<'_>,
        function: &str,
        args: [(&Bound<'_, PyAny>, &str); K],
        f: F,
    ) -> PyResult<(Vec<Vector6<f64>>, bool)>
    where
        F: Fn(&Platform, &Pose, [&Vector6<f64>; K]) -> stewart_core::Result<Vector6<f64>> + Sync,
    {
        let mut batches = Vec::with_capacity(K);
        let mut batched = false;
        for (obj, name) in args {
            let (rows, b) = batch6(obj, name)?;
            batched |= b;
            batches.push((name, rows));
        }
        let sizes: Vec<(&str, usize)> = batches.iter().map(|(n, r)| (*n, r.len())).collect();
        let n = broadcast(py, &sizes)?;
        let p = &self.inner;
        let out: stewart_core::Result<Vec<_>> = py.detach(|| {
            (0..n)
                .map(|k| {
                    let rows: [&Vector6<f64>; K] = std::array::from_fn(|j| row(&batches[j].1, k));
                    f(p, &pose_of(rows[0]), rows)
                })
                .collect()
        });
        let out = out.py_err(py)?;
        // Finite inputs can still overflow: refuse the row, naming the function and inputs.
        if let Some(k) = out.iter().position(|r| !r.iter().all(|x| x.is_finite())) {
            let inputs: Vec<String> = batches
                .iter()
                .map(|(name, rows)| format!("`{name}` = {:?}", row(rows, k).as_slice()))
                .collect();
            let at = if n > 1 {
                format!(" (row {k})")
            } else {
                String::new()
            };
            finite_output(py, out[k].as_slice(), || {
                (
                    format!("Platform.{function}"),
                    format!("{}{at}", inputs.join(", ")),
                )
            })?;
        }
        Ok((out, batched))
    }

    fn mats<'py, F>(
        &self,
        py: Python<'py>,
        function: &str,
        arg: &Bound<'py, PyAny>,
        f: F,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(&Platform, &Pose) -> stewart_core::Result<Matrix6<f64>>,
    {
        let (a, batched) = batch6(arg, "pose")?;
        let out: stewart_core::Result<Vec<_>> =
            a.iter().map(|x| f(&self.inner, &pose_of(x))).collect();
        let out = out.py_err(py)?;
        for (k, m) in out.iter().enumerate() {
            finite_output(py, m.as_slice(), || {
                (
                    format!("Platform.{function}"),
                    format!("`pose` = {:?}", a[k].as_slice()),
                )
            })?;
        }
        Ok(py_mats6(py, &out, batched))
    }
}

#[pymethods]
impl PyPlatform {
    /// The built-in default platform (docs/parameters.md §2; values documented in the README).
    #[staticmethod]
    fn default() -> Self {
        PyPlatform {
            inner: Platform::default(),
        }
    }

    /// A platform from the parameter file's keys as a dict (missing keys take the defaults;
    /// a missing `actuator` table means ideal force actuators).
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Self> {
        if !d.is_instance_of::<PyDict>() {
            return Err(raise(
                py,
                Exc::Parameter,
                format!(
                    "parameter `(root)`: expected a dict, got {}",
                    d.get_type().name()?
                ),
            ));
        }
        let json = py
            .import("stewart._params")?
            .call_method1("to_json", (d,))?;
        let text: String = json.extract()?;
        let (inner, warnings) = Platform::from_json_str_with_warnings(&text).py_err(py)?;
        warn_parameters(py, &warnings)?;
        Ok(PyPlatform { inner })
    }

    /// A platform from TOML text of the parameter file.
    #[staticmethod]
    fn from_toml_string(py: Python<'_>, text: &str) -> PyResult<Self> {
        let (inner, warnings) = Platform::from_toml_str_with_warnings(text).py_err(py)?;
        warn_parameters(py, &warnings)?;
        Ok(PyPlatform { inner })
    }

    /// A platform from a TOML parameter file (docs/parameters.md).
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            raise(
                py,
                Exc::Parameter,
                format!("cannot read parameter file {}: {e}", path.display()),
            )
        })?;
        let (inner, warnings) = Platform::from_toml_str_with_warnings(&text)
            .map_err(|e| raise(py, Exc::Parameter, format!("{}: {e}", path.display())))?;
        warn_parameters_in(py, &warnings, Some(&path))?;
        Ok(PyPlatform { inner })
    }

    /// Writes the parameter file as TOML (every key written).
    fn to_toml(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        std::fs::write(&path, self.inner.to_toml_string()).map_err(|e| {
            raise(
                py,
                Exc::Stewart,
                format!("cannot write {}: {e}", path.display()),
            )
        })
    }

    /// The parameter file as TOML text (every key written).
    fn to_toml_string(&self) -> String {
        self.inner.to_toml_string()
    }

    /// The parameter file as a dict, exactly the schema of docs/parameters.md.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?
            .call_method1("loads", (self.inner.to_json_string(),))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        match other.cast::<PyPlatform>() {
            Ok(o) => o.get().inner == self.inner,
            Err(_) => false,
        }
    }

    fn __repr__(&self) -> String {
        let kind = stewart_core::ActuatorModel::name(&self.inner.actuator);
        format!(
            "Platform(mass={} kg, legs {}+{} kg, stroke [{}, {}] m, actuator={kind})",
            self.inner.mass,
            self.inner.legs.lower_mass,
            self.inner.legs.upper_mass,
            self.inner.legs.stroke_min,
            self.inner.legs.stroke_max
        )
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyAny>,))> {
        let ctor = py
            .import("stewart._core")?
            .getattr("Platform")?
            .getattr("from_dict")?;
        Ok((ctor, (self.to_dict(py)?,)))
    }

    /// The same platform with ideal force actuators.
    fn with_ideal_actuators(&self) -> Self {
        PyPlatform {
            inner: self.inner.with_ideal_actuators(),
        }
    }

    /// This platform with the actuators of kind `kind` (an alias names its kind): `"ideal"`
    /// gives ideal force actuators; the platform's own kind gives it unchanged; any other kind
    /// is refused, naming the argument `actuators`.
    fn _with_actuator_kind(&self, py: Python<'_>, kind: &str) -> PyResult<Self> {
        let own = stewart_core::ActuatorModel::name(&self.inner.actuator);
        match stewart_core::Actuator::canonical(kind) {
            Some("ideal") => Ok(self.with_ideal_actuators()),
            Some(name) if name == own => Ok(self.clone()),
            Some(name) => Err(input_error(
                py,
                "actuators",
                format!("{name:?} but this platform has {own:?} actuators"),
            )),
            None => Err(input_error(
                py,
                "actuators",
                format!(
                    "{kind:?}; use None or one of {:?}",
                    stewart_core::Actuator::NAMES
                ),
            )),
        }
    }

    /// Whether the actuators have states of their own (the DC motors' armature currents).
    #[getter]
    fn actuator_states(&self) -> bool {
        stewart_core::ActuatorModel::has_states(&self.inner.actuator)
    }

    /// The same platform with massless legs.
    fn with_massless_legs(&self) -> Self {
        PyPlatform {
            inner: self.inner.with_massless_legs(),
        }
    }

    // --- Payload, perturbed platforms, design builder, dry friction and end stops ---

    /// A platform from the usual design parameters of a symmetric 6-6 platform (SI units,
    /// angles in rad).
    ///
    /// Base joints in three pairs at `120°k ± base_pair_angle` (default 10°) on a circle of
    /// `base_radius`; platform joints at `120°k + 60° ± platform_pair_angle` on a circle of
    /// `platform_radius`, the legs zig-zag as in the default platform. Without
    /// `platform_pair_angle` it is solved so that every leg is `leg_length` long (default
    /// 0.22 m) at the home pose `[0, 0, home_height, 0, 0, 0]`; give one of the two, not both.
    /// The platform is a thin disc of `platform_radius` and `platform_mass`; the leg bodies
    /// are the default's scaled to the home leg length `L0` (centres of mass `0.05 m L0/0.22 m`,
    /// inertias the default radii of gyration times `L0/0.22 m` at the new masses, unless
    /// given; docs/realism.md). Everything else is the
    /// default platform's. The defaults give `Platform.default()` (to rounding).
    #[staticmethod]
    #[pyo3(
        signature = (*, base_radius=None, platform_radius=None, base_pair_angle=None, platform_pair_angle=None, home_height=None, leg_length=None, platform_mass=None, lower_mass=None, upper_mass=None, lower_inertia=None, upper_inertia=None, stroke=None, actuator="dc_motor_ball_screw"),
        text_signature = "(*, base_radius=0.1, platform_radius=0.08, base_pair_angle=None, platform_pair_angle=None, home_height=0.21, leg_length=None, platform_mass=1.5, lower_mass=0.3, upper_mass=0.15, lower_inertia=None, upper_inertia=None, stroke=None, actuator='dc_motor_ball_screw')"
    )]
    #[allow(clippy::too_many_arguments)]
    fn build(
        py: Python<'_>,
        base_radius: Option<&Bound<'_, PyAny>>,
        platform_radius: Option<&Bound<'_, PyAny>>,
        base_pair_angle: Option<&Bound<'_, PyAny>>,
        platform_pair_angle: Option<&Bound<'_, PyAny>>,
        home_height: Option<&Bound<'_, PyAny>>,
        leg_length: Option<&Bound<'_, PyAny>>,
        platform_mass: Option<&Bound<'_, PyAny>>,
        lower_mass: Option<&Bound<'_, PyAny>>,
        upper_mass: Option<&Bound<'_, PyAny>>,
        lower_inertia: Option<&Bound<'_, PyAny>>,
        upper_inertia: Option<&Bound<'_, PyAny>>,
        stroke: Option<&Bound<'_, PyAny>>,
        actuator: &str,
    ) -> PyResult<Self> {
        // Numbers follow the input rules (docs/conventions.md): no strings, booleans or NaN.
        let or = |x: Option<&Bound<'_, PyAny>>, name: &str, default: f64| -> PyResult<f64> {
            Ok(opt_real(x, name)?.unwrap_or(default))
        };
        let base_radius = or(base_radius, "base_radius", 0.10)?;
        let platform_radius = or(platform_radius, "platform_radius", 0.08)?;
        let base_pair_angle = opt_real(base_pair_angle, "base_pair_angle")?;
        let platform_pair_angle = opt_real(platform_pair_angle, "platform_pair_angle")?;
        let home_height = or(home_height, "home_height", 0.21)?;
        let leg_length = opt_real(leg_length, "leg_length")?;
        let platform_mass = or(platform_mass, "platform_mass", 1.5)?;
        let lower_mass = or(lower_mass, "lower_mass", 0.3)?;
        let upper_mass = or(upper_mass, "upper_mass", 0.15)?;
        let lower_inertia = opt_real(lower_inertia, "lower_inertia")?;
        let upper_inertia = opt_real(upper_inertia, "upper_inertia")?;
        let stroke = match stroke {
            None => None,
            Some(s) if s.is_none() => None,
            Some(s) => {
                let pair: Vec<Bound<'_, PyAny>> = s.try_iter()?.collect::<PyResult<_>>()?;
                if pair.len() != 2 {
                    return Err(input_error(
                        py,
                        "stroke",
                        format!("expected (L_min, L_max), got {} values", pair.len()),
                    ));
                }
                Some((real(&pair[0], "stroke")?, real(&pair[1], "stroke")?))
            }
        };
        let d = Design::default();
        let actuator =
            stewart_core::Actuator::from_table(actuator, Default::default()).map_err(|_| {
                input_error(
                    py,
                    "actuator",
                    format!(
                        "{actuator:?}: expected one of {:?}",
                        stewart_core::Actuator::NAMES
                    ),
                )
            })?;
        let design = Design {
            base_radius,
            platform_radius,
            base_pair_angle: base_pair_angle.unwrap_or(d.base_pair_angle),
            platform_pair_angle,
            home_height,
            leg_length,
            platform_mass,
            lower_mass,
            upper_mass,
            lower_inertia,
            upper_inertia,
            stroke: stroke.map(|(a, b)| [a, b]),
            actuator,
        };
        let inner = Platform::from_design(&design).py_err(py)?;
        let height_key = if leg_length.is_some() {
            "leg_length"
        } else {
            "home_height"
        };
        warn_parameters(
            py,
            &inner.size_warnings(["base_radius", "platform_radius", height_key, "stroke"]),
        )?;
        Ok(PyPlatform { inner })
    }

    /// This platform carrying a rigid payload: `mass` (kg, >= 0), centre of mass `com` (m, in
    /// the platform frame T) and `inertia` (3×3 kg·m², about the payload's own centre of mass,
    /// in T; positive semidefinite). The platform and payload become one rigid body by the
    /// parallel-axis theorem; a zero payload returns an equal platform. Bad values raise
    /// `InputError` naming the argument.
    #[pyo3(signature = (mass, com=None, inertia=None))]
    fn with_payload(
        &self,
        py: Python<'_>,
        mass: &Bound<'_, PyAny>,
        com: Option<&Bound<'_, PyAny>>,
        inertia: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mass = real(mass, "mass")?;
        let c = match com {
            None => Vector3::zeros(),
            Some(c) => vec3(c, "com")?,
        };
        let i = match inertia {
            None => nalgebra::Matrix3::zeros(),
            Some(i) => {
                let (v, shape) = floats(i, "inertia")?;
                if shape != [3, 3] {
                    return Err(input_error(
                        py,
                        "inertia",
                        format!("expected shape (3, 3), got {shape:?}"),
                    ));
                }
                nalgebra::Matrix3::from_row_slice(&v)
            }
        };
        Ok(PyPlatform {
            inner: self.inner.with_payload(mass, &c, &i).py_err(py)?,
        })
    }

    /// θ, the parameters the dynamics are linear in (docs/identification.md): `sharing`
    /// `"shared"` (17) or `"per_leg"` (52); names and units from `parameter_names`.
    #[pyo3(signature = (sharing=None))]
    fn parameters<'py>(
        &self,
        py: Python<'py>,
        sharing: Option<&str>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = crate::regressor::sharing_of(py, sharing)?;
        Ok(crate::regressor::parameters(py, &self.inner, s))
    }

    /// `(name, unit)` of each entry of θ, in order.
    #[staticmethod]
    #[pyo3(signature = (sharing=None))]
    fn parameter_names(py: Python<'_>, sharing: Option<&str>) -> PyResult<Vec<(String, String)>> {
        Ok(crate::regressor::names(crate::regressor::sharing_of(
            py, sharing,
        )?))
    }

    /// This platform with the parameters θ; a non-physical θ raises `ParameterError` naming
    /// the parameter. What θ does not fix (geometry, limits, the split of the legs' bodies) is
    /// kept from this platform.
    #[pyo3(signature = (theta, sharing=None))]
    fn with_parameters(
        &self,
        py: Python<'_>,
        theta: &Bound<'_, PyAny>,
        sharing: Option<&str>,
    ) -> PyResult<Self> {
        let s = crate::regressor::sharing_of(py, sharing)?;
        Ok(PyPlatform {
            inner: crate::regressor::with_parameters(py, &self.inner, theta, s)?,
        })
    }

    /// The joint-space regressor `Y` (6 × n_θ) at `pose` with
    /// `Y θ = (M_q + J_r I) a + C_q(q, q̇) v + G_q + (c_v + b_r) q̇ + F_c tanh(q̇/v_s)`;
    /// `(N, 6)` arguments give `(N, 6, n_θ)`.
    #[pyo3(signature = (pose, qdot, v, a, sharing=None))]
    fn regressor<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
        sharing: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let s = crate::regressor::sharing_of(py, sharing)?;
        crate::regressor::regressor(
            py,
            &self.inner,
            [(pose, "pose"), (qdot, "qdot"), (v, "v"), (a, "a")],
            s,
        )
    }

    /// The regressor at the poses of leg lengths `q` (forward kinematics, each sample started
    /// from the previous pose, the first from `guess`, home by default): `(Y, poses)`.
    #[pyo3(signature = (q, qdot, v, a, guess=None, sharing=None))]
    #[allow(clippy::too_many_arguments)]
    fn regressor_at_lengths<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
        guess: Option<&Bound<'py, PyAny>>,
        sharing: Option<&str>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let s = crate::regressor::sharing_of(py, sharing)?;
        let g = opt_vec6(guess, "guess")?;
        crate::regressor::regressor_at_lengths(
            py,
            &self.inner,
            [(q, "q"), (qdot, "qdot"), (v, "v"), (a, "a")],
            g,
            s,
        )
    }

    /// What `regressor(...) @ parameters()` equals, from the dynamics:
    /// `(M_q + J_r I) a + C_q(q, q̇) v + G_q + (c_v + b_r) q̇ + F_c tanh(q̇/v_s)` (N).
    fn model_terms<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::regressor::model_terms(
            py,
            &self.inner,
            [(pose, "pose"), (qdot, "qdot"), (v, "v"), (a, "a")],
        )
    }

    /// The base parameters (QR, pivoting in θ's order, of the regressor stacked over `samples`
    /// random states near home): a dict with `independent`, `dependent` (indices of θ),
    /// `combination` (θ_b = θ[independent] + combination @ θ[dependent]), `pivots`,
    /// `tolerance` and `description` (what was merged or dropped).
    #[pyo3(signature = (sharing=None, samples=60, seed=0))]
    fn base_parameters<'py>(
        &self,
        py: Python<'py>,
        sharing: Option<&str>,
        samples: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let s = crate::regressor::sharing_of(py, sharing)?;
        crate::regressor::base(py, &self.inner, s, samples, seed)
    }

    /// A platform with parameters drawn around this one's: `spec` maps parameter-file keys
    /// (`"platform.mass"`, `"legs.lower_mass"`, `"geometry.base_joints"`, ...) to a spread,
    /// `{"relative": 0.1}` (±10 % of the value) or `{"absolute": 5e-4}` (in the key's unit, per
    /// coordinate), with `"distribution": "uniform"` (default; the spread is the half-width) or
    /// `"normal"` (the spread is the standard deviation); a bare number is a uniform relative
    /// spread. The same `seed` (an integer in [0, 2⁶⁴)) gives the same platform on every
    /// machine. Each draw is validated like a parameter file and redrawn if it breaks a
    /// bound; after 1000 invalid draws a `ParameterError` names the key.
    fn perturbed(
        &self,
        py: Python<'_>,
        seed: &Bound<'_, PyAny>,
        spec: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let seed: u64 = if seed.is_instance_of::<pyo3::types::PyBool>() {
            None
        } else {
            seed.extract().ok()
        }
        .ok_or_else(|| {
            input_error(
                py,
                "seed",
                format!("{seed}: expected an integer in [0, 2**64)"),
            )
        })?;
        if !spec.is_instance_of::<PyDict>() {
            return Err(input_error(
                py,
                "spec",
                format!("expected a dict, got {}", spec.get_type().name()?),
            ));
        }
        let json = py
            .import("stewart._params")?
            .call_method1("to_json", (spec,))
            .map_err(|e| input_error(py, "spec", e.value(py).to_string()))?;
        let text: String = json.extract()?;
        let spec = stewart_core::perturb::spec_from_json_str(&text).py_err(py)?;
        let p = &self.inner;
        Ok(PyPlatform {
            inner: py.detach(|| p.perturbed(seed, &spec)).py_err(py)?,
        })
    }

    /// Dry friction forces `f(q̇)` (N) at leg rates `qd` `(6,)` or `(N, 6)` (m/s):
    /// `f_i = F_c tanh(q̇_i/v_s) + (F_s − F_c) exp(−(q̇_i/v_st)²) tanh(q̇_i/v_s)`, with the
    /// sign of the rate. They resist the motion beside the viscous term:
    /// `M_q q̈ + c_q + G_q + c_v q̇ + f = u + d`; `q̇ᵀ f ≥ 0`. Zero without dry friction.
    fn friction_forces<'py>(
        &self,
        py: Python<'py>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(py, "friction_forces", [(qd, "qd")], |p, _, [v]| {
            Ok(p.friction_forces(v))
        })?;
        Ok(py_batch(py, &out, b))
    }

    /// The slopes `∂f_i/∂q̇_i` (N·s/m) of `friction_forces` at leg rates `qd` (the Jacobian
    /// is diagonal); the largest is `F_s/v_s`, at rest.
    fn friction_slopes<'py>(
        &self,
        py: Python<'py>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(py, "friction_slopes", [(qd, "qd")], |p, _, [v]| {
            Ok(p.friction_slopes(v))
        })?;
        Ok(py_batch(py, &out, b))
    }

    /// End-stop forces (N) at leg lengths `q` and rates `qd`: outside the stroke
    /// `−k_e (q − L_max) − c_e q̇` above and `−k_e (q − L_min) − c_e q̇` below, clamped so that
    /// a stop only pushes the leg back; zero inside the stroke and without end stops. They act
    /// on the legs like the actuator forces: `M_q q̈ + … = u + d + e`.
    fn end_stop_forces<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(
            py,
            "end_stop_forces",
            [(q, "q"), (qd, "qd")],
            |p, _, [q, v]| Ok(p.end_stop_forces(q, v)),
        )?;
        Ok(py_batch(py, &out, b))
    }

    /// The smallest effective leg mass (kg) at a pose (default: home): the smallest eigenvalue
    /// of `M_q + J_r 1`, with `J_r` the DC motors' reflected rotor inertia.
    #[pyo3(signature = (pose=None))]
    fn effective_leg_mass(&self, py: Python<'_>, pose: Option<&Bound<'_, PyAny>>) -> PyResult<f64> {
        let x = opt_vec6(pose, "pose")?.unwrap_or(self.inner.home_pose);
        self.inner.effective_leg_mass(&pose_of(&x)).py_err(py)
    }

    /// The longest explicit-integration substep (s) the dry friction allows,
    /// `2 m_eff v_s / F_s` with `m_eff = effective_leg_mass()` at home; `None` without dry
    /// friction.
    fn friction_substep_limit(&self, py: Python<'_>) -> PyResult<Option<f64>> {
        self.inner.friction_substep_limit().py_err(py)
    }

    /// Refuses an integration substep `h` (s) longer than `friction_substep_limit()` or
    /// `end_stop_substep_limit()`: a `ParameterError` naming the keys and the bound.
    fn check_substep(&self, py: Python<'_>, h: &Bound<'_, PyAny>) -> PyResult<()> {
        let h = real(h, "h")?;
        self.inner.check_substep(h).py_err(py)
    }

    /// The longest explicit-integration substep (s) the end stops allow, `2/|λ|` of
    /// `m_eff ẍ + c_e ẋ + k_e x = 0`; `None` without end stops.
    fn end_stop_substep_limit(&self, py: Python<'_>) -> PyResult<Option<f64>> {
        self.inner.end_stop_substep_limit().py_err(py)
    }

    /// Home pose `[px, py, pz, roll, pitch, yaw]` (m, rad).
    #[getter]
    fn home_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        py6(py, &self.inner.home_pose)
    }

    /// Base joint centres in B, `(6, 3)` m.
    #[getter]
    fn base_joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        joints(py, &self.inner.base_joints)
    }

    /// Platform joint centres in T, `(6, 3)` m.
    #[getter]
    fn platform_joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        joints(py, &self.inner.platform_joints)
    }

    /// Stroke limits `(L_min, L_max)`, m.
    #[getter]
    fn stroke(&self) -> (f64, f64) {
        (self.inner.legs.stroke_min, self.inner.legs.stroke_max)
    }

    /// Platform radius `ℓ` used to scale the condition number, m.
    #[getter]
    fn platform_radius(&self) -> f64 {
        self.inner.platform_radius()
    }

    /// `"ideal"` or `"dc_motor_ball_screw"`.
    #[getter]
    fn actuator_kind(&self) -> &'static str {
        stewart_core::ActuatorModel::name(&self.inner.actuator)
    }

    /// Rotor inertia reflected to each leg `J_r = J_m (2π/p_s)²` (kg); 0 for ideal actuators.
    #[getter]
    fn reflected_inertia(&self) -> f64 {
        self.inner.reflected_inertia()
    }

    /// Leg lengths `L_i` (m) at a pose `(6,)` or poses `(N, 6)`.
    fn inverse_kinematics<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(py, "inverse_kinematics", [(pose, "pose")], |p, x, _| {
            p.leg_lengths(x)
        })?;
        Ok(py_batch(py, &out, b))
    }

    /// Leg vectors `l_i = R p_i + P − b_i` in B, `(6, 3)` m, at one pose.
    fn leg_vectors<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = vec6(pose, "pose")?;
        let legs = self.inner.inverse_kinematics(&pose_of(&x)).py_err(py)?;
        let v: [Vector3<f64>; 6] = std::array::from_fn(|i| legs.n(i) * legs.length[i]);
        Ok(joints(py, &v))
    }

    /// Unit vectors `n_i = l_i / L_i` along the legs, base to platform, in B, `(6, 3)`.
    fn leg_unit_vectors<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = vec6(pose, "pose")?;
        let legs = self.inner.inverse_kinematics(&pose_of(&x)).py_err(py)?;
        let n: [Vector3<f64>; 6] = std::array::from_fn(|i| legs.n(i));
        Ok(joints(py, &n))
    }

    /// The Jacobian `J` (6×6) with `dL/dt = J [v; w]`, at a pose or `(N, 6, 6)` at N poses.
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.mats(py, "jacobian", pose, |p, x| {
            Ok(p.inverse_kinematics(x)?.jacobian)
        })
    }

    /// Leg rates `dL/dt = J t` (m/s).
    fn leg_rates<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(
            py,
            "leg_rates",
            [(pose, "pose"), (twist, "twist")],
            |p, x, [_, t]| Ok(p.inverse_kinematics(x)?.rates(t)),
        )?;
        Ok(py_batch(py, &out, b))
    }

    /// Leg accelerations `L̈ = J ṫ + J̇ t` (m/s²) for a pose, twist and `[v̇; ẇ]`.
    fn leg_accelerations<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
        accel: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(
            py,
            "leg_accelerations",
            [(pose, "pose"), (twist, "twist"), (accel, "accel")],
            |p, x, [_, t, a]| Ok(p.inverse_kinematics(x)?.accelerations(t, a)),
        )?;
        Ok(py_batch(py, &out, b))
    }

    /// Forward kinematics by Newton–Raphson on SE(3) (docs/equations.md §1.5).
    ///
    /// Returns `(pose, converged, iterations, residual)`; with `raise_on_failure` (default)
    /// a failure raises `ConvergenceError` instead. `guess` defaults to the home pose; `None`
    /// is `stewart.DEFAULT_FK_TOLERANCE` for `tolerance`, `stewart.DEFAULT_FK_MAX_ITERATIONS`
    /// for `max_iterations` and `stewart.DEFAULT_KAPPA_MAX` for `kappa_max`.
    #[pyo3(
        signature = (lengths, guess=None, tolerance=None, max_iterations=None, kappa_max=None, raise_on_failure=None),
        text_signature = "(self, lengths, guess=None, tolerance=None, max_iterations=None, kappa_max=None, raise_on_failure=True)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        lengths: &Bound<'py, PyAny>,
        guess: Option<&Bound<'py, PyAny>>,
        tolerance: Option<&Bound<'py, PyAny>>,
        max_iterations: Option<&Bound<'py, PyAny>>,
        kappa_max: Option<&Bound<'py, PyAny>>,
        raise_on_failure: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, bool, usize, f64)> {
        let raise_on_failure = opt_flag(raise_on_failure, "raise_on_failure", true)?;
        let tolerance =
            opt_real(tolerance, "tolerance")?.unwrap_or(stewart_core::defaults::FK_TOLERANCE);
        let max_iterations = opt_count(max_iterations, "max_iterations", 0)?
            .unwrap_or(stewart_core::defaults::FK_MAX_ITERATIONS as u64);
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(input_error(
                py,
                "tolerance",
                format!("{tolerance} must be positive"),
            ));
        }
        let kappa_max = kappa_of(kappa_max)?;
        check_kappa_max(py, kappa_max)?;
        let max_iterations = max_iterations as usize;
        let q = vec6(lengths, "lengths")?;
        let g = opt_vec6(guess, "guess")?.unwrap_or(self.inner.home_pose);
        let opts = FkOptions {
            tolerance,
            max_iterations,
            kappa_max,
        };
        let sol = self.inner.forward_kinematics(&q, &pose_of(&g), &opts);
        let converged = sol.status == FkStatus::Converged;
        if !converged && raise_on_failure {
            sol.into_result().py_err(py)?;
        }
        Ok((
            py6(py, &sol.pose.to_vector()),
            converged,
            sol.iterations,
            sol.residual,
        ))
    }

    /// Scaled condition number `κ = cond₂(J D)`, `D = diag(1,1,1,1/ℓ,1/ℓ,1/ℓ)` (docs/equations.md §1.6).
    fn condition_number(&self, py: Python<'_>, pose: &Bound<'_, PyAny>) -> PyResult<f64> {
        let x = vec6(pose, "pose")?;
        self.inner.condition_number(&pose_of(&x)).py_err(py)
    }

    /// The legs outside `[L_min, L_max]` at these lengths: a list of `(leg, length, excess)`,
    /// legs numbered 1 to 6, excess positive above `L_max` and negative below `L_min` (m).
    fn stroke_violations(&self, lengths: &Bound<'_, PyAny>) -> PyResult<Vec<(usize, f64, f64)>> {
        let q = vec6(lengths, "lengths")?;
        Ok(self
            .inner
            .stroke_violations(&q)
            .into_iter()
            .map(|v| (v.leg, v.length, v.excess))
            .collect())
    }

    /// Refuses a pose outside the stroke (`UnreachablePoseError`) or beyond `kappa_max`
    /// (`SingularityError`); returns the leg lengths otherwise. `kappa_max=None` is
    /// `stewart.DEFAULT_KAPPA_MAX`.
    #[pyo3(
        signature = (pose, kappa_max=None),
        text_signature = "(self, pose, kappa_max=None)"
    )]
    fn check_pose<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        kappa_max: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let kappa_max = kappa_of(kappa_max)?;
        check_kappa_max(py, kappa_max)?;
        let x = vec6(pose, "pose")?;
        let legs = self
            .inner
            .checked_legs(&pose_of(&x), kappa_max)
            .py_err(py)?;
        Ok(py6(py, &legs.length))
    }

    // Workspace checks (bindings in workspace.rs).
    /// Every limit at one pose `(6,)` or N poses `(N, 6)`, in parallel with the GIL released:
    /// a `stewart.workspace.PoseChecks` of named arrays (margins per leg, clearance and its
    /// pair, κ, the binding limit, reachable). `threads` bounds the worker threads (default:
    /// all cores); a result above `max_memory` bytes is refused with the size it needs.
    /// `kappa_max=None` is `stewart.DEFAULT_KAPPA_MAX`.
    #[pyo3(signature = (poses, kappa_max=None, threads=None, max_memory=2147483648))]
    fn check_poses<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
        kappa_max: Option<f64>,
        threads: Option<usize>,
        max_memory: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::workspace::check_poses(py, self, poses, kappa_max, threads, max_memory)
    }

    /// Checks every limit along `trajectory` at `rate` Hz over `[0, duration]` and refines the
    /// first crossing by bisection: a `stewart.workspace.TrajectoryCheck` (`ok`, `time`, `limit`,
    /// `leg`, `pair`, margin and pose). `rate=None` is `stewart.DEFAULT_CONTROL_RATE`,
    /// `kappa_max=None` `stewart.DEFAULT_KAPPA_MAX`.
    #[pyo3(signature = (trajectory, duration, rate=None, kappa_max=None))]
    fn check_trajectory<'py>(
        &self,
        py: Python<'py>,
        trajectory: &crate::classes::PyTrajectory,
        duration: f64,
        rate: Option<f64>,
        kappa_max: Option<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::workspace::check_trajectory(py, self, trajectory, duration, rate, kappa_max)
    }

    /// The optional workspace limits of the parameter file: a dict with `base_max_angle`,
    /// `platform_max_angle`, `base_axes`, `platform_axes` (6×3) and `leg_radius`, `None` when
    /// absent.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = &self.inner.limits;
        let d = PyDict::new(py);
        d.set_item("base_max_angle", l.base_max_angle)?;
        d.set_item("platform_max_angle", l.platform_max_angle)?;
        d.set_item("base_axes", l.base_axes.as_ref().map(|a| joints(py, a)))?;
        d.set_item(
            "platform_axes",
            l.platform_axes.as_ref().map(|a| joints(py, a)),
        )?;
        d.set_item("leg_radius", l.leg_radius)?;
        Ok(d)
    }

    /// Platform acceleration `[v̇; ẇ]` (base frame) under axial leg forces `u` (N) delivered to
    /// the legs: `M_x ṫ + h_x + g_x = Jᵀ (u − c_v q̇)`. It includes the viscous friction `c_v`
    /// (`legs.viscous_friction`), but not the rotor inertia and damping of DC motors (the
    /// actuator model adds them), the dry friction (`friction_forces`) or the end stops
    /// (`end_stop_forces`).
    ///
    /// With `check` (default) a pose outside the stroke raises `UnreachablePoseError` and one
    /// whose scaled condition number exceeds `kappa_max` (`None`: `stewart.DEFAULT_KAPPA_MAX`)
    /// raises `SingularityError`.
    #[pyo3(
        signature = (pose, twist, leg_forces, check=None, kappa_max=None),
        text_signature = "(self, pose, twist, leg_forces, check=True, kappa_max=None)"
    )]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
        leg_forces: &Bound<'py, PyAny>,
        check: Option<&Bound<'py, PyAny>>,
        kappa_max: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let check = opt_flag(check, "check", true)?;
        let kappa_max = kappa_of(kappa_max)?;
        check_kappa_max(py, kappa_max)?;
        let (out, b) = self.map_rows(
            py,
            "forward_dynamics",
            [(pose, "pose"), (twist, "twist"), (leg_forces, "leg_forces")],
            |p, x, [_, t, u]| {
                if check {
                    p.checked_legs(x, kappa_max)?;
                }
                p.forward_dynamics(x, t, u)
            },
        )?;
        Ok(py_batch(py, &out, b))
    }

    /// Leg forces (N) that give the acceleration `[v̇; ẇ]` at this pose and twist,
    /// `u = J⁻ᵀ (M_x ṫ + h_x + g_x) + c_v q̇`: it includes the viscous friction `c_v q̇`, so it
    /// inverts `forward_dynamics` exactly, and, like it, leaves out rotor inertia, dry friction
    /// and end stops. `check` and `kappa_max` (`None`: `stewart.DEFAULT_KAPPA_MAX`) as in
    /// `forward_dynamics`.
    #[pyo3(
        signature = (pose, twist, accel, check=None, kappa_max=None),
        text_signature = "(self, pose, twist, accel, check=True, kappa_max=None)"
    )]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
        accel: &Bound<'py, PyAny>,
        check: Option<&Bound<'py, PyAny>>,
        kappa_max: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let check = opt_flag(check, "check", true)?;
        let kappa_max = kappa_of(kappa_max)?;
        check_kappa_max(py, kappa_max)?;
        let (out, b) = self.map_rows(
            py,
            "inverse_dynamics",
            [(pose, "pose"), (twist, "twist"), (accel, "accel")],
            |p, x, [_, t, a]| {
                if check {
                    p.checked_legs(x, kappa_max)?;
                }
                p.inverse_dynamics(x, t, a)
            },
        )?;
        Ok(py_batch(py, &out, b))
    }

    /// Power the leg forces `u` (N) deliver at this state, `uᵀ q̇` with `q̇ = J t` (W).
    fn actuator_power(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        twist: &Bound<'_, PyAny>,
        leg_forces: &Bound<'_, PyAny>,
    ) -> PyResult<f64> {
        let x = vec6(pose, "pose")?;
        let t = vec6(twist, "twist")?;
        let u = vec6(leg_forces, "leg_forces")?;
        let legs = self.inner.inverse_kinematics(&pose_of(&x)).py_err(py)?;
        let power = u.dot(&legs.rates(&t));
        finite_output(py, &[power], || {
            (
                "Platform.actuator_power".to_string(),
                format!(
                    "`pose` = {:?}, `twist` = {:?}, `leg_forces` = {:?}",
                    x.as_slice(),
                    t.as_slice(),
                    u.as_slice()
                ),
            )
        })?;
        Ok(power)
    }

    /// Task-space mass matrix `M_x` (6×6; kg, kg·m, kg·m²).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.mats(py, "mass_matrix", pose, |p, x| {
            Ok(p.pose_dynamics(x)?.mass_matrix)
        })
    }

    /// Joint-space mass matrix `M_q = J⁻ᵀ M_x J⁻¹` (6×6, kg), without rotor inertia. No friction
    /// term is in `M_q`, `c_q` or `G_q`: the joint-space model is
    /// `M_q q̈ + c_q + G_q + c_v q̇ (+ dry friction) = u + d`, with `c_v q̇` a separate term.
    fn joint_mass_matrix<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.mats(py, "joint_mass_matrix", pose, |p, x| {
            Ok(p.joint_dynamics(x)?.mass_matrix())
        })
    }

    /// Task-space gravity wrench `g_x` (N, N·m).
    fn gravity_wrench<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(py, "gravity_wrench", [(pose, "pose")], |p, x, _| {
            Ok(p.pose_dynamics(x)?.gravity)
        })?;
        Ok(py_batch(py, &out, b))
    }

    /// `G_q = J⁻ᵀ g_x` (N): the leg forces that hold the platform still against gravity
    /// (no friction term).
    fn gravity_forces<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(py, "gravity_forces", [(pose, "pose")], |p, x, _| {
            Ok(p.joint_dynamics(x)?.gravity)
        })?;
        Ok(py_batch(py, &out, b))
    }

    /// Task-space velocity-product wrench `h_x(x, t)` (N, N·m).
    fn bias_wrench<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(
            py,
            "bias_wrench",
            [(pose, "pose"), (twist, "twist")],
            |p, x, [_, t]| Ok(p.pose_dynamics(x)?.bias(p, t)),
        )?;
        Ok(py_batch(py, &out, b))
    }

    /// Joint-space Coriolis vector `c_q(q, q̇)` (N) at a pose and leg rates `q̇` (m/s); it holds
    /// no friction (the viscous `c_v q̇` and the dry friction are separate terms).
    fn coriolis_forces<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        leg_rates: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(
            py,
            "coriolis_forces",
            [(pose, "pose"), (leg_rates, "leg_rates")],
            |p, x, [_, qd]| Ok(p.joint_dynamics(x)?.coriolis(p, qd)),
        )?;
        Ok(py_batch(py, &out, b))
    }

    /// `C_q(q, q̇) y` (N) by exact polarisation (docs/equations.md §2.4).
    fn christoffel_product<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        leg_rates: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(
            py,
            "christoffel_product",
            [(pose, "pose"), (leg_rates, "leg_rates"), (y, "y")],
            |p, x, [_, qd, y]| Ok(p.joint_dynamics(x)?.christoffel_product(p, qd, y)),
        )?;
        Ok(py_batch(py, &out, b))
    }

    /// The Christoffel matrix `C_q(q, q̇)` (6×6, kg/s), built column by column.
    fn christoffel_matrix<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        leg_rates: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = vec6(pose, "pose")?;
        let qd = vec6(leg_rates, "leg_rates")?;
        let jd = self.inner.joint_dynamics(&pose_of(&x)).py_err(py)?;
        let c = jd.christoffel_matrix(&self.inner, &qd);
        finite_output(py, c.as_slice(), || {
            (
                "Platform.christoffel_matrix".to_string(),
                format!(
                    "`pose` = {:?}, `leg_rates` = {:?}",
                    x.as_slice(),
                    qd.as_slice()
                ),
            )
        })?;
        Ok(py_mat6(py, &c))
    }

    /// Energy of platform and legs: `{"kinetic", "potential", "total"}` (J).
    fn energy<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let x = vec6(pose, "pose")?;
        let t = vec6(twist, "twist")?;
        let e = self.inner.energy(&pose_of(&x), &t).py_err(py)?;
        finite_output(py, &[e.kinetic, e.potential], || {
            (
                "Platform.energy".to_string(),
                format!("`pose` = {:?}, `twist` = {:?}", x.as_slice(), t.as_slice()),
            )
        })?;
        let d = PyDict::new(py);
        d.set_item("kinetic", e.kinetic)?;
        d.set_item("potential", e.potential)?;
        d.set_item("total", e.total())?;
        Ok(d)
    }
}

fn joints<'py>(py: Python<'py>, v: &[Vector3<f64>; 6]) -> Bound<'py, PyArray2<f64>> {
    numpy::ndarray::Array2::from_shape_fn((6, 3), |(i, j)| v[i][j]).into_pyarray(py)
}

/// Rotation matrix `R = Rz(yaw) Ry(pitch) Rx(roll)` of `[roll, pitch, yaw]` (rad).
#[pyfunction]
pub fn rotation_matrix<'py>(
    py: Python<'py>,
    angles: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = vec3(angles, "angles")?;
    Ok(py_mat3(py, &stewart_core::rotation::rotation_zyx(&a)))
}

/// Z-Y-X Euler angles `[roll, pitch, yaw]` of a rotation matrix (pitch in [−π/2, π/2]).
#[pyfunction]
pub fn euler_angles<'py>(
    py: Python<'py>,
    rotation: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (v, shape) = floats(rotation, "rotation")?;
    if shape != [3, 3] {
        return Err(input_error(
            py,
            "rotation",
            format!("expected shape (3, 3), got {shape:?}"),
        ));
    }
    let r = nalgebra::Matrix3::from_row_slice(&v);
    let e = stewart_core::rotation::euler_zyx_checked(&r, "rotation", 1e-9).py_err(py)?;
    Ok(numpy::ndarray::Array1::from_iter(e.iter().copied()).into_pyarray(py))
}

/// Angular velocity `w` (base frame, rad/s) from Euler angles and their rates.
#[pyfunction]
pub fn euler_rates_to_angular_velocity<'py>(
    py: Python<'py>,
    angles: &Bound<'py, PyAny>,
    rates: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let a = vec3(angles, "angles")?;
    let r = vec3(rates, "rates")?;
    let w = stewart_core::rotation::euler_rates_to_omega(&a, &r);
    Ok(numpy::ndarray::Array1::from_iter(w.iter().copied()).into_pyarray(py))
}

/// Euler-angle rates from the angular velocity `w` (base frame); refuses pitch = ±90°.
#[pyfunction]
pub fn angular_velocity_to_euler_rates<'py>(
    py: Python<'py>,
    angles: &Bound<'py, PyAny>,
    omega: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let a = vec3(angles, "angles")?;
    let w = vec3(omega, "omega")?;
    let r = stewart_core::rotation::omega_to_euler_rates(&a, &w).ok_or_else(|| {
        raise(
            py,
            Exc::Singularity,
            format!("pitch {} rad is ±90°: Euler rates are undefined", a[1]),
        )
    })?;
    Ok(numpy::ndarray::Array1::from_iter(r.iter().copied()).into_pyarray(py))
}

/// The `kappa_max` argument, 1e3 by default.
fn kappa_of(obj: Option<&Bound<'_, PyAny>>) -> PyResult<f64> {
    Ok(opt_real(obj, "kappa_max")?.unwrap_or(stewart_core::defaults::KAPPA_MAX))
}

/// `kappa_max` must be a number above 1 (the smallest condition number); NaN would switch the
/// check off silently.
fn check_kappa_max(py: Python<'_>, kappa_max: f64) -> PyResult<()> {
    if kappa_max.is_nan() || kappa_max <= 1.0 {
        return Err(input_error(
            py,
            "kappa_max",
            format!("{kappa_max} must exceed 1"),
        ));
    }
    Ok(())
}

/// Issues each parameter-file warning as a `stewart.ParameterWarning` (a `StewartWarning`),
/// attributed to the caller's line.
fn warn_parameters(py: Python<'_>, warnings: &[ParameterWarning]) -> PyResult<()> {
    warn_parameters_in(py, warnings, None)
}

/// [`warn_parameters`], naming the file the warnings are about.
fn warn_parameters_in(
    py: Python<'_>,
    warnings: &[ParameterWarning],
    file: Option<&std::path::Path>,
) -> PyResult<()> {
    if warnings.is_empty() {
        return Ok(());
    }
    let category = py.import("stewart.errors")?.getattr("ParameterWarning")?;
    let warn = py.import("warnings")?.getattr("warn")?;
    for w in warnings {
        let text = match file {
            Some(f) => format!("{}: {w}", f.display()),
            None => w.to_string(),
        };
        warn.call1((text, &category, 1))?;
    }
    Ok(())
}
