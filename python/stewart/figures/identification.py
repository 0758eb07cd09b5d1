"""The identification's figures: measured against predicted leg forces, and an adaptive law's
estimates over time (matplotlib, imported when drawn)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from stewart import _core
from stewart.identification import Record


def force_figure(record: Record, predicted: np.ndarray, path: str | Path, title: str) -> Path:
    """Measured and predicted leg forces, one panel per leg, with the residual."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 2, figsize=(10, 8), sharex=True)
    for i, ax in enumerate(axes.ravel()):
        ax.plot(record.time, record.force[:, i], lw=0.8, label="measured")
        ax.plot(record.time, predicted[:, i], lw=0.8, ls="--", label="predicted")
        ax.plot(record.time, record.force[:, i] - predicted[:, i], lw=0.6, label="residual")
        ax.set_title(f"leg {i + 1}")
        ax.set_ylabel("N")
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    p = Path(path)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def estimate_figure(
    result: Any,
    path: str | Path,
    *,
    identified: np.ndarray | None = None,
    truth: _core.Platform | None = None,
) -> Path | None:
    """An adaptive law's estimates θ̂ over time (``result.theta_hat``), one panel per
    parameter that moved, with the offline fit's value (``identified``, a full θ) dashed and
    the truth's dotted when given. None when the run has no estimates or none moved."""
    arrays = getattr(result, "arrays", {})
    if "theta_hat" not in arrays:
        return None
    theta = np.asarray(arrays["theta_hat"], dtype=float)
    moved = [j for j in range(theta.shape[1]) if np.ptp(theta[:, j]) > 0]
    if not moved:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    info = _core.Platform.parameter_names("shared")
    ref = None if truth is None else truth.parameters("shared")
    cols = min(3, len(moved))
    rows = -(-len(moved) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.8 * rows), squeeze=False)
    t = np.asarray(arrays["time"], dtype=float)
    for ax, j in zip(axes.ravel(), moved, strict=False):
        ax.plot(t, theta[:, j], lw=0.9, label="adaptive θ̂")
        if identified is not None:
            ax.axhline(identified[j], color="C1", ls="--", lw=0.9, label="offline fit")
        if ref is not None:
            ax.axhline(ref[j], color="k", ls=":", lw=0.9, label="true")
        ax.set_title(f"{info[j][0]} ({info[j][1]})", fontsize=9)
        ax.set_xlabel("t (s)")
        ax.grid(True, alpha=0.3)
    for ax in axes.ravel()[len(moved) :]:
        ax.set_visible(False)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("the adaptive law's estimates over time")
    fig.tight_layout()
    p = Path(path)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p
