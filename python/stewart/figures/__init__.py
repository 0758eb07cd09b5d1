"""The figures: ``plotting.py`` (a run's figures, matplotlib), ``viewer.py`` (the 3-D view in
rerun), ``workspace.py``, ``identification.py``, ``robustness.py``, ``sweep.py`` and ``hil.py``
(those modules' figures). They use the API; the API imports none of them, so
``SimulationResult.plot``, ``SimulationResult.to_rerun`` and ``Session.plot_latency`` call the
drawing functions that this package registers in ``stewart.results.DRAWINGS`` when it is
imported (``import stewart`` imports it; each drawing imports its module, and matplotlib or
rerun, when it is called)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from stewart import results as _results


# Each drawing imports its module when called, so that `import stewart` imports none of them.
def _plot(result: Any, kind: str, **kwargs: Any) -> Any:
    from stewart.figures.plotting import plot_result

    return plot_result(result, kind, **kwargs)


def _rerun(result: Any, platform: Any, **kwargs: Any) -> Any:
    from stewart.figures.viewer import log_result

    return log_result(result, platform, **kwargs)


def _hil_latency(session: Any, path: str | Path) -> Path:
    from stewart.figures.hil import latency_figure

    return latency_figure(session, path)


_results.DRAWINGS["plot"] = _plot
_results.DRAWINGS["rerun"] = _rerun
_results.DRAWINGS["hil_latency"] = _hil_latency
