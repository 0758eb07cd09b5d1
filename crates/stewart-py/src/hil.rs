//! `stewart._core.HilServer` and the protocol's layout and codec, for `stewart.hil`.
//!
//! The server's thread is pure Rust: it never takes the GIL. Python only starts it, polls
//! whether it finished, and stops it (with the GIL released while it joins).

use std::time::Duration;

use nalgebra::{Matrix3, Vector3, Vector6};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use stewart_core::hil::protocol::{self, Command, Hello, MeasurementPacket, Packet, Welcome};
use stewart_core::hil::{HilError, Mode, SafeAction, Server, ServerConfig, ServerHandle};
use stewart_core::{CommandKind, Measurement, Plant, Pose};

use crate::classes::{PyMeasurement, PyPlatform, PyRunOptions, PyTrajectory};
use crate::convert::*;
use crate::errors::{raise, Exc, IntoPy};
use crate::options::{pairs, resolve};

fn kind_of(py: Python<'_>, s: &str) -> PyResult<CommandKind> {
    match s {
        "force" => Ok(CommandKind::Force),
        "current" => Ok(CommandKind::Current),
        "voltage" => Ok(CommandKind::Voltage),
        other => Err(input_error(
            py,
            "command",
            format!("{other:?}; expected \"force\", \"current\" or \"voltage\""),
        )),
    }
}

fn kind_name(k: CommandKind) -> &'static str {
    match k {
        CommandKind::Force => "force",
        CommandKind::Current => "current",
        CommandKind::Voltage => "voltage",
    }
}

fn hil_error(py: Python<'_>, e: HilError) -> PyErr {
    match e {
        HilError::Plant(e) => crate::errors::to_pyerr(py, &e),
        HilError::NotLoopback { .. } => input_error(py, "bind", e.to_string()),
        other => {
            // stewart.hil.HilError derives from StewartError and OSError.
            let msg = other.to_string();
            py.import("stewart.hil")
                .and_then(|m| m.getattr("HilError"))
                .and_then(|c| c.call1((msg.as_str(),)))
                .map(PyErr::from_value)
                .unwrap_or_else(|_| raise(py, Exc::Stewart, msg))
        }
    }
}

/// The lockstep busy-poll (s) for this machine now: the default when a core is idle, else 0.
#[pyfunction]
pub fn hil_auto_busy_poll() -> f64 {
    stewart_core::hil::auto_busy_poll().as_secs_f64()
}

/// A HIL server for one session: binds at construction, serves on its own thread.
#[pyclass(name = "HilServer", module = "stewart._core")]
pub struct PyHilServer {
    handle: Option<ServerHandle>,
    addr: String,
    port: u16,
    actuator: &'static str,
}

