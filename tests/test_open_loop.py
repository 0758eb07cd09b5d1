"""The open-loop law ``Controller.open_loop``: a table of leg forces held over each tick."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import stewart

KP, KD = 4000.0, 150.0
DURATION = 0.3  # s: 300 ticks of Case 2, enough for the properties and quick


@pytest.fixture(scope="module")
def ideal() -> stewart.Platform:
    return stewart.Platform.default().with_ideal_actuators()


@pytest.fixture(scope="module")
def case2() -> stewart.Trajectory:
    return stewart.Trajectory.case2_printed()


def pd_plus() -> stewart.Controller:
    return stewart.Controller.pd_plus([KP] * 6, [KD] * 6)


def recorded(plat: stewart.Platform, traj: stewart.Trajectory, **kw: object):
    return stewart.simulate(plat, traj, pd_plus(), DURATION, **kw)


@pytest.mark.parametrize("actuators", ["ideal", "dc_motor"])
def test_replaying_pd_plus_forces_reproduces_the_run(case2, actuators):
    """The forces a PD+ run recorded, replayed open loop, give that run's motion: the plant
    sees the same held command every tick, so the states agree to round-off."""
    plat = stewart.Platform.default()
    if actuators == "ideal":
        plat = plat.with_ideal_actuators()
    closed = recorded(plat, case2)
    u = closed.arrays["force"]
    assert u.shape == (round(DURATION * 1000) + 1, 6)
    law = stewart.Controller.open_loop(u)
    assert law.kind == "open_loop"
    opened = stewart.simulate(plat, case2, law, DURATION)
    assert opened.status == "completed"
    for key in ("pose", "twist", "q", "qd", "current", "energy"):
        a, b = closed.arrays[key], opened.arrays[key]
        scale = max(1.0, float(np.max(np.abs(a))))
        assert np.max(np.abs(a - b)) <= 1e-12 * scale, key
    np.testing.assert_array_equal(opened.arrays["force"], u)
    # The run's table is not consumed: the same law replays it again from row 0.
    again = stewart.simulate(plat, case2, law, DURATION)
    np.testing.assert_array_equal(again.arrays["pose"], opened.arrays["pose"])


def test_open_loop_ignores_the_sensors(ideal, case2):
    """Open loop, the true motion does not depend on what the sensors read: noisy legs and a
    pose estimated from them leave it unchanged, while PD+ on the same sensors departs."""
    u = recorded(ideal, case2).arrays["force"]
    noisy = stewart.Sensors(length_noise=1e-4, rate_noise=1e-3, seed=7, estimate_pose=True)
    clean = stewart.simulate(ideal, case2, stewart.Controller.open_loop(u), DURATION)
    blind = stewart.simulate(ideal, case2, stewart.Controller.open_loop(u), DURATION, sensors=noisy)
    np.testing.assert_array_equal(blind.arrays["pose"], clean.arrays["pose"])
    assert not np.array_equal(blind.arrays["q_measured"], clean.arrays["q_measured"])
    fed_back = recorded(ideal, case2, sensors=noisy)
    assert np.max(np.abs(fed_back.arrays["pose"] - clean.arrays["pose"])) > 1e-7


def test_plant_control_loop_matches_simulate(ideal, case2):
    """``Plant.control`` takes one row per call: a Python loop of control + step gives the
    motion of simulate, and asking past the table is refused, naming the tick."""
    u = recorded(ideal, case2).arrays["force"][:-1]  # exactly one row per tick
    n = len(u)
    law = stewart.Controller.open_loop(u)
    sim = stewart.simulate(ideal, case2, law, DURATION)
    plant = stewart.Plant(ideal)
    pose0, twist0 = case2.task(0.0)[:2]
    m = plant.reset(pose0, twist0)
    law2 = stewart.Controller.open_loop(u)
    for k in range(n):
        ref = case2.joint_reference(ideal, k * 1e-3)
        cmd = plant.control(law2, m, ref)
        np.testing.assert_array_equal(cmd, u[k])
        m = plant.step(cmd)
    np.testing.assert_allclose(plant.state.pose, sim.arrays["pose"][-1], rtol=0, atol=1e-12)
    with pytest.raises(stewart.StewartError, match=rf"{n} rows.*tick {n}"):
        plant.control(law2, m, case2.joint_reference(ideal, n * 1e-3))
    # A run of exactly n ticks records the last row again at its end (it acts on no period).
    np.testing.assert_array_equal(sim.arrays["force"][-1], u[-1])


def test_energy_balance_and_lyapunov(ideal, case2):
    """Without friction the mechanical energy changes by the work of the held forces,
    ``u_k · (q_{k+1} − q_k)`` per tick exactly (u is constant over the tick), up to the
    integration error; the law has no Lyapunov function and reports NaN."""
    assert ideal.to_dict()["legs"]["viscous_friction"] == 0.0
    u = recorded(ideal, case2).arrays["force"]
    r = stewart.simulate(ideal, case2, stewart.Controller.open_loop(u), DURATION)
    a = r.arrays
    work = np.einsum("ki,ki->k", a["force"][:-1], np.diff(a["q"], axis=0))
    change = np.diff(a["energy"])
    # The work per tick is of order 1e-4 J here; RK4 at 1 ms leaves ~1e-15 J (measured).
    assert np.max(np.abs(work)) > 1e-5
    np.testing.assert_allclose(change, work, rtol=0, atol=1e-8 * np.max(np.abs(work)))
    assert np.all(np.isnan(a["lyapunov"]))
    law = stewart.Controller.open_loop(u)
    m = stewart.Plant(ideal).reset(*case2.task(0.0)[:2])
    assert math.isnan(law.lyapunov(m, case2.joint_reference(ideal, 0.0)))


def test_refuses_short_tables_and_continuous_control(ideal, case2):
    u = np.zeros((299, 6))
    with pytest.raises(stewart.StewartError, match=r"299 rows.*300 control ticks"):
        stewart.simulate(ideal, case2, stewart.Controller.open_loop(u), DURATION)
    case = stewart.Case(ideal, case2, stewart.Controller.open_loop(u), DURATION)
    with pytest.raises(stewart.StewartError, match=r"299 rows"):
        stewart.simulate_batch([case])
    with pytest.raises(stewart.StewartError, match="continuous_control"):
        stewart.simulate(
            ideal,
            case2,
            stewart.Controller.open_loop(np.zeros((300, 6))),
            DURATION,
            continuous_control=True,
        )


@pytest.mark.parametrize(
    ("table", "words"),
    [
        (np.zeros(6), r"commands.*\(N, 6\).*\[6\]"),
        (np.zeros((4, 5)), r"commands.*\[4, 5\]"),
        (np.zeros((0, 6)), r"commands.*\[0, 6\]"),
        ([[0.0] * 6, [1.0, 2.0, float("nan"), 0.0, 0.0, 0.0]], r"(?i)commands.*element 8.*nan"),
        ([[0.0] * 6, [0.0, 0.0, 0.0, 0.0, float("inf"), 0.0]], r"(?i)commands.*element 10.*inf"),
        ("forces", r"commands.*string"),
    ],
)
def test_bad_tables_are_named(table, words):
    with pytest.raises(stewart.StewartError, match=words):
        stewart.Controller.open_loop(table)


def test_batch_pickle_and_repr(ideal, case2):
    u = recorded(ideal, case2).arrays["force"]
    law = stewart.Controller.open_loop(u)
    copy = pickle.loads(pickle.dumps(law))
    assert copy == law
    np.testing.assert_array_equal(copy.commands, u)
    assert law.gains == {} and law.force_limit is None
    assert pd_plus().commands is None
    assert repr(law) == f"Controller.open_loop(<{len(u)} rows>)"
    alone = stewart.simulate(ideal, case2, law, DURATION)
    case = stewart.Case(ideal, case2, copy, DURATION, record="full")
    (batched,) = stewart.simulate_batch([case, case])[:1]
    np.testing.assert_array_equal(batched.arrays["pose"], alone.arrays["pose"])


def test_linearized_law_is_the_held_row(ideal):
    """The law ignores the state: its derivative at rest is zero and its force is the row
    due next (reading it does not move the table on)."""
    rows = np.arange(12.0).reshape(2, 6)
    law = stewart.Controller.open_loop(rows)
    jac = stewart._core._law_jacobian(ideal, law, ideal.home_pose)
    np.testing.assert_array_equal(jac["force"], rows[0])
    for key in ("d_q", "d_qd", "d_ref"):
        np.testing.assert_array_equal(jac[key], 0.0)
    m = stewart.Plant(ideal).measure()
    np.testing.assert_array_equal(law.update(m, (m.q, m.qd, np.zeros(6))), rows[0])
