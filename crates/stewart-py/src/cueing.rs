//! Motion-cueing bindings: the washout and limiter (`Cueing`), the vestibular models and the
//! cues of a moving platform. Arrays in, arrays out; the loops run in Rust with the GIL
//! released. `stewart.cueing` builds the Python API on these.

use nalgebra::{Vector3, Vector6};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stewart_core::cueing::{perception, Cueing, CueingParams};

use crate::classes::PyPlatform;
use crate::convert::{batch6, floats, input_error, vec3};
use crate::errors::IntoPy;

/// Rows of three from an `(N, 3)` array-like, finite.
fn rows3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Vector3<f64>>> {
    let (v, shape) = floats(obj, name)?;
    match shape.as_slice() {
        [_, 3] => Ok(v.chunks_exact(3).map(Vector3::from_column_slice).collect()),
        [3] => Ok(vec![Vector3::from_column_slice(&v)]),
        _ => Err(input_error(
            obj.py(),
            name,
            format!("expected shape (N, 3), got {shape:?}"),
        )),
    }
}

/// Two arrays of rows.
type Pair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

fn py_rows3<'py>(py: Python<'py>, rows: &[Vector3<f64>]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = rows.iter().flat_map(|r| r.iter().copied()).collect();
    Array2::from_shape_vec((rows.len(), 3), flat)
        .expect("rows of 3")
        .into_pyarray(py)
}

fn py_rows<'py, const N: usize>(py: Python<'py>, rows: Vec<[f64; N]>) -> Bound<'py, PyArray2<f64>> {
    let n = rows.len();
    Array2::from_shape_vec((n, N), rows.into_iter().flatten().collect())
        .expect("rows")
        .into_pyarray(py)
}

/// The classical washout with tilt coordination and its limiter, for one platform: stateful
/// (`step`, `reset`) or over a whole record (`run`). `params` is the JSON of
/// `stewart.cueing.CueingParams` (every key optional).
#[pyclass(name = "Cueing", module = "stewart._core")]
pub struct PyCueing {
    inner: Cueing,
}

#[pymethods]
impl PyCueing {
    #[new]
    #[pyo3(signature = (platform, params = "{}"))]
    fn new(py: Python<'_>, platform: &PyPlatform, params: &str) -> PyResult<Self> {
        let p = CueingParams::from_json(params).py_err(py)?;
        Ok(PyCueing {
            inner: Cueing::new(&platform.inner, p).py_err(py)?,
        })
    }

    /// The parameters in force, as JSON (defaults filled in).
    #[getter]
    fn params(&self) -> String {
        self.inner.params().to_json()
    }

    /// The leg speed (m/s) and force (N) limits the limiter keeps, `None` for none.
    #[getter]
    fn leg_limits(&self) -> (Option<f64>, Option<f64>) {
        self.inner.limiter().leg_limits()
    }

    /// The limiter's counts so far (samples, workspace, speed, force, force_unresolved,
    /// non_finite).
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.limiter().stats();
        let d = PyDict::new(py);
        d.set_item("samples", s.samples)?;
        d.set_item("workspace", s.workspace)?;
        d.set_item("speed", s.speed)?;
        d.set_item("force", s.force)?;
        d.set_item("force_unresolved", s.force_unresolved)?;
        d.set_item("non_finite", s.non_finite)?;
        Ok(d)
    }

    /// Back to rest at neutral, the counts zeroed.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// One sample: specific force `f` (m/s², 3) and angular velocity `w` (rad/s, 3) at the MRP
    /// in the vehicle frame. Returns `(pose, legs, action)`: the pose sent, its leg lengths and
    /// the limiter's action bits.
    fn step(
        &mut self,
        py: Python<'_>,
        f: &Bound<'_, PyAny>,
        w: &Bound<'_, PyAny>,
    ) -> PyResult<([f64; 6], [f64; 6], u8)> {
        let f = vec3(f, "f")?;
        let w = vec3(w, "w")?;
        let o = self.inner.step(&f, &w).py_err(py)?;
        Ok((o.pose.into(), o.legs, o.action))
    }

    /// A whole record from the current state: `f`, `w` of shape (N, 3). Returns a dict of
    /// arrays: `cue` (N, 6: MRP displacement and angles about neutral), `tilt` (N, 2),
    /// `desired` and `pose` (N, 6), `legs` (N, 6), `action` (N,).
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        f: &Bound<'py, PyAny>,
        w: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let f = rows3(f, "f")?;
        let w = rows3(w, "w")?;
        let inner = &mut self.inner;
        let out = py.detach(|| inner.run(&f, &w)).py_err(py)?;
        let d = PyDict::new(py);
        let v6 = |g: &dyn Fn(&stewart_core::cueing::CueOutput) -> Vector6<f64>| -> Vec<[f64; 6]> {
            out.iter().map(|o| g(o).into()).collect()
        };
        d.set_item("cue", py_rows(py, v6(&|o| o.cue.to_vector())))?;
        d.set_item("desired", py_rows(py, v6(&|o| o.desired)))?;
        d.set_item("pose", py_rows(py, v6(&|o| o.pose)))?;
        d.set_item("legs", py_rows(py, out.iter().map(|o| o.legs).collect()))?;
        d.set_item(
            "tilt",
            py_rows(py, out.iter().map(|o| o.cue.tilt).collect()),
        )?;
        let action: Array1<u8> = out.iter().map(|o| o.action).collect();
        d.set_item("action", action.into_pyarray(py))?;
        Ok(d)
    }
}

