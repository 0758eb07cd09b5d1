"""Scenario files: the built-in paper cases meet their own bounds; bad files are refused by name."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

import stewart
from _toml import tomllib
from conftest import hold_scenario, write_text
from stewart.scenarios import (
    ScenarioError,
    ScenarioNotFoundError,
    list_builtin,
    load_scenario,
    parse_scenario,
    settling_time,
)

PAPER_CASES = {"case1", "case1_disturbed", "case2", "case2_disturbed", "case2_kane"}

MINIMAL = hold_scenario(0.2)


@pytest.fixture(scope="module")
def builtin_runs() -> dict[str, tuple[stewart.scenarios.Scenario, stewart.SimulationResult]]:
    out = {}
    for name in list_builtin():
        scenario = load_scenario(name)
        out[name] = (scenario, scenario.run())
    return out


def test_the_paper_cases_ship_as_builtin_scenarios():
    assert PAPER_CASES <= set(list_builtin())


@pytest.mark.parametrize("name", list_builtin())
def test_every_builtin_scenario_runs_and_meets_the_bounds_in_its_own_file(name, builtin_runs):
    scenario, result = builtin_runs[name]
    checks = scenario.check(result)
    error_bounds = [c for c in checks if c.name.startswith("max |e|")]
    assert error_bounds, f"{name} states no tracking bound"
    assert result.completed
    failed = [str(c) for c in checks if not c.passed]
    assert not failed, failed


@pytest.mark.parametrize("name", sorted(PAPER_CASES))
def test_the_paper_cases_use_pd_plus_on_the_default_platform_for_one_second(name, builtin_runs):
    scenario, _ = builtin_runs[name]
    assert scenario.controller_kind == "pd_plus"
    assert scenario.duration == 1.0
    assert scenario.platform == stewart.Platform.default()
    assert scenario.platform.actuator_kind == "dc_motor_ball_screw"


def test_case1_reaches_the_seeds_set_point_as_an_offset_from_home(builtin_runs):
    scenario, result = builtin_runs["case1"]
    target = scenario.platform.home_pose + np.array([0.07, 0.06, 0.05, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(result.pose[-1], target, atol=1e-4)
    np.testing.assert_allclose(
        result.q_desired[-1], scenario.platform.inverse_kinematics(target), atol=1e-12
    )


def test_the_step_disturbance_leaves_the_pd_plus_offset_d0_over_kp(builtin_runs):
    for case in ("case1", "case2"):
        plain = builtin_runs[case][1]
        scenario, disturbed = builtin_runs[f"{case}_disturbed"]
        offset = 1.0 / scenario.gains["kp"]
        late = disturbed.time >= 0.7
        shift = (disturbed.error - plain.error)[late]
        np.testing.assert_allclose(shift, offset, rtol=0.1)
        early = disturbed.time < 0.5
        np.testing.assert_allclose(disturbed.error[early], plain.error[early], atol=1e-12)


def test_a_bound_that_the_run_misses_is_reported_as_failed():
    data = parse_scenario_text(MINIMAL).data
    data["controller"]["kp"] = 50.0
    data["controller"]["kd"] = 5.0
    data["trajectory"] = {"kind": "kane", "target_offset": [0.01, 0, 0, 0, 0, 0], "tf": 0.1}
    data["expect"] = {"max_error_after": {"t": 0.0, "max": 1e-6}, "force_range": [-1.0, 1.0]}
    scenario = parse_scenario(data)
    checks = scenario.check(scenario.run())
    assert [c.passed for c in checks] == [True, False, False]
    assert "FAILED" in str(checks[1])


def parse_scenario_text(text: str) -> stewart.scenarios.Scenario:
    return parse_scenario(tomllib.loads(textwrap.dedent(text)))


def test_settling_time_is_when_every_leg_stays_within_its_band(builtin_runs):
    _, result = builtin_runs["case1"]
    ts = settling_time(result, 0.02)
    assert ts is not None and 0.3 < ts < 0.6
    k = int(np.searchsorted(result.time, ts))
    move = np.abs(result.q_desired[-1] - result.q[0])
    assert (np.abs(result.q[k:] - result.q_desired[-1]) <= 0.02 * move).all()
    assert (np.abs(result.q[k - 1] - result.q_desired[-1]) > 0.02 * move).any()


# --- refusals --------------------------------------------------------------------------------

BAD_KEYS = [
    ("[bogus]\nx = 1\n", "`bogus`"),
    ("[scenario]\ndurration = 1.0\n", "`scenario.durration`"),
    ("[trajectory]\ntarget_ofset = [0, 0, 0, 0, 0, 0]\n", "`trajectory.target_ofset`"),
    ("[controller]\nkpp = 1.0\n", "`controller.kpp`"),
    ('[disturbance]\nkind = "step"\namp = 1.0\n', "`disturbance.amp`"),
    ("[sensors]\nnoise = 1e-6\n", "`sensors.noise`"),
    ("[initial]\ntwits = [0, 0, 0, 0, 0, 0]\n", "`initial.twits`"),
    ("[expect]\nmax_error = 1e-3\n", "`expect.max_error`"),
    ("[expect]\nmax_error_after = {tt = 0.3, max = 1e-3}\n", "`expect.max_error_after.tt`"),
    ("[platform.legs]\nbogus = 1.0\n", "`platform.legs.bogus`"),
    ('[platform]\nfiel = "p.toml"\n', "`platform.fiel`"),
]


def merged(base: str, extra: str) -> dict:
    """The minimal scenario with the tables of ``extra`` merged in: keys added to a table, or
    the table replaced when ``extra`` gives its ``kind``."""
    data = tomllib.loads(textwrap.dedent(base))
    for table, values in tomllib.loads(extra).items():
        if isinstance(data.get(table), dict) and "kind" not in values:
            data[table].update(values)
        else:
            data[table] = values
    return data


@pytest.mark.parametrize(("extra", "named"), BAD_KEYS, ids=[k for _, k in BAD_KEYS])
def test_an_unknown_key_is_refused_with_its_name(extra, named):
    with pytest.raises(ScenarioError) as err:
        parse_scenario(merged(MINIMAL, extra))
    assert named in str(err.value)


BAD_VALUES = [
    ('[controller]\nkp = "high"\n', "`controller.kp`"),
    ("[controller]\nkp = [1.0, 2.0]\n", "`controller.kp`"),
    ("[controller]\nkp = -5.0\n", "kp"),
    ('[controller]\nkind = "pid"\n', "`controller.kind`"),
    ('[trajectory]\nkind = "kane"\ntarget_offset = [0.01, 0.0]\n', "`trajectory.target_offset`"),
    ('[trajectory]\nkind = "spline"\n', "`trajectory.kind`"),
    ("[trajectory]\npose = [0, 0, 0.21, 0, 0, 0]\n", "`trajectory.offset`"),
    ("[scenario]\nduration = -1.0\n", "`scenario.duration`"),
    ("[scenario]\nsubsteps = 0\n", "`scenario.substeps`"),
    ('[disturbance]\nkind = "impulse"\n', "`disturbance.kind`"),
    ("[expect]\nforce_range = [5.0, -5.0]\n", "`expect.force_range`"),
    ("[platform.platform]\nmass = -1.0\n", "platform.mass"),
]


@pytest.mark.parametrize(("extra", "named"), BAD_VALUES, ids=[k for _, k in BAD_VALUES])
def test_a_bad_value_is_refused_with_its_key(extra, named):
    with pytest.raises(ScenarioError) as err:
        parse_scenario(merged(MINIMAL, extra))
    assert named in str(err.value)


def test_a_missing_duration_is_refused_by_name():
    data = merged(MINIMAL, "")
    del data["scenario"]["duration"]
    with pytest.raises(ScenarioError, match="`scenario.duration`: missing"):
        parse_scenario(data)


def test_scenario_errors_are_parameter_errors():
    assert issubclass(ScenarioError, stewart.ParameterError)
    assert issubclass(ScenarioNotFoundError, ScenarioError)


def test_invalid_toml_is_refused_with_the_file_and_line(tmp_path):
    path = write_text(tmp_path, "[scenario]\nduration = = 1\n")
    with pytest.raises(ScenarioError, match=r"user\.toml: not valid TOML.*line 2"):
        load_scenario(path)


def test_a_missing_name_or_file_is_not_found():
    with pytest.raises(ScenarioNotFoundError, match="case1"):
        load_scenario("no_such_case")
    with pytest.raises(ScenarioNotFoundError, match="no scenario file"):
        load_scenario("missing/file.toml")


def test_an_unreachable_reference_is_refused_before_the_run_with_leg_and_time():
    data = merged(MINIMAL, "")
    data["trajectory"] = {"kind": "kane", "target_offset": [0, 0, 0.2, 0, 0, 0], "tf": 0.1}
    scenario = parse_scenario(data)
    with pytest.raises(stewart.UnreachablePoseError, match=r"leg \d = .* at t = 0\.\d+ s"):
        scenario.run()


# --- user files ------------------------------------------------------------------------------


def test_a_user_scenario_with_an_inline_platform_runs(tmp_path):
    path = write_text(
        tmp_path,
        MINIMAL
        + """
        [platform]
        gravity = [0.0, 0.0, -9.81]

        [platform.platform]
        mass = 2.0

        [platform.legs]
        stroke = [0.17, 0.33]
        """,
    )
    # A changed mass without its inertia warns (the 1.5 kg disc's inertia would be kept).
    with pytest.warns(stewart.ParameterWarning, match="platform.inertia"):
        scenario = load_scenario(path)
    params = scenario.platform.to_dict()
    assert params["platform"]["mass"] == 2.0
    assert scenario.platform.stroke == (0.17, 0.33)
    assert scenario.platform.actuator_kind == "ideal"  # no [platform.actuator], as in a file
    assert scenario.name == "user"
    result = scenario.run()
    assert result.completed and result.metadata["actuator"] == "ideal"
    assert result.max_abs_error() < 1e-6


def test_a_user_scenario_with_a_platform_file_path_runs(tmp_path):
    params = stewart.Platform.default().to_dict()
    params["platform"]["mass"] = 1.8
    platform = stewart.Platform.from_dict(params)
    (tmp_path / "rigs").mkdir()
    platform.to_toml(tmp_path / "rigs" / "rig.toml")
    path = write_text(
        tmp_path,
        MINIMAL
        + """
        [platform]
        file = "rigs/rig.toml"
        """,
        name="sub.toml",
    )
    scenario = load_scenario(path)
    assert scenario.platform == platform
    assert scenario.run().completed


def test_a_platform_file_and_inline_tables_together_are_refused(tmp_path):
    data = merged(MINIMAL, '[platform]\nfile = "p.toml"\n[platform.legs]\nupper_mass = 0.1\n')
    with pytest.raises(ScenarioError, match="`platform.legs`: give either"):
        parse_scenario(data, path=tmp_path / "x.toml")


def test_a_missing_platform_file_is_refused_by_key(tmp_path):
    path = write_text(tmp_path, MINIMAL + '\n[platform]\nfile = "nowhere.toml"\n')
    with pytest.raises(ScenarioError, match="`platform.file`: no such parameter file"):
        load_scenario(path)


def test_every_trajectory_kind_loads_with_offsets_from_home():
    home = stewart.Platform.default().home_pose
    kinds = {
        "kane": {"start_offset": [0] * 6, "target_offset": [0.01, 0, 0, 0, 0, 0], "tf": 0.5},
        "hold": {"pose": list(home)},
        "case2_printed": {},
        "case2_kane": {},
        "ramp_sine": {"a": [0.01, 0, 0, 0, 0, 0], "b": [0.0] * 6},
        "sampled": {"times": [0.0, 1.0], "offsets": [[0] * 6, [0, 0, 0.01, 0, 0, 0]]},
        "hermite": {
            "times": [0.0, 1.0],
            "offsets": [[0] * 6, [0, 0, 0.01, 0, 0, 0]],
            "rates": [[0] * 6, [0] * 6],
        },
        "per_axis_sine": {"amplitude": [0.0, 0.0, 0.01, 0, 0, 0], "frequency": [1.0] * 6},
        "sum": {"terms": [{"kind": "kane", "target_offset": [0.01, 0, 0, 0, 0, 0]}]},
        "sequence": {
            "segments": [
                {"kind": "kane", "target_offset": [0.01, 0, 0, 0, 0, 0], "tf": 0.5},
                {"kind": "hold", "offset": [0.01, 0, 0, 0, 0, 0]},
            ],
            "switch_times": [0.5],
        },
    }
    for kind, keys in kinds.items():
        data = merged(MINIMAL, "")
        data["trajectory"] = {"kind": kind, **keys}
        pose, _, _ = parse_scenario(data).trajectory.sample(0.0)
        np.testing.assert_allclose(pose, home, atol=1e-12, err_msg=kind)


def test_initial_offset_disturbance_series_and_sensors_reach_the_run():
    data = merged(MINIMAL, "")
    data["initial"] = {"offset": [0.002, 0, 0, 0, 0, 0]}
    data["disturbance"] = {"kind": "series", "times": [0.0, 0.1], "values": [[0.0] * 6, [2.0] * 6]}
    data["sensors"] = {"quantization": 1e-6}
    scenario = parse_scenario(data)
    result = scenario.run()
    np.testing.assert_allclose(result.pose[0, 0], 0.002, atol=1e-12)
    assert result.disturbance[50].max() == 0.0 and result.disturbance[150].min() == 2.0
    steps = np.diff(np.unique(np.round(result.q_measured[:, 0] / 1e-6, 6)))
    assert np.allclose(steps, np.round(steps))


def scenario_trajectory(table: dict) -> stewart.Trajectory:
    data = merged(MINIMAL, "")
    data["trajectory"] = table
    return parse_scenario(data).trajectory


TIMES = np.linspace(0.0, 1.5, 31)


def same_motion(a: stewart.Trajectory, b: stewart.Trajectory) -> None:
    """Equal poses, rates and accelerations at every time of TIMES (to round-off)."""
    for t in TIMES:
        for x, y in zip(a.sample(t), b.sample(t), strict=True):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12, err_msg=f"t = {t}")


def test_a_sum_is_its_base_plus_its_terms_read_as_offsets():
    home = stewart.Platform.default().home_pose
    surge = [0.01, 0, 0, 0, 0, 0]
    amplitude, frequency = [0, 0, 0, 0.002, 0, 0], [0, 0, 0, 0.5, 0, 0]
    got = scenario_trajectory(
        {
            "kind": "sum",
            "base_offset": [0, 0, 0.001, 0, 0, 0],
            "terms": [
                {"kind": "kane", "target_offset": surge},
                {"kind": "per_axis_sine", "amplitude": amplitude, "frequency": frequency},
            ],
        }
    )
    base = home + np.array([0, 0, 0.001, 0, 0, 0])
    kane = stewart.Trajectory.kane(np.zeros(6), surge, 0.0, 1.0)
    sine = stewart.Trajectory.per_axis_sine(amplitude, frequency, np.zeros(6), np.zeros(6))
    # The expected motion, composed by hand: base + kane + sine, coordinate by coordinate.
    for t in TIMES:
        k, s_ = kane.sample(t), sine.sample(t)
        pose, rate, accel = got.sample(t)
        np.testing.assert_allclose(pose, base + k[0] + s_[0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(rate, k[1] + s_[1], rtol=0, atol=1e-15)
        np.testing.assert_allclose(accel, k[2] + s_[2], rtol=0, atol=1e-13)


def test_a_sequence_follows_each_segment_from_its_switch_time():
    home = stewart.Platform.default().home_pose
    up = [0, 0, 0.01, 0, 0, 0]
    got = scenario_trajectory(
        {
            "kind": "sequence",
            "segments": [
                {"kind": "kane", "target_offset": up, "tf": 0.5},
                {"kind": "kane", "start_offset": up, "target_offset": [0] * 6, "t0": 0.5},
            ],
            "switch_times": [0.5],
        }
    )
    first = stewart.Trajectory.kane(home, home + up, 0.0, 0.5)
    second = stewart.Trajectory.kane(home + up, home, 0.5, 1.0)
    for t in TIMES:
        want = first.sample(t) if t < 0.5 else second.sample(t)
        for x, y in zip(got.sample(t), want, strict=True):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12, err_msg=f"t = {t}")


def test_per_axis_sine_and_hermite_take_their_keys():
    home = stewart.Platform.default().home_pose
    amplitude, frequency, phase = [0.01, 0, 0, 0, 0, 0.02], [1.0, 0, 0, 0, 0, 2.0], [0.3] * 6
    same_motion(
        scenario_trajectory(
            {
                "kind": "per_axis_sine",
                "amplitude": amplitude,
                "frequency": frequency,
                "phase": phase,
            }
        ),
        stewart.Trajectory.per_axis_sine(amplitude, frequency, phase, home),
    )
    times = [0.0, 0.4, 1.0]
    offsets = np.array([[0] * 6, [0, 0, 0.01, 0, 0, 0], [0.01, 0, 0.01, 0, 0, 0]])
    rates = np.array([[0] * 6, [0.01, 0, 0, 0, 0, 0], [0] * 6])
    got = scenario_trajectory(
        {
            "kind": "hermite",
            "times": times,
            "offsets": offsets.tolist(),
            "rates": rates.tolist(),
        }
    )
    # A Hermite spline meets the given poses and rates at its knots.
    for t, o, r in zip(times, offsets, rates, strict=True):
        pose, rate, _ = got.sample(t)
        np.testing.assert_allclose(pose, home + o, rtol=0, atol=1e-15)
        np.testing.assert_allclose(rate, r, rtol=0, atol=1e-12)


NESTED_ERRORS = [
    (
        {"kind": "sum", "terms": [{"kind": "per_axis_sine", "amplitude": [0.0] * 6}]},
        "`trajectory.terms[0].frequency`",
    ),
    (
        {"kind": "sum", "terms": [{"kind": "hold", "offset": [0] * 6}, {"kind": "spline"}]},
        "`trajectory.terms[1].kind`",
    ),
    ({"kind": "sum", "terms": {"kind": "hold"}}, "`trajectory.terms`"),
    ({"kind": "sum"}, "`trajectory.terms`"),
    (
        {
            "kind": "sequence",
            "segments": [{"kind": "hold", "offset": [0] * 6}, {"kind": "hold", "offset": [0] * 6}],
            "switch_times": [0.5, 1.0],
        },
        "`trajectory.switch_times`",
    ),
    (
        {"kind": "sequence", "segments": [{"kind": "hold", "offset": [0] * 6}]},
        "`trajectory.segments`",
    ),
    (
        {
            "kind": "hermite",
            "times": [0.0, 1.0],
            "offsets": [[0] * 6, [0] * 6],
        },
        "`trajectory.rates`",
    ),
    (
        {
            "kind": "sequence",
            "segments": [
                {"kind": "hold", "offset": [0] * 6},
                {"kind": "hold", "offset": [0.01, 0, 0, 0, 0, 0], "speed": 1},
            ],
            "switch_times": [0.5],
        },
        "`trajectory.segments[1].speed`",
    ),
]


@pytest.mark.parametrize(("table", "named"), NESTED_ERRORS, ids=[n for _, n in NESTED_ERRORS])
def test_errors_inside_terms_and_segments_name_their_place(table, named):
    with pytest.raises(ScenarioError) as err:
        scenario_trajectory(table)
    assert named in str(err.value)


def test_a_sequence_with_a_jump_is_refused_by_the_core_with_the_place():
    with pytest.raises(ScenarioError) as err:
        scenario_trajectory(
            {
                "kind": "sequence",
                "segments": [
                    {"kind": "hold", "offset": [0] * 6},
                    {"kind": "hold", "offset": [0.01, 0, 0, 0, 0, 0]},
                ],
                "switch_times": [0.5],
            }
        )
    assert "[trajectory]" in str(err.value)


def test_every_example_in_the_scenario_docs_parses():
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "scenarios.md").read_text()
    blocks = re.findall(r"```toml\n(.*?)```", text, re.S)
    assert len(blocks) >= 2
    for block in blocks:
        sc = parse_scenario(merged(MINIMAL, block))
        assert np.isfinite(sc.trajectory.sample(0.5)[0]).all()


OPEN_LOOP = """
[scenario]
duration = 0.2

