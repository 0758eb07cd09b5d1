"""The linearization of a scenario's platform and controller: models, modes, stiffness,
Bode figures and the files of ``stewart linearize`` and of the report's section."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stewart import _core
from stewart.linearize import LinearModel, Mode, linearize

__all__ = ["Analysis", "analyse", "bode_figure", "for_scenario", "markdown", "write"]

AXES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass
class Analysis:
    """Open loop, closed loop (continuous and at the control rate), modes and stiffness of a
    platform and controller at one pose."""

    pose: np.ndarray
    open_loop: LinearModel
    closed_loop: LinearModel
    discrete: LinearModel
    modes: list[Mode]
    stiffness: np.ndarray
    control_rate: float
    command_delay: int


def analyse(
    platform: _core.Platform,
    pose: Any,
    controller: _core.Controller,
    *,
    control_rate: float = _core.DEFAULT_CONTROL_RATE,
    command_delay: int = 0,
    substeps: int | None = None,
    current_bandwidth: float | None = None,
    model: _core.Platform | None = None,
) -> Analysis:
    """Linearizes ``platform`` at rest at ``pose``, open loop (force command → pose) and on
    ``controller``'s legs (reference and wrench → legs and pose); the controller on its own
    ``model`` when one is given (as in ``simulate``)."""
    pose = np.asarray(pose, dtype=float)
    common: dict[str, Any] = {"current_bandwidth": current_bandwidth}
    open_loop = linearize(
        platform, pose, inputs=("force", "wrench"), outputs=("q", "position", "rotation"),
        **common,
    )  # fmt: skip
    signals: dict[str, Any] = {
        "inputs": ("reference", "wrench"),
        "outputs": ("q", "position", "rotation"),
    }
    closed = linearize(platform, pose, controller=controller, model=model, **signals, **common)
    discrete = linearize(
        platform, pose, controller=controller, model=model, control_rate=control_rate,
        command_delay=command_delay, substeps=substeps, **signals, **common,
    )  # fmt: skip
    gain = closed.select(inputs=closed.inputs[6:], outputs=closed.outputs[6:]).static_gain()
    return Analysis(
        pose=pose,
        open_loop=open_loop,
        closed_loop=closed,
        discrete=discrete,
        modes=closed.modes(),
        stiffness=np.linalg.inv(gain),
        control_rate=float(control_rate),
        command_delay=int(command_delay),
    )


def for_scenario(scenario: Any, pose: Any = None, *, command_delay: int = 0) -> Analysis:
    """:func:`analyse` with a scenario's platform, controller (on the scenario's ``[model]``
    when it has one), rate and drive; the pose defaults to the scenario's start."""
    if pose is None:
        if scenario.initial_pose is not None:
            pose = scenario.initial_pose
        else:
            pose = scenario.trajectory.sample(0.0)[0]
    return analyse(
        scenario.platform, pose, scenario.controller(), control_rate=scenario.control_rate,
        command_delay=command_delay, substeps=scenario.substeps,
        current_bandwidth=scenario.current_bandwidth, model=scenario.model,
    )  # fmt: skip


def _task_force(model: LinearModel, platform: _core.Platform, pose: np.ndarray) -> LinearModel:
    """Force → pose per axis: the leg forces ``J⁻ᵀ e_j`` that put a unit wrench on axis j."""
    sub = model.select(inputs=[f"F{i}" for i in range(1, 7)], outputs=list(AXES))
    j = platform.jacobian(pose)
    b = sub.B @ np.linalg.inv(j.T)
    return LinearModel(sub.A, b, sub.C, sub.D @ np.linalg.inv(j.T), sub.states,
                       AXES, sub.outputs, sub.operating_point, sub.dt)  # fmt: skip


