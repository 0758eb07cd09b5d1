"""The DC-motor integration schemes from Python: the multirate default against the reference
(full RK4 at every drive substep) on Case 2, the option on Plant, simulate and scenarios, and
bad values refused by name."""

import numpy as np
import pytest

import stewart
from _toml import tomllib
from conftest import hold_scenario
from stewart.scenarios import ScenarioError, parse_scenario

DC = stewart.Platform.default()
CASE2 = stewart.Trajectory.case2_printed()
PDPLUS = (4000.0, 150.0)


def run(scheme, **kw):
    law = stewart.Controller.pd_plus(*PDPLUS)
    return stewart.simulate(DC, CASE2, law, 1.0, motor_scheme=scheme, **kw)


def test_multirate_tracks_the_reference_scheme_within_1e_8_m():
    fast, ref = run("multirate"), run("reference")
    assert fast.q.shape == ref.q.shape
    assert np.abs(fast.q - ref.q).max() <= 1e-8
    # Not the same computation: the schemes differ, if only in rounding.
    assert not np.array_equal(fast.q, ref.q)


@pytest.mark.parametrize("scheme", ["multirate", "reference"])
def test_plant_steps_follow_the_scheme_of_simulate(scheme):
    # Plant.step holding simulate's recorded forces reproduces its leg lengths.
    ref = run(scheme)
    plant = stewart.Plant(DC, motor_scheme=scheme)
    plant.reset(ref.pose[0], ref.twist[0])
    for k in range(20):
        m = plant.step(ref.force[k])
        assert np.abs(m.q - ref.q[k + 1]).max() <= 1e-12


@pytest.mark.parametrize(
    ("kw", "named"),
    [
        ({"motor_scheme": "fast"}, "motor_scheme"),
        ({"mechanical_substeps": 3}, "mechanical_substeps"),
        ({"mechanical_substeps": 0}, "mechanical_substeps"),
    ],
)
def test_bad_scheme_options_are_refused_by_name(kw, named):
    with pytest.raises(stewart.StewartError, match=named):
        stewart.Plant(DC, **kw)


def scenario(extra: str):
    text = hold_scenario(0.05).replace("[scenario]\n", f"[scenario]\n{extra}\n", 1)
    return parse_scenario(tomllib.loads(text))


def test_the_scenario_key_selects_the_scheme():
    assert scenario("").motor_scheme == "multirate"
    assert scenario('motor_scheme = "reference"').motor_scheme == "reference"
    with pytest.raises(ScenarioError, match="scenario.motor_scheme"):
        scenario('motor_scheme = "euler"')
