"""The adaptive Slotine–Li law (docs/adaptive.md): equal to Slotine–Li with Γ = 0, θ̂ within
its bounds, V non-increasing in continuous control, stable over random payloads, the same run
step by step as through simulate, bad Γ and bounds refused by name; a law of the registry like
the others: pickled mid-run it continues bit for bit, in cases and in scenario files."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import stewart
from stewart.robustness import ADAPTIVE_GAMMA

N = 17
AMPLITUDE = [0.02, 0.02, 0.015, 0.05, 0.05, 0.08]
FREQUENCY = [0.5, 0.7, 0.9, 0.6, 0.8, 0.4]
LAMBDA, KD = 4000.0 / 150.0, 150.0


def gamma() -> np.ndarray:
    """The platform's ten parameters and the Coulomb level adapted."""
    g = np.zeros(N)
    g[0] = 200.0
    g[1:4] = 2.0
    g[4:10] = 0.02
    g[16] = 20.0
    return g


def sine() -> stewart.Trajectory:
    return stewart.Trajectory.per_axis_sine(AMPLITUDE, FREQUENCY)


def payload(mass: float = 0.5, com: tuple[float, float, float] = (0.02, 0.0, 0.0)):
    return stewart.Platform.default().with_payload(mass, com=com)


def theta_of(p: stewart.Platform) -> np.ndarray:
    """θ's platform part (m, m c, Ī about T's origin) by hand, and the Coulomb level."""
    d = p.to_dict()
    m = float(d["platform"]["mass"])
    c = np.asarray(d["platform"]["com"], dtype=float)
    ic = np.asarray(d["platform"]["inertia"], dtype=float)
    ibar = ic + m * (c @ c * np.eye(3) - np.outer(c, c))
    upper = [ibar[0, 0], ibar[0, 1], ibar[0, 2], ibar[1, 1], ibar[1, 2], ibar[2, 2]]
    return np.array([m, *(m * c), *upper])


def test_zero_gamma_is_slotine_li_bit_for_bit() -> None:
    model = stewart.Platform.default()
    fixed = stewart.simulate(
        payload(), sine(), stewart.Controller.slotine_li(LAMBDA, KD), 0.5, model=model
    )
    law = stewart.Controller.adaptive_slotine_li(LAMBDA, KD, 0.0)
    adaptive = stewart.simulate(payload(), sine(), law, 0.5, model=model)
    assert np.array_equal(fixed.force, adaptive.force)
    assert np.array_equal(fixed.q, adaptive.q)
    # The estimate is recorded and stays the model's.
    th = adaptive.theta_hat
    assert th.shape == (len(adaptive.time), N)
    assert np.array_equal(th[0, :10], th[-1, :10])
    np.testing.assert_allclose(th[0, :10], theta_of(model), rtol=1e-14, atol=1e-18)


def test_adaptation_learns_the_payload() -> None:
    model = stewart.Platform.default()
    plant = payload()
    law = stewart.Controller.adaptive_slotine_li(LAMBDA, KD, gamma())
    r = stewart.simulate(plant, sine(), law, 3.0, model=model)
    fixed = stewart.simulate(
        plant, sine(), stewart.Controller.slotine_li(LAMBDA, KD), 3.0, model=model
    )
    late = r.time >= 2.0
    assert np.abs(r.error[late]).max() < 0.1 * np.abs(fixed.error[late]).max()
    # The mass moves from the model's towards the plant's.
    m0, m_true = theta_of(model)[0], theta_of(plant)[0]
    assert abs(r.theta_hat[-1, 0] - m_true) < 0.5 * abs(m0 - m_true)


def test_estimate_stays_within_its_bounds() -> None:
    model = stewart.Platform.default()
    th0 = np.zeros(N)
    th0[:10] = theta_of(model)
    width = 0.05 * np.abs(th0) + 1e-4
    lower = np.full(N, -np.inf)
    upper = np.full(N, np.inf)
    lower[:10], upper[:10] = th0[:10] - width[:10], th0[:10] + width[:10]
    law = stewart.Controller.adaptive_slotine_li(LAMBDA, KD, gamma(), lower=lower, upper=upper)
    r = stewart.simulate(payload(), sine(), law, 1.0, model=model)
    th = r.theta_hat
    assert (th >= lower).all() and (th <= upper).all()
    # The mass's upper bound is reached (the payload is heavier): the bound did act.
    assert (th[:, 0] == upper[0]).any()