#[pymethods]
impl PyHilServer {
    #[new]
    #[pyo3(signature = (platform, bind="127.0.0.1:0", mode="lockstep", *, options=None, watchdog_periods=20, safe_action="brake", brake_time_constant=stewart_core::defaults::HIL_BRAKE_TIME_CONSTANT, brake_ramp=stewart_core::defaults::HIL_BRAKE_RAMP, command_limit=None, spin=1e-4, busy_poll=None, ticks=None, start_pose=None, start_twist=None, trajectory=None, idle_timeout=None, allow_remote=false, **changes))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        platform: &PyPlatform,
        bind: &str,
        mode: &str,
        options: Option<PyRef<'_, PyRunOptions>>,
        watchdog_periods: u32,
        safe_action: &str,
        brake_time_constant: f64,
        brake_ramp: f64,
        command_limit: Option<f64>,
        spin: f64,
        busy_poll: Option<f64>,
        ticks: Option<u64>,
        start_pose: Option<&Bound<'_, PyAny>>,
        start_twist: Option<&Bound<'_, PyAny>>,
        trajectory: Option<PyRef<'_, PyTrajectory>>,
        idle_timeout: Option<f64>,
        allow_remote: bool,
        changes: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        // The plant's run options (rate, substeps, command, drive, condition check,
        // disturbance, sensors), checked once.
        let options = resolve(py, options.as_deref(), pairs(changes)?, "")?;
        let addr = bind.parse().map_err(|e| {
            input_error(
                py,
                "bind",
                format!("{bind:?} is not HOST:PORT with a numeric IP ({e})"),
            )
        })?;
        let mode = match mode {
            "lockstep" => Mode::Lockstep,
            "realtime" => Mode::Realtime,
            other => {
                return Err(input_error(
                    py,
                    "mode",
                    format!("{other:?}; expected \"lockstep\" or \"realtime\""),
                ))
            }
        };
        let safe_action = match safe_action {
            "hold" => SafeAction::Hold,
            "gravity" => SafeAction::Gravity,
            "zero" => SafeAction::Zero,
            "brake" => SafeAction::Brake,
            other => {
                return Err(input_error(
                    py,
                    "safe_action",
                    format!("{other:?}; expected \"brake\", \"gravity\", \"hold\" or \"zero\""),
                ))
            }
        };
        if !(spin.is_finite() && spin >= 0.0) {
            return Err(input_error(py, "spin", format!("{spin} must be ≥ 0 (s)")));
        }
        let busy_poll = match busy_poll {
            None => stewart_core::hil::auto_busy_poll(),
            Some(b) if b.is_finite() && (0.0..=1.0).contains(&b) => Duration::from_secs_f64(b),
            Some(b) => {
                return Err(input_error(
                    py,
                    "busy_poll",
                    format!("{b} must be within [0, 1] s"),
                ))
            }
        };
        let idle_timeout = match idle_timeout {
            None => None,
            Some(t) if t.is_finite() && t > 0.0 => Some(Duration::from_secs_f64(t)),
            Some(t) => {
                return Err(input_error(
                    py,
                    "idle_timeout",
                    format!("{t} must be positive (s)"),
                ))
            }
        };
        let plant = Plant::new(platform.inner.clone(), &options.inner).py_err(py)?;
        let config = ServerConfig {
            bind: addr,
            allow_remote,
            mode,
            watchdog_periods,
            safe_action,
            brake: stewart_core::hil::Brake {
                time_constant: brake_time_constant,
                ramp: brake_ramp,
            },
            command_limit,
            spin: Duration::from_secs_f64(spin),
            busy_poll,
            ticks,
            start_pose: opt_vec6(start_pose, "start_pose")?.map(|x| Pose::from_vector(&x)),
            start_twist: opt_vec6(start_twist, "start_twist")?,
            reference: trajectory.map(|t| t.inner.clone()),
            idle_timeout,
        };
        let server = Server::bind(plant, config).map_err(|e| hil_error(py, e))?;
        let local = server.local_addr();
        let handle = server.spawn().map_err(|e| hil_error(py, e))?;
        Ok(PyHilServer {
            handle: Some(handle),
            addr: local.to_string(),
            port: local.port(),
            actuator: stewart_core::ActuatorModel::name(&platform.inner.actuator),
        })
    }

    /// `HOST:PORT` bound.
    #[getter]
    fn address(&self) -> &str {
        &self.addr
    }

    /// The port bound (the system's choice when asked for port 0).
    #[getter]
    fn port(&self) -> u16 {
        self.port
    }

    /// Whether the session ended on its own (bye, duration, event, idle timeout), or was
    /// stopped.
    #[getter]
    fn finished(&self) -> bool {
        self.handle.as_ref().is_none_or(|h| h.is_finished())
    }

    /// Ends the session and returns `(arrays, (kind, time, event, message), stats_json)`
    /// (`event` a `stewart.events.Event` when an event stopped the plant); `None` once stopped.
    #[allow(clippy::type_complexity)]
    fn stop<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<
        Option<(
            Bound<'py, PyDict>,
            (String, f64, Option<Bound<'py, PyAny>>, String),
            String,
        )>,
    > {
        let Some(handle) = self.handle.take() else {
            return Ok(None);
        };
        let mut s = py.detach(move || handle.stop());
        let d = crate::result::record_dict(py, &mut s.record)?;
        let h = &s.hil;
        d.set_item("command", py_rows(py, &h.command))?;
        d.set_item("command_seq", PyArray1::from_slice(py, &h.command_seq))?;
        d.set_item("watchdog", PyArray1::from_slice(py, &h.watchdog))?;
        d.set_item("wall_time", PyArray1::from_slice(py, &h.wall_time))?;
        d.set_item("latency", PyArray1::from_slice(py, &h.latency))?;
        let status = crate::result::run_outcome(
            py,
            s.record.status.as_ref(),
            s.stats.plant_time,
            s.stats.end_reason.clone(),
        )?;
        Ok(Some((d, status, s.stats.to_json())))
    }

    /// The platform's actuator kind, as `Platform.actuator_kind` names it (`"ideal"` or
    /// `"dc_motor_ball_screw"`).
    #[getter]
    fn actuator(&self) -> &'static str {
        self.actuator
    }
}