[trajectory]
kind = "hold"
offset = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

[initial]
offset = [0.0, 0.0, 0.002, 0.0, 0.0, 0.0]

[controller]
kind = "open_loop"
file = "{file}"
"""


@pytest.mark.parametrize("suffix", [".npy", ".csv", ".txt"])
def test_an_open_loop_scenario_replays_a_recorded_run(tmp_path, suffix):
    """A PD+ run's recorded forces, saved to a file and named by an open_loop scenario, drive the
    same motion again (the controller no longer looks at the measurement)."""
    closed = parse_scenario(
        merged(
            OPEN_LOOP.format(file="x"), '[controller]\nkind = "pd_plus"\nkp = 4000.0\nkd = 150.0\n'
        )
    )
    ref = closed.run()
    table = tmp_path / f"forces{suffix}"
    if suffix == ".npy":
        np.save(table, ref.force)
    else:
        np.savetxt(table, ref.force, delimiter="," if suffix == ".csv" else " ", fmt="%.17e")
    sc = load_scenario(write_text(tmp_path, OPEN_LOOP.format(file=table.name)))
    assert sc.controller_kind == "open_loop" and sc.force_limit is None
    r = sc.run()
    assert r.completed
    np.testing.assert_allclose(r.q, ref.q, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(r.force[:-1], ref.force[:-1])


def test_a_bad_open_loop_table_is_refused_naming_the_file(tmp_path):
    missing = OPEN_LOOP.format(file="nowhere.npy")
    with pytest.raises(ScenarioError, match="controller.file"):
        load_scenario(write_text(tmp_path, missing))
    np.save(tmp_path / "short.npy", np.zeros((10, 6)))
    short = load_scenario(write_text(tmp_path, OPEN_LOOP.format(file="short.npy"), "s.toml"))
    with pytest.raises(stewart.StewartError, match="10 rows"):
        short.run()
    np.save(tmp_path / "wide.npy", np.zeros((300, 5)))
    with pytest.raises(ScenarioError, match="controller.file"):
        load_scenario(write_text(tmp_path, OPEN_LOOP.format(file="wide.npy"), "w.toml"))
    bad = np.zeros((300, 6))
    bad[7, 2] = np.nan
    np.save(tmp_path / "nan.npy", bad)
    with pytest.raises(ScenarioError, match="controller.file.*element 44.*NaN"):
        load_scenario(write_text(tmp_path, OPEN_LOOP.format(file="nan.npy"), "n.toml"))
    data = merged(OPEN_LOOP.format(file="x.npy"), "[controller]\nkp = 1.0\n")
    with pytest.raises(ScenarioError, match="controller.kp"):
        parse_scenario(data)
