//! `stewart.Trajectory` and `stewart.JointReference`.

use nalgebra::Vector6;
use numpy::PyArray1;
use pyo3::prelude::*;
use stewart_core::{JointReference, SampledTrajectory, Trajectory};

use crate::convert::*;
use crate::errors::IntoPy;
use crate::platform::PyPlatform;

/// A reference trajectory in pose space, exact in its first two derivatives.
///
/// Build one with `Trajectory.kane`, `Trajectory.hold`, `Trajectory.ramp_sine`,
/// `Trajectory.sampled`, `Trajectory.case2_printed` or `Trajectory.case2_kane`.
#[pyclass(name = "Trajectory", module = "stewart._core", frozen)]
#[derive(Clone)]
pub struct PyTrajectory {
    pub inner: Trajectory,
}

/// Desired leg lengths `q` (m), rates `qd` (m/s) and accelerations `qdd` (m/s²).
#[pyclass(name = "JointReference", module = "stewart._core", frozen)]
#[derive(Clone)]
pub struct PyJointReference {
    pub inner: JointReference,
}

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
        crate::pickle::reduce(
            py,
            "joint_reference",
            crate::pickle::reference_state(py, &self.inner)?,
        )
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

fn home_or(p: Option<&Bound<'_, PyAny>>) -> PyResult<Vector6<f64>> {
    Ok(opt_vec6(p, "home")?.unwrap_or(stewart_core::Platform::default().home_pose))
}

#[pymethods]
impl PyTrajectory {
    /// Kane's transition (seed eq. 5, cycloidal) from `start` at `t0` to `end` at `tf`.
    #[staticmethod]
    #[pyo3(signature = (start, end, t0=0.0, tf=1.0))]
    fn kane(
        py: Python<'_>,
        start: &Bound<'_, PyAny>,
        end: &Bound<'_, PyAny>,
        t0: f64,
        tf: f64,
    ) -> PyResult<Self> {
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

    /// `x(t) = base + a t − b sin(omega t)` per pose coordinate.
    #[staticmethod]
    #[pyo3(signature = (base, a, b, omega=std::f64::consts::PI))]
    fn ramp_sine(
        base: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        omega: f64,
    ) -> PyResult<Self> {
        if !omega.is_finite() {
            return Err(input_error(
                base.py(),
                "omega",
                format!("{omega} is not finite"),
            ));
        }
        Ok(PyTrajectory {
            inner: Trajectory::RampSine {
                base: vec6(base, "base")?,
                a: vec6(a, "a")?,
                b: vec6(b, "b")?,
                omega,
            },
        })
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

    /// The seed's Case 2 time law as printed, as offsets from `home` (default home pose).
    #[staticmethod]
    #[pyo3(signature = (home=None))]
    fn case2_printed(home: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(PyTrajectory {
            inner: Trajectory::case2_printed(&home_or(home)?),
        })
    }

    /// The exact Kane law that Case 2 rounds: a transition to `home + 2A` over 2 s.
    #[staticmethod]
    #[pyo3(signature = (home=None))]
    fn case2_kane(home: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(PyTrajectory {
            inner: Trajectory::case2_kane(&home_or(home)?),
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
        let s: Vec<_> = ts.iter().map(|&t| self.inner.sample(t)).collect();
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
        let s: Vec<_> = ts.iter().map(|&t| self.inner.sample(t)).collect();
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
        t: f64,
    ) -> PyResult<PyJointReference> {
        if !t.is_finite() {
            return Err(input_error(py, "t", format!("{t} is not a finite time")));
        }
        let r = platform
            .inner
            .joint_reference(&self.inner.sample(t))
            .py_err(py)?;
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
        let pick = |g: fn(&JointReference) -> Vector6<f64>| {
            let rows: Vec<_> = refs.iter().map(g).collect();
            py_rows(py, &rows).into_any()
        };
        Ok((pick(|r| r.q), pick(|r| r.qd), pick(|r| r.qdd)))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        crate::pickle::reduce(
            py,
            "trajectory",
            crate::pickle::trajectory_state(py, &self.inner)?,
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyTrajectory>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        match &self.inner {
            Trajectory::Hold(_) => "Trajectory.hold(...)".into(),
            Trajectory::Kane { t0, tf, .. } => format!("Trajectory.kane(..., t0={t0}, tf={tf})"),
            Trajectory::RampSine { omega, .. } => {
                format!("Trajectory.ramp_sine(..., omega={omega})")
            }
            Trajectory::Sampled(_) => "Trajectory.sampled(...)".into(),
        }
    }
}
