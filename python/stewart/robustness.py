"""A robustness study: the laws with a PD tuning on Case 2 against a plant that is not their model.

Each case changes one thing the controller does not know (the plant's parameters, or what its
sensors tell it), then all of them at once; the controller keeps the nominal platform as its
model. :func:`study` runs them; :mod:`stewart.report.robustness` (``table``, ``summary``) and
:mod:`stewart.figures.robustness` (``figure``) present them, and ``stewart report`` includes
both (docs/realism.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from stewart import _core
from stewart.results import SimulationResult
from stewart.scenarios import load_scenario
from stewart.simulation import simulate

__all__ = [
    "ADAPTIVE_GAMMA",
    "CASES",
    "CASES_BY_NAME",
    "LAWS",
    "Row",
    "controller",
    "study",
    "task_errors",
]

#: The laws of the core's registry that have a PD tuning, and their gains on Case 2 from the
#: scenario's K_p and K_d (``stewart.Controller.tuned``: PD+ and PD + gravity take them as
#: they are; Slotine–Li Λ = K_p/K_d and the same K_D; computed torque the same error dynamics
#: per unit of the model's effective leg mass; adaptive Slotine–Li Slotine–Li's gains and the
#: adaptation gain :data:`ADAPTIVE_GAMMA`).
LAWS = tuple(law["name"] for law in _core.Controller.laws() if law["tuning"])


def _tuned_gamma() -> np.ndarray:
    law = _core.Controller.tuned("adaptive_slotine_li", 1.0, 1.0, 1.0)
    if law is None:  # pragma: no cover - the core's adaptive law has a tuning
        raise RuntimeError("the adaptive Slotine–Li law has no tuning")
    gamma: np.ndarray = np.diag(law.params["gamma"]).copy()
    return gamma


#: The adaptive law's Γ in its tuning (the diagonal, in θ's order: platform m, m c, Ī; legs
#: m2, m2e2, m1e1, K0; J_r, viscous, Coulomb; SI units): it adapts the platform's (the
#: payload's) ten parameters; the legs, the drives and the friction keep the model's values
#: (docs/adaptive.md). The core's tuning holds it (``Controller.tuned``).
ADAPTIVE_GAMMA = _tuned_gamma()

#: Seed of the base-joint draw.
JOINT_SEED = 9


def _legs(platform: _core.Platform, **keys: Any) -> _core.Platform:
    d = platform.to_dict()
    d["legs"] = {**d["legs"], **keys}
    return _core.Platform.from_dict(d)


def _heavier_legs(platform: _core.Platform) -> _core.Platform:
    legs = platform.to_dict()["legs"]
    return _legs(
        platform,
        **{
            k: legs[k] * 1.1 for k in ("lower_mass", "upper_mass", "lower_inertia", "upper_inertia")
        },
    )


def _payload(platform: _core.Platform) -> _core.Platform:
    return platform.with_payload(0.5, com=(0.02, 0.0, 0.0))


def _joints(platform: _core.Platform) -> _core.Platform:
    return platform.perturbed(JOINT_SEED, {"geometry.base_joints": {"absolute": 0.5e-3}})


def _friction(platform: _core.Platform) -> _core.Platform:
    return _legs(platform, coulomb_friction=0.5, static_friction=0.5)


@dataclass(frozen=True)
class Case:
    """One column of the study: what the plant and the sensors do differently."""

    name: str
    label: str
    plant: Callable[[_core.Platform], _core.Platform]
    sensors: dict[str, Any]


def _same(p: _core.Platform) -> _core.Platform:
    return p


CASES: tuple[Case, ...] = (
    Case("nominal", "nominal (plant = model)", _same, {}),
    Case("payload", "0.5 kg payload, 2 cm off-axis", _payload, {}),
    Case("leg_masses", "leg masses +10 %", _heavier_legs, {}),
    Case("base_joints", "base joints ±0.5 mm", _joints, {}),
    Case("friction", "Coulomb friction 0.5 N", _friction, {}),
    Case("delay", "one-tick measurement delay", _same, {"delay": 1}),
    Case(
        "encoder",
        "encoder-difference rates, 1 µm",
        _same,
        {"quantization": 1e-6, "rate_source": "difference"},
    ),
    Case(
        "all",
        "all together",
        lambda p: _friction(_joints(_heavier_legs(_payload(p)))),
        {"delay": 1, "quantization": 1e-6, "rate_source": "difference"},
    ),
)


#: The cases by name.
CASES_BY_NAME: dict[str, Case] = {c.name: c for c in CASES}


@dataclass
class Row:
    """The metrics of one run."""

    law: str
    case: str
    status: str
    joint_error: float  # m, max |q − q_d|
    position_error: float  # m, max |p − p_d|
    orientation_error: float  # rad, max angle of R_dᵀ R
    peak_force: float  # N, max |u|
    result: SimulationResult


def _controller(law: str, kp: float, kd: float, m_eff: float) -> _core.Controller:
    controller = _core.Controller.tuned(law, kp, kd, m_eff)
    if controller is None:
        raise ValueError(f"the law {law!r} has no PD tuning")
    return controller


def controller(law: str, model: _core.Platform | None = None) -> _core.Controller:
    """The study's controller ``law`` with Case 2's gains (K_p = 4000 N/m, K_d = 150 N·s/m),
    computed torque scaled by ``model``'s effective leg mass (default platform if None)."""
    model = model if model is not None else _core.Platform.default()
    return _controller(law, 4000.0, 150.0, model.effective_leg_mass())


def task_errors(
    result: SimulationResult, trajectory: _core.Trajectory
) -> tuple[np.ndarray, np.ndarray]:
    """Task-space errors per tick: position |p − p_d| (m) and orientation, the angle of
    ``R_dᵀ R`` (rad), from the recorded true pose and the trajectory's desired pose."""
    desired = np.asarray(trajectory.sample(result.time)[0])
    pose = result.pose
    position = np.linalg.norm(pose[:, :3] - desired[:, :3], axis=1)
    angle = np.empty(len(pose))
    for k in range(len(pose)):
        r = _core.rotation_matrix(desired[k, 3:]).T @ _core.rotation_matrix(pose[k, 3:])
        angle[k] = np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))
    return position, angle


def study(duration: float = 1.0, laws: tuple[str, ...] = LAWS) -> list[Row]:
    """Runs every law on every case of Case 2 (DC motors, the scenario's rate and substeps)."""
    sc = load_scenario("case2")
    nominal = sc.platform
    kp, kd = float(sc.gains["kp"]), float(sc.gains["kd"])
    m_eff = nominal.effective_leg_mass()
    rows: list[Row] = []
    for case in CASES:
        plant = case.plant(nominal)
        sensors = _core.Sensors(**case.sensors) if case.sensors else None
        for law in laws:
            r = simulate(
                plant,
                sc.trajectory,
                _controller(law, kp, kd, m_eff),
                duration,
                control_rate=sc.control_rate,
                substeps=sc.substeps,
                sensors=sensors,
                model=nominal,
                on_event="return",
            )
            pos, ang = task_errors(r, sc.trajectory)
            rows.append(
                Row(
                    law,
                    case.name,
                    r.status,
                    float(np.abs(r.error).max()),
                    float(pos.max()),
                    float(ang.max()),
                    float(np.abs(r.force).max()),
                    r,
                )
            )
    return rows


_NAMES = {law["name"]: str(law["label"]) for law in _core.Controller.laws()}