def bode_figure(
    curves: list[tuple[str, LinearModel, list[tuple[int, int]], str]],
    path: str | Path,
    *,
    title: str,
    omega: np.ndarray | None = None,
) -> Path:
    """Bode magnitude and phase of the (output, input) pairs of each model: ``curves`` is a
    list of (label prefix, model, pairs, linestyle)."""
    from stewart.figures.plotting import _COLORS, _figure, _save

    w = 2 * np.pi * np.logspace(-1, 2.7, 400) if omega is None else omega
    fig = _figure(9, 6.5)
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    for prefix, model, pairs, style in curves:
        nyquist = np.pi / model.dt if model.dt else np.inf
        ww = w[w < nyquist]
        g = model.frequency_response(ww)
        for k, (o, i) in enumerate(pairs):
            h = g[o, i]
            label = f"{prefix}{model.inputs[i]} → {model.outputs[o]}"
            color = _COLORS[k % len(_COLORS)]
            ax_m.loglog(ww / (2 * np.pi), np.abs(h), style, color=color, label=label, lw=1.2)
            ax_p.semilogx(ww / (2 * np.pi), np.degrees(np.unwrap(np.angle(h))), style,
                          color=color, lw=1.2)  # fmt: skip
    ax_m.set_ylabel("magnitude (SI)")
    ax_p.set_ylabel("phase (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    ax_m.set_title(title)
    ax_m.grid(True, which="both", alpha=0.3)
    ax_p.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return _save(fig, path)


def figure_jobs(analysis: Analysis, platform: _core.Platform) -> list[tuple[str, str, Any]]:
    """(caption, file name, writer) of the linearization figures."""
    pose = analysis.pose
    tf = _task_force(analysis.open_loop, platform, pose)
    diag = [(k, k) for k in range(6)]
    cl = analysis.closed_loop
    dl = analysis.discrete
    legs = [(k, k) for k in range(6)]
    comp = [(6 + k, 6 + k) for k in range(6)]
    return [
        (
            "Open loop: leg forces J⁻ᵀe_j (a unit wrench on axis j) → pose axis j",
            "bode_open_loop.png",
            lambda p: bode_figure(
                [("", tf, diag, "-")], p, title="Open loop, force → pose per axis"
            ),  # fmt: skip
        ),
        (
            "Closed loop: leg set point → leg length, continuous (solid) and at "
            f"{analysis.control_rate:g} Hz with the zero-order hold (dashed)",
            "bode_closed_loop.png",
            lambda p: bode_figure(
                [("", cl, legs, "-"), ("ZOH ", dl, legs, "--")],
                p,
                title="Closed loop, reference → legs",
            ),  # fmt: skip
        ),
        (
            "Closed loop: wrench → pose per axis (dynamic compliance)",
            "bode_compliance.png",
            lambda p: bode_figure(
                [("", cl, comp, "-")], p, title="Closed loop, wrench → pose"
            ),  # fmt: skip
        ),
    ]


def write(
    analysis: Analysis,
    platform: _core.Platform,
    out: str | Path,
    *,
    figures: bool = True,
) -> list[Path]:
    """Writes the three models as ``.npz``, ``modes.csv``, ``stiffness.csv`` and (with
    ``figures``) the Bode plots into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, model in (
        ("open_loop", analysis.open_loop),
        ("closed_loop", analysis.closed_loop),
        ("closed_loop_discrete", analysis.discrete),
    ):
        path = out / f"{name}.npz"
        model.save(path)
        written.append(path)
    rows = ["frequency_hz,damping,eigenvalue_real,eigenvalue_imag," + ",".join(AXES)]
    for m in analysis.modes:
        shape = ",".join(f"{abs(s) * np.sign(s.real or 1):.6g}" for s in m.shape)
        ev = m.eigenvalue
        rows.append(f"{m.frequency:.6g},{m.damping:.6g},{ev.real:.6g},{ev.imag:.6g},{shape}")
    (out / "modes.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    written.append(out / "modes.csv")
    header = "static stiffness, wrench per [dP; dphi], rows and columns " + " ".join(AXES)
    np.savetxt(out / "stiffness.csv", analysis.stiffness, delimiter=",", fmt="%.9g", header=header)
    written.append(out / "stiffness.csv")
    if figures:
        for _, fname, job in figure_jobs(analysis, platform):
            written.append(job(out / fname))
    return written


def markdown(analysis: Analysis, figures: list[tuple[str, str]] | None = None) -> list[str]:
    """The report's linearization section as Markdown lines."""
    cl = analysis.closed_loop
    lines = [
        "## Linearization",
        "",
        f"Exact linearization (`stewart.linearize`) at rest at the pose "
        f"`{np.array2string(analysis.pose, precision=4)}`, with {len(cl.states)} states "
        f"({', '.join(cl.states[:3])}, …). Open loop: the force command through the actuators; "
        f"closed loop: the scenario's controller, its reference held at the pose; discrete: at "
        f"{analysis.control_rate:g} Hz with the zero-order hold"
        + (
            f" and {analysis.command_delay} ticks of command delay"
            if analysis.command_delay
            else ""
        )  # fmt: skip
        + ".",
        "",
        "The lowest modes (one per conjugate pair). *Mechanical share* is the part of the unit "
        "eigenvector in the 12 mechanical states (SI units); the modes near the current "
        "loop's corner frequencies are mostly electrical.",
        "",
        "| Mode | Frequency (Hz) | Damping | Largest motion | Mechanical share |",
        "|---|---|---|---|---|",
    ]
    for k, m in enumerate(analysis.modes[:12]):
        big = int(np.argmax(np.abs(m.shape)))
        lines.append(
            f"| {k + 1} | {m.frequency:.3g} | {m.damping:.3f} | {AXES[big]} | "
            f"{m.participation:.3f} |"
        )
    lam = cl.poles()
    disc = np.abs(analysis.discrete.poles()).max()
    lines += [
        "",
        f"Slowest closed-loop pole {np.min(np.abs(lam.real)):.3g} s⁻¹, fastest "
        f"{np.max(np.abs(lam)):.3g} rad/s; largest discrete-time pole magnitude {disc:.6f}.",
        "",
        "Static stiffness diagonal (N/m for x, y, z; N·m/rad for rx, ry, rz): "
        + ", ".join(
            f"{a} {v:.4g}" for a, v in zip(AXES, np.diag(analysis.stiffness), strict=True)
        )  # fmt: skip
        + ".",
        "",
    ]
    for caption, rel in figures or []:
        lines += [f"![{caption}]({rel})", "", f"*{caption}*", ""]
    return lines