def test_lyapunov_function_does_not_grow_in_continuous_control() -> None:
    p = stewart.Platform.default().with_ideal_actuators()
    g = gamma()
    g[15] = 1.0  # viscous coefficient too
    law = stewart.Controller.adaptive_slotine_li(LAMBDA, KD, g)
    start = np.asarray(p.home_pose) + [0.003, -0.002, 0.001, 0.01, 0.0, 0.02]
    r = stewart.simulate(
        p, sine(), law, 1.0, continuous_control=True, initial_pose=start, substeps=4
    )
    v = r.lyapunov
    assert v[0] > 0
    assert not np.array_equal(r.theta_hat[0], r.theta_hat[-1])
    growth = np.diff(v) - 1e-9 * v[:-1] - 1e-12 * v[0]
    assert (growth <= 0).all(), f"V grows by {growth.max():.3e} J at tick {growth.argmax() + 1}"


def test_lyapunov_function_with_the_true_parameters_falls_with_an_unknown_payload() -> None:
    """With the plant's own θ in ``½ θ̃ᵀ Γ⁻¹ θ̃`` (an unknown payload, θ̃(0) ≠ 0) and the law at
    every RK4 stage, V falls; it rises only over the first ticks, where s = 0 and the estimate
    has not moved yet, by the Euler step of the update: at least 3× less per halving of the
    control period."""
    model = stewart.Platform.default().with_ideal_actuators()
    plant = model.with_payload(0.5, com=(0.02, 0.0, 0.0))
    g = np.zeros(N)
    g[0], g[1:4], g[4:10] = 200.0, 2.0, 0.02
    rises = []
    for rate in (1000.0, 2000.0):
        law = stewart.Controller.adaptive_slotine_li(LAMBDA, KD, g)
        r = stewart.simulate(
            plant,
            sine(),
            law,
            0.3,
            model=model,
            continuous_control=True,
            substeps=4,
            control_rate=rate,
        )
        v = r.lyapunov
        # V(0) is the estimate's term alone (the run starts on the reference).
        th0 = model.parameters()[:10] - plant.parameters()[:10]
        expected = 0.5 * float(th0 @ (th0 / g[:10]))
        assert v[0] == pytest.approx(expected, rel=1e-9)
        dv = np.diff(v)
        late = r.time[:-1] >= 2e-3
        assert (dv[late] <= 1e-12 * v[0]).all(), (
            f"V grows at t = {r.time[:-1][late][dv[late].argmax()]}"
        )
        assert v[-1] < 0.01 * v[0]
        rises.append(float(dv[dv > 0].sum()))
    assert rises[1] <= rises[0] / 3, rises


def test_a_full_gamma_keeps_the_estimate_within_its_bounds() -> None:
    """A non-diagonal Γ (the step projected on the active faces, then clamped)."""
    model = stewart.Platform.default()
    th0 = model.parameters()
    width = np.zeros(N)
    width[:4] = 0.05 * np.abs(th0[:4]) + 1e-4
    lower, upper = th0 - width, th0 + width
    rng = np.random.default_rng(7)
    a = rng.standard_normal((N, N)) * 0.1
    gam = np.diag(gamma()) + a @ a.T * (np.outer(gamma(), gamma()) > 0)
    law = stewart.Controller.adaptive_slotine_li(LAMBDA, KD, gam, lower=lower, upper=upper)
    r = stewart.simulate(payload(), sine(), law, 1.0, model=model)
    th = r.theta_hat
    assert r.status == "completed"
    assert (th >= lower).all() and (th <= upper).all()
    assert (th[:, 0] == upper[0]).any()  # the mass's bound acted


def test_step_by_step_equals_simulate() -> None:
    model = stewart.Platform.default()
    plant_p = payload()
    law = stewart.Controller.adaptive_slotine_li(LAMBDA, KD, gamma())
    r = stewart.simulate(plant_p, sine(), law, 0.2, model=model)
    plant = stewart.Plant(plant_p, model=model)
    pose, twist, _ = sine().task(0.0)
    m = plant.reset(pose, twist)
    law.reset(plant=plant_p, control_period=1e-3)
    for k in range(len(r.time) - 1):
        u = law.update(m, sine().joint_reference(model, m.time), model=model)
        assert np.array_equal(u, r.force[k])
        assert np.array_equal(law.theta_hat, r.theta_hat[k])
        m = plant.step(u)


