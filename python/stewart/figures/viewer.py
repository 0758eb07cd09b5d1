"""A 3-D view that moves: runs and HIL sessions as rerun recordings (the extra ``viewer``).

:func:`log_result` logs a :class:`~stewart.SimulationResult` (a simulation's, or a HIL
session's ``Session.result``) to a rerun recording: to an ``.rrd`` file, a spawned viewer,
or a recording stream of your own. :class:`LiveView` logs a HIL session while it runs, from
the client's measurements (pass ``view.log`` as ``Client.run(on_tick=...)``). Both log the
same entities (docs/viewer.md), on one timeline ``time`` (the plant's time, s):

* ``world/base/joints``, ``world/base/outline``: the base joints and their hexagon (static);
* ``world/platform``: the platform's pose as a transform, with ``world/platform/joints`` and
  ``world/platform/outline`` in its frame (static there, moving with it);
* ``world/legs``: the six legs as line strips from base to platform joint, coloured by their
  margin to the stroke (green in the middle half, yellow at a quarter, red at the end);
* ``signals/<name>``: the 1 kHz signals as scalar series, one per leg: ``leg_length`` (m),
  ``leg_margin`` (the margin as a fraction of half the stroke: 1 mid-stroke, 0 at its end),
  ``leg_rate`` (m/s), ``force`` (N), ``current`` (A, DC motors), ``error`` (m, q − q_d) and
  ``position_error`` (m) / ``orientation_error`` (rad) where the run has a reference.

rerun-sdk is imported when first needed: without it every function raises ``ImportError``
saying to install ``stewart[viewer]``. Open a recording with ``rerun FILE.rrd`` (the
viewer the package installs) or ``rerun --web-viewer FILE.rrd`` in a browser.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from stewart import _core
from stewart.errors import InputError

if TYPE_CHECKING:
    from stewart.hil import MeasurementPacket
    from stewart.results import SimulationResult

__all__ = ["LiveView", "leg_margin", "log_result", "margin_colors"]

#: The timeline every entity is logged on: the plant's time (s).
TIMELINE = "time"
#: The signals logged as scalar series: name -> (the result's array, unit).
SIGNALS: dict[str, tuple[str, str]] = {
    "leg_length": ("q", "m"),
    "leg_rate": ("qd", "m/s"),
    "force": ("force", "N"),
    "current": ("current", "A"),
    "position_error": ("position_error", "m"),
    "orientation_error": ("orientation_error", "rad"),
}
LEGS = [f"leg {i}" for i in range(1, 7)]


def _rerun() -> Any:
    try:
        import rerun
    except ImportError as e:  # pragma: no cover - the test environment has it
        raise ImportError("the 3-D view needs rerun-sdk: pip install 'stewart[viewer]'") from e
    return rerun


def leg_margin(platform: _core.Platform, q: Any) -> np.ndarray:
    """Each leg's margin to the nearer end of its stroke as a fraction of half the stroke:
    1 at mid-stroke, 0 at an end, negative beyond (same shape as ``q``, m)."""
    lo, hi = platform.stroke
    lengths = np.asarray(q, dtype=float)
    margin: np.ndarray = np.minimum(lengths - lo, hi - lengths) / (0.5 * (hi - lo))
    return margin


def margin_colors(margin: Any) -> np.ndarray:
    """RGBA (uint8, ``margin.shape + (4,)``): green from a margin of 0.5 up, through yellow
    at 0.25 to red at 0 and beyond."""
    t = np.clip(np.asarray(margin, dtype=float) / 0.5, 0.0, 1.0)
    rgba = np.empty(t.shape + (4,), dtype=np.uint8)
    rgba[..., 0] = np.round(255 * np.minimum(1.0, 2.0 * (1.0 - t)))
    rgba[..., 1] = np.round(255 * np.minimum(1.0, 2.0 * t))
    rgba[..., 2] = 0
    rgba[..., 3] = 255
    return rgba


def _rotations(angles: np.ndarray) -> np.ndarray:
    return (
        np.stack([_core.rotation_matrix(a) for a in angles]) if len(angles) else np.empty((0, 3, 3))
    )


def _recording(path: str | Path | None, recording: Any, spawn: bool, application_id: str) -> Any:
    rr = _rerun()
    rec = recording if recording is not None else rr.RecordingStream(application_id)
    if path is not None:
        rec.save(str(path))
    if spawn:
        rec.spawn()
    return rec


def _log_geometry(rr: Any, rec: Any, platform: _core.Platform) -> None:
    """The static parts: axes, base and platform joints and their outlines, series names."""
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for name, joints in (("base", platform.base_joints), ("platform", platform.platform_joints)):
        j = np.asarray(joints, dtype=float)
        rec.log(
            f"world/{name}/joints",
            rr.Points3D(j, radii=0.004, labels=LEGS),
            static=True,
        )
        rec.log(
            f"world/{name}/outline",
            rr.LineStrips3D([np.vstack([j, j[:1]])], radii=0.002),
            static=True,
        )
    for name in [*SIGNALS, "leg_margin", "error"]:
        names = [name.replace("_", " ")] if name.endswith("_error") and name != "error" else LEGS
        rec.log(f"signals/{name}", rr.SeriesLines(names=names), static=True)


def _leg_strips(platform: _core.Platform, pose: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """(N, 6, 2, 3): each leg from its base joint to its platform joint, in the world."""
    base = np.asarray(platform.base_joints, dtype=float)
    top = pose[:, None, :3] + np.einsum("nij,kj->nki", rot, np.asarray(platform.platform_joints))
    strips = np.empty(top.shape[:2] + (2, 3))
    strips[:, :, 0] = base
    strips[:, :, 1] = top
    return strips


def log_result(
    result: SimulationResult,
    platform: _core.Platform | None = None,
    *,
    path: str | Path | None = None,
    recording: Any = None,
    spawn: bool = False,
    every: int = 1,
    application_id: str = "stewart",
) -> Any:
    """Logs ``result`` to a rerun recording and returns the ``rerun.RecordingStream``.

    ``platform`` is the one that ran (default: the one in ``result.metadata``; a HIL
    session's result has none, so pass it). ``path`` writes an ``.rrd`` file (complete when
    this returns), ``spawn`` opens a viewer, ``recording`` logs into a stream of your own;
    ``every`` keeps every n-th tick (1: all). Raises ``InputError`` for a result recorded
    with ``record="summary"`` (it has no ticks) or without a platform.
    """
    rr = _rerun()
    if platform is None:
        d = result.metadata.get("platform")
        if not isinstance(d, dict):
            raise InputError(
                "invalid `platform`: the result's metadata holds no platform (a HIL session's "
                "does not): pass the platform that ran"
            )
        platform = _core.Platform.from_dict(d)
    if not isinstance(every, int) or every < 1:
        raise InputError(f"invalid `every`: {every!r} must be a whole number ≥ 1")
    a = result.arrays
    if "time" not in a or "pose" not in a or len(a["time"]) == 0:
        raise InputError(
            "invalid `result`: it holds no ticks (recorded with record='summary'?); "
            "record='full' keeps what the view needs"
        )
    rec = _recording(path, recording, spawn, application_id)
    _log_geometry(rr, rec, platform)
    sel = slice(None, None, every)
    t = np.asarray(a["time"][sel], dtype=float)
    pose = np.asarray(a["pose"][sel], dtype=float)
    rot = _rotations(pose[:, 3:])
    index = [rr.TimeColumn(TIMELINE, duration=t)]
    rec.send_columns(
        "world/platform",
        index,
        rr.Transform3D.columns(translation=pose[:, :3], mat3x3=rot.reshape(-1, 9)),
    )
    q = np.asarray(a["q"][sel], dtype=float)
    margin = leg_margin(platform, q)
    n = len(t)
    rec.send_columns(
        "world/legs",
        index,
        rr.LineStrips3D.columns(
            strips=list(_leg_strips(platform, pose, rot).reshape(n * 6, 2, 3)),
            colors=margin_colors(margin).reshape(n * 6, 4),
        ).partition([6] * n),
    )
    series: dict[str, np.ndarray] = {"leg_margin": margin}
    for name, (key, _) in SIGNALS.items():
        if key in a:
            series[name] = np.asarray(a[key][sel], dtype=float)
    if "current" in series and not np.any(series["current"]):
        del series["current"]  # ideal actuators: no currents
    if "q_desired" in a:
        series["error"] = q - np.asarray(a["q_desired"][sel], dtype=float)
    for name, values in series.items():
        values = values.reshape(n, -1)
        keep = np.isfinite(values).all(axis=1)
        if not keep.any():
            continue  # e.g. the errors of a HIL session without a trajectory
        rec.send_columns(
            f"signals/{name}",
            [rr.TimeColumn(TIMELINE, duration=t[keep])],
            rr.Scalars.columns(scalars=values[keep]).partition([values.shape[1]] * int(keep.sum())),
        )
    status = result.status + (f": {result.stop_reason}" if result.stop_reason else "")
    rec.log("run", rr.TextDocument(status), static=True)
    if path is not None:
        rec.flush()
    return rec


class LiveView:
    """Logs a HIL session as it runs, from the client's side: ``view.log(m, u)`` for each
    measurement ``m`` and the command ``u`` sent for it (``Client.run(on_tick=view.log)``).

    ``platform`` is the served one; ``trajectory`` adds the tracking errors. The recording
    goes to ``path`` (an ``.rrd``), a spawned viewer (``spawn``) or your ``recording``.
    ``every`` logs every n-th tick (default 10: a 100 Hz view of a 1 kHz session; each logged
    tick costs the client about 0.1 ms). Call :meth:`close` (or use it as a context manager)
    to finish the file.
    """

    def __init__(
        self,
        platform: _core.Platform,
        *,
        trajectory: _core.Trajectory | None = None,
        path: str | Path | None = None,
        recording: Any = None,
        spawn: bool = False,
        every: int = 10,
        application_id: str = "stewart-hil",
    ) -> None:
        if not isinstance(every, int) or every < 1:
            raise InputError(f"invalid `every`: {every!r} must be a whole number ≥ 1")
        self._rr = _rerun()
        self.platform = platform
        self.trajectory = trajectory
        self.every = every
        self.recording = _recording(path, recording, spawn, application_id)
        self._path = path
        _log_geometry(self._rr, self.recording, platform)

    def log(self, m: MeasurementPacket, u: Any) -> None:
        """Logs measurement ``m`` (and command ``u``) if its tick is one to keep."""
        if m.seq % self.every:
            return
        rr, rec = self._rr, self.recording
        rec.set_time(TIMELINE, duration=m.time)
        position = np.asarray(m.position, dtype=float)
        rot = np.asarray(m.rotation, dtype=float).reshape(3, 3)
        rec.log("world/platform", rr.Transform3D(translation=position, mat3x3=rot))
        pose = np.concatenate([position, np.zeros(3)])[None]
        strips = _leg_strips(self.platform, pose, rot[None])[0]
        margin = leg_margin(self.platform, m.q)
        rec.log("world/legs", rr.LineStrips3D(list(strips), colors=margin_colors(margin)))
        rec.log("signals/leg_length", rr.Scalars(np.asarray(m.q, dtype=float)))
        rec.log("signals/leg_rate", rr.Scalars(np.asarray(m.qd, dtype=float)))
        rec.log("signals/leg_margin", rr.Scalars(margin))
        rec.log("signals/force", rr.Scalars(np.asarray(u, dtype=float).reshape(6)))
        if np.any(m.current):
            rec.log("signals/current", rr.Scalars(np.asarray(m.current, dtype=float)))
        if self.trajectory is not None:
            ref = self.trajectory.joint_reference(self.platform, m.time)
            rec.log("signals/error", rr.Scalars(np.asarray(m.q) - np.asarray(ref.q)))

    def close(self) -> None:
        """Flushes the recording (the ``.rrd`` is complete after this)."""
        self.recording.flush()
        if self._path is not None:
            self.recording.disconnect()

    def __enter__(self) -> LiveView:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
