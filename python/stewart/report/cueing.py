"""The figures and scores written by ``stewart cue`` (:mod:`stewart.cli.cue`) and the report's
cueing section (the test set's scores). docs/cueing.md."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from stewart import _core
from stewart.cueing import CHANNELS, CueingParams, CueingResult, _or_dash, run

__all__ = ["figures", "report_section", "test_set_scores"]

_LABELS = {
    "f_x": "f_x (m/s²)",
    "f_y": "f_y (m/s²)",
    "f_z": "f_z (m/s²)",
    "w_x": "ω_x (rad/s)",
    "w_y": "ω_y (rad/s)",
    "w_z": "ω_z (rad/s)",
}


def figures(result: CueingResult, out: Path) -> list[Path]:
    """The perceived specific force and angular velocity per channel (vehicle against
    simulator) and the workspace used; returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    t = result.time - result.time[0]
    p = result.perceived
    sim = "plant" if "plant" in p else "kinematic"
    files = []
    for group, idx, fname in (
        ("specific force", range(3), "perceived_specific_force.png"),
        ("angular velocity", range(3, 6), "perceived_angular_velocity.png"),
    ):
        fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
        for ax, i in zip(axes, idx, strict=True):
            ax.plot(t, p["vehicle"][:, i], label="vehicle")
            ax.plot(t, p[sim][:, i], label=f"simulator ({sim})")
            if sim == "plant":
                ax.plot(t, p["kinematic"][:, i], "--", lw=0.8, label="simulator (kinematic cue)")
            ax.set_ylabel(_LABELS[CHANNELS[i]])
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8)
        axes[0].set_title(f"{result.telemetry.name}: perceived {group}")
        axes[-1].set_xlabel("time (s)")
        fig.tight_layout()
        path = out / f"{result.telemetry.name}_{fname}"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    fig, ax = plt.subplots(figsize=(7, 3.2))
    names = ["x", "y", "z", "roll", "pitch", "yaw", "stroke"]
    vals = [*np.nan_to_num(result.scores.workspace_used).tolist(), result.scores.stroke_used]
    ax.bar(names, vals)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_ylabel("fraction used")
    ax.set_title(f"{result.telemetry.name}: workspace and stroke used")
    fig.tight_layout()
    path = out / f"{result.telemetry.name}_workspace_used.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    files.append(path)
    return files


def _per_channel(values: np.ndarray) -> dict[str, float | None]:
    """``values`` by channel name; an undefined score (NaN) is ``None``, JSON's null."""
    return {c: None if np.isnan(x) else float(x) for c, x in zip(CHANNELS, values, strict=True)}


def _summary(result: CueingResult) -> dict[str, Any]:
    s = result.scores
    d: dict[str, Any] = {
        "name": result.telemetry.name,
        "samples": len(result.time),
        "rms": _per_channel(s.rms),
        "correlation": _per_channel(s.correlation),
        "lag": _per_channel(s.lag),
        "false_cue": _per_channel(s.false_cue),
        "workspace_used": [None if np.isnan(x) else float(x) for x in s.workspace_used],
        "stroke_used": None if np.isnan(s.stroke_used) else s.stroke_used,
        "limiter": s.limiter,
    }
    if result.plant is not None:
        d["plant_vs_kinematic_rms"] = _per_channel(_plant_gap(result))
        d["max_position_error"] = float(result.plant.summary["max_position_error"])
    return d


def _plant_gap(result: CueingResult) -> np.ndarray:
    """RMS difference per channel of the perceived plant and kinematic cues."""
    p = result.perceived
    return np.asarray(np.sqrt(np.mean((p["plant"] - p["kinematic"]) ** 2, axis=0)))


def test_set_scores(rate: float = 100.0) -> list[CueingResult]:
    """The test set cued, run through the plant and scored on the default platform."""
    from stewart.manoeuvres import test_set

    platform = _core.Platform.default()
    return [run(t, platform, CueingParams(rate=rate)) for t in test_set(rate)]


def report_section(figdir: Path | None) -> tuple[list[str], list[Path]]:
    """The report's cueing section: the test set's scores and, with ``figdir``, the figures of
    the double lane change."""
    results = test_set_scores()
    lines = [
        "## Motion cueing",
        "",
        "The classical washout with tilt coordination and its limiter (docs/cueing.md) on the",
        "default platform, every manoeuvre of the test set run through the plant (PD+, DC",
        "motors); perceived specific force (otoliths) and angular velocity (canals) of the",
        "vehicle against those of the plant's motion. RMS errors in m/s² and rad/s; a",
        'correlation is "–" where the manoeuvre leaves that channel constant.',
        "",
        "| manoeuvre | RMS f_x | RMS f_y | RMS ω_z | corr f_x | corr f_y | corr ω_z "
        "| stroke used | limiter acts | plant vs kinematic f (RMS) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    files: list[Path] = []
    for r in results:
        s = r.scores
        gap = _plant_gap(r)
        acts = s.limiter.get("workspace", 0) + s.limiter.get("speed", 0)
        lines.append(
            f"| {r.telemetry.name} | {s.rms[0]:.3f} | {s.rms[1]:.3f} | {s.rms[5]:.4f} "
            f"| {_or_dash(s.correlation[0], '.2f')} | {_or_dash(s.correlation[1], '.2f')} "
            f"| {_or_dash(s.correlation[5], '.2f')} "
            f"| {s.stroke_used:.2f} | {acts} / {s.limiter.get('samples', 0)} "
            f"| {float(np.max(gap[:3])):.2e} |"
        )
    lines += ["", "Reproduce: `stewart cue double_lane_change` (and each name above).", ""]
    if figdir is not None:
        for path in figures(results[0], figdir):
            files.append(path)
            lines += [f"![{path.stem}](figures/{path.name})", ""]
    return lines, files
