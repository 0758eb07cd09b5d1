"""A plant that is not the controller's model: the controller's own model, dry friction and end
stops in the plant, sensor timing, command delay and the drive's current limit.

Each test checks a property against an independent computation from the public API."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stewart

CASE2 = stewart.Trajectory.case2_printed()
IDEAL = stewart.Platform.default().with_ideal_actuators()
RATE = 1000.0
T = 1.0 / RATE


def pd_plus():
    return stewart.Controller.pd_plus(kp=4000.0, kd=150.0)


def with_legs(platform, **legs):
    d = platform.to_dict()
    d["legs"] = {**d["legs"], **legs}
    return stewart.Platform.from_dict(d)


def run(platform, duration=0.3, **kw):
    if platform is FRICTION:
        kw.setdefault("substeps", 2)  # the friction's explicit bound is 0.74 ms
    return stewart.simulate(platform, CASE2, kw.pop("controller", pd_plus()), duration, **kw)


# --- the controller's own model ---------------------------------------------------------------


@pytest.mark.parametrize(
    "platform,sensors",
    [
        (IDEAL, None),
        (stewart.Platform.default(), stewart.Sensors(length_noise=1e-6, seed=3)),
        (IDEAL, stewart.Sensors(quantization=1e-6, estimate_pose=True)),
    ],
)
def test_a_model_equal_to_the_plant_reproduces_the_run_bit_for_bit(platform, sensors):
    base = run(platform, 0.2, sensors=sensors)
    copy = stewart.Platform.from_dict(platform.to_dict())
    for model in (platform, copy):
        other = run(platform, 0.2, sensors=sensors, model=model)
        assert base.arrays.keys() == other.arrays.keys()
        for name, arr in base.arrays.items():
            assert np.array_equal(arr, other.arrays[name]), name


def loaded_plant():
    return IDEAL.with_payload(0.5, com=(0.02, 0.0, 0.03), inertia=np.diag([1e-3, 1e-3, 2e-3]))


def test_with_a_payload_only_in_the_plant_the_commands_are_the_models_law():
    plant = loaded_plant()
    kp, kd = 4000.0, 150.0
    r = run(plant, 0.3, model=IDEAL, controller=stewart.Controller.pd_plus(kp, kd))
    assert r.completed
    # PD+ rebuilt from the model's public terms at the measured state (the geometry is the
    # plant's, so the pose handed to the controller is the true one).
    for k in range(0, len(r), 37):
        pose, q, qd = r.pose[k], r.q_measured[k], r.qd_measured[k]
        ref = CASE2.joint_reference(IDEAL, r.time[k])
        e, ed = q - ref.q, qd - ref.qd
        u = (
            IDEAL.joint_mass_matrix(pose) @ ref.qdd
            + IDEAL.christoffel_product(pose, qd, ref.qd)
            + IDEAL.gravity_forces(pose)
            - kp * e
            - kd * ed
        )
        np.testing.assert_allclose(r.force[k], u, rtol=1e-9, atol=1e-9)
    # The commands differ from the loaded platform's own law: the model is not the plant.
    k = 100
    g_loaded = plant.gravity_forces(r.pose[k])
    assert np.abs(g_loaded - IDEAL.gravity_forces(r.pose[k])).max() > 0.5
    # The plant moves as the loaded platform: replaying the commands open loop on a plant of
    # the loaded platform (no model) gives the same states, bit for bit.
    replay = stewart.Plant(plant, control_rate=RATE)
    replay.reset(r.pose[0], r.twist[0])
    for k in range(len(r) - 1):
        replay.step(r.force[k])
        assert np.array_equal(replay.state.pose, r.pose[k + 1]), k
    # And not as the model: its own forward dynamics drifts away from the record.
    nominal = stewart.Plant(IDEAL, control_rate=RATE)
    nominal.reset(r.pose[0], r.twist[0])
    for k in range(100):
        nominal.step(r.force[k])
    assert np.abs(nominal.state.pose - r.pose[100]).max() > 1e-4


def test_the_plants_acceleration_is_the_payload_platforms_forward_dynamics():
    plant = loaded_plant()
    p = stewart.Plant(plant, control_rate=RATE, model=IDEAL, substeps=1)
    p.reset()
    u = IDEAL.gravity_forces(IDEAL.home_pose)
    # A fine control rate makes the one-step velocity change the acceleration.
    fine = stewart.Plant(plant, control_rate=1e5, model=IDEAL)
    fine.reset()
    fine.step(u)
    accel = fine.state.twist / 1e-5
    expected = plant.forward_dynamics(plant.home_pose, np.zeros(6), u)
    np.testing.assert_allclose(accel, expected, rtol=1e-3, atol=1e-6)
    assert p.model.to_dict() == IDEAL.to_dict()


def test_a_model_with_other_joints_gets_the_pose_from_its_own_forward_kinematics():
    d = IDEAL.to_dict()
    joints = np.asarray(d["geometry"]["base_joints"]) + 0.5e-3
    d["geometry"]["base_joints"] = joints.tolist()
    model = stewart.Platform.from_dict(d)
    plant = stewart.Plant(IDEAL, model=model)
    m = plant.measure()
    # The true pose is not handed over: the pose is FK of the measured legs on the model.
    assert not np.array_equal(m.pose, plant.state.pose)
    np.testing.assert_allclose(model.inverse_kinematics(m.pose), m.q, atol=1e-11)
    u = plant.control(pd_plus(), m, CASE2.joint_reference(model, 0.0))
    assert np.array_equal(u, pd_plus().update(m, CASE2.joint_reference(model, 0.0), model=model))
    r = run(IDEAL, 0.2, model=model)
    assert r.completed
    # Perfect leg tracking of the model's references leaves the platform off the desired pose.
    desired = CASE2.sample(r.time)[0]
    assert np.abs(r.pose[-1, :3] - desired[-1, :3]).max() > 1e-4


def test_controller_update_uses_the_given_model():
    plant = loaded_plant()
    m = stewart.Measurement(plant, plant.inverse_kinematics(plant.home_pose), np.zeros(6))
    ref = stewart.JointReference(m.q, np.zeros(6), np.zeros(6))
    c = stewart.Controller.pd_plus(100.0, 10.0)
    np.testing.assert_allclose(c.update(m, ref), plant.gravity_forces(m.pose), atol=1e-9)
    np.testing.assert_allclose(c.update(m, ref, model=IDEAL), IDEAL.gravity_forces(m.pose), 1e-9)


def test_a_broken_model_is_refused():
    d = IDEAL.to_dict()
    d["geometry"]["base_joints"] = d["geometry"]["base_joints"][:5]
    with pytest.raises(stewart.ParameterError, match="base_joints"):
        stewart.Platform.from_dict(d)


# --- dry friction -------------------------------------------------------------------------------

FRICTION = with_legs(IDEAL, coulomb_friction=0.5, static_friction=0.8, viscous_friction=0.3)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
def test_friction_dissipates_at_every_state(qd):
    qd = np.array(qd)
    assert qd @ FRICTION.friction_forces(qd) >= 0.0


def test_the_power_balance_with_friction_closes():
    r = run(FRICTION, 0.3)
    assert r.completed
    # dE/dt = q̇ᵀ u − c_v |q̇|² − q̇ᵀ f(q̇), integrated by the trapezoid rule over the ticks.
    qd = r.qd
    friction = np.einsum("ij,ij->i", qd, FRICTION.friction_forces(qd))
    # The held u_k acts over [t_k, t_k+1): pair it with the rates at both ends.
    p_in = np.einsum("ij,ij->i", qd[1:], r.force[:-1]) + np.einsum(
        "ij,ij->i", qd[:-1], r.force[:-1]
    )
    visc = 0.3 * (np.einsum("ij,ij->i", qd, qd))
    work = 0.5 * T * (p_in - (visc[1:] + visc[:-1]) - (friction[1:] + friction[:-1]))
    residual = np.diff(r.energy) - work
    lost = 0.5 * T * (friction[1:] + friction[:-1])
    assert lost.sum() > 1e-3  # the friction did work
    assert abs(residual.sum()) < 0.02 * lost.sum(), (residual.sum(), lost.sum())
    # Without the friction term the balance is off by the friction's work.
    assert abs((residual - lost).sum()) > 0.5 * lost.sum()


def test_pd_plus_lyapunov_never_increases_when_it_cancels_the_friction_it_knows():
    r = run(FRICTION, 0.3, continuous_control=True)
    v = r.lyapunov
    assert np.all(np.diff(v) <= 1e-9 * max(1.0, v.max())), np.diff(v).max()
    # A model that does not know the friction leaves an error the known one cancels.
    ignorant = run(
        FRICTION,
        0.3,
        continuous_control=True,
        model=with_legs(FRICTION, coulomb_friction=0.0, static_friction=0.0),
    )
    assert np.abs(ignorant.error).max() > 2 * np.abs(r.error).max()


def test_a_substep_too_long_for_the_friction_is_refused():
    stiff = with_legs(IDEAL, coulomb_friction=3.0, static_friction=3.5, friction_velocity=2e-4)
    with pytest.raises(stewart.ParameterError, match="friction_velocity"):
        stewart.Plant(stiff)
    stewart.Plant(stiff, substeps=40)


def test_friction_levels_out_of_order_are_refused():
    with pytest.raises(stewart.ParameterError, match="static_friction"):
        with_legs(IDEAL, coulomb_friction=1.0, static_friction=0.5)


# --- end stops ---------------------------------------------------------------------------------

STOPS = with_legs(IDEAL, end_stop_stiffness=2e4, end_stop_damping=20.0)


def falling(platform, ticks):
    """A plant with no command at all: the platform falls into its lower end stops."""
    p = stewart.Plant(platform, control_rate=RATE)
    p.reset()
    energies, depths = [], []
    lo, hi = platform.stroke
    for _ in range(ticks):
        q = p.state.q
        depth = np.maximum(lo - q, 0.0) + np.maximum(q - hi, 0.0)
        energies.append(p.energy()["total"])
        depths.append(depth)
        p.step(np.zeros(6))
    return p, np.array(energies), np.array(depths)


def test_a_run_driven_into_the_end_stops_survives_and_records_the_contacts():
    with pytest.raises(stewart.SimulationError):
        falling(IDEAL, 1000)
    p, energy, depth = falling(STOPS, 1000)
    contacts = p.contacts()
    assert contacts and all(c.kind == "end_stop_contact" for c in contacts)
    assert {c.leg for c in contacts} <= set(range(1, 7))
    assert all(c.depth < 0 for c in contacts)  # below L_min
    first = min(c.time for c in contacts)
    outside = np.argwhere(depth.max(axis=1) > 0)[0, 0]
    assert first == pytest.approx(outside * T)
    # The stops hold the platform: its weight over six springs bounds the depth at rest, and
    # the energy of the fall bounds it on the way in.
    stored = 0.5 * 2e4 * (depth**2).sum(axis=1)
    assert stored.max() <= energy[0] - energy.min() + 1e-9
    weight = (STOPS.to_dict()["platform"]["mass"] + 6 * 0.45) * 9.81
    assert depth[-1].max() < 2 * weight / 2e4
    # Energy (mechanism plus springs) never grows through a contact without input.
    total = energy + stored
    assert np.all(np.diff(total) <= 1e-6), np.diff(total).max()


def test_a_simulated_run_into_a_stop_returns_its_contacts():
    c = stewart.Controller.pd_gravity(kp=50.0, kd=5.0, force_limit=1.0)
    r = stewart.simulate(STOPS, CASE2, c, 0.5)
    assert r.completed
    assert r.contacts and r.contacts[0].kind == "end_stop_contact"


# --- sensors and timing --------------------------------------------------------------------------


def test_a_measurement_delay_shifts_the_record_by_exactly_the_delay():
    d = 3
    r = run(IDEAL, 0.1, sensors=stewart.Sensors(delay=d))
    q, qm = r.q, r.q_measured
    assert np.array_equal(qm[d:], q[:-d])
    assert np.array_equal(qm[:d], np.repeat(q[:1], d, axis=0))
    assert np.array_equal(r.qd_measured[d:], r.qd[:-d])


def test_dropouts_repeat_the_previous_sample():
    r = run(IDEAL, 0.3, sensors=stewart.Sensors(dropout=0.3, seed=5))
    q, qm = r.q, r.q_measured
    fresh = np.all(qm == q, axis=1)
    repeated = np.all(qm[1:] == qm[:-1], axis=1)
    assert np.all(fresh[1:] | repeated)
    assert fresh[0]
    assert 0.2 < 1 - fresh.mean() < 0.4
    again = run(IDEAL, 0.3, sensors=stewart.Sensors(dropout=0.3, seed=5))
    assert np.array_equal(again.q_measured, qm)


@pytest.mark.parametrize("cutoff", [None, 100.0])
def test_difference_rates_are_the_differences_of_the_recorded_lengths(cutoff):
    sensors = stewart.Sensors(quantization=1e-6, rate_source="difference", rate_cutoff=cutoff)
    r = run(IDEAL, 0.2, sensors=sensors)
    qm, rate = r.q_measured, r.qd_measured
    raw = (qm[1:] - qm[:-1]) / T
    assert np.array_equal(rate[0], np.zeros(6))
    if cutoff is None:
        assert np.array_equal(rate[1:], raw)
    else:
        a = 1 - np.exp(-2 * np.pi * cutoff * T)
        expected = np.zeros_like(rate)
        for k in range(1, len(rate)):
            expected[k] = expected[k - 1] + (raw[k - 1] - expected[k - 1]) * a
        np.testing.assert_allclose(rate, expected, rtol=1e-12, atol=1e-12)


def test_a_bias_is_added_to_the_measured_lengths():
    bias = np.array([1, -2, 3, -4, 5, -6]) * 1e-4
    p = stewart.Plant(IDEAL, sensors=stewart.Sensors(bias=bias))
    np.testing.assert_allclose(p.measure().q, p.state.q + bias, rtol=0, atol=1e-15)


def test_a_command_delay_holds_the_start_then_shifts_the_commands():
    d = 2
    r = run(IDEAL, 0.1, command_delay=d)
    replay = stewart.Plant(IDEAL, control_rate=RATE)
    replay.reset(r.pose[0], r.twist[0])
    hold = IDEAL.gravity_forces(r.pose[0])
    acting = [hold] * d + list(r.force[:-d])
    for k in range(len(r) - 1):
        replay.step(acting[k])
        assert np.array_equal(replay.state.pose, r.pose[k + 1]), k


def test_the_drive_clamps_its_current_reference_at_max_current():
    d = stewart.Platform.default().to_dict()
    d["actuator"]["max_current"] = 0.5
    limited = stewart.Platform.from_dict(d)
    p = stewart.Plant(limited)
    p.reset()
    for _ in range(3):
        p.step(np.full(6, 200.0))  # 2.5 A of reference
    assert np.abs(p.state.current).max() <= 0.5 * 1.02
    assert p.time_at_current_limit == pytest.approx(p.time, rel=1e-9)
    free = stewart.Plant(stewart.Platform.default())
    free.reset()
    for _ in range(3):
        free.step(np.full(6, 200.0))
    assert np.abs(free.state.current).max() > 1.0
    d["actuator"]["max_current"] = -1.0
    with pytest.raises(stewart.ParameterError, match="max_current"):
        stewart.Platform.from_dict(d)


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"delay": -1}, "delay"),
        ({"dropout": 1.0}, "dropout"),
        ({"dropout": -0.1}, "dropout"),
        ({"rate_source": "encoder"}, "rate_source"),
        ({"rate_cutoff": 10.0}, "rate_cutoff"),
        ({"rate_source": "difference", "rate_cutoff": -1.0}, "rate_cutoff"),
    ],
)
def test_bad_sensor_options_are_refused_by_name(kwargs, name):
    with pytest.raises(stewart.InputError, match=name):
        stewart.Sensors(**kwargs)


def test_a_negative_command_delay_is_refused():
    with pytest.raises(stewart.InputError, match="command_delay"):
        run(IDEAL, 0.01, command_delay=-1)
    with pytest.raises(stewart.InputError, match="command_delay"):
        stewart.Plant(IDEAL, command_delay=-2)


# --- scenarios ----------------------------------------------------------------------------------

SCENARIO = """
[scenario]
duration = 0.2
command_delay = 1

