//! `stewart.Platform`: parameters, kinematics and dynamics.

use nalgebra::{Matrix6, Vector3, Vector6};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stewart_core::{FkOptions, FkStatus, Platform, Pose};

use crate::convert::*;
use crate::errors::{raise, IntoPy};

/// A Stewart platform: geometry, bodies, legs, actuators and gravity (SI units).
///
/// Poses are `[px, py, pz, roll, pitch, yaw]` (m, rad) with `R = Rz(yaw) Ry(pitch) Rx(roll)`;
/// twists `[v; w]` are the velocity of the platform frame's origin and the angular velocity,
/// both in the base frame. Arrays of shape `(6,)` give one result; `(N, 6)` give N.
#[pyclass(name = "Platform", module = "stewart._core", frozen)]
#[derive(Clone)]
pub struct PyPlatform {
    pub inner: Platform,
}

fn pose_of(x: &Vector6<f64>) -> Pose {
    Pose::from_vector(x)
}

impl PyPlatform {
    /// Applies `f(pose, rows)` over broadcast batches of 6-vector arguments, the first of
    /// which is the pose: `(6,)` arguments broadcast against `(N, 6)` ones.
    fn map_rows<F, const K: usize>(
        &self,
        py: Python<'_>,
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
        Ok((out.py_err(py)?, batched))
    }

    fn mats<'py, F>(
        &self,
        py: Python<'py>,
        arg: &Bound<'py, PyAny>,
        f: F,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(&Platform, &Pose) -> stewart_core::Result<Matrix6<f64>>,
    {
        let (a, batched) = batch6(arg, "pose")?;
        let out: stewart_core::Result<Vec<_>> =
            a.iter().map(|x| f(&self.inner, &pose_of(x))).collect();
        Ok(py_mats6(py, &out.py_err(py)?, batched))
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
                "ParameterError",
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
        Ok(PyPlatform {
            inner: Platform::from_json_str(&text).py_err(py)?,
        })
    }

    /// A platform from TOML text of the parameter file.
    #[staticmethod]
    fn from_toml_string(py: Python<'_>, text: &str) -> PyResult<Self> {
        Ok(PyPlatform {
            inner: Platform::from_toml_str(text).py_err(py)?,
        })
    }

