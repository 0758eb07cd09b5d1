"""What a result records beyond the plant's state (the desired and the controller's pose, the
run's metadata), the `Recorder` of a Python loop, the figures as returned `Figure`s drawn into
given axes, and the small accessors a loop needs (`Measurement.twist`, `Plant.disturbance`,
`Trajectory.description`)."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import stewart
from stewart.figures import plotting

IDEAL = stewart.Platform.default().with_ideal_actuators()
CASE2 = stewart.Trajectory.case2_printed()
HOME = IDEAL.home_pose
POSE = HOME + np.array([0.01, -0.005, 0.01, 0.05, -0.03, 0.1])


def pd_plus():
    return stewart.Controller.pd_plus(4000.0, 150.0)


@pytest.fixture(scope="module")
def runs():
    """Case 2 for 0.2 s with the true pose, and with the pose estimated from noisy legs."""
    noisy = stewart.Sensors(length_noise=1e-6, seed=4, estimate_pose=True)
    return {
        "true": stewart.simulate(IDEAL, CASE2, pd_plus(), 0.2),
        "estimated": stewart.simulate(IDEAL, CASE2, pd_plus(), 0.2, sensors=noisy),
    }


def test_pose_desired_is_the_trajectory_at_each_tick(runs):
    r = runs["true"]
    np.testing.assert_array_equal(r.pose_desired, CASE2.sample(r.time)[0])
    # The reference's legs are the inverse kinematics of that pose.
    np.testing.assert_allclose(IDEAL.inverse_kinematics(r.pose_desired), r.q_desired, atol=1e-15)


def test_pose_measured_is_the_true_pose_unless_it_is_estimated(runs):
    r = runs["true"]
    np.testing.assert_array_equal(r.pose_measured, r.pose)
    est = runs["estimated"]
    gap = np.abs(est.pose_measured - est.pose).max()
    assert 0 < gap < 1e-4  # micrometre leg noise: an estimate near, but not at, the truth
    # The estimate is the pose whose legs are the measured lengths.
    np.testing.assert_allclose(
        IDEAL.inverse_kinematics(est.pose_measured), est.q_measured, rtol=0, atol=1e-12
    )


def test_a_trajectory_description_rebuilds_the_same_trajectory():
    trajectories = [
        stewart.Trajectory.hold(POSE),
        stewart.Trajectory.kane(HOME, POSE, 0.1, 0.7),
        stewart.Trajectory.ramp_sine(HOME, np.full(6, 0.01), np.full(6, 0.002), omega=2.0),
        CASE2,
    ]
    t = np.linspace(0.0, 1.0, 23)
    for traj in trajectories:
        d = dict(traj.description)
        kind = d.pop("kind")
        again = getattr(stewart.Trajectory, kind)(**d)
        for a, b in zip(traj.sample(t), again.sample(t), strict=True):
            np.testing.assert_array_equal(a, b, err_msg=kind)
    assert stewart.Trajectory.sampled([0.0, 1.0], [HOME, POSE]).description == {"kind": "sampled"}


def test_ramp_sine_shows_its_default_omega_and_the_sign_of_b():
    sig = inspect.signature(stewart.Trajectory.ramp_sine)
    assert sig.parameters["omega"].default == np.pi
    # A +2 cm heave: b = -0.02 on z.
    traj = stewart.Trajectory.ramp_sine(HOME, np.zeros(6), [0, 0, -0.02, 0, 0, 0])
    assert traj.sample(0.5)[0][2] == pytest.approx(HOME[2] + 0.02, abs=1e-15)


def test_a_recorder_refuses_a_measurement_of_another_tick():
    plant = stewart.Plant(IDEAL)
    rec = stewart.Recorder(plant, trajectory=CASE2)
    m = plant.reset(CASE2.sample(0.0)[0])
    g = IDEAL.gravity_forces(m.pose)
    rec.record(m, g)
    plant.step(g)
    with pytest.raises(stewart.InputError, match="measurement"):
        rec.record(m, g)  # the old tick's measurement, after the step
    with pytest.raises(stewart.InputError, match="command"):
        rec.record(plant.measure(), np.zeros(5))
    r = rec.result()
    assert len(r) == 1 and np.isnan(r.lyapunov).all()
    no_trajectory = stewart.Recorder(plant)
    with pytest.raises(stewart.InputError, match="reference"):
        no_trajectory.record(plant.measure(), g)


def test_a_recorded_result_saves_and_plots_like_a_simulated_one(tmp_path):
    pytest.importorskip("matplotlib")
    plant = stewart.Plant(IDEAL, disturbance=stewart.Disturbance.step(0.01, 0.5))
    ctrl = pd_plus()
    rec = stewart.Recorder(plant, controller=ctrl, trajectory=CASE2, metadata={"rig": "bench 2"})
    m = plant.reset(CASE2.sample(0.0)[0])
    for _ in range(20):
        u = ctrl.update(m, CASE2.joint_reference(IDEAL, m.time))
        rec.record(m, u)
        m = plant.step(u)
    r = rec.result()
    assert r.metadata["rig"] == "bench 2"
    assert r.metadata["controller"]["kind"] == "pd_plus"
    np.testing.assert_array_equal(r.disturbance[r.time >= 0.01], 0.5)
    np.testing.assert_array_equal(r.disturbance[r.time < 0.01], 0.0)
    back = stewart.load(r.save(tmp_path / "rig.npz"))
    assert back.metadata == r.metadata
    fig = back.plot("platform_drawing", times=(0.0, 0.019))
    assert len(fig.axes) == 2


def test_each_figure_is_returned_and_drawn_into_given_axes(runs, tmp_path):
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    r = runs["true"]
    panels = {
        plotting.leg_lengths: 3,
        plotting.leg_speeds: 3,
        plotting.tracking_errors: 1,
        plotting.actuator_forces: 1,  # ideal actuators: forces only
        plotting.lyapunov_energy: 2,
    }
    for fn, n in panels.items():
        fig = fn(r)
        assert isinstance(fig, Figure) and len(fig.axes) == n, fn.__name__
        mine = Figure()
        axes = mine.subplots(n, 1, squeeze=False)[:, 0]
        assert fn(r, ax=axes[0] if n == 1 else axes) is mine
        assert all(ax.has_data() for ax in axes), fn.__name__
        with pytest.raises(ValueError, match="panel"):
            fn(r, ax=list(Figure().subplots(n + 1, 1)))
    one = Figure().subplots()
    assert plotting.error_comparison({"a": r}, ax=one) is one.figure
    path = tmp_path / "e.svg"
    assert isinstance(r.plot("tracking_errors", path=path), Figure)
    assert path.read_text().lstrip().startswith("<?xml")
    with pytest.raises(ValueError, match="leg_lengths"):
        r.plot("no_such_kind")


def test_measurement_twist_inverts_the_leg_rates_at_its_pose():
    twist = np.array([0.02, -0.01, 0.015, 0.2, -0.1, 0.3])
    m = stewart.Measurement(
        IDEAL, IDEAL.inverse_kinematics(POSE), IDEAL.leg_rates(POSE, twist), pose=POSE
    )
    np.testing.assert_allclose(m.twist, twist, rtol=1e-12, atol=1e-15)
    plant = stewart.Plant(IDEAL)
    m = plant.reset(POSE, twist)
    np.testing.assert_allclose(m.twist, plant.state.twist, rtol=1e-12, atol=1e-15)


def test_a_plant_gives_back_its_disturbance_and_sensors():
    d = stewart.Disturbance.step(0.25, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    plant = stewart.Plant(IDEAL, disturbance=d, sensors=stewart.Sensors(rate_noise=1e-3, seed=9))
    for t in (0.0, 0.2499, 0.25, 1.0):
        np.testing.assert_array_equal(plant.disturbance.at(t), d.at(t))
    assert (plant.sensors.rate_noise, plant.sensors.seed) == (1e-3, 9)
    np.testing.assert_array_equal(stewart.Plant(IDEAL).disturbance.at(5.0), np.zeros(6))


def test_no_signature_shows_an_unreadable_default():
    """help() and inspect show every default as a value (never `...`), and a named core
    default is never a copied literal: its parameter shows `None` and its docstring names
    the constant (`stewart.DEFAULT_KAPPA_MAX`, ...)."""
    named = {
        "kappa_max": "DEFAULT_KAPPA_MAX",
        "control_rate": "DEFAULT_CONTROL_RATE",
        "rate": "DEFAULT_CONTROL_RATE",
        "kappa_check_every": "DEFAULT_KAPPA_CHECK_EVERY",
        "tolerance": "DEFAULT_FK_TOLERANCE",
        "max_iterations": "DEFAULT_FK_MAX_ITERATIONS",
    }
    callables = [getattr(stewart._core, n) for n in ("simulate", "rotation_matrix")]
    for cls in (
        stewart.Platform,
        stewart.Plant,
        stewart.Trajectory,
        stewart.Controller,
        stewart.Measurement,
        stewart.Disturbance,
        stewart.Sensors,
        stewart.PlantVector,
        stewart.TaskVector,
    ):
        callables.append(cls)
        callables += [v for k, v in vars(cls).items() if callable(v) and not k.startswith("_")]
    checked = 0
    for fn in callables:
        try:
            sig = inspect.signature(fn)
        except (TypeError, ValueError):
            continue
        for p in sig.parameters.values():
            assert p.default is not Ellipsis, (fn, p.name)
            if p.name in named and p.default is not inspect.Parameter.empty:
                assert p.default is None, (fn, p.name, p.default)
                doc = getattr(fn, "__func__", fn).__doc__ or ""  # a staticmethod's own
                assert named[p.name] in doc, (fn, p.name)
                checked += 1
    # The run options' defaults (simulate, Case, Plant and the HIL server read them).
    defaults = stewart.RunOptions()
    for name in sorted(named.keys() & set(stewart.RunOptions.fields())):
        assert getattr(defaults, name) == getattr(stewart, named[name]), name
        checked += 1
    assert checked >= 10


def test_a_default_shown_as_none_is_the_named_constant():
    """`None` for a named default gives what the constant gives, bit for bit."""
    d = stewart
    q = IDEAL.inverse_kinematics(POSE)
    np.testing.assert_array_equal(
        IDEAL.forward_kinematics(q)[0],
        IDEAL.forward_kinematics(
            q,
            tolerance=d.DEFAULT_FK_TOLERANCE,
            max_iterations=d.DEFAULT_FK_MAX_ITERATIONS,
            kappa_max=d.DEFAULT_KAPPA_MAX,
        )[0],
    )
    np.testing.assert_array_equal(
        IDEAL.check_pose(POSE), IDEAL.check_pose(POSE, kappa_max=d.DEFAULT_KAPPA_MAX)
    )
    poses = np.stack([HOME, POSE])
    a, b = IDEAL.check_poses(poses), IDEAL.check_poses(poses, kappa_max=d.DEFAULT_KAPPA_MAX)
    np.testing.assert_array_equal(a.kappa_margin, b.kappa_margin)
    short = stewart.Trajectory.ramp_sine(HOME, np.zeros(6), [0, 0, 0.005, 0, 0, 0])
    a = IDEAL.check_trajectory(short, 0.1)
    b = IDEAL.check_trajectory(short, 0.1, d.DEFAULT_CONTROL_RATE, d.DEFAULT_KAPPA_MAX)
    assert (a.ticks, a.min_relative_margin) == (b.ticks, b.min_relative_margin)
    f = stewart.Trajectory.from_function(lambda t: HOME, 0.01)
    g = stewart.Trajectory.from_function(lambda t: HOME, 0.01, d.DEFAULT_CONTROL_RATE)
    t = np.linspace(0.0, 0.01, 7)
    np.testing.assert_array_equal(f.sample(t)[0], g.sample(t)[0])


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04 truncated", b"not an archive"])
def test_load_of_an_empty_or_broken_file_names_the_path(tmp_path, content):
    path = tmp_path / "empty.npz"
    path.write_bytes(content)
    with pytest.raises(stewart.InputError, match="invalid `path`.*empty.npz"):
        stewart.load(path)
    with pytest.raises(stewart.InputError, match="invalid `path`.*nowhere.npz"):
        stewart.load(tmp_path / "nowhere.npz")