[platform]
ideal_actuators = true

[model]
platform = {{ mass = 1.2, inertia = [[0.0135, 0, 0], [0, 0.0135, 0], [0, 0, 0.027]] }}

[trajectory]
kind = "case2_printed"

[controller]
kind = "pd_plus"
kp = 4000.0
kd = 150.0

[sensors]
delay = 1
bias = 1e-5
rate_source = "difference"
rate_cutoff = 200.0
{extra}
"""


def test_a_scenario_with_a_model_and_sensor_timing_is_the_same_run_as_simulate(tmp_path):
    from stewart.scenarios import load_scenario

    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(extra=""))
    s = load_scenario(path)
    assert s.model is not None and s.model.to_dict()["platform"]["mass"] == 1.2
    r = s.run()
    model = s.model
    direct = stewart.simulate(
        IDEAL,
        CASE2,
        pd_plus(),
        0.2,
        model=model,
        command_delay=1,
        sensors=stewart.Sensors(delay=1, bias=1e-5, rate_source="difference", rate_cutoff=200.0),
    )
    for name, arr in direct.arrays.items():
        assert np.array_equal(arr, r.arrays[name]), name


@pytest.mark.parametrize(
    "old,new,key",
    [
        ("\ndelay = 1\n", "\ndelay = 1\ndropout = 1.5\n", "sensors.dropout"),
        ("\ndelay = 1\n", "\ndelay = -1\n", "sensors.delay"),
        ("command_delay = 1", "command_delay = -1", "scenario.command_delay"),
        ('rate_source = "difference"', 'rate_source = "encoder"', "rate_source"),
    ],
)
def test_bad_scenario_sensor_keys_are_refused_by_name(tmp_path, old, new, key):
    from stewart.scenarios import ScenarioError, load_scenario

    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(extra="").replace(old, new))
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        load_scenario(path)


def test_a_scenario_model_from_a_broken_file_is_refused(tmp_path):
    from stewart.scenarios import ScenarioError, load_scenario

    (tmp_path / "bad.toml").write_text("[geometry]\nbase_joints = [[0, 0, 0]]\n")
    lines = SCENARIO.format(extra="").splitlines()
    at = lines.index("[model]")
    lines[at + 1] = 'file = "bad.toml"'
    path = tmp_path / "s.toml"
    path.write_text("\n".join(lines))
    with pytest.raises(ScenarioError, match=r"model\.file.*base_joints"):
        load_scenario(path)


# --- the robustness study ------------------------------------------------------------------------


def test_the_robustness_study_finds_what_a_wrong_model_costs():
    from stewart import robustness as rb
    from stewart.report import robustness as rb_text

    rows = rb.study(duration=0.3, laws=("pd_plus", "computed_torque"))
    assert len(rows) == 2 * len(rb.CASES)
    by = {(r.law, r.case): r for r in rows}
    for law in ("pd_plus", "computed_torque"):
        nominal = by[(law, "nominal")]
        assert nominal.status == "completed"
        # A payload the model does not know costs tracking accuracy.
        assert by[(law, "payload")].joint_error > 10 * nominal.joint_error
        # A calibration error leaves the platform off the pose however well the legs track.
        assert by[(law, "base_joints")].position_error > 10 * nominal.position_error
        # Task-space errors: the nominal run starts on the reference.
        pos, ang = rb.task_errors(nominal.result, CASE2)
        assert pos[0] < 1e-12 and ang[0] < 1e-6
        assert pos.max() == pytest.approx(nominal.position_error)
    lines = rb_text.table(rows)
    assert len(lines) == 2 + len(rows)
    assert any("computed torque" in line for line in rb_text.summary(rows))


def test_the_cli_runs_a_scenario_with_a_model_and_sensor_timing(tmp_path, capsys):
    from stewart.cli import main

    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(extra=""))
    assert main(["run", str(path)]) == 0
    path.write_text(SCENARIO.format(extra="dropout = 2.0"))
    assert main(["run", str(path)]) == 2
    assert "sensors.dropout" in capsys.readouterr().err