def test_monte_carlo_of_payloads_is_stable() -> None:
    # The robustness study's Γ, over 100 payloads of 0–1 kg up to 3 cm off-axis.
    rng = np.random.default_rng(23)
    model = stewart.Platform.default()
    cases = []
    draws = []
    for _ in range(100):
        mass = rng.uniform(0.0, 1.0)
        radius, angle = 0.03 * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
        com = (radius * np.cos(angle), radius * np.sin(angle), rng.uniform(-0.01, 0.01))
        draws.append((mass, com))
        cases.append(
            stewart.Case(
                payload(mass, com),
                sine(),
                stewart.Controller.adaptive_slotine_li(LAMBDA, KD, ADAPTIVE_GAMMA),
                1.0,
                model=model,
                summary_window=(0.5, 1.0),
            )
        )
    results = stewart.simulate_batch(cases)
    late = np.array([r.summary["max_joint_error"] for r in results])
    assert all(r.status == "completed" for r in results)
    assert np.isfinite(late).all()
    # Stable and tracking: every case well inside what fixed Slotine–Li leaves with 1 kg.
    worst = int(late.argmax())
    assert late.max() < 2e-4, f"case {worst} {draws[worst]}: {late.max():.3e} m"


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"gamma": -1.0}, "gamma"),
        ({"gamma": np.diag([1.0] * 16 + [-1.0])}, "gamma"),
        ({"gamma": np.ones((17, 17)) + np.triu(np.ones((17, 17)), 1)}, "gamma"),
        ({"gamma": [1.0, 2.0]}, "gamma"),
        ({"gamma": np.nan}, "gamma"),
        ({"gamma": 1.0, "lower": [1.0] * 17, "upper": [0.0] * 17}, "bounds"),
        ({"gamma": 1.0, "lower": [0.0] * 3}, "lower"),
    ],
)
def test_bad_gamma_and_bounds_are_refused_by_name(kwargs: dict, name: str) -> None:
    with pytest.raises(stewart.StewartError, match=name):
        stewart.Controller.adaptive_slotine_li(LAMBDA, KD, **kwargs)


def test_the_robustness_study_has_the_adaptive_row_and_its_estimates(tmp_path) -> None:
    from stewart import robustness as rb
    from stewart.figures import robustness as rb_figures
    from stewart.report import robustness as rb_text

    rows = rb.study(duration=0.5, laws=("pd_plus", "slotine_li", "adaptive_slotine_li"))
    by = {(r.law, r.case): r for r in rows}
    assert all(r.status == "completed" for r in rows)
    # The payload is learnt: the late error drops well below fixed Slotine–Li's.
    late = {}
    for law in ("slotine_li", "adaptive_slotine_li"):
        r = by[(law, "payload")].result
        late[law] = np.abs(r.error[r.time >= 0.3]).max()
    assert late["adaptive_slotine_li"] < 0.05 * late["slotine_li"]
    assert any("Adaptive Slotine–Li" in line for line in rb_text.summary(rows))
    assert any("adaptive Slotine–Li" in line for line in rb_text.table(rows))
    pytest.importorskip("matplotlib")
    path = rb_figures.estimate_figure(rows, tmp_path / "estimates.png")
    assert path is not None and path.stat().st_size > 0


def test_linearization_freezes_the_estimate() -> None:
    p = stewart.Platform.default()
    home = p.home_pose
    sl = stewart.linearize(p, home, controller=stewart.Controller.slotine_li(LAMBDA, KD))
    law = stewart.Controller.adaptive_slotine_li(LAMBDA, KD, gamma())
    # Before any run the estimate is the platform's own: Slotine–Li's linearization exactly.
    fresh = stewart.linearize(p, home, controller=law)
    assert np.array_equal(fresh.A, sl.A)
    # After a run with a payload the frozen estimate holds it: the law no longer holds the
    # bare platform still at its reference, and the linearization says so (naming the forces).
    stewart.simulate(payload(), sine(), law, 2.0, model=p)
    with pytest.raises(stewart.InputError, match="forces"):
        stewart.linearize(p, home, controller=law)
    # Reset, it is Slotine–Li's again.
    law.reset()
    assert np.array_equal(stewart.linearize(p, home, controller=law).A, sl.A)


def _loop(law: stewart.Controller, ticks: int, split: int | None = None):
    """A step-by-step run with the payload unknown to the model; at tick ``split`` the law
    is replaced by its pickled copy. The forces and θ̂ per tick, and the law at the end."""
    model = stewart.Platform.default()
    plant_p = payload()
    plant = stewart.Plant(plant_p, model=model)
    pose, twist, _ = sine().task(0.0)
    m = plant.reset(pose, twist)
    law.reset(plant=plant_p, control_period=1e-3)
    forces, thetas = [], []
    for k in range(ticks):
        if k == split:
            copy = pickle.loads(pickle.dumps(law, protocol=pickle.HIGHEST_PROTOCOL))
            assert copy == law and copy is not law
            np.testing.assert_array_equal(copy.theta_hat, law.theta_hat)
            law = copy
        u = law.update(m, sine().joint_reference(model, m.time), model=model)
        forces.append(u)
        thetas.append(law.theta_hat)
        m = plant.step(u)
    return np.array(forces), np.array(thetas), law