/// The protocol's fields: dicts with `packet`, `name`, `offset`, `type`, `count`, `unit`,
/// `meaning`; and its version, magic and packet sizes.
#[pyfunction]
pub fn hil_layout(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let fields = PyList::empty(py);
    for f in protocol::LAYOUT {
        let d = PyDict::new(py);
        d.set_item("packet", f.packet)?;
        d.set_item("name", f.name)?;
        d.set_item("offset", f.offset)?;
        d.set_item("type", f.ty)?;
        d.set_item("count", f.count)?;
        d.set_item("unit", f.unit)?;
        d.set_item("meaning", f.meaning)?;
        fields.append(d)?;
    }
    let sizes = PyDict::new(py);
    for (k, v) in protocol::SIZES {
        sizes.set_item(*k, *v)?;
    }
    let types = PyDict::new(py);
    for (k, v) in [
        ("hello", protocol::kind::HELLO),
        ("command", protocol::kind::COMMAND),
        ("measurement", protocol::kind::MEASUREMENT),
        ("welcome", protocol::kind::WELCOME),
        ("refuse", protocol::kind::REFUSE),
        ("bye", protocol::kind::BYE),
    ] {
        types.set_item(k, v)?;
    }
    let d = PyDict::new(py);
    d.set_item("version", protocol::VERSION)?;
    d.set_item("magic", PyBytes::new(py, &protocol::MAGIC))?;
    d.set_item("fields", fields)?;
    d.set_item("sizes", sizes)?;
    d.set_item("types", types)?;
    Ok(d)
}

fn get<'py, T: FromPyObjectOwned<'py>>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<T> {
    match d.get_item(key)? {
        Some(v) => v
            .extract::<T>()
            .map_err(|e| input_error(d.py(), key, e.into())),
        None => Err(input_error(d.py(), key, "missing")),
    }
}

