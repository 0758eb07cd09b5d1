"""The figures: ``plotting.py`` (a run's figures, matplotlib), ``viewer.py`` (the 3-D view in
rerun), ``workspace.py``, ``identification.py``, ``robustness.py``, ``sweep.py`` and ``hil.py``
(those modules' figures). They use the API; the API imports none of them, so
``SimulationResult.plot``, ``SimulationResult.to_rerun`` and ``Session.plot_latency`` call the
drawing functions that this package registers in ``stewart.results.DRAWINGS`` when it is
imported (``import stewart`` imports it; matplotlib and rerun are imported only when
drawing)."""

from stewart import results as _results
from stewart.figures.hil import latency_figure as _latency_figure
from stewart.figures.plotting import plot_result as _plot_result
from stewart.figures.viewer import log_result as _log_result

_results.DRAWINGS["plot"] = _plot_result
_results.DRAWINGS["rerun"] = _log_result
_results.DRAWINGS["hil_latency"] = _latency_figure
