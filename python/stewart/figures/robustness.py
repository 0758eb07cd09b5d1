"""The robustness study's figures (matplotlib, imported when drawn): each law's errors by case,
and an adaptive law's estimates over time, from :func:`stewart.robustness.study`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stewart.robustness import _NAMES, CASES, CASES_BY_NAME, LAWS, Row
from stewart.scenarios import load_scenario


def figure(rows: list[Row], path: str | Path) -> Path:
    """A grouped bar chart (log scale) of max joint and position error per case and law."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    laws = [law for law in LAWS if any(r.law == law for r in rows)]
    by = {(r.law, r.case): r for r in rows}
    x = np.arange(len(CASES))
    w = 0.8 / len(laws)
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for ax, attr, unit in (
        (axes[0], "joint_error", "max joint error (m)"),
        (axes[1], "position_error", "max position error (m)"),
    ):
        for i, law in enumerate(laws):
            vals = [getattr(by[(law, c.name)], attr) for c in CASES]
            ax.bar(x + (i - (len(laws) - 1) / 2) * w, vals, w, label=_NAMES[law])
        ax.set_yscale("log")
        ax.set_ylabel(unit)
        ax.grid(True, axis="y", which="both", alpha=0.3)
    lo, hi = axes[0].get_ylim()
    axes[0].set_ylim(lo, hi * 20)  # room for the legend above the bars
    axes[0].legend(ncol=len(laws), fontsize=8, loc="upper center")
    axes[1].set_xticks(x, [c.label for c in CASES], rotation=25, ha="right", fontsize=8)
    axes[0].set_title("Case 2: the laws against a plant that is not their model")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def estimate_figure(rows: list[Row], path: str | Path, case: str = "payload") -> Path | None:
    """The adaptive law's estimates over time in ``case`` (default the payload): the mass
    and the first moment, with the plant's values dashed. None if the rows hold no adaptive
    run of that case."""
    run = next((r for r in rows if r.law == "adaptive_slotine_li" and r.case == case), None)
    if run is None or "theta_hat" not in run.result.arrays:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nominal = load_scenario("case2").platform
    body = CASES_BY_NAME[case].plant(nominal).to_dict()["platform"]
    mass = float(body["mass"])
    truth = {0: mass, **{1 + k: mass * float(c) for k, c in enumerate(body["com"])}}
    theta = run.result.theta_hat
    t = run.result.time
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    panels = (
        (axes[0], [0], ["m"], "mass (kg)"),
        (axes[1], [1, 2, 3], ["m c_x", "m c_y", "m c_z"], "first moment (kg·m)"),
    )
    for ax, idx, labels, unit in panels:
        for i, lab in zip(idx, labels, strict=True):
            (line,) = ax.plot(t, theta[:, i], label=f"{lab} estimate")
            ax.axhline(truth[i], color=line.get_color(), ls="--", lw=0.8, label=f"{lab} plant")
        ax.set_xlabel("t (s)")
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"Adaptive Slotine–Li on Case 2, {CASES_BY_NAME[case].label}: θ̂ over time")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
