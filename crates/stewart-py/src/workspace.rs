//! Workspace bindings: pose checks, trajectory checks and workspace maps. Every loop runs in
//! Rust on rayon's threads with the GIL released; results are numpy arrays wrapped into the
//! named results of `stewart.workspace`.

use nalgebra::{Vector3, Vector6};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stewart_core::defaults::{CONTROL_RATE, KAPPA_MAX};
use stewart_core::workspace::{
    check_memory, with_threads, CheckTable, Grid, GridAxis, RayHit, WorkspaceKind,
    CHECK_FLOAT_COLUMNS, SUMMARY_COLUMNS,
};
use stewart_core::{Checker, Platform};

use crate::classes::{PyPlatform, PyTrajectory};
use crate::convert::{batch6, floats, input_error, py6, vec6};
use crate::errors::IntoPy;

/// The checker of `p` at `kappa_max` (`None`: `stewart.DEFAULT_KAPPA_MAX`).
fn checker<'a>(py: Python<'_>, p: &'a Platform, kappa_max: Option<f64>) -> PyResult<Checker<'a>> {
    Checker::new(p, kappa_max.unwrap_or(KAPPA_MAX)).py_err(py)
}

fn threads_arg(py: Python<'_>, threads: Option<usize>) -> PyResult<Option<usize>> {
    if threads == Some(0) {
        return Err(input_error(py, "threads", "0 must be at least 1"));
    }
    Ok(threads)
}

/// Bytes per pose of a full check: the input row and the outputs (40 floats, five integers,
/// a flag).
const CHECK_BYTES: usize = (CHECK_FLOAT_COLUMNS + 6 + 5) * 8 + 1;

/// `Platform.check_poses`: every margin of N poses as `stewart.workspace.PoseChecks`.
///
/// A C-contiguous float64 array is read in place (no copy); the outputs are allocated by Rust
/// and handed to NumPy without a copy, and the worker threads write every output where it ends
/// up, so nothing is converted after the loop.
pub fn check_poses<'py>(
    py: Python<'py>,
    platform: &PyPlatform,
    poses: &Bound<'py, PyAny>,
    kappa_max: Option<f64>,
    threads: Option<usize>,
    max_memory: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let threads = threads_arg(py, threads)?;
    let ch = checker(py, &platform.inner, kappa_max)?;
    let (_, shape) = floats_shape(poses)?;
    let n = match shape.as_slice() {
        [6] => 1,
        [n, 6] => *n,
        _ => {
            return Err(input_error(
                py,
                "poses",
                format!("expected shape (6,) or (N, 6), got {shape:?}"),
            ))
        }
    };
    check_memory("poses", n, CHECK_BYTES, max_memory).py_err(py)?;
    let mut table = CheckTable::zeros(n);
    {
        let out = table.columns();
        // In place only when the rows lie one after the other (C order); `as_slice` would also
        // take a Fortran-ordered array, whose flat order is not rows of six.
        let array = poses
            .cast::<PyArrayDyn<f64>>()
            .ok()
            .filter(|a| a.is_c_contiguous());
        let view = match array {
            Some(a) => Some(
                a.try_readonly()
                    .map_err(|e| input_error(py, "poses", format!("cannot be read ({e})")))?,
            ),
            None => None,
        };
        match view.as_ref().and_then(|v| v.as_slice().ok()) {
            Some(x) => py.detach(|| with_threads(threads, || ch.check_columns_into(x, out))),
            None => {
                let (x, _) = floats(poses, "poses")?;
                py.detach(|| with_threads(threads, || ch.check_columns_into(&x, out)))
            }
        }
        .py_err(py)?
        .py_err(py)?;
    }
    let CheckTable {
        values,
        pair,
        binding,
        binding_legs: legs,
        reachable,
    } = table;
    let rows = |v: Vec<i64>| Array2::from_shape_vec((n, 2), v).expect("two columns");
    let values = Array2::from_shape_vec((n, CHECK_FLOAT_COLUMNS), values).expect("rows");
    py.import("stewart.workspace")?
        .getattr("_pose_checks")?
        .call1((
            values.into_pyarray(py),
            rows(pair).into_pyarray(py),
            binding.into_pyarray(py),
            rows(legs).into_pyarray(py),
            reachable.into_pyarray(py),
            shape.len() == 2,
        ))
}

