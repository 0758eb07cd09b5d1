"""Figures of a run, in the layout of the paper's figures (needs matplotlib: ``pip install
'stewart[plot]'``).

Every figure function takes a :class:`~stewart.SimulationResult` (and, for drawings of the
mechanism, the :class:`~stewart.Platform`) and returns the matplotlib ``Figure``, which a
notebook displays. With ``path`` it also writes the figure to that file (PNG, SVG, PDF, ... by
the suffix). With ``ax`` it draws into axes you made, e.g. ``fig, ax = plt.subplots()``, and
returns their figure: one ``Axes`` for a one-panel figure, a sequence of them for the
multi-panel ones (the number is given in each function). Without ``ax`` the figure is a bare
``Figure`` on the non-interactive Agg canvas: importing this module never imports matplotlib,
and no function opens a window.
:func:`animation` is the exception: it writes a file and returns its path.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from stewart.results import SimulationResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "actuator_forces",
    "animation",
    "animation_writer",
    "error_comparison",
    "leg_lengths",
    "leg_speeds",
    "lyapunov_energy",
    "platform_drawing",
    "tracking_errors",
]

#: Legs drawn together, as in the paper's Figs. 7–9 (a) legs 1–2, (b) 3–4, (c) 5–6.
LEG_PAIRS = ((0, 1), (2, 3), (4, 5))
_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
_DPI = 110


def _figure(width: float, height: float, **kwargs: Any) -> Any:
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install 'stewart[plot]'") from exc
    fig = Figure(figsize=(width, height), **kwargs)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Any, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=_DPI)
    return path


def _panels(
    ax: Any, n: int, width: float, height: float, *, sharex: bool = True
) -> tuple[Any, list[Any], bool]:
    """``(figure, n axes, made)``: new axes on a new figure, or the ``n`` axes given as ``ax``."""
    if ax is None:
        fig = _figure(width, height, layout="constrained")
        axes = list(np.atleast_1d(fig.subplots(n, 1, sharex=sharex)))
        return fig, axes, True
    if isinstance(ax, np.ndarray):
        axes = list(ax.ravel())
    elif isinstance(ax, (list, tuple)):
        axes = list(ax)
    else:
        axes = [ax]
    if len(axes) != n:
        raise ValueError(f"ax: this figure draws {n} panel(s); got {len(axes)} axes")
    return axes[0].figure, axes, False


def _done(fig: Figure, path: str | Path | None) -> Figure:
    if path is not None:
        _save(fig, path)
    return fig


def _title(result: SimulationResult, what: str, title: str | None) -> str:
    if title is not None:
        return title
    name = result.metadata.get("scenario")
    return f"{what} — {name}" if name else what


def _by_pairs(
    result: SimulationResult,
    path: str | Path | None,
    ax: Any,
    desired: str,
    actual: str,
    ylabel: str,
    title: str,
    scale: float = 1.0,
    marks: Sequence[tuple[float, float]] | None = None,
    marks_label: str = "",
) -> Figure:
    t = result.arrays["time"]
    fig, axes, made = _panels(ax, 3, 7.0, 7.5)
    for ax, (i, j), letter in zip(axes, LEG_PAIRS, "abc", strict=True):
        for leg in (i, j):
            c = _COLORS[leg]
            ax.plot(
                t,
                result.arrays[desired][:, leg] * scale,
                "--",
                color=c,
                lw=1.2,
                label=f"leg {leg + 1} desired",
            )
            ax.plot(
                t,
                result.arrays[actual][:, leg] * scale,
                "-",
                color=c,
                lw=1.0,
                alpha=0.8,
                label=f"leg {leg + 1} actual",
            )
            if marks is not None:
                ax.plot(
                    *marks[leg],
                    "x",
                    color=c,
                    ms=8,
                    mew=2,
                    label=f"{marks_label}, leg {leg + 1}" if marks_label else None,
                )
        ax.set_ylabel(ylabel)
        ax.set_title(f"({letter}) legs {i + 1} and {j + 1}", fontsize=10, loc="left")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2 if marks is None else 3, loc="best")
    axes[-1].set_xlabel("time t (s)")
    if made:
        fig.suptitle(title)
    return _done(fig, path)


def leg_lengths(
    result: SimulationResult,
    path: str | Path | None = None,
    *,
    ax: Any = None,
    title: str | None = None,
) -> Figure:
    """Desired (dashed) and actual (solid) leg lengths in three panels, legs 1–2, 3–4 and 5–6
    (the paper's Figs. 7 and 8); ``ax``: three axes."""
    return _by_pairs(
        result,
        path,
        ax,
        "q_desired",
        "q",
        "leg length L (m)",
        _title(result, "Desired and actual leg lengths", title),
    )


def leg_speeds(
    result: SimulationResult,
    path: str | Path | None = None,
    *,
    ax: Any = None,
    title: str | None = None,
    claimed: Sequence[float] | None = None,
    claimed_time: float | None = None,
    claimed_label: str = "paper's claim",
) -> Figure:
    """Desired and actual leg speeds dL/dt by pairs of legs (the paper's Figs. 9 and 13);
    ``ax``: three axes.

    ``claimed`` (six speeds, m/s) at ``claimed_time`` (s) are marked with crosses, to set
    published values beside the computed curves.
    """
    marks = None
    if claimed is not None:
        if claimed_time is None or len(claimed) != 6:
            raise ValueError("claimed needs six speeds and a claimed_time")
        marks = [(claimed_time, v) for v in claimed]
    return _by_pairs(
        result,
        path,
        ax,
        "qd_desired",
        "qd",
        "leg speed dL/dt (m/s)",
        _title(result, "Desired and actual leg speeds", title),
        marks=marks,
        marks_label=claimed_label,
    )


def tracking_errors(
    result: SimulationResult,
    path: str | Path | None = None,
    *,
    ax: Any = None,
    title: str | None = None,
) -> Figure:
    """The tracking error e = L − L_desired of the six legs (mm; the paper's Fig. 12);
    ``ax``: one axes."""
    t = result.arrays["time"]
    e = result.error * 1e3
    fig, (ax,), _ = _panels(ax, 1, 7.0, 4.0)
    for leg in range(6):
        ax.plot(t, e[:, leg], color=_COLORS[leg], lw=1.0, label=f"leg {leg + 1}")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("tracking error e = L − L_d (mm)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    ax.set_title(_title(result, "Tracking errors", title))
    return _done(fig, path)


def error_comparison(
    results: Mapping[str, SimulationResult],
    path: str | Path | None = None,
    *,
    ax: Any = None,
    title: str = "Largest tracking error over the six legs",
    reference_lines: Mapping[str, float] | None = None,
) -> Figure:
    """``max_i |e_i(t)|`` (m, log scale) of several runs, labelled by the mapping's keys, with
    optional horizontal lines (label → value in m), e.g. a published error; ``ax``: one axes."""
    fig, (ax,), _ = _panels(ax, 1, 7.0, 4.0)
    for k, (label, result) in enumerate(results.items()):
        err = np.abs(result.error).max(axis=1)
        ax.semilogy(
            result.arrays["time"],
            np.maximum(err, 1e-12),
            lw=1.1,
            label=label,
            color=_COLORS[k % len(_COLORS)],
        )
    for k, (label, value) in enumerate((reference_lines or {}).items()):
        ax.axhline(value, ls=("--", ":", "-.")[k % 3], color="k", lw=1.0, label=label)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("max over legs |e| (m)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return _done(fig, path)


def actuator_forces(
    result: SimulationResult,
    path: str | Path | None = None,
    *,
    ax: Any = None,
    title: str | None = None,
) -> Figure:
    """The commanded leg forces (N; the paper's Fig. 14) and, with DC motors, the armature
    voltages (V) and currents (A); ``ax``: three axes with DC motors, else one."""
    t = result.arrays["time"]
    # Ideal actuators record zero currents: panels for the motors only where they ran.
    motors = bool(np.any(result.arrays["current"]))
    fig, axes, _ = _panels(ax, 3 if motors else 1, 7.0, 7.5 if motors else 4.0)
    for leg in range(6):
        axes[0].plot(
            t, result.arrays["force"][:, leg], color=_COLORS[leg], lw=1.0, label=f"leg {leg + 1}"
        )
    axes[0].set_ylabel("leg force F (N)")
    axes[0].legend(fontsize=8, ncol=3)
    if motors:
        for leg in range(6):
            axes[1].plot(t, result.arrays["voltage"][:, leg], color=_COLORS[leg], lw=1.0)
            axes[2].plot(t, result.arrays["current"][:, leg], color=_COLORS[leg], lw=1.0)
        axes[1].set_ylabel("armature voltage V (V)")
        axes[2].set_ylabel("armature current i (A)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time t (s)")
    axes[0].set_title(_title(result, "Actuator forces", title))
    return _done(fig, path)


def lyapunov_energy(
    result: SimulationResult,
    path: str | Path | None = None,
    *,
    ax: Any = None,
    title: str | None = None,
) -> Figure:
    """The controller's Lyapunov function V (J, log scale) and the stored energies (J);
    ``ax``: two axes."""
    t = result.arrays["time"]
    v = result.arrays["lyapunov"]
    fig, (top, bottom), _ = _panels(ax, 2, 7.0, 6.0)
    positive = v[v > 0]
    floor = positive.min() if positive.size else 1e-30
    top.semilogy(t, np.maximum(v, floor), color="tab:blue", lw=1.1)
    top.set_ylabel("Lyapunov function V (J)")
    top.grid(True, which="both", alpha=0.3)
    top.set_title(_title(result, "Lyapunov function and energy", title))
    mech = result.arrays["energy"]
    act = result.arrays["actuator_energy"]
    bottom.plot(t, mech - mech[0], color="tab:green", lw=1.1, label="platform and legs, E − E(0)")
    bottom.plot(t, act, color="tab:red", lw=1.1, label="rotors and inductors")
    bottom.set_ylabel("energy (J)")
    bottom.set_xlabel("time t (s)")
    bottom.grid(True, alpha=0.3)
    bottom.legend(fontsize=8)
    return _done(fig, path)


# ---------------------------------------------------------------------------------------------
# The mechanism


def _rotation(pose: np.ndarray) -> np.ndarray:
    from stewart._core import rotation_matrix

    return np.asarray(rotation_matrix(np.asarray(pose[3:6], dtype=float)))


def _joints(platform: Any, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    base = np.asarray(platform.base_joints)
    top = np.asarray(platform.platform_joints) @ _rotation(pose).T + np.asarray(pose[:3])
    return base, top


def _segments(platform: Any, pose: np.ndarray) -> list[np.ndarray]:
    """Polylines (n × 3) of the drawing: base ring, platform ring, six legs, base joints,
    platform joints, in the order of :data:`_STYLES`."""
    base, top = _joints(platform, pose)
    lines = [np.vstack([base, base[:1]]), np.vstack([top, top[:1]])]
    lines += [np.vstack([base[leg], top[leg]]) for leg in range(6)]
    return [*lines, base, top]


_STYLES: list[dict[str, Any]] = [
    {"color": "0.35", "lw": 1.5},
    {"color": "black", "lw": 2.0},
    *({"color": c, "lw": 2.2} for c in _COLORS),
    {"color": "0.2", "ls": "none", "marker": "o", "ms": 4},
    {"color": "navy", "ls": "none", "marker": "o", "ms": 4},
]


def _draw(ax: Any, platform: Any, pose: np.ndarray) -> list[Any]:
    artists = []
    for seg, style in zip(_segments(platform, pose), _STYLES, strict=True):
        artists += ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], **style)
    return artists


def _frame_axes(ax: Any, platform: Any, poses: np.ndarray) -> None:
    pts = [np.asarray(platform.base_joints)]
    for pose in poses:
        pts.append(_joints(platform, pose)[1])
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    centre = (lo + hi) / 2
    half = max((hi - lo).max() / 2, 0.05) * 1.1
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(min(0.0, lo[2]), min(0.0, lo[2]) + 2 * half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)", fontsize=8)
    ax.set_ylabel("y (m)", fontsize=8)
    ax.set_zlabel("z (m)", fontsize=8)
    ax.tick_params(labelsize=6)


def _pose_at(result: SimulationResult, t: float) -> tuple[float, np.ndarray]:
    times = result.arrays["time"]
    k = int(np.argmin(np.abs(times - t)))
    return float(times[k]), result.arrays["pose"][k]


def platform_drawing(
    result: SimulationResult,
    platform: Any,
    path: str | Path | None = None,
    *,
    ax: Any = None,
    times: Sequence[float] | None = None,
    title: str | None = None,
) -> Figure:
    """3D drawings of the platform (base joints, platform joints, legs) at chosen instants
    (s; default start, middle and end of the run), one panel each, from the result's poses;
    ``ax``: one 3D axes (``projection="3d"``) per instant."""
    t = result.arrays["time"]
    if times is None:
        times = (float(t[0]), float(t[len(t) // 2]), float(t[-1]))
    samples = [_pose_at(result, s) for s in times]
    poses = np.array([p for _, p in samples])
    if ax is None:
        fig = _figure(3.6 * len(samples), 4.4)
        fig.subplots_adjust(left=0.02, right=0.96, bottom=0.04, top=0.80, wspace=0.15)
        axes = [
            fig.add_subplot(1, len(samples), k + 1, projection="3d") for k in range(len(samples))
        ]
        fig.suptitle(_title(result, "Platform", title), y=0.97)
    else:
        fig, axes, _ = _panels(ax, len(samples), 0.0, 0.0)
    for ax, (tk, pose) in zip(axes, samples, strict=True):
        _draw(ax, platform, pose)
        _frame_axes(ax, platform, poses)
        ax.view_init(elev=22, azim=-60)
        ax.set_title(
            f"t = {tk:.2f} s\nP = ({pose[0]:.3f}, {pose[1]:.3f}, {pose[2]:.3f}) m", fontsize=9
        )
    return _done(fig, path)


def animation_writer() -> tuple[str, str] | None:
    """The animation writer available: ``("pillow", ".gif")``, ``("ffmpeg", ".mp4")`` or None."""
    try:
        from matplotlib import animation as anim
    except ImportError:  # pragma: no cover - depends on the environment
        return None
    if anim.writers.is_available("pillow"):
        return ("pillow", ".gif")
    if anim.writers.is_available("ffmpeg"):
        return ("ffmpeg", ".mp4")
    return None


def animation(
    result: SimulationResult,
    platform: Any,
    path: str | Path,
    *,
    frames: int = 40,
    fps: int = 20,
    title: str | None = None,
) -> Path:
    """An animation of the platform over the run: a GIF with pillow, else an MP4 with ffmpeg
    (the suffix of ``path`` is replaced to match), of ``frames`` instants evenly spaced in
    time. Raises RuntimeError when neither writer is available (see
    :func:`animation_writer`)."""
    writer = animation_writer()
    if writer is None:
        raise RuntimeError("no animation writer: install pillow (GIF) or ffmpeg (MP4)")
    from matplotlib import animation as anim

    name, suffix = writer
    path = Path(path).with_suffix(suffix)
    path.parent.mkdir(parents=True, exist_ok=True)
    t = result.arrays["time"]
    idx = np.unique(np.linspace(0, len(t) - 1, max(2, frames)).round().astype(int))
    poses = result.arrays["pose"][idx]
    fig = _figure(5.0, 5.0)
    fig.subplots_adjust(left=0.0, right=0.95, bottom=0.03, top=0.9)
    ax = fig.add_subplot(projection="3d")
    lines = _draw(ax, platform, poses[0])
    _frame_axes(ax, platform, poses)
    ax.view_init(elev=22, azim=-60)
    heading = _title(result, "Platform", title)
    label = ax.set_title("", fontsize=9)

    if name == "pillow":
        writer_obj: Any = anim.PillowWriter(fps=fps)
    else:
        writer_obj = anim.FFMpegWriter(fps=fps)
    # Frames are grabbed by hand: FuncAnimation would render each frame twice on Agg.
    with writer_obj.saving(fig, str(path), dpi=80):
        for k in range(len(idx)):
            for line, seg in zip(lines, _segments(platform, poses[k]), strict=True):
                line.set_data_3d(seg[:, 0], seg[:, 1], seg[:, 2])
            label.set_text(f"{heading}\nt = {t[idx[k]]:.2f} s")
            writer_obj.grab_frame()
    return path


def plot_result(result: SimulationResult, kind: str, *, ax: Any = None, **kwargs: Any) -> Figure:
    """:meth:`SimulationResult.plot`: the figure function named ``kind`` drawn for ``result``
    (``"platform_drawing"`` on the platform saved in its metadata)."""
    kinds = {
        "leg_lengths": leg_lengths,
        "leg_speeds": leg_speeds,
        "tracking_errors": tracking_errors,
        "actuator_forces": actuator_forces,
        "lyapunov_energy": lyapunov_energy,
    }
    if kind == "platform_drawing":
        from stewart._core import Platform

        if "platform" not in result.metadata:
            raise ValueError("this result's metadata has no platform to draw")
        platform = Platform.from_dict(result.metadata["platform"])
        return platform_drawing(result, platform, ax=ax, **kwargs)
    if kind not in kinds:
        names = ", ".join(repr(k) for k in [*kinds, "platform_drawing"])
        raise ValueError(f"unknown plot kind {kind!r}; expected one of {names}")
    return kinds[kind](result, ax=ax, **kwargs)
