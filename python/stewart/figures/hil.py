"""The HIL session's figures (matplotlib, imported when drawn)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stewart.hil import Session


def latency_figure(session: Session, path: str | Path) -> Path:
    """:meth:`stewart.hil.Session.plot_latency`: a histogram of the command latency
    (measurement sent → command received), log scale, with its percentiles marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lat = session.result.arrays["latency"] * 1e6
    lat = lat[np.isfinite(lat)]
    fig, ax = plt.subplots(figsize=(7, 4))
    if lat.size:
        lo, hi = max(lat.min(), 0.1), max(lat.max(), 1.0)
        bins = np.geomspace(lo, hi * 1.0001, 60)
        ax.hist(lat, bins=list(bins), color="tab:blue")
        ax.set_xscale("log")
        p = session.stats["latency_us"]
        for name, style in (("p50", "-"), ("p99", "--"), ("p999", ":")):
            ax.axvline(p[name], color="k", linestyle=style, label=f"{name} {p[name]:.1f} µs")
        ax.legend()
    ax.set_xlabel("latency, measurement sent → command received (µs)")
    ax.set_ylabel("ticks")
    ax.set_title(
        f"{session.stats['mode']} session, {session.stats['ticks']} ticks at "
        f"{1 / session.stats['control_period']:.0f} Hz"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)
