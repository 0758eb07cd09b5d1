"""Trajectory kinds beyond the paper's: sums, sequences, per-axis sines, Hermite splines and
trajectories sampled from a Python function; and the sampled spline's rate at its first
sample. Derivatives are checked by central (inside) or one-sided (at span ends) differences."""

import math

import numpy as np
import pytest

import stewart

IDEAL = stewart.Platform.default().with_ideal_actuators()
HOME = IDEAL.home_pose
A = np.array([0.035, 0.03, 0.025, 0.08, 0.13, 0.17])  # Case 2's ramp rates


def central(traj, ts, h=1e-6):
    """(rate, accel) by central differences of pose and rate."""
    p_plus, r_plus, _ = traj.sample(ts + h)
    p_minus, r_minus, _ = traj.sample(ts - h)
    return (p_plus - p_minus) / (2 * h), (r_plus - r_minus) / (2 * h)


def assert_derivatives(traj, ts, rate_tol=1e-7, accel_tol=1e-5):
    _, rate, accel = traj.sample(ts)
    fd_rate, fd_accel = central(traj, ts)
    np.testing.assert_allclose(rate, fd_rate, atol=rate_tol)
    np.testing.assert_allclose(accel, fd_accel, atol=accel_tol)


def ramp_samples(n=101, dt=0.01):
    times = np.arange(n) * dt
    return times, HOME + np.outer(times, A)


def test_sampled_rate_at_the_first_sample_is_the_splines_right_derivative():
    times, poses = ramp_samples()
    traj = stewart.Trajectory.sampled(times, poses)
    x0, rate0, _ = traj.sample(0.0)
    h = 1e-6
    x1, _, _ = traj.sample(h)
    x2, _, _ = traj.sample(2 * h)
    # Second-order one-sided difference from the right.
    np.testing.assert_allclose(rate0, (4 * x1 - 3 * x0 - x2) / (2 * h), atol=1e-7)
    # A natural spline through a straight line is the line: the ramp's own rate.
    np.testing.assert_allclose(rate0, A, atol=1e-12)


def test_a_run_on_a_sampled_ramp_has_no_start_transient():
    times, poses = ramp_samples(201, 0.005)
    traj = stewart.Trajectory.sampled(times, poses)
    pdplus = stewart.Controller.pd_plus(4000.0, 150.0)
    r = stewart.simulate(IDEAL, traj, pdplus, 0.5)
    exact = stewart.simulate(IDEAL, stewart.Trajectory.ramp_sine(HOME, A, np.zeros(6)), pdplus, 0.5)
    # The run starts with the ramp's own twist, as on the exact ramp: the same tracking error
    # tick by tick (starting at rest gave an extra 2.6e-5 m transient).
    assert np.abs(r.error - exact.error).max() < 1e-11
    assert r.max_abs_error(0.0, 0.005) < 1e-8


def test_per_axis_sine_matches_its_formula_and_derivatives():
    amp = np.array([0.01, 0.02, 0.005, 0.05, 0.04, 0.1])
    freq = np.array([0.5, 1.0, 2.0, 0.25, 3.0, 0.0])
    phase = np.array([0.0, 0.3, -1.0, 2.0, 0.1, 0.7])
    traj = stewart.Trajectory.per_axis_sine(amp, freq, phase, offset=HOME)
    ts = np.linspace(0.0, 2.0, 37)
    pose, _, _ = traj.sample(ts)
    expected = HOME + amp * np.sin(2 * math.pi * np.outer(ts, freq) + phase)
    np.testing.assert_allclose(pose, expected, atol=1e-15)
    assert_derivatives(traj, ts[1:])
    # Scalars broadcast to the six coordinates; the offset defaults to the home pose.
    same = stewart.Trajectory.per_axis_sine(0.01, 1.0)
    np.testing.assert_allclose(same.sample(0.25)[0], HOME + 0.01, atol=1e-15)
    with pytest.raises(stewart.InputError, match="frequency"):
        stewart.Trajectory.per_axis_sine(0.01, -1.0)
    with pytest.raises(stewart.InputError, match="frequency"):
        stewart.Trajectory.per_axis_sine(0.01, 1e300)


def test_sums_add_poses_rates_and_accelerations():
    kane = stewart.Trajectory.kane(HOME, HOME + 0.02, 0.1, 0.9)
    sine = stewart.Trajectory.per_axis_sine(
        0.005, [1.0, 2.0, 0.5, 1.0, 1.5, 0.7], offset=np.zeros(6)
    )
    total = stewart.Trajectory.sum([kane, sine])
    ts = np.linspace(0.0, 1.2, 25)
    for a, b, s in zip(kane.sample(ts), sine.sample(ts), total.sample(ts), strict=True):
        np.testing.assert_array_equal(s, a + b)
    for a, b in zip((kane + sine).sample(ts), total.sample(ts), strict=True):
        np.testing.assert_array_equal(a, b)
    assert_derivatives(total, np.array([0.3, 0.75, 1.1]))
    with pytest.raises(stewart.InputError, match="terms"):
        stewart.Trajectory.sum([])
    with pytest.raises(stewart.InputError, match=r"terms\[1\]"):
        stewart.Trajectory.sum([kane, 3.0])