/// The shape of an array-like without converting its values when it is already an array.
fn floats_shape(obj: &Bound<'_, PyAny>) -> PyResult<((), Vec<usize>)> {
    if let Ok(shape) = obj.getattr("shape") {
        if let Ok(s) = shape.extract::<Vec<usize>>() {
            return Ok(((), s));
        }
    }
    let (_, s) = floats(obj, "poses")?;
    Ok(((), s))
}

/// `Platform.check_trajectory`: the first crossing of a limit along a trajectory.
pub fn check_trajectory<'py>(
    py: Python<'py>,
    platform: &PyPlatform,
    trajectory: &PyTrajectory,
    duration: f64,
    rate: Option<f64>,
    kappa_max: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let rate = rate.unwrap_or(CONTROL_RATE);
    let kappa_max = kappa_max.unwrap_or(KAPPA_MAX);
    let ch = checker(py, &platform.inner, Some(kappa_max))?;
    let t = &trajectory.inner;
    let r = py
        .detach(|| ch.check_trajectory(t, duration, rate))
        .py_err(py)?;
    let c = &r.check;
    let d = PyDict::new(py);
    d.set_item("ticks", r.ticks)?;
    d.set_item("time", r.time)?;
    d.set_item("tick_time", r.tick_time)?;
    d.set_item("pose", py6(py, &r.pose))?;
    d.set_item("limit", c.binding.name())?;
    d.set_item("leg", (c.binding_leg > 0).then_some(c.binding_leg))?;
    d.set_item("leg2", (c.binding_leg2 > 0).then_some(c.binding_leg2))?;
    d.set_item("margin", c.binding_margin())?;
    let i = c.binding_leg.saturating_sub(1);
    let value = match c.binding {
        stewart_core::Limit::Stroke => c.lengths[i],
        stewart_core::Limit::BaseAngle => c.base_angle[i],
        stewart_core::Limit::PlatformAngle => c.platform_angle[i],
        stewart_core::Limit::Interference => c.clearance,
        stewart_core::Limit::Conditioning => c.kappa,
    };
    d.set_item("value", value)?;
    d.set_item("min_relative_margin", r.min_relative_margin)?;
    d.set_item("duration", duration)?;
    d.set_item("rate", rate)?;
    d.set_item("kappa_max", kappa_max)?;
    py.import("stewart.workspace")?
        .getattr("_trajectory_check")?
        .call1((d,))
}

fn axes6(py: Python<'_>, axes: Vec<(f64, f64, usize)>) -> PyResult<[GridAxis; 6]> {
    if axes.len() != 6 {
        return Err(input_error(py, "axes", "expected six (lo, hi, n) ranges"));
    }
    Ok(std::array::from_fn(|d| GridAxis {
        lo: axes[d].0,
        hi: axes[d].1,
        n: axes[d].2,
    }))
}

fn summary_array<'py>(
    py: Python<'py>,
    rows: usize,
    fill: impl FnOnce(&mut [f64]) -> stewart_core::Result<()> + Send,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let out = PyArray2::<f64>::zeros(py, [rows, SUMMARY_COLUMNS], false);
    {
        let mut rw = out.readwrite();
        let slice = rw
            .as_slice_mut()
            .map_err(|e| input_error(py, "out", e.to_string()))?;
        py.detach(|| with_threads(threads, || fill(slice)))
            .py_err(py)?
            .py_err(py)?;
    }
    Ok(out)
}

