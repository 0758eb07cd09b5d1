"""A sweep's figures (``stewart sweep``; matplotlib, imported when drawn): histograms of the
metrics and their scatter against each varied key."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from stewart.results import SUMMARY
from stewart.sweep import key_label


def write_figures(table: Any, varied: Sequence[str], out: Path) -> list[Path]:
    """Histograms of the main metrics and their scatter against each varied column (not the
    per-run ``seed``, a 64-bit hash that orders nothing); each axis names its unit."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [
        m
        for m in (
            "max_joint_error",
            "rms_joint_error",
            "max_position_error",
            "max_orientation_error",
            "max_force",
            "max_voltage",
        )
        if m in table.columns and table[m].notna().any()
    ]
    written = []
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for ax, m in zip(axes.flat, shown, strict=False):
        x = table[m].dropna()
        ax.hist(x, bins=min(50, max(5, int(math.sqrt(len(x))))))
        ax.set_xlabel(f"{m} [{SUMMARY[m][0]}]")
        ax.set_ylabel("runs")
    for ax in list(axes.flat)[len(shown) :]:
        ax.set_visible(False)
    fig.suptitle(f"{len(table)} runs, {int((table['status'] == 'completed').sum())} completed")
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.09, top=0.92, wspace=0.3, hspace=0.35)
    path = out / "histograms.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    written.append(path)
    for var in varied:
        if var == "seed":
            continue
        if var not in table.columns or not np.issubdtype(table[var].dtype, np.number):
            continue
        fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
        ok = table["status"] == "completed"
        for ax, m in zip(axes.flat, shown, strict=False):
            ax.scatter(table.loc[ok, var], table.loc[ok, m], s=6, label="completed")
            if (~ok).any():
                ax.scatter(
                    table.loc[~ok, var],
                    table.loc[~ok, m],
                    s=10,
                    marker="x",
                    color="C3",
                    label="not completed",
                )
            ax.set_xlabel(key_label(var))
            ax.set_ylabel(f"{m} [{SUMMARY[m][0]}]")
        for ax in list(axes.flat)[len(shown) :]:
            ax.set_visible(False)
        fig.subplots_adjust(left=0.07, right=0.98, bottom=0.09, top=0.95, wspace=0.3, hspace=0.35)
        path = out / f"scatter_{var.replace('.', '_')}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written
