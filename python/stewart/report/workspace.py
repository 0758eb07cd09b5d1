"""The workspace's files (``stewart workspace``: the figures and ``travel.md``) and the report's
workspace section, on :mod:`stewart.workspace`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from stewart import _core
from stewart.errors import StewartError
from stewart.figures.workspace import (
    _legend,
    _slice,
    boundary_figure,
    orientation_figure,
    slice_figures,
)
from stewart.workspace import (
    LIMITS,
    _limit_label,
    boundary,
    constant_orientation,
    extent,
    inscribed_ball,
    legend_limits,
    march_step,
    position_reach,
    travel_ranges,
    volume,
)


def write_workspace(
    platform: _core.Platform,
    out: Path,
    *,
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
    resolution: int = 121,
    figures: bool = True,
) -> dict[str, Any]:
    """Writes the workspace figures and ``travel.md`` into ``out``; returns a summary (travel
    ranges, volumes, files)."""
    out.mkdir(parents=True, exist_ok=True)
    travel = travel_ranges(platform, kappa_max=kappa_max)
    home = platform.home_pose
    box = extent(platform, kappa_max=kappa_max)
    lo3, hi3 = box.lo, box.hi
    vol = volume(platform, "constant_orientation", lo3, hi3, samples=200_000, kappa_max=kappa_max)
    dex = volume(platform, "dexterous", lo3, hi3, samples=20_000, kappa_max=kappa_max)
    for v, what in ((vol, "constant-orientation"), (dex, "dexterous")):
        if v.saturated:
            raise StewartError(
                f"the {what} volume's sampling box {np.round(lo3, 4).tolist()} to "
                f"{np.round(hi3, 4).tolist()} m is entirely reachable ({v.hits} of {v.samples} "
                "samples): the box does not contain the workspace, so its volume is not measured"
            )
    r = position_reach(platform)
    ball = inscribed_ball(
        platform, rays=500, tol=1e-7 * max(1.0, r), t_max=r, step=march_step(r),
        kappa_max=kappa_max,
    )  # fmt: skip
    box_mm = f"in the box {np.round(lo3 * 1e3, 1).tolist()} to {np.round(hi3 * 1e3, 1).tolist()} mm"
    text = [
        "# Workspace",
        "",
        f"Travel about the home pose {np.round(home, 4).tolist()} (each axis alone, ray "
        f"bisection to {travel.tol:g}; combined: {travel.combined:.3f} of each range at once):",
        "",
        travel.to_markdown(),
        f"Constant-orientation volume (home orientation): {vol.volume * 1e6:.1f} ± "
        f"{vol.std_error * 1e6:.1f} cm³ ({vol.samples} samples {box_mm}, "
        f"{vol.hits / vol.samples:.1%} reachable).  ",
        f"Dexterous volume (every orientation within ±5°): {dex.volume * 1e6:.1f} ± "
        f"{dex.std_error * 1e6:.1f} cm³ ({dex.samples} samples, "
        f"{dex.hits / dex.samples:.1%} reachable).  ",
        f"Largest ball of positions about home: radius {ball.radius * 1e3:.2f} mm "
        f"(stopped by {ball.limit}, {ball.rays} rays).",
        "",
    ]
    files: list[Path] = []
    travel_path = out / "travel.md"
    travel_path.write_text("\n".join(text), encoding="utf-8")
    files.append(travel_path)
    if figures:
        files += slice_figures(platform, out, n=resolution, kappa_max=kappa_max, box=box)
        files.append(
            orientation_figure(platform, out, n=max(31, resolution * 3 // 4), kappa_max=kappa_max)
        )
        files.append(boundary_figure(platform, out, kappa_max=kappa_max))
    return {
        "travel": travel,
        "volume": vol,
        "dexterous_volume": dex,
        "ball": ball,
        "box": box,
        "files": files,
    }


def report_section(
    platform: _core.Platform,
    target: Any,
    name: str,
    figures_dir: Path | None = None,
    *,
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
) -> tuple[list[str], list[Path]]:
    """Markdown lines of the report's workspace section for ``platform`` with the scenario
    ``name``'s set point ``target`` placed in it, and the figure written (xy slice through the
    target, when ``figures_dir`` is given)."""
    target = np.asarray(target, dtype=float)
    home = platform.home_pose
    travel = travel_ranges(platform, kappa_max=kappa_max)
    lo3 = np.array([-0.2, -0.2, 0.0])
    hi3 = np.array([0.2, 0.2, 0.4])
    vol = volume(platform, "constant_orientation", lo3, hi3, samples=100_000, kappa_max=kappa_max)
    c = platform.check_poses(target, kappa_max=kappa_max)
    ray = boundary(platform, [target - home], tol=1e-9, t_max=20.0, step=1e-3, kappa_max=kappa_max)
    t_b = float(ray.t[0])
    offset = float(np.linalg.norm(target[:3] - home[:3]))
    limit = _limit_label(int(ray.binding[0]), int(ray.leg[0]), int(ray.leg2[0]))
    lim = platform.limits
    extra = [k for k, v in lim.items() if v is not None and not k.endswith("axes")]
    lines = [
        "## Workspace of the default platform",
        "",
        "Every limit of a pose is checked (`Platform.check_poses`): the stroke "
        f"[{platform.stroke[0]}, {platform.stroke[1]}] m and κ ≤ {kappa_max:g}"
        + (
            f", and {', '.join(extra)}"
            if extra
            else " (the default platform sets no joint-angle or leg-radius limits)"
        )
        + ". Travel about home, each axis alone (ray bisection to 1e-9; with no joint-angle or "
        "leg-radius limits these are the stroke's and κ's alone):",
        "",
        travel.to_markdown(),
        f"Constant-orientation workspace at the home orientation: {vol.volume * 1e6:.0f} ± "
        f"{vol.std_error * 1e6:.0f} cm³ (Monte Carlo, {vol.samples} samples, one standard error).",
        "",
    ]
    if bool(c.reachable):
        i = int(np.argmin(c.stroke_margin))
        lines.append(
            f"The paper's {name} set point {np.round(target, 4).tolist()} lies **inside** it: its "
            f"tightest leg is leg {i + 1} at {c.lengths[i]:.4f} m, "
            f"{c.stroke_margin[i] * 1e3:.1f} mm from the stroke end, κ = {float(c.kappa):.2f}; "
            "along the ray from home through the "
            f"set point the boundary is at {t_b:.3f} × the set point's offset "
            f"({(t_b - 1) * offset * 1e3:.1f} mm beyond it, where {limit} binds)."
        )
    else:
        lines.append(
            f"The paper's {name} set point {np.round(target, 4).tolist()} lies **outside** it: "
            f"{LIMITS[int(c.binding)]} (leg {int(c.binding_leg)}) is crossed; along the ray from "
            f"home the boundary is at {t_b:.3f} × its offset, "
            f"{(1 - t_b) * offset * 1e3:.1f} mm short."
        )
    lines.append("")
    written: list[Path] = []
    if figures_dir is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        figures_dir.mkdir(parents=True, exist_ok=True)
        span = (-0.15, 0.15, 121)
        m = constant_orientation(platform, span, span, float(target[2]), kappa_max=kappa_max)
        fig, ax = plt.subplots(figsize=(5.2, 4.6))
        _slice(ax, m, f"xy at z = {target[2] * 1e3:.0f} mm (the {name} set point's height)")
        ax.plot(target[0] * 1e3, target[1] * 1e3, "k*", ms=12, label=f"{name} set point")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        _legend(ax, legend_limits([m]))
        fig.tight_layout()
        path = figures_dir / "workspace_case1.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
        lines += [
            f"![Workspace slice through the {name} set point](figures/{path.name})",
            "",
            f"*The constant-orientation workspace at the {name} set point's height, coloured by "
            "the binding limit (paler: unreachable); the star is the set point.*",
            "",
        ]
    return lines, written