/// The JSON of the default cueing parameters.
#[pyfunction]
pub fn cueing_defaults() -> String {
    CueingParams::default().to_json()
}

/// Perceived specific force and angular velocity (otolith and canal models) of `f`, `w`
/// (N, 3) sampled `dt` apart.
#[pyfunction]
pub fn cueing_perceive<'py>(
    py: Python<'py>,
    dt: f64,
    f: &Bound<'py, PyAny>,
    w: &Bound<'py, PyAny>,
) -> PyResult<Pair<'py>> {
    let f = rows3(f, "f")?;
    let w = rows3(w, "w")?;
    let (pf, pw) = py.detach(|| perception::perceive(dt, &f, &w)).py_err(py)?;
    Ok((py_rows3(py, &pf), py_rows3(py, &pw)))
}

/// Specific force and angular velocity at the MRP (in T) of a platform moving through `poses`
/// with `twists` and `accels` (N, 6, in B), in the platform frame, under `platform`'s gravity.
#[pyfunction]
pub fn cueing_platform_cues<'py>(
    py: Python<'py>,
    platform: &PyPlatform,
    poses: &Bound<'py, PyAny>,
    twists: &Bound<'py, PyAny>,
    accels: &Bound<'py, PyAny>,
    mrp: &Bound<'py, PyAny>,
) -> PyResult<Pair<'py>> {
    let (x, _) = batch6(poses, "poses")?;
    let (t, _) = batch6(twists, "twists")?;
    let (a, _) = batch6(accels, "accels")?;
    let r = vec3(mrp, "mrp")?;
    let g = platform.inner.gravity;
    let (f, w) = perception::platform_cues(&x, &t, &a, &r, &g).py_err(py)?;
    Ok((py_rows3(py, &f), py_rows3(py, &w)))
}

/// Twists and accelerations (N, 6, in B) of poses sampled `dt` apart, by central differences.
#[pyfunction]
pub fn cueing_differentiate<'py>(
    py: Python<'py>,
    dt: f64,
    poses: &Bound<'py, PyAny>,
) -> PyResult<Pair<'py>> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(input_error(
            py,
            "dt",
            format!("{dt} must be a positive period (s)"),
        ));
    }
    let (x, _) = batch6(poses, "poses")?;
    let (t, a) = perception::differentiate(dt, &x);
    let conv = |v: Vec<Vector6<f64>>| v.into_iter().map(<[f64; 6]>::from).collect::<Vec<_>>();
    Ok((py_rows(py, conv(t)), py_rows(py, conv(a))))
}

/// Registers the class and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCueing>()?;
    m.add_function(wrap_pyfunction!(cueing_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(cueing_perceive, m)?)?;
    m.add_function(wrap_pyfunction!(cueing_platform_cues, m)?)?;
    m.add_function(wrap_pyfunction!(cueing_differentiate, m)?)?;
    Ok(())
}