def test_sequences_switch_on_time_and_refuse_a_jump_in_pose():
    up = HOME + np.array([0.0, 0.0, 0.02, 0.0, 0.0, 0.1])
    first = stewart.Trajectory.kane(HOME, up, 0.0, 1.0)
    hold = stewart.Trajectory.hold(up)
    back = stewart.Trajectory.kane(up, HOME, 1.5, 2.5)
    seq = stewart.Trajectory.sequence([first, hold, back], [1.0, 1.5])
    for seg, ts in ((first, [0.0, 0.4, 0.999]), (hold, [1.0, 1.3]), (back, [1.5, 2.0, 3.0])):
        for a, b in zip(seq.sample(np.array(ts)), seg.sample(np.array(ts)), strict=True):
            np.testing.assert_array_equal(a, b)
    # The pose is continuous across the switches.
    for ts in (1.0, 1.5):
        before, _, _ = seq.sample(ts - 1e-9)
        after, _, _ = seq.sample(ts)
        assert np.abs(after - before).max() < 1e-8
    with pytest.raises(stewart.InputError, match=r"segments\[1\]"):
        stewart.Trajectory.sequence([first, stewart.Trajectory.hold(HOME)], [1.0])
    with pytest.raises(stewart.InputError, match="switch_times"):
        stewart.Trajectory.sequence([first, hold], [])
    with pytest.raises(stewart.InputError, match="switch_times"):
        stewart.Trajectory.sequence([first, hold, back], [1.5, 1.0])
    # A sequence runs: PD+ follows it through both switches.
    r = stewart.simulate(IDEAL, seq, stewart.Controller.pd_plus(4000.0, 150.0), 2.6)
    assert r.completed and r.max_abs_error() < 1e-5


@pytest.mark.parametrize("with_accels", [False, True])
def test_hermite_splines_meet_their_knots_with_the_given_derivatives(with_accels):
    exact = stewart.Trajectory.case2_printed()
    times = np.linspace(0.0, 1.0, 21)
    poses, rates, accels = exact.sample(times)
    traj = stewart.Trajectory.hermite(times, poses, rates, accels if with_accels else None)
    p, r, a = traj.sample(times)
    np.testing.assert_allclose(p, poses, atol=1e-15)
    np.testing.assert_allclose(r, rates, atol=1e-13)
    if with_accels:
        np.testing.assert_allclose(a, accels, atol=1e-11)
    inside = np.array([0.013, 0.26, 0.5001, 0.777, 0.99])
    assert_derivatives(traj, inside)
    err = np.abs(traj.sample(inside)[0] - exact.sample(inside)[0]).max()
    assert err < (1e-8 if with_accels else 1e-5)
    # Outside the span the end poses are held at rest.
    _, r_out, a_out = traj.sample(np.array([-0.5, 1.5]))
    np.testing.assert_array_equal(r_out, 0.0)
    np.testing.assert_array_equal(a_out, 0.0)


def test_hermite_refuses_mismatched_rows_naming_them():
    times = np.array([0.0, 0.5, 1.0])
    poses = np.tile(HOME, (3, 1))
    with pytest.raises(stewart.InputError, match="rates"):
        stewart.Trajectory.hermite(times, poses, np.zeros((2, 6)))
    with pytest.raises(stewart.InputError, match="accels"):
        stewart.Trajectory.hermite(times, poses, np.zeros((3, 6)), np.zeros((4, 6)))
    with pytest.raises(stewart.InputError, match="times"):
        stewart.Trajectory.hermite(times[::-1], poses, np.zeros((3, 6)))


def test_from_function_samples_once_on_the_tick_grid():
    calls = []

    def f(t):
        calls.append(t)
        return HOME + 0.01 * np.sin(2 * math.pi * t) * np.ones(6)

    traj = stewart.Trajectory.from_function(f, 0.5, 1000.0)
    np.testing.assert_allclose(calls, np.arange(501) / 1000.0, atol=0.0)
    n = len(calls)
    ts = np.arange(501) / 1000.0
    np.testing.assert_allclose(traj.sample(ts)[0], [f(t) for t in ts], atol=1e-15)
    del calls[n:]
    # The spline answers in between; the function is not called again by sampling or a run.
    traj.sample(np.linspace(0.0, 0.5, 7))
    stewart.simulate(IDEAL, traj, stewart.Controller.pd_plus(4000.0, 150.0), 0.5)
    assert len(calls) == n


def test_from_function_with_rates_and_accelerations_is_a_hermite_spline():
    exact = stewart.Trajectory.case2_printed()

    def f(t):
        return exact.sample(t)

    traj = stewart.Trajectory.from_function(f, 1.0, 50.0)
    inside = np.array([0.011, 0.37, 0.905])
    assert np.abs(traj.sample(inside)[0] - exact.sample(inside)[0]).max() < 1e-8
    # Rates and accelerations are the function's at the ticks, exactly.
    ticks = np.arange(51) / 50.0
    for got, want in zip(traj.sample(ticks)[1:], exact.sample(ticks)[1:], strict=True):
        np.testing.assert_allclose(got, want, atol=1e-11)


def test_from_function_refuses_bad_functions_and_grids():
    with pytest.raises(stewart.InputError, match="f"):
        stewart.Trajectory.from_function(3.0, 1.0)
    with pytest.raises(stewart.InputError, match=r"f\(0.5\)"):
        stewart.Trajectory.from_function(lambda t: HOME * (np.nan if t == 0.5 else 1.0), 1.0, 10)
    with pytest.raises(stewart.InputError, match="duration"):
        stewart.Trajectory.from_function(lambda t: HOME, 0.0105, 1000.0)
    with pytest.raises(stewart.InputError, match="rate"):
        stewart.Trajectory.from_function(lambda t: HOME, 1.0, -5.0)
    with pytest.raises(stewart.InputError, match=r"f\(0.1\)"):
        stewart.Trajectory.from_function(lambda t: HOME if t < 0.1 else (HOME, HOME), 1.0, 10)
    with pytest.raises(ZeroDivisionError):
        stewart.Trajectory.from_function(lambda t: 1 / 0, 1.0, 10)
