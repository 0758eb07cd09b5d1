"""The workspace's figures: slices coloured by the binding limit, the orientation workspace and
the boundary in 3-D (matplotlib, imported when drawn), on :mod:`stewart.workspace`'s maps."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from stewart import _core
from stewart.workspace import (
    LIMITS,
    Extent,
    WorkspaceMap,
    home_boundary,
    legend_limits,
    orientation_workspace,
    slice_maps,
)

#: One colour per limit (figures), unreachable points drawn paler.
COLOURS = ("#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3")


def _rgb(m: WorkspaceMap) -> np.ndarray:
    from matplotlib.colors import to_rgb

    pal = np.array([to_rgb(c) for c in COLOURS])
    rgb = pal[m.binding]
    # Unreachable points: the violated limit's colour, washed out towards grey.
    shade = np.where(m.reachable, 1.0, 0.35)[..., None]
    out: np.ndarray = rgb * shade + (1 - shade) * 0.82
    return out


def _legend(ax: Any, codes: Sequence[int]) -> None:
    from matplotlib.patches import Patch

    ax.legend(
        handles=[Patch(color=COLOURS[c], label=LIMITS[c]) for c in codes],
        loc="upper right",
        fontsize=6,
        framealpha=0.8,
    )


def _slice(ax: Any, m: WorkspaceMap, title: str, scale: tuple[float, float] = (1e3, 1e3)) -> None:
    a, b = m.values
    img = _rgb(m).transpose(1, 0, 2)
    ax.imshow(
        img,
        origin="lower",
        extent=(a[0] * scale[0], a[-1] * scale[0], b[0] * scale[1], b[-1] * scale[1]),
        aspect="equal" if scale[0] == scale[1] else "auto",
        interpolation="nearest",
    )
    ax.set_title(title, fontsize=8)


def slice_figures(
    platform: _core.Platform,
    out: Path,
    *,
    n: int = 121,
    half_width: float | None = None,
    z_levels: Sequence[float] | None = None,
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
    box: Extent | None = None,
) -> list[Path]:
    """``slices.png``: the :func:`slice_maps`, each point coloured by its binding limit
    (paler: unreachable); the legend lists the limits that bind in the figure. Returns the
    files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    maps = slice_maps(
        platform, n=n, half_width=half_width, z_levels=z_levels, kappa_max=kappa_max, box=box
    )
    fig, axs = plt.subplots(2, 3, figsize=(11, 7.2))
    labels = [("x", "y")] * 4 + [("x", "z"), ("y", "z")]
    for ax, (title, m), (a, b) in zip(axs.flat, maps, labels, strict=True):
        _slice(ax, m, title)
        ax.set_xlabel(f"{a} (mm)")
        ax.set_ylabel(f"{b} (mm)")
    _legend(axs.flat[0], legend_limits([m for _, m in maps]))
    fig.suptitle("Constant-orientation workspace (home orientation), coloured by the binding limit")
    fig.tight_layout()
    path = out / "slices.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def orientation_figure(
    platform: _core.Platform, out: Path, *, n: int = 91, kappa_max: float = _core.DEFAULT_KAPPA_MAX
) -> Path:
    """``orientation.png``: roll–pitch slices of the orientation workspace at home, at three
    yaw angles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a = np.radians(40.0)
    fig, axs = plt.subplots(1, 3, figsize=(11, 3.9))
    deg = float(np.degrees(1.0))
    maps = []
    for ax, yaw in zip(axs, np.radians([0.0, 20.0, 40.0]), strict=True):
        m = orientation_workspace(
            platform,
            platform.home_pose[:3],
            (-a, a, n),
            (-a, a, n),
            float(yaw),
            kappa_max=kappa_max,
        )
        maps.append(m)
        _slice(ax, m, f"yaw = {np.degrees(yaw):.0f}°", scale=(deg, deg))
        ax.set_xlabel("roll (°)")
        ax.set_ylabel("pitch (°)")
    _legend(axs[0], legend_limits(maps))
    fig.suptitle("Orientation workspace at the home position")
    fig.tight_layout()
    path = out / "orientation.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def boundary_figure(
    platform: _core.Platform,
    out: Path,
    *,
    rays: int = 1500,
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
) -> Path:
    """``boundary_3d.png``: the constant-orientation workspace's boundary about home by ray
    bisection, each point coloured by the limit crossed there."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    b = home_boundary(platform, rays, kappa_max)
    p = b.poses[:, :3] * 1e3
    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    colours = np.asarray(COLOURS, dtype=object)[b.binding]
    ax.scatter(p[:, 0], p[:, 1], p[:, 2], c=list(colours), s=4, depthshade=True)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    _legend(ax, sorted({int(c) for c in b.binding}))
    ax.set_title("Workspace boundary at the home orientation (ray bisection)", fontsize=9)
    path = out / "boundary_3d.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
