"""The batch closed-loop run."""

from __future__ import annotations

import threading
from typing import Any, Literal

import numpy as np

from stewart import _core
from stewart._core import DEFAULT_CONTROL_RATE, DEFAULT_KAPPA_CHECK_EVERY, DEFAULT_KAPPA_MAX
from stewart.errors import SimulationError
from stewart.results import SimulationResult


def simulate(
    platform: _core.Platform,
    trajectory: _core.Trajectory,
    controller: _core.Controller,
    duration: float,
    *,
    control_rate: float = DEFAULT_CONTROL_RATE,
    substeps: int | None = None,
    disturbance: _core.Disturbance | None = None,
    sensors: _core.Sensors | None = None,
    initial_pose: Any = None,
    initial_twist: Any = None,
    kappa_max: float = DEFAULT_KAPPA_MAX,
    kappa_check_every: int = DEFAULT_KAPPA_CHECK_EVERY,
    current_bandwidth: float | None = None,
    continuous_control: bool = False,
    on_event: Literal["raise", "return"] = "raise",
    check_reference: bool = False,
    motor_scheme: Literal["multirate", "reference"] = "multirate",
    mechanical_substeps: int | None = None,
) -> SimulationResult:
    """Runs ``controller`` against the plant along ``trajectory`` for ``duration`` seconds.

    The loop runs wholly in Rust with the GIL released: the controller at ``control_rate``
    (Hz) with a zero-order hold, the plant integrated by RK4 in ``substeps`` per period
    (default: 10 with DC motors, 1 with ideal actuators). With DC motors the controller's
    force command goes through the drive's current loop (bandwidth ``current_bandwidth``
    rad/s, default 2π·300 Hz). ``motor_scheme="multirate"`` (default) runs that loop and the
    armature currents at the drive rate (``substeps`` per period, each solved exactly) and
    the mechanics by ``mechanical_substeps`` RK4 steps per period (default 1);
    ``"reference"`` integrates everything by RK4 at every substep (docs/performance.md).

    ``initial_pose``/``initial_twist`` default to the trajectory's start (at rest when only
    the pose is given). ``disturbance`` acts on the plant only; ``sensors`` adds
    quantization, noise or pose estimation by forward kinematics.

    An event (a leg leaving its stroke, κ above ``kappa_max``, a non-finite state, forward
    kinematics failing) stops the run: with ``on_event="raise"`` (default) a
    :class:`~stewart.SimulationError` carries ``time``, ``leg``, the typed ``event``
    (:class:`stewart.events.Event`) and the partial ``result``; with ``"return"`` the result
    says so in ``status`` and ``event``. Ctrl-C raises ``KeyboardInterrupt``.

    With ``check_reference`` the reference is first checked against every limit at each
    control tick (:meth:`~stewart.Platform.check_trajectory`) and, like ``initial_pose``,
    refused with :class:`~stewart.UnreachablePoseError` (κ: :class:`~stewart.SingularityError`)
    naming the first time and the leg.
    """
    if not isinstance(on_event, str) or on_event not in ("raise", "return"):
        raise _input_error("on_event", f"{on_event!r}; expected 'raise' or 'return'")
    rate = _real(control_rate, "control_rate")
    if not np.isfinite(rate) or rate <= 0:
        raise _input_error("control_rate", f"{control_rate} must be a positive rate in Hz")
    duration = _real(duration, "duration")
    if check_reference:
        from stewart.workspace import check_reference as _check_reference

        _check_reference(
            platform,
            trajectory,
            duration,
            control_rate=rate,
            kappa_max=kappa_max,
            initial_pose=initial_pose,
        )
    arrays, (status, time, event, message) = _core.simulate(
        platform,
        trajectory,
        controller,
        float(duration),
        control_rate=rate,
        substeps=substeps,
        disturbance=disturbance,
        sensors=sensors,
        initial_pose=initial_pose,
        initial_twist=initial_twist,
        kappa_max=kappa_max,
        kappa_check_every=kappa_check_every,
        current_bandwidth=current_bandwidth,
        continuous_control=continuous_control,
        check_signals=threading.current_thread() is threading.main_thread(),
        motor_scheme=motor_scheme,
        mechanical_substeps=mechanical_substeps,
    )
    result = SimulationResult(
        arrays=arrays,
        status=status,
        stop_time=None if status == "completed" else time,
        stop_leg=None if event is None else event.leg,
        stop_reason="interrupted" if status == "interrupted" else (event.message if event else ""),
        event=event,
        metadata={
            "controller": controller.kind,
            "control_rate": rate,
            "duration": float(duration),
            "actuator": platform.actuator_kind,
        },
    )
    if status == "stopped" and on_event == "raise":
        err = SimulationError(message, time=time, leg=event.leg, reason=event.message, event=event)
        err.result = result  # type: ignore[attr-defined]
        raise err
    return result


def _real(value: Any, name: str) -> float:
    """A real number (int or float, Python or NumPy): not a string, a bool or complex."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise _input_error(name, f"expected a real number, got {type(value).__name__} {value!r}")
    return float(value)


def _input_error(name: str, reason: str) -> Exception:
    from stewart.errors import InputError

    return InputError(f"invalid `{name}`: {reason}")