/// The summary (reachable, binding, leg, leg2, relative margin) of every pose of a grid.
#[pyfunction]
#[pyo3(signature = (platform, axes, kappa_max=None, threads=None, max_memory=2147483648))]
pub fn workspace_grid<'py>(
    py: Python<'py>,
    platform: &PyPlatform,
    axes: Vec<(f64, f64, usize)>,
    kappa_max: Option<f64>,
    threads: Option<usize>,
    max_memory: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let threads = threads_arg(py, threads)?;
    let ch = checker(py, &platform.inner, kappa_max)?;
    let grid = Grid::new(axes6(py, axes)?, max_memory).py_err(py)?;
    summary_array(py, grid.len(), |s| ch.grid_into(&grid, s), threads)
}

fn orientations(obj: &Bound<'_, PyAny>) -> PyResult<Vec<Vector3<f64>>> {
    let (v, shape) = floats(obj, "orientations")?;
    match shape.as_slice() {
        [_, 3] => Ok(v.chunks_exact(3).map(Vector3::from_column_slice).collect()),
        _ => Err(input_error(
            obj.py(),
            "orientations",
            format!("expected shape (K, 3), got {shape:?}"),
        )),
    }
}

/// Dexterity of each position of a grid (angle axes ignored) over a set of orientations.
#[pyfunction]
#[pyo3(signature = (platform, axes, orientations, kappa_max=None, threads=None, max_memory=2147483648))]
pub fn workspace_dexterous<'py>(
    py: Python<'py>,
    platform: &PyPlatform,
    axes: Vec<(f64, f64, usize)>,
    orientations: &Bound<'py, PyAny>,
    kappa_max: Option<f64>,
    threads: Option<usize>,
    max_memory: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let threads = threads_arg(py, threads)?;
    let ch = checker(py, &platform.inner, kappa_max)?;
    let o = self::orientations(orientations)?;
    let grid = Grid::new(axes6(py, axes)?, max_memory).py_err(py)?;
    summary_array(py, grid.len(), |s| ch.dexterous_into(&grid, &o, s), threads)
}

/// A Monte-Carlo volume: `(volume, std_error, samples, hits)`.
#[pyfunction]
#[pyo3(signature = (platform, kind, lo, hi, fixed, samples, seed=0, kappa_max=None, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn workspace_volume(
    py: Python<'_>,
    platform: &PyPlatform,
    kind: &str,
    lo: (f64, f64, f64),
    hi: (f64, f64, f64),
    fixed: &Bound<'_, PyAny>,
    samples: usize,
    seed: u64,
    kappa_max: Option<f64>,
    threads: Option<usize>,
) -> PyResult<(f64, f64, usize, usize)> {
    let threads = threads_arg(py, threads)?;
    let ch = checker(py, &platform.inner, kappa_max)?;
    let three = |name: &str| -> PyResult<Vector3<f64>> {
        let (v, shape) = floats(fixed, name)?;
        if shape != [3] {
            return Err(input_error(
                py,
                name,
                format!("expected shape (3,), got {shape:?}"),
            ));
        }
        Ok(Vector3::from_column_slice(&v))
    };
    let kind = match kind {
        "constant_orientation" => WorkspaceKind::ConstantOrientation(three("orientation")?),
        "orientation" => WorkspaceKind::Orientation(three("position")?),
        "dexterous" => WorkspaceKind::Dexterous(orientations(fixed)?),
        other => return Err(input_error(py, "kind", format!("unknown kind {other:?}"))),
    };
    let lo = Vector3::new(lo.0, lo.1, lo.2);
    let hi = Vector3::new(hi.0, hi.1, hi.2);
    let v = py
        .detach(|| with_threads(threads, || ch.volume(&kind, &lo, &hi, samples, seed)))
        .py_err(py)?
        .py_err(py)?;
    Ok((v.volume, v.std_error, v.samples, v.hits))
}

type Hits<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// Rows `[t, t_out, binding, leg, leg2]` and the poses at `t`.
fn hits_arrays<'py>(py: Python<'py>, hits: &[RayHit]) -> Hits<'py> {
    let rows = Array2::from_shape_fn((hits.len(), 5), |(k, j)| {
        let h = &hits[k];
        match j {
            0 => h.t,
            1 => h.t_out,
            2 => h.binding as u8 as f64,
            3 => h.leg as f64,
            _ => h.leg2 as f64,
        }
    });
    let poses = Array2::from_shape_fn((hits.len(), 6), |(k, j)| hits[k].pose[j]);
    (rows.into_pyarray(py), poses.into_pyarray(py))
}

