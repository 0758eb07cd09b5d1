"""Run events as data: what stopped a run, with typed fields instead of a formatted string.

An :class:`Event` comes with every :class:`~stewart.SimulationError` (``err.event``) and every
stopped :class:`~stewart.SimulationResult` (``result.event``). Its ``kind`` says which fields
are set; the others are ``None``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

__all__ = ["EVENT_KINDS", "Event"]

#: The kinds of event and what each one sets.
EVENT_KINDS: dict[str, str] = {
    "stroke_exceeded": "a leg left its stroke: leg, length (m), limits (min, max) (m)",
    "singular": "the scaled condition number passed its limit: kappa, kappa_max",
    "non_finite": "the state became non-finite or an RK4 stage failed on it: cause (or None)",
    "estimate_failed": (
        "forward kinematics of the measured legs did not converge: failure, iterations, "
        "residual (m)"
    ),
    "end_stop_contact": "a leg pressed into an end stop: leg, depth (m)",
    "model_failed": "the controller's model could not be built at the measured pose: cause",
    "non_finite_signal": (
        "the controller's command or the trajectory's joint reference was not finite (inputs "
        "that overflow): cause, and the first non-finite leg for a command"
    ),
}


@dataclass(frozen=True)
class Event:
    """An event of a run at ``time`` (s).

    Attributes:
        kind: one of :data:`EVENT_KINDS`.
        time: when it happened (s): the first control tick whose state shows it.
        message: the human-readable reason, e.g. ``"leg 6 left its stroke [0.18, 0.32] m: ..."``.
        leg: the leg (1 to 6, in the parameter file's row order) it concerns, or ``None``.
        length: the leg's length (m), for ``stroke_exceeded``.
        limits: the stroke ``(min, max)`` (m), for ``stroke_exceeded``.
        kappa: the scaled condition number, for ``singular``.
        kappa_max: the limit it passed, for ``singular``.
        failure: why forward kinematics stopped, for ``estimate_failed``.
        iterations: forward-kinematics iterations, for ``estimate_failed``.
        residual: the last residual ``max |q − L(pose)|`` (m), for ``estimate_failed``.
        depth: how far the leg is into its end stop (m), for ``end_stop_contact``.
        cause: the underlying error's message, for ``non_finite``, ``model_failed`` and
            ``non_finite_signal``.
    """

    kind: str
    time: float
    message: str
    leg: int | None = None
    length: float | None = None
    limits: tuple[float, float] | None = None
    kappa: float | None = None
    kappa_max: float | None = None
    failure: str | None = None
    iterations: int | None = None
    residual: float | None = None
    depth: float | None = None
    cause: str | None = None

    def __str__(self) -> str:
        return self.message

    def to_dict(self) -> dict[str, Any]:
        """The set fields as a JSON-ready dict (``limits`` as a list)."""
        d = {k: v for k, v in asdict(self).items() if v is not None}
        if self.limits is not None:
            d["limits"] = list(self.limits)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Event:
        """The inverse of :meth:`to_dict`."""
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown event fields {sorted(unknown)}")
        args = dict(d)
        if args.get("limits") is not None:
            lo, hi = args["limits"]
            args["limits"] = (float(lo), float(hi))
        return cls(**args)
