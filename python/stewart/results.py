"""The record of a closed-loop run, with named arrays in SI units."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stewart.events import Event

#: Per-tick arrays of a result: name -> (unit, description). Rows are control ticks.
ARRAYS: dict[str, tuple[str, str]] = {
    "time": ("s", "time of the control tick t_k = k T_c"),
    "pose": ("m, rad", "true pose [px, py, pz, roll, pitch, yaw]"),
    "twist": ("m/s, rad/s", "true twist [v; w], both in the base frame"),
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
    """Arrays of a run (see :data:`ARRAYS` for units) and how it ended.

    ``status`` is ``"completed"``, ``"stopped"`` (an event; ``stop_time``, ``stop_leg`` 1–6 or
    None, ``stop_reason`` say which, and ``event`` gives it as data: a
    :class:`stewart.events.Event`) or ``"interrupted"``.
    """

    arrays: dict[str, np.ndarray]
    status: str = "completed"
    stop_time: float | None = None
    stop_leg: int | None = None
    stop_reason: str = ""
    metadata: dict[str, Any] = field(default_factory=dict)
    event: Event | None = None

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("arrays", {})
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
        return self.arrays["q"] - self.arrays["q_desired"]

    @property
    def rate_error(self) -> np.ndarray:
        """Rate error ė = q̇ − q̇_desired (m/s)."""
        return self.arrays["qd"] - self.arrays["qd_desired"]

    def max_abs_error(self, t_from: float = 0.0, t_to: float = np.inf) -> float:
        """Largest |e| over all legs for t_from ≤ t ≤ t_to (m)."""
        t = self.arrays["time"]
        sel = (t >= t_from - 1e-12) & (t <= t_to + 1e-12)
        if not sel.any():
            raise ValueError(f"no samples between {t_from} s and {t_to} s")
        return float(np.abs(self.error[sel]).max())

    def __len__(self) -> int:
        return len(self.arrays["time"])

    def __repr__(self) -> str:
        t = self.arrays["time"]
        end = f"{t[-1]:.3f} s" if len(t) else "no samples"
        extra = (
            f", stopped at {self.stop_time} s: {self.stop_reason}"
            if self.status == "stopped"
            else ""
        )
        return f"SimulationResult({len(t)} ticks to {end}, {self.status}{extra})"

    def save(self, path: str | Path) -> Path:
        """Writes the arrays and status to a compressed ``.npz`` file; returns its path."""
        path = Path(path)
        meta = {
            "status": self.status,
            "stop_time": self.stop_time,
            "stop_leg": self.stop_leg,
            "stop_reason": self.stop_reason,
            "event": None if self.event is None else self.event.to_dict(),
            "metadata": self.metadata,
        }
        np.savez_compressed(path, __meta__=np.array(json.dumps(meta)), **self.arrays)
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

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
        """Writes the per-tick arrays as CSV: one column per component, named with its unit."""
        path = Path(path)
        header: list[str] = []
        columns: list[np.ndarray] = []
        for name, arr in self.arrays.items():
            for label, unit in _components(name, arr):
                header.append(f"{label} [{unit}]")
            columns.append(arr.reshape(len(arr), -1))
        np.savetxt(path, np.hstack(columns), delimiter=",", header=",".join(header), comments="")
        return path


def _components(name: str, arr: np.ndarray) -> list[tuple[str, str]]:
    """Column labels and units of one array: ``pose_px [m]``, ``q_3 [m]``, ``energy [J]``."""
    if arr.ndim == 1:
        return [(name, ARRAYS.get(name, HIL_ARRAYS.get(name, ("", "")))[0])]
    if name in _LABELS:
        return [(f"{name}_{lab}", unit) for lab, unit in _LABELS[name]]
    unit = ARRAYS.get(name, HIL_ARRAYS.get(name, ("", "")))[0]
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


def load(path: str | Path) -> SimulationResult:
    """Reads a result written by :meth:`SimulationResult.save`."""
    from stewart.errors import InputError

    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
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
        )
    except InputError:
        raise
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise InputError(
            f"invalid `path`: {path} is not a result written by SimulationResult.save ({exc!r})"
        ) from exc
