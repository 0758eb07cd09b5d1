"""The Runge–Kutta method of ideal actuators from Python: RK3 against RK4 on Case 2, its
third-order convergence on a forced motion, the option on Plant, simulate, the batch and
scenarios, and the cases it is refused in, by name."""

import numpy as np
import pytest

import stewart
from _toml import tomllib
from conftest import hold_scenario
from stewart.scenarios import ScenarioError, parse_scenario

IDEAL = stewart.Platform.default().with_ideal_actuators()
CASE2 = stewart.Trajectory.case2_printed()


def pd_plus():
    return stewart.Controller.pd_plus([4000.0] * 6, [150.0] * 6)


def test_rk3_follows_rk4_on_case_2_and_plant_steps_match_simulate():
    a = stewart.simulate(IDEAL, CASE2, pd_plus(), 1.0)
    b = stewart.simulate(IDEAL, CASE2, pd_plus(), 1.0, integrator="rk3")
    gap = np.abs(a.q - b.q).max()
    assert 0.0 < gap < 1e-7
    assert b.metadata["substeps"] == 1
    assert (a.metadata["integrator"], b.metadata["integrator"]) == ("rk4", "rk3")
    # The step-by-step plant integrates as simulate does.
    plant = stewart.Plant(IDEAL, integrator="rk3")
    assert plant.integrator == "rk3" and stewart.Plant(IDEAL).integrator == "rk4"
    plant.reset(b.pose[0], b.twist[0])
    for k in range(20):
        m = plant.step(b.force[k])
        assert np.abs(m.q - b.q[k + 1]).max() <= 1e-12


def test_rk3_error_falls_eightfold_when_the_step_halves():
    forces = stewart.simulate(IDEAL, CASE2, pd_plus(), 0.3).force

    def path(method, substeps):
        law = stewart.Controller.open_loop(forces)
        r = stewart.simulate(IDEAL, CASE2, law, 0.3, substeps=substeps, integrator=method)
        return r.pose[:, :3]

    ref = path("rk4", 16)
    errors = [np.linalg.norm(path("rk3", s) - ref, axis=1).max() for s in (1, 2, 4)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(6.0 < r < 10.0 for r in ratios), errors


def test_the_batch_runs_the_integrator_of_each_case():
    case = stewart.Case(
        platform=IDEAL, trajectory=CASE2, controller=pd_plus(), duration=0.2, integrator="rk3"
    )
    batch = stewart.simulate_batch([case, case.replace(integrator="rk4")], progress=False)
    alone = stewart.simulate(IDEAL, CASE2, pd_plus(), 0.2, integrator="rk3", record="summary")
    assert batch[0].summary == alone.summary
    assert batch[0].summary != batch[1].summary


@pytest.mark.parametrize(
    ("platform", "kw", "reason"),
    [
        (IDEAL, {"integrator": "euler"}, "euler"),
        (IDEAL, {"integrator": 3}, "rk4"),
        (stewart.Platform.default(), {"integrator": "rk3"}, "DC motors"),
    ],
)
def test_bad_or_unsupported_integrators_are_refused_by_name(platform, kw, reason):
    with pytest.raises(stewart.InputError, match=f"integrator.*{reason}"):
        stewart.Plant(platform, **kw)
    with pytest.raises(stewart.InputError, match=f"integrator.*{reason}"):
        stewart.simulate(platform, CASE2, pd_plus(), 0.01, **kw)


def scenario(extra: str):
    text = hold_scenario(0.05).replace("[scenario]\n", f"[scenario]\n{extra}\n", 1)
    return parse_scenario(tomllib.loads(text + "\n[platform]\nideal_actuators = true\n"))


def test_the_scenario_key_selects_the_integrator():
    assert scenario("").integrator == "rk4"
    s = scenario('integrator = "rk3"')
    assert s.integrator == "rk3"
    assert s.run().status == "completed"
    with pytest.raises(ScenarioError, match="scenario.integrator"):
        scenario('integrator = "rk2"')