    /// A platform from a TOML parameter file (docs/parameters.md).
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            raise(
                py,
                "ParameterError",
                format!("cannot read parameter file {}: {e}", path.display()),
            )
        })?;
        Platform::from_toml_str(&text)
            .map(|inner| PyPlatform { inner })
            .map_err(|e| raise(py, "ParameterError", format!("{}: {e}", path.display())))
    }

    /// Writes the parameter file as TOML (every key written).
    fn to_toml(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        std::fs::write(&path, self.inner.to_toml_string()).map_err(|e| {
            raise(
                py,
                "StewartError",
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
        let kind = match self.inner.actuator {
            stewart_core::Actuator::Ideal => "ideal",
            stewart_core::Actuator::DcMotor(_) => "dc_motor_ball_screw",
        };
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

    /// The same platform with massless legs.
    fn with_massless_legs(&self) -> Self {
        PyPlatform {
            inner: self.inner.with_massless_legs(),
        }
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
        match self.inner.actuator {
            stewart_core::Actuator::Ideal => "ideal",
            stewart_core::Actuator::DcMotor(_) => "dc_motor_ball_screw",
        }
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
        let (out, b) = self.map_rows(py, [(pose, "pose")], |p, x, _| p.leg_lengths(x))?;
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
        let v: [Vector3<f64>; 6] = std::array::from_fn(|i| legs.n[i] * legs.length[i]);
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
        Ok(joints(py, &legs.n))
    }

    /// The Jacobian `J` (6×6) with `dL/dt = J [v; w]`, at a pose or `(N, 6, 6)` at N poses.
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.mats(py, pose, |p, x| Ok(p.inverse_kinematics(x)?.jacobian))
    }

    /// Leg rates `dL/dt = J t` (m/s).
    fn leg_rates<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(py, [(pose, "pose"), (twist, "twist")], |p, x, [_, t]| {
            Ok(p.inverse_kinematics(x)?.rates(t))
        })?;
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
            [(pose, "pose"), (twist, "twist"), (accel, "accel")],
            |p, x, [_, t, a]| Ok(p.inverse_kinematics(x)?.accelerations(t, a)),
        )?;
        Ok(py_batch(py, &out, b))
    }

    /// Forward kinematics by Newton–Raphson on SE(3) (docs/equations.md §1.5).
    ///
    /// Returns `(pose, converged, iterations, residual)`; with `raise_on_failure` (default)
    /// a failure raises `ConvergenceError` instead. `guess` defaults to the home pose.
    #[pyo3(signature = (lengths, guess=None, tolerance=1e-12, max_iterations=20, kappa_max=1e3, raise_on_failure=true))]
    #[allow(clippy::too_many_arguments)]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        lengths: &Bound<'py, PyAny>,
        guess: Option<&Bound<'py, PyAny>>,
        tolerance: f64,
        max_iterations: i64,
        kappa_max: f64,
        raise_on_failure: bool,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, bool, usize, f64)> {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(input_error(
                py,
                "tolerance",
                format!("{tolerance} must be positive"),
            ));
        }
        check_kappa_max(py, kappa_max)?;
        let max_iterations = usize::try_from(max_iterations).map_err(|_| {
            input_error(
                py,
                "max_iterations",
                format!("{max_iterations} must be >= 0"),
            )
        })?;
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
    /// (`SingularityError`); returns the leg lengths otherwise.
    #[pyo3(signature = (pose, kappa_max=1e3))]
    fn check_pose<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        kappa_max: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        check_kappa_max(py, kappa_max)?;
        let x = vec6(pose, "pose")?;
        let legs = self
            .inner
            .checked_legs(&pose_of(&x), kappa_max)
            .py_err(py)?;
        Ok(py6(py, &legs.length))
    }

    /// Platform acceleration `[v̇; ẇ]` (base frame) under axial leg forces `u` (N) delivered to
    /// the legs, with viscous friction; no rotor inertia (the actuator model adds it).
    ///
    /// With `check` (default) a pose outside the stroke raises `UnreachablePoseError` and one
    /// whose scaled condition number exceeds `kappa_max` raises `SingularityError`.
    #[pyo3(signature = (pose, twist, leg_forces, check=true, kappa_max=1e3))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
        leg_forces: &Bound<'py, PyAny>,
        check: bool,
        kappa_max: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        check_kappa_max(py, kappa_max)?;
        let (out, b) = self.map_rows(
            py,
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

    /// Leg forces (N) that give the acceleration `[v̇; ẇ]` at this pose and twist:
    /// `u = J⁻ᵀ (M_x ṫ + h_x + g_x) + c_v q̇`. It **includes** the legs' viscous friction
    /// `c_v q̇` (docs/equations.md §2.3), and no rotor inertia; `check` and `kappa_max` as in
    /// `forward_dynamics`.
    #[pyo3(signature = (pose, twist, accel, check=true, kappa_max=1e3))]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
        accel: &Bound<'py, PyAny>,
        check: bool,
        kappa_max: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        check_kappa_max(py, kappa_max)?;
        let (out, b) = self.map_rows(
            py,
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
        Ok(u.dot(&legs.rates(&t)))
    }

    /// Task-space mass matrix `M_x` (6×6; kg, kg·m, kg·m²).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.mats(py, pose, |p, x| Ok(p.pose_dynamics(x)?.mass_matrix))
    }

    /// Joint-space mass matrix `M_q = J⁻ᵀ M_x J⁻¹` (6×6, kg), without rotor inertia. Like
    /// `c_q` and `G_q` it holds no friction: the model is `M_q q̈ + c_q + G_q + c_v q̇ = u + d`
    /// (docs/equations.md §2.4).
    fn joint_mass_matrix<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.mats(py, pose, |p, x| Ok(p.joint_dynamics(x)?.mass_matrix()))
    }

    /// Task-space gravity wrench `g_x` (N, N·m).
    fn gravity_wrench<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(py, [(pose, "pose")], |p, x, _| {
            Ok(p.pose_dynamics(x)?.gravity)
        })?;
        Ok(py_batch(py, &out, b))
    }

    /// `G_q = J⁻ᵀ g_x` (N): the leg forces that hold the platform still against gravity. Gravity
    /// only: no friction, no velocity terms.
    fn gravity_forces<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(py, [(pose, "pose")], |p, x, _| {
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
        let (out, b) = self.map_rows(py, [(pose, "pose"), (twist, "twist")], |p, x, [_, t]| {
            Ok(p.pose_dynamics(x)?.bias(p, t))
        })?;
        Ok(py_batch(py, &out, b))
    }

    /// Joint-space Coriolis vector `c_q(q, q̇)` (N) at a pose and leg rates `q̇` (m/s): the
    /// velocity-quadratic terms only, without gravity and without the viscous friction `c_v q̇`.
    fn coriolis_forces<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        leg_rates: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (out, b) = self.map_rows(
            py,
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
        Ok(py_mat6(py, &jd.christoffel_matrix(&self.inner, &qd)))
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
    let e = stewart_core::rotation::euler_zyx(&r);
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
            "SingularityError",
            format!("pitch {} rad is ±90°: Euler rates are undefined", a[1]),
        )
    })?;
    Ok(numpy::ndarray::Array1::from_iter(r.iter().copied()).into_pyarray(py))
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

fn vec3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vector3<f64>> {
    let (v, shape) = floats(obj, name)?;
    if shape != [3] {
        return Err(input_error(
            obj.py(),
            name,
            format!("expected shape (3,), got {shape:?}"),
        ));
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}
