"""Free motion conserves energy; dynamics refuse poses outside the workspace; actuator power."""

import numpy as np
import pytest

import stewart

NO_GRAVITY = stewart.Platform.from_dict(
    {**stewart.Platform.default().with_ideal_actuators().to_dict(), "gravity": [0.0, 0.0, 0.0]}
)
HOME = NO_GRAVITY.home_pose


def test_free_motion_without_friction_or_control_conserves_energy_over_two_seconds():
    """RK4 at the default 1 ms step (one substep): dynamics.md §7.5 reached 2e-14 over 1 s."""
    plant = stewart.Plant(NO_GRAVITY)
    twist = np.array([0.01, -0.008, 0.005, 0.1, -0.15, 0.2])
    plant.reset(HOME, twist)
    e0 = plant.energy()["total"]
    assert e0 > 1e-5
    drift = 0.0
    for _ in range(2000):
        plant.step(np.zeros(6))
        drift = max(drift, abs(plant.energy()["total"] - e0) / e0)
    assert drift < 1e-10
    # It moved: the check is not of a platform at rest.
    assert np.abs(plant.state.pose - HOME).max() > 1e-3


def test_the_drift_of_free_motion_falls_as_the_fourth_power_of_the_step():
    def drift(period: float) -> float:
        plant = stewart.Plant(NO_GRAVITY, control_rate=1 / period)
        plant.reset(HOME, np.array([0.02, 0.0, -0.01, 0.8, -0.6, 1.0]))
        e0 = plant.energy()["total"]
        for _ in range(round(0.3 / period)):
            plant.step(np.zeros(6))
        return abs(plant.energy()["total"] - e0) / e0

    coarse, fine = drift(8e-3), drift(2e-3)
    # RK4: a quarter of the step leaves at most about 4⁻⁴ of the drift.
    assert fine < coarse / 50
    assert coarse < 1e-9


def test_dynamics_refuse_a_pose_outside_the_stroke_naming_the_leg():
    p = stewart.Platform.default()
    low = np.array([0.07, 0.06, 0.05, 0.0, 0.0, 0.0])  # Case 1 read as an absolute z
    with pytest.raises(stewart.UnreachablePoseError, match="leg 1"):
        p.forward_dynamics(low, np.zeros(6), np.zeros(6))
    with pytest.raises(stewart.UnreachablePoseError):
        p.inverse_dynamics(low, np.zeros(6), np.zeros(6))
    # Unchecked, the model still evaluates.
    assert np.all(np.isfinite(p.forward_dynamics(low, np.zeros(6), np.zeros(6), check=False)))


def test_dynamics_refuse_a_pose_beyond_the_condition_limit():
    p = stewart.Platform.default()
    kappa = p.condition_number(p.home_pose)
    with pytest.raises(stewart.SingularityError):
        p.forward_dynamics(p.home_pose, np.zeros(6), np.zeros(6), kappa_max=0.9 * kappa + 0.1)
    with pytest.raises(stewart.InputError, match="kappa_max"):
        p.forward_dynamics(p.home_pose, np.zeros(6), np.zeros(6), kappa_max=float("nan"))


def test_actuator_power_is_the_force_times_the_leg_rates():
    p = stewart.Platform.default()
    rng = np.random.default_rng(3)
    for _ in range(20):
        pose = p.home_pose + rng.uniform(-0.02, 0.02, 6)
        twist = rng.uniform(-0.3, 0.3, 6)
        u = rng.uniform(-10, 10, 6)
        expect = float(u @ (p.jacobian(pose) @ twist))
        assert p.actuator_power(pose, twist, u) == pytest.approx(expect, rel=1e-14, abs=1e-15)
