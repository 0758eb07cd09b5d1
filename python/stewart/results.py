"""The record of a closed-loop run, with named arrays in SI units.

:func:`stewart.simulate` returns a :class:`SimulationResult`; a :class:`Recorder` builds the
same record from a Python loop of :meth:`stewart.Plant.step`. :meth:`SimulationResult.save`
and :func:`load` keep the arrays, the status and the metadata (controller, gains, platform,
trajectory, package version) in one ``.npz`` file.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from stewart.events import Event

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from stewart import _core
#: The drawings of the API's objects, by name: ``"plot"`` (``result, kind, ax=…, **kwargs`` →
#: a matplotlib ``Figure``) and ``"rerun"`` (``result, platform, path=…, **kwargs`` → a
#: ``rerun.RecordingStream``), behind :meth:`SimulationResult.plot` and
#: :meth:`SimulationResult.to_rerun`, and ``"hil_latency"`` (``session, path`` → the file),
#: behind :meth:`stewart.hil.Session.plot_latency`. The figures (:mod:`stewart.figures`) sit
#: above the API and fill it when imported, which ``import stewart`` does: the API imports
#: none of them.
DRAWINGS: dict[str, Callable[..., Any]] = {}

#: The summary metrics every result carries (``result.summary``), computed in Rust over every
#: tick whatever is recorded: name -> (unit, description). Error metrics cover the summary
#: window (default: the whole run) and are NaN when no tick fell in it.
SUMMARY: dict[str, tuple[str, str]] = {
    "ticks": ("", "control ticks run"),
    "window_ticks": ("", "ticks inside the summary window"),
    "max_joint_error": ("m", "max |q - q_desired| over legs and window"),
    "rms_joint_error": ("m", "RMS of q - q_desired over legs and window"),
    "max_position_error": ("m", "max task-space position error over the window"),
    "max_orientation_error": ("rad", "max task-space orientation error over the window"),
    "max_force": ("N", "max |commanded leg force|"),
    "max_current": ("A", "max |armature current|"),
    "max_voltage": ("V", "max |armature voltage| (mean over a period)"),
    "time_at_voltage_limit": ("s", "time with a leg's period-mean voltage at +-V_max"),
    "time_at_current_limit": ("s", "time with a leg's current at its limit"),
    "end_stop_contacts": ("", "end-stop contacts"),
}

#: Per-tick arrays of a result: name -> (unit, description). Rows are control ticks.
ARRAYS: dict[str, tuple[str, str]] = {
    "time": ("s", "time of the control tick t_k = k T_c"),
    "pose": ("m, rad", "true pose [px, py, pz, roll, pitch, yaw]"),
    "twist": ("m/s, rad/s", "true twist [v; w], both in the base frame"),
    "pose_desired": ("m, rad", "the trajectory's pose at t_k"),
    "pose_measured": ("m, rad", "the pose the controller used: true, or estimated by FK"),
    "position_error": ("m", "task-space position error |P - P_desired|"),
    "orientation_error": ("rad", "task-space orientation error, the angle of R_desired^T R"),
    "q_desired": ("m", "desired leg lengths"),
    "qd_desired": ("m/s", "desired leg rates"),
    "qdd_desired": ("m/s^2", "desired leg accelerations"),
    "q": ("m", "true leg lengths"),
    "qd": ("m/s", "true leg rates"),
    "q_measured": ("m", "leg lengths as the controller measured them"),
    "qd_measured": ("m/s", "leg rates as the controller measured them"),
    "force": ("N", "commanded leg forces u_k, held over [t_k, t_k+1)"),
    "current": ("A", "armature currents (zero with ideal actuators)"),
    "voltage": ("V", "mean armature voltage over the previous period"),
    "disturbance": ("N", "leg-force disturbance over [t_k, t_k+1)"),
    "energy": ("J", "mechanical energy of platform and legs"),
    "actuator_energy": ("J", "energy stored in rotors and inductors"),
    "lyapunov": ("J", "the controller's Lyapunov function"),
}

#: The per-tick array an adaptive law's run adds (docs/adaptive.md), as :data:`ARRAYS`.
ADAPTIVE_ARRAYS: dict[str, tuple[str, str]] = {
    "theta_hat": (
        "SI (per parameter)",
        "the adaptive law's estimate θ̂ its command used at t_k, one column per parameter "
        "(Platform.parameter_info() order)",
    ),
}

#: The per-tick arrays a hardware-in-the-loop session adds (stewart.hil), as :data:`ARRAYS`.
HIL_ARRAYS: dict[str, tuple[str, str]] = {
    "command": ("N, A or V", "command values held over [t_k, t_k+1)"),
    "command_seq": ("", "sequence number of that command; -1 for the safe action"),
    "watchdog": ("", "whether the watchdog's safe action was held"),
    "wall_time": ("s", "wall time at which measurement k was sent, from the hello"),
    "latency": ("s", "measurement k sent -> command k received (NaN: never)"),
}


@dataclass
class SimulationResult:
    """Arrays of a run (see :data:`ARRAYS` for names and units) and how it ended.

    Each array is an attribute too: ``result.q`` is ``result.arrays["q"]``, one row per control
    tick. ``status`` is ``"completed"``, ``"stopped"`` (an event; ``stop_time``, ``stop_leg``
    1–6 or None, ``stop_reason`` say which, and ``event`` gives it as data: a
    :class:`stewart.events.Event`) or ``"interrupted"``. ``metadata`` says what was run:
    ``stewart_version``, ``controller`` (``kind``, ``gains``, ``force_limit``), ``platform``
    (the parameter file as a dict), ``actuator``, ``trajectory`` (its ``description``),
    ``control_rate`` (Hz), ``substeps``, ``integrator``, ``duration`` (s), ``sensors`` and,
    for a scenario, ``scenario``; every value is plain JSON.
    In a batch ``status`` may also be ``"failed"`` (the case could not run: ``stop_reason``
    says why) or ``"not_run"`` (the batch was cancelled first). ``summary`` holds the metrics
    of :data:`SUMMARY`; ``arrays`` is empty for a run recorded with ``record="summary"``.
    """

    arrays: dict[str, np.ndarray]
    status: str = "completed"
    stop_time: float | None = None
    stop_leg: int | None = None
    stop_reason: str = ""
    metadata: dict[str, Any] = field(default_factory=dict)
    event: Event | None = None
    #: End-stop contacts (events of kind ``end_stop_contact``: time of entry, leg, deepest
    #: signed depth), in order of entry; empty without end stops.
    contacts: list[Event] = field(default_factory=list)
    summary: dict[str, Any] = field(default_factory=dict)

    def __getattr__(self, name: str) -> np.ndarray:
        arrays: dict[str, np.ndarray] = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(f"SimulationResult has no attribute {name!r}")

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | set(self.arrays))

    @property
    def completed(self) -> bool:
        """Whether the run covered its whole duration."""
        return self.status == "completed"

    @property
    def error(self) -> np.ndarray:
        """Tracking error e = q − q_desired (m), per tick and leg."""
        e: np.ndarray = self.arrays["q"] - self.arrays["q_desired"]
        return e

    @property
    def rate_error(self) -> np.ndarray:
        """Rate error ė = q̇ − q̇_desired (m/s)."""
        e: np.ndarray = self.arrays["qd"] - self.arrays["qd_desired"]
        return e

    def max_abs_error(self, t_from: float = 0.0, t_to: float = np.inf) -> float:
        """Largest |e| over all legs for t_from ≤ t ≤ t_to (m)."""
        from stewart.errors import InputError

        t = self.arrays["time"]
        sel = (t >= t_from - 1e-12) & (t <= t_to + 1e-12)
        if not sel.any():
            span = f"{t[0]:.6g} s to {t[-1]:.6g} s" if len(t) else "no samples"
            stop = f", stopped at {self.stop_time} s" if self.status == "stopped" else ""
            raise InputError(
                f"invalid `t_from`/`t_to`: no samples between {t_from} s and {t_to} s "
                f"(the result holds {span}{stop})"
            )
        return float(np.abs(self.error[sel]).max())

    def __len__(self) -> int:
        return len(self.arrays.get("time", ()))

    def __repr__(self) -> str:
        t = self.arrays.get("time", np.empty(0))
        end = f"{t[-1]:.3f} s" if len(t) else "no samples"
        extra = (
            f", stopped at {self.stop_time} s: {self.stop_reason}"
            if self.status == "stopped"
            else ""
        )
        return f"SimulationResult({len(t)} ticks to {end}, {self.status}{extra})"

    def save(self, path: str | Path) -> Path:
        """Writes the arrays, status and metadata to a compressed NumPy archive at exactly
        ``path`` (whatever its suffix: ``load`` reads it back from the same name); returns it.
        """
        path = Path(path)
        meta = {
            "status": self.status,
            "stop_time": self.stop_time,
            "stop_leg": self.stop_leg,
            "stop_reason": self.stop_reason,
            "event": None if self.event is None else self.event.to_dict(),
            "metadata": self.metadata,
            "contacts": [c.to_dict() for c in self.contacts],
            "summary": self.summary,
        }
        # A file object, so that NumPy does not append ".npz" to another suffix.
        payload: dict[str, Any] = {"__meta__": np.array(json.dumps(meta)), **self.arrays}
        with open(path, "wb") as f:
            np.savez_compressed(f, **payload)
        return path

    def plot(self, kind: str = "tracking_errors", *, ax: Any = None, **kwargs: Any) -> Figure:
        """A figure of the run (needs matplotlib), returned as a ``Figure`` (a notebook shows
        it). ``kind`` names a function of :mod:`stewart.figures.plotting`: ``"leg_lengths"``,
        ``"leg_speeds"``, ``"tracking_errors"`` (default), ``"actuator_forces"``,
        ``"lyapunov_energy"`` or ``"platform_drawing"`` (drawn on the platform saved in the
        metadata). ``ax`` and the other keywords (``path``, ``title``, ...) go to that function.
        """
        figure: Figure = DRAWINGS["plot"](self, kind, ax=ax, **kwargs)
        return figure

    def to_rerun(
        self, path: str | Path | None = None, *, platform: Any = None, **kwargs: Any
    ) -> Any:
        """The run as a rerun recording (needs the extra ``viewer``): written to ``path`` (an
        ``.rrd``), or shown with ``spawn=True``; returns the ``rerun.RecordingStream``. The
        platform, legs coloured by their margin to the stroke, and the 1 kHz signals on one
        timeline: :func:`stewart.figures.viewer.log_result` (docs/viewer.md) takes the
        keywords."""
        return DRAWINGS["rerun"](self, platform, path=path, **kwargs)

    def to_dataframe(self) -> Any:
        """The per-tick arrays as a pandas DataFrame (needs pandas), one column per component."""
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("to_dataframe needs pandas: pip install pandas") from exc
        cols: dict[str, np.ndarray] = {}
        for name, arr in self.arrays.items():
            for k, (label, _) in enumerate(_components(name, arr)):
                cols[label] = arr if arr.ndim == 1 else arr[:, k]
        return pd.DataFrame(cols).set_index("time")

    def to_csv(self, path: str | Path) -> Path:
        """Writes the per-tick arrays as CSV: one column per component, named with its unit.

        Each value is written with 17 significant digits in exponent form (``%.16e``), the
        fewest that name every double, so any correctly rounding reader gets every bit back:
        ``numpy.loadtxt``, Python's ``float``, pandas 3, or pandas 2 with
        ``read_csv(path, float_precision="round_trip")``. pandas 2's default parser is faster
        but not correctly rounding: it keeps each value to within 2 units in the last place
        (a relative error below 5e-16).
        """
        path = Path(path)
        header: list[str] = []
        columns: list[np.ndarray] = []
        for name, arr in self.arrays.items():
            for label, unit in _components(name, arr):
                header.append(f"{label} [{unit}]")
            columns.append(arr.reshape(len(arr), -1))
        table = np.hstack(columns) if columns else np.zeros((0, 0))
        np.savetxt(path, table, fmt="%.16e", delimiter=",", header=",".join(header), comments="")
        return path


def _components(name: str, arr: np.ndarray) -> list[tuple[str, str]]:
    """Column labels and units of one array: ``pose_px [m]``, ``q_3 [m]``, ``energy [J]``."""
    if arr.ndim == 1:
        return [(name, ARRAYS.get(name, HIL_ARRAYS.get(name, ("", "")))[0])]
    if name in _LABELS:
        return [(f"{name}_{lab}", unit) for lab, unit in _LABELS[name]]
    unit = ARRAYS.get(name, HIL_ARRAYS.get(name, ADAPTIVE_ARRAYS.get(name, ("", ""))))[0]
    return [(f"{name}_{i + 1}", unit) for i in range(arr.shape[1])]


_LABELS = {
    "pose": [
        ("px", "m"),
        ("py", "m"),
        ("pz", "m"),
        ("roll", "rad"),
        ("pitch", "rad"),
        ("yaw", "rad"),
    ],
    "twist": [
        ("vx", "m/s"),
        ("vy", "m/s"),
        ("vz", "m/s"),
        ("wx", "rad/s"),
        ("wy", "rad/s"),
        ("wz", "rad/s"),
    ],
}
_LABELS["pose_desired"] = _LABELS["pose_measured"] = _LABELS["pose"]


def load(path: str | Path) -> SimulationResult:
    """Reads a result written by :meth:`SimulationResult.save`, from the path it was given."""
    from stewart.errors import InputError

    path = Path(path)
    try:
        # The file is opened (and closed) here: NumPy leaves it open when it is no archive.
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as data:
            if "__meta__" not in data.files:
                raise InputError(
                    f"invalid `path`: {path} was not written by SimulationResult.save "
                    "(it has no `__meta__` entry)"
                )
            meta = json.loads(str(data["__meta__"]))
            arrays = {k: data[k] for k in data.files if k != "__meta__"}
        return SimulationResult(
            arrays=arrays,
            status=meta["status"],
            stop_time=meta["stop_time"],
            stop_leg=meta["stop_leg"],
            stop_reason=meta["stop_reason"],
            metadata=meta.get("metadata", {}),
            event=None if meta.get("event") is None else Event.from_dict(meta["event"]),
            contacts=[Event.from_dict(c) for c in meta.get("contacts", [])],
            summary=meta.get("summary", {}),
        )
    except InputError:
        raise
    except (
        OSError,
        EOFError,
        zipfile.BadZipFile,
        ValueError,
        KeyError,
        TypeError,
        AttributeError,
    ) as exc:
        raise InputError(
            f"invalid `path`: {path} is not a result written by SimulationResult.save ({exc!r})"
        ) from exc


_JSON_SCALARS = (float, int, str, bool, type(None))


def plain(value: Any) -> Any:
    """``value`` as plain JSON values: arrays and tuples become lists, NumPy scalars floats."""
    if isinstance(value, _JSON_SCALARS):
        return value
    if isinstance(value, np.ndarray):
        # A numeric array's ``tolist`` already holds Python scalars; only object arrays can
        # hold something that needs converting.
        return plain(value.tolist()) if value.dtype == object else value.tolist()
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def run_metadata(
    platform: _core.Platform,
    controller: _core.Controller | None,
    trajectory: _core.Trajectory | None,
    *,
    control_rate: float,
    substeps: int,
    duration: float | None = None,
    sensors: _core.Sensors | None = None,
    integrator: str = "rk4",
) -> dict[str, Any]:
    """What a result saves about its run (see :class:`SimulationResult`), as plain JSON."""
    from stewart._core import __version__

    meta: dict[str, Any] = {
        "stewart_version": __version__,
        "controller": None
        if controller is None
        else {
            "kind": controller.kind,
            "gains": controller.gains,
            "force_limit": controller.force_limit,
        },
        "platform": None,  # filled below
        "actuator": platform.actuator_kind,
        "trajectory": None if trajectory is None else trajectory.description,
        "control_rate": float(control_rate),
        "substeps": int(substeps),
        "integrator": str(integrator),
        "duration": None if duration is None else float(duration),
    }
    if sensors is None:
        from stewart._core import Sensors

        sensors = Sensors()
    meta["sensors"] = {
        name: getattr(sensors, name)
        for name in ("quantization", "length_noise", "rate_noise", "seed", "estimate_pose")
    }
    out: dict[str, Any] = plain(meta)
    # The parameter file's dict is plain JSON already (decoded from the core's JSON).
    out["platform"] = platform.to_dict()
    return out


class Recorder:
    """Turns a Python loop of :meth:`stewart.Plant.step` into a :class:`SimulationResult`, with
    the arrays, units and metadata of :func:`stewart.simulate`::

        plant = stewart.Plant(platform)
        rec = stewart.Recorder(plant, controller=ctrl, trajectory=traj)
        m = plant.reset(*traj.task(0.0)[:2])
        for _ in range(1000):
            ref = traj.joint_reference(platform, m.time)
            u = ctrl.update(m, ref)
            rec.record(m, u, ref)   # the tick's state, before u acts
            m = plant.step(u)
        rec.record(m, ctrl.update(m, traj.joint_reference(platform, m.time)))
        result = rec.result()

    Call :meth:`record` once per tick with the tick's measurement, before ``plant.step``.
    ``reference`` defaults to ``trajectory``'s at the tick; ``pose_desired`` needs
    ``trajectory`` and ``lyapunov`` needs ``controller`` (NaN without them). Such a loop gives
    the arrays of ``simulate`` bit for bit.
    """

    def __init__(
        self,
        plant: _core.Plant,
        *,
        controller: _core.Controller | None = None,
        trajectory: _core.Trajectory | None = None,
        metadata: Mapping[str, Any] | None = None,
    ) -> None:
        self.plant = plant
        self.controller = controller
        self.trajectory = trajectory
        self.extra = dict(metadata or {})
        self._rows: dict[str, list[Any]] = {name: [] for name in ARRAYS}

    def __len__(self) -> int:
        return len(self._rows["time"])

    def record(
        self,
        measurement: _core.Measurement,
        command: Any,
        reference: _core.JointReference | Sequence[Any] | None = None,
    ) -> None:
        """Records the tick of ``measurement`` (the plant's current tick) and the ``command``
        about to be applied (N, or A or V for the plant's command kind)."""
        from stewart._core import JointReference
        from stewart.errors import InputError

        plant = self.plant
        t = measurement.time
        if t != plant.time:
            raise InputError(
                f"invalid `measurement`: its time {t} s is not the plant's tick {plant.time} s; "
                "record each tick before `plant.step`"
            )
        if reference is None:
            if self.trajectory is None:
                raise InputError("invalid `reference`: needed when the Recorder has no trajectory")
            reference = self.trajectory.joint_reference(plant.platform, t)
        if not isinstance(reference, JointReference):
            reference = JointReference(*reference)
        u = np.asarray(command, dtype=float)
        if u.shape != (6,):
            raise InputError(f"invalid `command`: expected 6 values, got shape {u.shape}")
        # The core's row, as simulate records it.
        lyapunov = (
            None if self.controller is None else self.controller.lyapunov(measurement, reference)
        )
        row = plant.row(measurement, u, reference, self.trajectory, lyapunov)
        for name, value in row.items():
            self._rows[name].append(value)

    def result(self, status: str = "completed") -> SimulationResult:
        """The ticks recorded so far as a result (the Recorder can go on recording)."""
        arrays = {}
        for name, rows in self._rows.items():
            shape = (len(rows),) if name in _SCALARS else (len(rows), 6)
            arrays[name] = np.array(rows, dtype=float).reshape(shape)
        t = arrays["time"]
        meta = run_metadata(
            self.plant.platform,
            self.controller,
            self.trajectory,
            control_rate=self.plant.control_rate,
            substeps=self.plant.substeps,
            duration=max(len(t) - 1, 0) / self.plant.control_rate,
            sensors=self.plant.sensors,
            integrator=self.plant.integrator,
        )
        meta.update(plain(self.extra))
        return SimulationResult(arrays=arrays, status=status, metadata=meta)


_SCALARS = {
    "time",
    "position_error",
    "orientation_error",
    "energy",
    "actuator_energy",
    "lyapunov",
}

_LABELS["pose_desired"] = _LABELS["pose"]