def test_a_law_pickled_mid_run_continues_bit_for_bit() -> None:
    ticks, split = 400, 250
    f_once, th_once, end_once = _loop(
        stewart.Controller.adaptive_slotine_li(LAMBDA, KD, gamma()), ticks
    )
    f_split, th_split, end_split = _loop(
        stewart.Controller.adaptive_slotine_li(LAMBDA, KD, gamma()), ticks, split
    )
    # θ̂ had moved before the split (the copy carries a state, not the start).
    assert not np.array_equal(th_once[split - 1], th_once[0])
    np.testing.assert_array_equal(f_split, f_once)
    np.testing.assert_array_equal(th_split, th_once)
    assert end_split == end_once
    # The parameters come back as they were given (Γ a matrix, the bounds ±inf).
    params = end_split.params
    np.testing.assert_array_equal(params["gamma"], np.diag(gamma()))
    assert np.isneginf(params["lower"]).all() and np.isposinf(params["upper"]).all()
    assert stewart.Controller.build(
        "adaptive_slotine_li", **params
    ) == stewart.Controller.adaptive_slotine_li(LAMBDA, KD, gamma())


def test_cases_of_the_adaptive_law_cross_a_pickle_and_run_the_same() -> None:
    model = stewart.Platform.default()
    lower = np.full(N, -np.inf)
    lower[0] = 0.0
    cases = [
        stewart.Case(
            payload(mass),
            sine(),
            stewart.Controller.adaptive_slotine_li(LAMBDA, KD, ADAPTIVE_GAMMA, lower=lower),
            0.3,
            model=model,
            record="full",
        )
        for mass in (0.2, 0.8)
    ]
    here = stewart.simulate_batch(cases)
    there = stewart.simulate_batch(pickle.loads(pickle.dumps(cases)))
    for a, b in zip(here, there, strict=True):
        np.testing.assert_array_equal(a.force, b.force)
        np.testing.assert_array_equal(a.theta_hat, b.theta_hat)


SCENARIO = """
[scenario]
duration = 1.0

[trajectory]
kind = "per_axis_sine"
amplitude = [0.02, 0.02, 0.015, 0.05, 0.05, 0.08]
frequency = [0.5, 0.7, 0.9, 0.6, 0.8, 0.4]

[controller]
kind = "adaptive_slotine_li"
lambda = 26.666666666666668
kd = 150.0
gamma = [500.0, 5.0, 5.0, 5.0, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0, 0, 0, 0, 0, 0, 0]
lower = [0.0, -0.05, -0.05, -0.05, -inf, -inf, -inf, -inf, -inf, -inf, -inf, -inf, -inf,
         -inf, -inf, -inf, -inf]
upper = inf
force_limit = 500.0
"""


def test_a_scenario_runs_the_adaptive_law(tmp_path) -> None:
    from stewart.scenarios import load_scenario

    path = tmp_path / "adaptive.toml"
    path.write_text(SCENARIO, encoding="utf-8")
    sc = load_scenario(str(path))
    law = sc.controller()
    lower = np.full(N, -np.inf)
    lower[:4] = [0.0, -0.05, -0.05, -0.05]
    want = stewart.Controller.adaptive_slotine_li(
        LAMBDA, KD, ADAPTIVE_GAMMA, lower=lower, force_limit=500.0
    )
    assert law == want
    r = sc.run()
    direct = stewart.simulate(sc.platform, sc.trajectory, want, 1.0)
    assert r.status == "completed"
    np.testing.assert_array_equal(r.force, direct.force)
    assert r.theta_hat.shape == (len(r.time), N)
    assert (r.theta_hat[:, 0] >= 0.0).all()


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("gamma", "[1.0, 2.0]"),
        ("gamma", "nan"),
        ("lower", "[0.0, 1.0]"),
        ("upper", '"high"'),
        ("gamma", "-1.0"),
    ],
)
def test_a_scenario_names_a_bad_adaptive_parameter(key: str, value: str) -> None:
    from _toml import tomllib
    from stewart.scenarios import ScenarioError, parse_scenario

    data = tomllib.loads(SCENARIO.replace(f"\n{key} = ", f"\n{key} = {value}\n_old_{key} = "))
    del data["controller"][f"_old_{key}"]
    with pytest.raises(ScenarioError, match=key):
        parse_scenario(data)