fn raw6(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Vector6<f64>> {
    let v: Vec<f64> = get(d, key)?;
    if v.len() != 6 {
        return Err(input_error(
            d.py(),
            key,
            format!("{} values, not 6", v.len()),
        ));
    }
    Ok(Vector6::from_column_slice(&v))
}

/// Encodes a packet given as a dict (as [`hil_decode`] returns it) with the Rust codec; values
/// are written as given (NaN included), for testing other codecs against this one.
#[pyfunction]
pub fn hil_encode<'py>(
    py: Python<'py>,
    packet: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyBytes>> {
    let ty: String = get(packet, "type")?;
    let p = match ty.as_str() {
        "hello" => {
            let pose: Option<Vec<f64>> = get(packet, "pose")?;
            let twist: Option<Vec<f64>> = get(packet, "twist")?;
            let v6 = |v: Option<Vec<f64>>| {
                v.filter(|x| x.len() == 6)
                    .map(|x| Vector6::from_column_slice(&x))
            };
            Packet::Hello(Hello {
                pose: v6(pose),
                twist: v6(twist),
            })
        }
        "command" => Packet::Command(Command {
            seq: get(packet, "seq")?,
            kind: kind_of(py, &get::<String>(packet, "kind")?)?,
            values: raw6(packet, "values")?,
        }),
        "measurement" => {
            let pos: Vec<f64> = get(packet, "position")?;
            let rot: Vec<f64> = get(packet, "rotation")?;
            if pos.len() != 3 || rot.len() != 9 {
                return Err(input_error(py, "position", "3 values and rotation 9"));
            }
            Packet::Measurement(MeasurementPacket {
                seq: get(packet, "seq")?,
                time: get(packet, "time")?,
                applied: get(packet, "applied")?,
                status: get(packet, "status")?,
                leg: get(packet, "leg")?,
                flags: get(packet, "flags")?,
                fk_iterations: get(packet, "fk_iterations")?,
                q: raw6(packet, "q")?,
                qd: raw6(packet, "qd")?,
                current: raw6(packet, "current")?,
                position: Vector3::from_column_slice(&pos),
                rotation: Matrix3::from_row_slice(&rot),
            })
        }
        "welcome" => Packet::Welcome(Welcome {
            control_period: get(packet, "control_period")?,
            mode: get(packet, "mode")?,
            command: kind_of(py, &get::<String>(packet, "command")?)?,
            actuator: get(packet, "actuator")?,
            safe_action: get(packet, "safe_action")?,
            watchdog: get(packet, "watchdog")?,
            command_limit: get(packet, "command_limit")?,
        }),
        "refuse" => Packet::Refuse(get(packet, "reason")?),
        "bye" => Packet::Bye,
        other => {
            return Err(input_error(
                py,
                "type",
                format!("unknown packet type {other:?}"),
            ))
        }
    };
    let mut buf = [0u8; protocol::size::MAX];
    let n = protocol::encode(&p, &mut buf);
    Ok(PyBytes::new(py, &buf[..n]))
}

/// Decodes a datagram with the Rust codec into a dict (`type` and the fields); a malformed
/// one raises `InputError` with the reason.
#[pyfunction]
pub fn hil_decode<'py>(py: Python<'py>, data: &[u8]) -> PyResult<Bound<'py, PyDict>> {
    let p = protocol::decode(data).map_err(|e| input_error(py, "packet", e.to_string()))?;
    let d = PyDict::new(py);
    let list = |v: &[f64]| v.to_vec();
    match p {
        Packet::Hello(h) => {
            d.set_item("type", "hello")?;
            d.set_item("pose", h.pose.map(|x| list(x.as_slice())))?;
            d.set_item("twist", h.twist.map(|x| list(x.as_slice())))?;
        }
        Packet::Command(c) => {
            d.set_item("type", "command")?;
            d.set_item("seq", c.seq)?;
            d.set_item("kind", kind_name(c.kind))?;
            d.set_item("values", list(c.values.as_slice()))?;
        }
        Packet::Measurement(m) => {
            d.set_item("type", "measurement")?;
            d.set_item("seq", m.seq)?;
            d.set_item("time", m.time)?;
            d.set_item("applied", m.applied)?;
            d.set_item("status", m.status)?;
            d.set_item("leg", m.leg)?;
            d.set_item("flags", m.flags)?;
            d.set_item("fk_iterations", m.fk_iterations)?;
            d.set_item("q", list(m.q.as_slice()))?;
            d.set_item("qd", list(m.qd.as_slice()))?;
            d.set_item("current", list(m.current.as_slice()))?;
            d.set_item("position", list(m.position.as_slice()))?;
            d.set_item("rotation", list(m.rotation.transpose().as_slice()))?;
        }
        Packet::Welcome(w) => {
            d.set_item("type", "welcome")?;
            d.set_item("control_period", w.control_period)?;
            d.set_item("mode", w.mode)?;
            d.set_item("command", kind_name(w.command))?;
            d.set_item("actuator", w.actuator)?;
            d.set_item("safe_action", w.safe_action)?;
            d.set_item("watchdog", w.watchdog)?;
            d.set_item("command_limit", w.command_limit)?;
        }
        Packet::Refuse(r) => {
            d.set_item("type", "refuse")?;
            d.set_item("reason", r)?;
        }
        Packet::Bye => d.set_item("type", "bye")?,
    }
    Ok(d)
}

/// A `Measurement` for `Controller.update` from a measurement packet's fields, bit for bit:
/// the pose from its position and row-major rotation matrix as sent.
#[pyfunction]
#[pyo3(signature = (platform, time, q, qd, position, rotation, current, fk_iterations=0))]
#[allow(clippy::too_many_arguments)]
pub fn hil_measurement(
    platform: Py<PyPlatform>,
    time: f64,
    q: &Bound<'_, PyAny>,
    qd: &Bound<'_, PyAny>,
    position: &Bound<'_, PyAny>,
    rotation: &Bound<'_, PyAny>,
    current: &Bound<'_, PyAny>,
    fk_iterations: usize,
) -> PyResult<PyMeasurement> {
    let py = q.py();
    let (pos, _) = floats(position, "position")?;
    let (rot, _) = floats(rotation, "rotation")?;
    if pos.len() != 3 || rot.len() != 9 {
        return Err(input_error(
            py,
            "position",
            format!(
                "{} position and {} rotation values; need 3 and 9",
                pos.len(),
                rot.len()
            ),
        ));
    }
    Ok(PyMeasurement {
        inner: Measurement {
            time,
            q: vec6(q, "q")?,
            qd: vec6(qd, "qd")?,
            pose: Pose {
                position: Vector3::from_column_slice(&pos),
                rotation: Matrix3::from_row_slice(&rot),
            },
            current: vec6(current, "current")?,
            fk_iterations,
        },
        platform,
    })
}
