"""Many runs at once: a run description (:class:`Case`) and :func:`simulate_batch`, which runs a
sequence of them on a thread pool in Rust with the GIL released (docs/batch.md)."""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from stewart import _core
from stewart.errors import InputError
from stewart.results import SimulationResult
from stewart.simulation import make_result

__all__ = ["Case", "simulate_batch"]


@dataclass
class Case:
    """One closed-loop run: the arguments of :func:`stewart.simulate`, as data.

    ``model`` is the platform the controller believes in; ``None`` (the default) is the
    plant's own platform. ``record`` defaults to
    ``"summary"``: a batch usually wants the metrics, not the rows. ``params`` carries
    whatever describes the case (a sweep puts its varied values there); it is copied into
    the result's ``metadata``. A case pickles when its parts do (every stewart object does).
    """

    platform: _core.Platform
    trajectory: _core.Trajectory
    controller: _core.Controller
    duration: float
    model: _core.Platform | None = None
    control_rate: float = 1000.0
    substeps: int | None = None
    disturbance: _core.Disturbance | None = None
    sensors: _core.Sensors | None = None
    initial_pose: Any = None
    initial_twist: Any = None
    kappa_max: float = 1e3
    kappa_check_every: int = 1
    current_bandwidth: float | None = None
    continuous_control: bool = False
    command_delay: int = 0
    motor_scheme: Literal["multirate", "reference"] = "multirate"
    mechanical_substeps: int | None = None
    integrator: Literal["rk4", "rk3"] = "rk4"
    record: Literal["full", "summary"] = "summary"
    record_every: int = 1
    summary_window: tuple[float, float] | None = None
    params: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_scenario(cls, scenario: Any, **changes: Any) -> Case:
        """The run of a :class:`~stewart.scenarios.Scenario` (a fresh controller from its
        ``[controller]`` table), with ``changes`` to any field. Every field the scenario has
        under the same name is taken from it."""
        shared = {f.name for f in dataclasses.fields(scenario)} & set(_run_fields())
        case = cls(
            controller=scenario.controller(),
            params={"scenario": scenario.name},
            **{name: getattr(scenario, name) for name in shared},
        )
        return case.replace(**changes) if changes else case

    def replace(self, **changes: Any) -> Case:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def arguments(self) -> dict[str, Any]:
        """The keyword arguments of :func:`stewart.simulate` this case stands for (every
        field but ``params``)."""
        return {name: getattr(self, name) for name in _run_fields()}

    def run(self) -> SimulationResult:
        """This case alone, through :func:`stewart.simulate` (events end the result)."""
        from stewart.simulation import simulate

        return _with_params(simulate(**self.arguments(), on_event="return"), self)

    def core_arguments(self, index: int = 0) -> dict[str, Any]:
        """The dict :func:`stewart._core.simulate_batch` takes for this case."""
        d = self.arguments()
        for name in ("initial_pose", "initial_twist"):
            if d[name] is not None:
                d[name] = np.asarray(d[name])
        window = d["summary_window"]
        if window is not None:
            d["summary_window"] = (float(window[0]), float(window[1]))
        return d


def _run_fields() -> tuple[str, ...]:
    """The names of :class:`Case`'s fields that are arguments of :func:`stewart.simulate`."""
    return tuple(f.name for f in dataclasses.fields(Case) if f.name != "params")


def simulate_batch(
    cases: Sequence[Case],
    *,
    threads: int | None = None,
    progress: bool | Callable[[int, int], object] | None = None,
) -> list[SimulationResult]:
    """Runs every case on ``threads`` threads (default: one per core) in Rust with the GIL
    released; returns one :class:`~stewart.SimulationResult` per case, in input order,
    identical to running each case alone whatever the thread count.

    Every case is checked before any runs: a bad part raises naming the case's index and the
    argument (``cases[3].duration``). A run that fails (an unreachable reference, say) or
    stops on an event does not stop the others: its ``status`` (``"failed"`` or
    ``"stopped"``) and ``stop_reason`` say why. ``progress`` draws the project's progress
    bar on a terminal (``True``: always; ``None``: when stderr is a terminal) or is called
    as ``progress(done, total)``. Ctrl-C cancels the batch within about 50 ms and raises
    ``KeyboardInterrupt`` whose ``results`` attribute holds every case's result so far
    (``"interrupted"`` or ``"not_run"`` for the unfinished ones).
    """
    if isinstance(cases, Case):
        raise InputError("invalid `cases`: expected a sequence of Case, got one Case")
    cases = list(cases)
    for i, c in enumerate(cases):
        if not isinstance(c, Case):
            raise InputError(
                f"invalid `cases[{i}]`: expected a stewart.Case, got {type(c).__name__}"
            )
    if threads is not None and (
        isinstance(threads, bool) or not isinstance(threads, int) or threads < 1
    ):
        raise InputError(f"invalid `threads`: {threads!r}; give a positive integer or None")
    args = [c.core_arguments(i) for i, c in enumerate(cases)]
    bar = None
    callback: Callable[[int, int], object] | None
    if callable(progress):
        callback = progress
    elif progress is False or not cases:
        callback = None
    else:
        from stewart._progress import Progress

        bar = Progress(len(cases), enabled=True if progress else None)
        bar.start("runs")

        def callback(done: int, total: int) -> None:
            assert bar is not None
            bar.advance(done - bar.done)

    main = threading.current_thread() is threading.main_thread()
    try:
        raw = _core.simulate_batch(args, threads=threads, progress=callback, check_signals=main)
    except KeyboardInterrupt as exc:
        partial = getattr(exc, "results", None)
        if partial is not None:
            exc.results = _results(cases, partial)  # type: ignore[attr-defined]
        raise
    finally:
        if bar is not None:
            bar.close()
    return _results(cases, raw)


def _results(cases: Sequence[Case], raw: Sequence[Any]) -> list[SimulationResult]:
    out = []
    for case, (arrays, status, summary) in zip(cases, raw, strict=True):
        out.append(_with_params(make_result(arrays, status, summary, case.record, {}), case))
    return out


def _with_params(result: SimulationResult, case: Case) -> SimulationResult:
    result.metadata.update(
        {
            "controller": case.controller.kind,
            "control_rate": float(case.control_rate),
            "duration": float(case.duration),
            "actuator": case.platform.actuator_kind,
            **case.params,
        }
    )
    return result
