"""The figures: ``plotting.py`` (a run's figures, matplotlib), ``viewer.py`` (the 3-D view in
rerun), ``workspace.py``, ``identification.py``, ``robustness.py`` and ``sweep.py`` (those
modules' figures). They use the API; the API imports none of them, so
``SimulationResult.plot`` and ``SimulationResult.to_rerun`` call the drawing functions that
this package registers in :mod:`stewart.results` when it is imported (``import stewart``
imports it; matplotlib and rerun are imported only when drawing)."""

from stewart import results as _results
from stewart.figures.plotting import plot_result as _plot_result
from stewart.figures.viewer import log_result as _log_result

_results.DRAWINGS["plot"] = _plot_result
_results.DRAWINGS["rerun"] = _log_result