/// Ray bisection from `centre` along each row of `directions`.
#[pyfunction]
#[pyo3(signature = (platform, centre, directions, t_max, step, tol, kappa_max=None, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn workspace_boundaries<'py>(
    py: Python<'py>,
    platform: &PyPlatform,
    centre: &Bound<'py, PyAny>,
    directions: &Bound<'py, PyAny>,
    t_max: f64,
    step: f64,
    tol: f64,
    kappa_max: Option<f64>,
    threads: Option<usize>,
) -> PyResult<Hits<'py>> {
    let threads = threads_arg(py, threads)?;
    let ch = checker(py, &platform.inner, kappa_max)?;
    let c = vec6(centre, "centre")?;
    let (dirs, _) = batch6(directions, "directions")?;
    let hits = py
        .detach(|| with_threads(threads, || ch.boundaries(&c, &dirs, t_max, step, tol)))
        .py_err(py)?
        .py_err(py)?;
    Ok(hits_arrays(py, &hits))
}

/// Single-axis travel ranges: 12 rays (−x, +x, −y, ..., +yaw).
#[pyfunction]
#[pyo3(signature = (platform, centre, reach=1.0, reach_angle=std::f64::consts::PI, step_position=1e-3, step_angle=0.5f64.to_radians(), tol=1e-9, kappa_max=None))]
#[allow(clippy::too_many_arguments)]
pub fn workspace_travel<'py>(
    py: Python<'py>,
    platform: &PyPlatform,
    centre: &Bound<'py, PyAny>,
    reach: f64,
    reach_angle: f64,
    step_position: f64,
    step_angle: f64,
    tol: f64,
    kappa_max: Option<f64>,
) -> PyResult<Hits<'py>> {
    let ch = checker(py, &platform.inner, kappa_max)?;
    let c = vec6(centre, "centre")?;
    let r = py
        .detach(|| ch.travel_ranges(&c, reach, reach_angle, step_position, step_angle, tol))
        .py_err(py)?;
    let hits: Vec<RayHit> = r.iter().flat_map(|t| [t.negative, t.positive]).collect();
    Ok(hits_arrays(py, &hits))
}

/// The combined travel: the largest scale of the box `[-neg, pos]` about `centre` reachable at
/// its 3⁶ points.
#[pyfunction]
#[pyo3(signature = (platform, centre, negative, positive, tol=1e-6, kappa_max=None))]
pub fn workspace_combined(
    py: Python<'_>,
    platform: &PyPlatform,
    centre: &Bound<'_, PyAny>,
    negative: &Bound<'_, PyAny>,
    positive: &Bound<'_, PyAny>,
    tol: f64,
    kappa_max: Option<f64>,
) -> PyResult<f64> {
    let ch = checker(py, &platform.inner, kappa_max)?;
    let c = vec6(centre, "centre")?;
    let n: Vector6<f64> = vec6(negative, "negative")?;
    let p: Vector6<f64> = vec6(positive, "positive")?;
    if !(tol.is_finite() && tol > 0.0) {
        return Err(input_error(py, "tol", format!("{tol} must be positive")));
    }
    py.detach(|| ch.combined_scale(&c, &n, &p, tol)).py_err(py)
}

/// Registers the module-level functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(workspace_grid, m)?)?;
    m.add_function(wrap_pyfunction!(workspace_dexterous, m)?)?;
    m.add_function(wrap_pyfunction!(workspace_volume, m)?)?;
    m.add_function(wrap_pyfunction!(workspace_boundaries, m)?)?;
    m.add_function(wrap_pyfunction!(workspace_travel, m)?)?;
    m.add_function(wrap_pyfunction!(workspace_combined, m)?)?;
    Ok(())
}
