"""Rotations, inverse and forward kinematics, the Jacobian and trajectories (dynamics.md §1, §5).

Every expected value is either built independently here (rotations, leg vectors, finite
differences) or quoted from dynamics.md.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import stewart
from conftest import HOME, twists, workspace_poses

PLATFORM = stewart.Platform.default()

CASE1_TARGET = HOME + np.array([0.07, 0.06, 0.05, 0.0, 0.0, 0.0])
CASE1_ABSOLUTE_Z = np.array([0.07, 0.06, 0.05, 0.0, 0.0, 0.0])
CASE1_LEGS = np.array([0.2614, 0.2811, 0.2947, 0.2658, 0.2933, 0.3025])  # dynamics.md §5
CASE2_A = np.array([0.035, 0.03, 0.025, 0.08, 0.13, 0.17])
CASE2_B = np.array([0.01, 0.01, 0.01, 0.03, 0.04, 0.05])


# --- independent reference implementations -------------------------------------------------


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(b: float) -> np.ndarray:
    c, s = math.cos(b), math.sin(b)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(g: float) -> np.ndarray:
    c, s = math.cos(g), math.sin(g)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def zyx(eta: np.ndarray) -> np.ndarray:
    return rot_z(eta[2]) @ rot_y(eta[1]) @ rot_x(eta[0])


def skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def vee(s: np.ndarray) -> np.ndarray:
    return np.array([s[2, 1] - s[1, 2], s[0, 2] - s[2, 0], s[1, 0] - s[0, 1]]) / 2.0


def exp_so3(phi: np.ndarray) -> np.ndarray:
    """Rodrigues' formula."""
    theta = float(np.linalg.norm(phi))
    k = skew(phi)
    if theta < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + math.sin(theta) / theta * k + (1.0 - math.cos(theta)) / theta**2 * k @ k


def pose_of(position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    return np.concatenate([position, stewart.euler_angles(rotation)])


def leg_vectors(platform: stewart.Platform, pose: np.ndarray) -> np.ndarray:
    """`l_i = R p_i + P − b_i` (model.md §2), one row per leg."""
    r = zyx(pose[3:])
    return platform.platform_joints @ r.T + pose[:3] - platform.base_joints


def along(pose: np.ndarray, twist: np.ndarray, accel: np.ndarray, s: float) -> np.ndarray:
    """The pose at time `s` of a motion through `pose` with this twist and acceleration at 0.

    `P(s) = P + s v + s²/2 v̇` and `R(s) = exp([s w + s²/2 ẇ]×) R`, so that at s = 0 the
    twist is `[v; w]` and its derivative `[v̇; ẇ]`, both in B.
    """
    p = pose[:3] + s * twist[:3] + 0.5 * s * s * accel[:3]
    r = exp_so3(s * twist[3:] + 0.5 * s * s * accel[3:]) @ zyx(pose[3:])
    return pose_of(p, r)


def _vec(half_width: float, n: int) -> st.SearchStrategy[np.ndarray]:
    element = st.floats(-half_width, half_width, allow_nan=False, allow_infinity=False)
    return st.lists(element, min_size=n, max_size=n).map(np.array)


euler_triples = st.tuples(st.floats(-3.1, 3.1), st.floats(-1.5, 1.5), st.floats(-3.1, 3.1)).map(
    np.array
)
task_accelerations = st.tuples(_vec(2.0, 3), _vec(10.0, 3)).map(np.concatenate)


# --- rotations -------------------------------------------------------------------------------


@given(euler_triples)
def test_rotation_matrix_is_orthonormal_with_unit_determinant_and_equals_rz_ry_rx(eta):
    r = stewart.rotation_matrix(eta)
    assert r.shape == (3, 3)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-14)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(r, zyx(eta), atol=1e-15)


@given(euler_triples)
def test_euler_angles_recover_the_angles_that_built_the_rotation(eta):
    back = stewart.euler_angles(stewart.rotation_matrix(eta))
    np.testing.assert_allclose(back, eta, atol=1e-10)


@given(euler_triples, _vec(2.0, 3))
def test_euler_rate_conversions_invert_each_other(eta, rates):
    w = stewart.euler_rates_to_angular_velocity(eta, rates)
    np.testing.assert_allclose(stewart.angular_velocity_to_euler_rates(eta, w), rates, atol=1e-10)


@given(euler_triples, _vec(2.0, 3))
def test_angular_velocity_of_euler_rates_is_the_derivative_of_the_rotation(eta, rates):
    # [w]× = Ṙ Rᵀ with w in B, by a central difference of R(η + s η̇).
    h = 1e-6
    r_dot = (zyx(eta + h * rates) - zyx(eta - h * rates)) / (2 * h)
    w = vee(r_dot @ zyx(eta).T)
    np.testing.assert_allclose(stewart.euler_rates_to_angular_velocity(eta, rates), w, atol=1e-8)


def test_euler_rates_are_refused_at_ninety_degrees_of_pitch():
    with pytest.raises(stewart.SingularityError, match="pitch"):
        stewart.angular_velocity_to_euler_rates([0.1, math.pi / 2, 0.2], [0.0, 0.0, 1.0])


# --- geometry and inverse kinematics -----------------------------------------------------------


def test_default_geometry_has_the_joint_angles_and_radii_of_model_md():
    a_p = 9.134712
    base = PLATFORM.base_joints
    plat = PLATFORM.platform_joints
    angle = lambda xy: np.degrees(np.arctan2(xy[:, 1], xy[:, 0])) % 360.0  # noqa: E731
    np.testing.assert_allclose(angle(base), [350, 10, 110, 130, 230, 250], atol=1e-9)
    np.testing.assert_allclose(
        angle(plat), [300 + a_p, 60 - a_p, 60 + a_p, 180 - a_p, 180 + a_p, 300 - a_p], atol=1e-5
    )
    np.testing.assert_allclose(np.linalg.norm(base, axis=1), 0.10, rtol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(plat, axis=1), 0.08, rtol=1e-14)
    np.testing.assert_array_equal(base[:, 2], 0.0)
    np.testing.assert_array_equal(plat[:, 2], 0.0)
    assert PLATFORM.platform_radius == pytest.approx(0.08, rel=1e-14)
    np.testing.assert_array_equal(PLATFORM.home_pose, HOME)


def test_every_leg_is_0_22_m_long_at_home():
    np.testing.assert_allclose(PLATFORM.inverse_kinematics(HOME), 0.22, atol=1e-12)


@given(workspace_poses)
def test_leg_vectors_and_lengths_are_r_p_plus_p_minus_b(pose):
    expected = leg_vectors(PLATFORM, pose)
    np.testing.assert_allclose(PLATFORM.leg_vectors(pose), expected, atol=1e-15)
    np.testing.assert_allclose(
        PLATFORM.inverse_kinematics(pose), np.linalg.norm(expected, axis=1), atol=1e-15
    )


@given(st.lists(workspace_poses, min_size=1, max_size=8))
def test_batched_inverse_kinematics_and_jacobian_equal_a_loop_of_single_calls(poses):
    batch = np.array(poses)
    lengths = PLATFORM.inverse_kinematics(batch)
    jacobians = PLATFORM.jacobian(batch)
    assert lengths.shape == (len(poses), 6)
    assert jacobians.shape == (len(poses), 6, 6)
    for k, pose in enumerate(poses):
        np.testing.assert_array_equal(lengths[k], PLATFORM.inverse_kinematics(pose))
        np.testing.assert_array_equal(jacobians[k], PLATFORM.jacobian(pose))


@given(workspace_poses, twists)
def test_jacobian_times_a_twist_is_the_central_difference_of_leg_lengths(pose, twist):
    eps = 1e-6
    zero = np.zeros(6)
    plus = PLATFORM.inverse_kinematics(along(pose, twist, zero, eps))
    minus = PLATFORM.inverse_kinematics(along(pose, twist, zero, -eps))
    difference = (plus - minus) / (2 * eps)
    rates = PLATFORM.jacobian(pose) @ twist
    scale = max(float(np.abs(rates).max()), 1e-3)
    assert np.abs(difference - rates).max() <= 1e-7 * scale
    np.testing.assert_allclose(PLATFORM.leg_rates(pose, twist), rates, rtol=1e-13, atol=1e-16)


@given(workspace_poses, twists, task_accelerations)
def test_leg_accelerations_are_the_second_difference_of_leg_lengths(pose, twist, accel):
    h = 1e-4
    lengths = [PLATFORM.inverse_kinematics(along(pose, twist, accel, s)) for s in (-h, 0.0, h)]
    difference = (lengths[2] - 2 * lengths[1] + lengths[0]) / h**2
    expected = PLATFORM.leg_accelerations(pose, twist, accel)
    scale = max(float(np.abs(expected).max()), 1e-2)
    assert np.abs(difference - expected).max() <= 1e-5 * scale


def test_leg_accelerations_include_the_velocity_product_term():
    # At zero acceleration a pure rotation still lengthens the legs at a nonzero rate of change.
    twist = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    jdot_t = PLATFORM.leg_accelerations(HOME, twist, np.zeros(6))
    assert np.abs(jdot_t).max() > 1e-3


# --- forward kinematics ---------------------------------------------------------------------


@given(workspace_poses)
def test_forward_kinematics_inverts_inverse_kinematics_from_a_cold_start_at_home(pose):
    lengths = PLATFORM.inverse_kinematics(pose)
    found, converged, iterations, residual = PLATFORM.forward_kinematics(lengths)
    assert converged
    assert iterations <= 6
    assert residual < 1e-12
    np.testing.assert_allclose(found, pose, atol=1e-10)


def test_forward_kinematics_warm_started_along_case_2_takes_one_iteration_per_millisecond():
    dt = 1e-3
    times = np.arange(0.0, 1.0, dt)
    poses, twist, _ = stewart.Trajectory.case2_printed().task(times)
    advanced_guess, previous_guess = HOME, HOME
    advanced, previous = [], []
    for k in range(len(times)):
        lengths = PLATFORM.inverse_kinematics(poses[k])
        found, converged, iterations, _ = PLATFORM.forward_kinematics(lengths, advanced_guess)
        assert converged
        advanced.append(iterations)
        # The previous pose advanced by the previous twist (dynamics.md §1.5).
        r = exp_so3(dt * twist[k, 3:]) @ zyx(found[3:])
        advanced_guess = pose_of(found[:3] + dt * twist[k, :3], r)
        previous_guess, converged, iterations, _ = PLATFORM.forward_kinematics(
            lengths, previous_guess
        )
        assert converged
        previous.append(iterations)
    assert set(advanced[1:]) == {1}
    assert max(previous[1:]) == 2


def test_forward_kinematics_refuses_leg_lengths_that_no_pose_can_have():
    lengths = np.array([0.05, 0.40, 0.22, 0.22, 0.22, 0.22])
    # Legs 1 and 2 cannot close: |L2 − L1| ≤ |b1 − b2| + |p1 − p2| for any pose.
    b, p = PLATFORM.base_joints, PLATFORM.platform_joints
    assert lengths[1] - lengths[0] > np.linalg.norm(b[0] - b[1]) + np.linalg.norm(p[0] - p[1])
    with pytest.raises(stewart.ConvergenceError, match="did not converge"):
        PLATFORM.forward_kinematics(lengths)
    pose, converged, iterations, residual = PLATFORM.forward_kinematics(
        lengths, raise_on_failure=False
    )
    assert not converged
    assert pose.shape == (6,)
    assert 0 <= iterations <= 20
    assert residual > 1e-12


def test_forward_kinematics_reports_the_iteration_limit_instead_of_hiding_it():
    lengths = PLATFORM.inverse_kinematics(HOME + np.array([0.02, 0.0, 0.01, 0.1, 0.0, 0.0]))
    _, converged, iterations, residual = PLATFORM.forward_kinematics(
        lengths, max_iterations=1, raise_on_failure=False
    )
    assert (converged, iterations) == (False, 1)
    assert residual > 1e-12
    with pytest.raises(stewart.ConvergenceError):
        PLATFORM.forward_kinematics(lengths, max_iterations=1)


# --- singularity measure and stroke ------------------------------------------------------------


def test_condition_number_is_4_54_at_home_and_6_28_at_the_case_1_target():
    assert PLATFORM.condition_number(HOME) == pytest.approx(4.54, abs=5e-3)
    assert PLATFORM.condition_number(CASE1_TARGET) == pytest.approx(6.28, abs=5e-3)
    assert np.linalg.cond(PLATFORM.jacobian(HOME)) == pytest.approx(40.1, abs=0.05)


@given(workspace_poses)
def test_condition_number_is_that_of_the_jacobian_scaled_by_the_platform_radius(pose):
    scale = np.diag([1.0, 1.0, 1.0] + [1.0 / PLATFORM.platform_radius] * 3)
    expected = np.linalg.cond(PLATFORM.jacobian(pose) @ scale)
    assert PLATFORM.condition_number(pose) == pytest.approx(expected, rel=1e-9)


def test_case_1_target_has_the_leg_lengths_of_dynamics_md_within_the_stroke():
    lengths = PLATFORM.inverse_kinematics(CASE1_TARGET)
    np.testing.assert_allclose(lengths, CASE1_LEGS, atol=5e-5)
    assert PLATFORM.stroke_violations(lengths) == []
    np.testing.assert_allclose(PLATFORM.check_pose(CASE1_TARGET), lengths, rtol=1e-15)
    low, high = PLATFORM.stroke
    assert high >= 0.303 and low < lengths.min()


def test_case_1_read_as_an_absolute_z_is_refused_as_unreachable():
    lengths = PLATFORM.inverse_kinematics(CASE1_ABSOLUTE_Z)
    assert lengths.min() == pytest.approx(0.057, abs=5e-4)
    assert lengths.max() == pytest.approx(0.162, abs=5e-4)
    low, _ = PLATFORM.stroke
    violations = PLATFORM.stroke_violations(lengths)
    assert [v[0] for v in violations] == [1, 2, 3, 4, 5, 6]
    for leg, length, excess in violations:
        assert length == lengths[leg - 1]
        assert excess == pytest.approx(length - low, abs=1e-15)
        assert excess < 0
    with pytest.raises(stewart.UnreachablePoseError, match="leg 1"):
        PLATFORM.check_pose(CASE1_ABSOLUTE_Z)


def test_stroke_violations_report_leg_number_length_and_signed_excess():
    low, high = PLATFORM.stroke
    lengths = np.array([0.22, high + 0.01, low, high, low - 0.02, 0.22])
    violations = PLATFORM.stroke_violations(lengths)
    assert [(leg, length) for leg, length, _ in violations] == [(2, high + 0.01), (5, low - 0.02)]
    assert violations[0][2] == pytest.approx(0.01, abs=1e-15)
    assert violations[1][2] == pytest.approx(-0.02, abs=1e-15)


def test_check_pose_names_the_one_leg_that_leaves_a_shorter_stroke():
    params = PLATFORM.to_dict()
    params["legs"]["stroke"] = [0.18, 0.30]
    short = stewart.Platform.from_dict(params)
    with pytest.raises(stewart.UnreachablePoseError, match="leg 6"):
        short.check_pose(CASE1_TARGET)


def test_check_pose_refuses_a_pose_beyond_kappa_max():
    with pytest.raises(stewart.SingularityError, match="condition number"):
        PLATFORM.check_pose(HOME, kappa_max=4.0)
    np.testing.assert_allclose(PLATFORM.check_pose(HOME, kappa_max=5.0), 0.22, atol=1e-12)


# --- trajectories ----------------------------------------------------------------------------


kane_cases = st.tuples(workspace_poses, workspace_poses, st.floats(-1.0, 1.0), st.floats(0.2, 3.0))


@given(kane_cases)
def test_kane_transition_starts_and_ends_at_rest_at_its_end_poses(case):
    start, end, t0, duration = case
    tf = t0 + duration
    trajectory = stewart.Trajectory.kane(start, end, t0, tf)
    for t, pose in ((t0 - 0.5, start), (t0, start), (tf, end), (tf + 0.5, end)):
        x, rate, accel = trajectory.sample(t)
        np.testing.assert_allclose(x, pose, atol=1e-15)
        np.testing.assert_array_equal(rate, 0.0)
        np.testing.assert_array_equal(accel, 0.0)


@given(kane_cases)
def test_kane_transition_peaks_in_speed_at_half_time_and_in_acceleration_at_a_quarter(case):
    start, end, t0, duration = case
    trajectory = stewart.Trajectory.kane(start, end, t0, t0 + duration)
    delta = end - start
    x, rate, _ = trajectory.sample(t0 + duration / 2)
    np.testing.assert_allclose(x, start + delta / 2, atol=1e-14)
    np.testing.assert_allclose(rate, 2 * delta / duration, atol=1e-13)
    _, _, accel = trajectory.sample(t0 + duration / 4)
    np.testing.assert_allclose(accel, 2 * math.pi * delta / duration**2, rtol=1e-12, atol=1e-12)


def _assert_derivatives_match_differences(trajectory, times, h=1e-6):
    pose, rate, accel = trajectory.sample(times)
    pose_p, rate_p, _ = trajectory.sample(times + h)
    pose_m, rate_m, _ = trajectory.sample(times - h)
    rate_scale = max(float(np.abs(rate).max()), 1e-3)
    accel_scale = max(float(np.abs(accel).max()), 1e-3)
    assert np.abs((pose_p - pose_m) / (2 * h) - rate).max() <= 1e-6 * rate_scale
    assert np.abs((rate_p - rate_m) / (2 * h) - accel).max() <= 1e-5 * accel_scale


@given(kane_cases)
def test_kane_transition_rates_and_accelerations_are_derivatives_of_its_poses(case):
    start, end, t0, duration = case
    trajectory = stewart.Trajectory.kane(start, end, t0, t0 + duration)
    times = t0 + duration * np.linspace(0.01, 0.99, 25)
    _assert_derivatives_match_differences(trajectory, times)


def test_batched_sampling_equals_a_loop_of_single_samples():
    trajectory = stewart.Trajectory.case2_kane()
    times = np.linspace(-0.5, 2.5, 13)
    batch = trajectory.sample(times)
    for k, t in enumerate(times):
        for whole, single in zip(batch, trajectory.sample(float(t)), strict=True):
            np.testing.assert_array_equal(whole[k], single)


def test_case_2_printed_law_differs_from_the_exact_kane_law_only_by_the_rounded_sine():
    printed = stewart.Trajectory.case2_printed()
    exact = stewart.Trajectory.case2_kane()
    times = np.linspace(0.0, 2.0, 41)
    s = np.sin(math.pi * times)[:, None]
    c = np.cos(math.pi * times)[:, None]
    k = CASE2_A / math.pi - CASE2_B  # exact sine coefficient Δ/2π = A/π minus the printed B
    pp, rp, ap = printed.sample(times)
    pk, rk, ak = exact.sample(times)
    np.testing.assert_allclose(pp - pk, k * s, atol=1e-14)
    np.testing.assert_allclose(rp - rk, k * math.pi * c, atol=1e-14)
    np.testing.assert_allclose(ap - ak, -k * math.pi**2 * s, atol=1e-13)


def test_case_2_printed_law_starts_moving_and_the_exact_law_peaks_at_one_second():
    printed = stewart.Trajectory.case2_printed()
    x, rate, accel = printed.sample(0.0)
    np.testing.assert_allclose(x, HOME, atol=1e-15)
    quoted = [3.6e-3, -1.4e-3, -6.4e-3, -1.4e-2, 4.3e-3, 1.3e-2]  # two significant figures
    assert [float(f"{r:.1e}") for r in rate] == quoted
    np.testing.assert_allclose(accel, 0.0, atol=1e-15)
    exact = stewart.Trajectory.case2_kane()
    np.testing.assert_allclose(
        2 * CASE2_A / (2 * math.pi), [0.0111, 0.0095, 0.0080, 0.0255, 0.0414, 0.0541], atol=5e-5
    )
    _, rate, _ = exact.sample(1.0)
    np.testing.assert_allclose(rate, 2 * CASE2_A, rtol=1e-14)  # peak speed 2Δ/T with Δ = 2A
    x, rate, _ = exact.sample(2.0)
    np.testing.assert_allclose(x, HOME + 2 * CASE2_A, atol=1e-15)
    np.testing.assert_array_equal(rate, 0.0)


def test_ramp_sine_is_the_law_of_its_coefficients():
    base, a, b, omega = HOME, CASE2_A, CASE2_B, 2.5
    trajectory = stewart.Trajectory.ramp_sine(base, a, b, omega)
    t = 0.7
    x, rate, accel = trajectory.sample(t)
    np.testing.assert_allclose(x, base + a * t - b * math.sin(omega * t), atol=1e-15)
    np.testing.assert_allclose(rate, a - b * omega * math.cos(omega * t), atol=1e-15)
    np.testing.assert_allclose(accel, b * omega**2 * math.sin(omega * t), atol=1e-14)


def test_hold_is_a_constant_pose_at_rest():
    trajectory = stewart.Trajectory.hold(CASE1_TARGET)
    for t in (-1.0, 0.0, 3.0):
        x, rate, accel = trajectory.sample(t)
        np.testing.assert_array_equal(x, CASE1_TARGET)
        np.testing.assert_array_equal(rate, 0.0)
        np.testing.assert_array_equal(accel, 0.0)


@given(st.lists(st.floats(0.05, 1.0), min_size=2, max_size=8), workspace_poses, twists)
def test_sampled_trajectory_passes_through_its_samples_and_reproduces_a_straight_line(
    steps, start, slope
):
    times = np.concatenate([[0.0], np.cumsum(steps)])
    poses = start + times[:, None] * slope
    trajectory = stewart.Trajectory.sampled(times, poses)
    x, _, _ = trajectory.sample(times)
    np.testing.assert_allclose(x, poses, atol=1e-13)
    # A natural cubic spline through points on a line is that line.
    inside = times[0] + (times[-1] - times[0]) * np.linspace(0.003, 0.997, 17)
    x, rate, accel = trajectory.sample(inside)
    np.testing.assert_allclose(x, start + inside[:, None] * slope, atol=1e-12)
    np.testing.assert_allclose(rate, np.broadcast_to(slope, rate.shape), atol=1e-11)
    np.testing.assert_allclose(accel, 0.0, atol=1e-9)


def test_sampled_trajectory_holds_its_end_poses_outside_the_sampled_span():
    times = np.array([0.0, 0.5, 1.0, 2.0])
    poses = HOME + np.outer([0.0, 0.01, -0.01, 0.005], np.ones(6))
    trajectory = stewart.Trajectory.sampled(times, poses)
    for t, pose in ((-1.0, poses[0]), (-1e-9, poses[0]), (2.0 + 1e-9, poses[-1]), (5.0, poses[-1])):
        x, rate, accel = trajectory.sample(t)
        np.testing.assert_allclose(x, pose, atol=1e-15)
        np.testing.assert_array_equal(rate, 0.0)
        np.testing.assert_array_equal(accel, 0.0)
    # The end times belong to the span: the spline's one-sided rates there, not rest.
    for t, side in ((0.0, 1.0), (2.0, -1.0)):
        x, rate, _ = trajectory.sample(t)
        h = 1e-7
        x_h, _, _ = trajectory.sample(t + side * h)
        np.testing.assert_allclose(rate, side * (x_h - x) / h, atol=1e-6)
        assert np.abs(rate).max() > 1e-3


def test_sampled_trajectory_of_a_smooth_motion_converges_to_it_with_exact_derivatives():
    # sin has zero curvature at 0 and π, so the natural end conditions are exact there.
    times = np.linspace(0.0, math.pi, 50)
    amplitude = np.array([0.01, 0.02, 0.015, 0.1, 0.05, 0.12])
    trajectory = stewart.Trajectory.sampled(times, HOME + np.outer(np.sin(times), amplitude))
    inside = np.linspace(0.05, math.pi - 0.05, 101)
    x, rate, accel = trajectory.sample(inside)
    np.testing.assert_allclose(x, HOME + np.outer(np.sin(inside), amplitude), atol=1e-7)
    np.testing.assert_allclose(rate, np.outer(np.cos(inside), amplitude), atol=1e-5)
    np.testing.assert_allclose(accel, -np.outer(np.sin(inside), amplitude), atol=1e-3)
    off_knots = inside[np.abs(np.subtract.outer(inside, times)).min(axis=1) > 1e-4]
    _assert_derivatives_match_differences(trajectory, off_knots)


def test_task_twist_is_the_angular_velocity_of_the_sampled_euler_angles():
    trajectory = stewart.Trajectory.case2_printed()
    h = 1e-6
    for t in (0.0, 0.3, 0.77, 1.0):
        pose, twist, accel = trajectory.task(t)
        x, rate, _ = trajectory.sample(t)
        np.testing.assert_array_equal(pose, x)
        np.testing.assert_allclose(twist[:3], rate[:3], rtol=1e-15)
        r_dot = (zyx(trajectory.sample(t + h)[0][3:]) - zyx(trajectory.sample(t - h)[0][3:])) / (
            2 * h
        )
        np.testing.assert_allclose(twist[3:], vee(r_dot @ zyx(pose[3:]).T), atol=1e-9)
        w_dot = (trajectory.task(t + h)[1] - trajectory.task(t - h)[1]) / (2 * h)
        np.testing.assert_allclose(accel, w_dot, atol=1e-8)


@pytest.mark.parametrize(
    "trajectory",
    [
        stewart.Trajectory.case2_printed(),
        stewart.Trajectory.kane(HOME, CASE1_TARGET, 0.0, 1.5),
    ],
    ids=["case2_printed", "kane_to_case1"],
)
def test_joint_references_are_leg_lengths_rates_and_accelerations_of_the_trajectory(trajectory):
    h = 1e-5
    times = np.linspace(0.05, 1.0, 20)
    q, qd, qdd = trajectory.joint_references(PLATFORM, times)
    poses, twist, _ = trajectory.task(times)
    np.testing.assert_allclose(q, PLATFORM.inverse_kinematics(poses), atol=1e-15)
    np.testing.assert_allclose(qd, np.einsum("nij,nj->ni", PLATFORM.jacobian(poses), twist))
    q_p, qd_p, _ = trajectory.joint_references(PLATFORM, times + h)
    q_m, qd_m, _ = trajectory.joint_references(PLATFORM, times - h)
    np.testing.assert_allclose((q_p - q_m) / (2 * h), qd, atol=1e-9)
    np.testing.assert_allclose((qd_p - qd_m) / (2 * h), qdd, atol=1e-7)
    single = trajectory.joint_reference(PLATFORM, float(times[7]))
    np.testing.assert_array_equal(single.q, q[7])
    np.testing.assert_array_equal(single.qd, qd[7])
    np.testing.assert_array_equal(single.qdd, qdd[7])


def test_case_2_desired_leg_motion_matches_the_reference_values_of_dynamics_md():
    trajectory = stewart.Trajectory.case2_printed()
    times = np.linspace(0.0, 1.0, 1001)
    q, qd, qdd = trajectory.joint_references(PLATFORM, times)
    np.testing.assert_allclose(qd[-1], [0.030, 0.071, 0.076, 0.076, 0.089, 0.084], atol=1.5e-3)
    np.testing.assert_array_equal(np.argmax(np.abs(qd), axis=0), len(times) - 1)
    np.testing.assert_allclose(qd[600], [0.002, 0.038, 0.043, 0.041, 0.051, 0.047], atol=1.5e-3)
    assert np.all((qd[0] > -0.0085) & (qd[0] < -0.0035))
    assert q.min() == pytest.approx(0.2174, abs=5e-5)
    assert q.max() == pytest.approx(0.2584, abs=5e-5)
    assert np.abs(qdd).max() == pytest.approx(0.143, abs=5e-4)
    poses, twist, _ = trajectory.task(times)
    assert np.linalg.norm(twist[:, :3], axis=1).max() == pytest.approx(0.107, abs=5e-4)
    assert np.linalg.norm(twist[:, 3:], axis=1).max() == pytest.approx(0.434, abs=5e-4)
    kappa = max(PLATFORM.condition_number(x) for x in poses[::10])
    assert kappa == pytest.approx(5.27, abs=5e-3)


# --- bad inputs ------------------------------------------------------------------------------

_P = PLATFORM
_T = stewart.Trajectory.case2_printed()
_Q = np.full(6, 0.22)
_Z = np.zeros(6)
_E = np.zeros(3)

# (label, argument name, call taking the bad value, a good value of the argument)
CALLS = [
    ("inverse_kinematics", "pose", lambda v: _P.inverse_kinematics(v), HOME),
    ("leg_vectors", "pose", lambda v: _P.leg_vectors(v), HOME),
    ("jacobian", "pose", lambda v: _P.jacobian(v), HOME),
    ("leg_rates.pose", "pose", lambda v: _P.leg_rates(v, _Z), HOME),
    ("leg_rates.twist", "twist", lambda v: _P.leg_rates(HOME, v), _Z),
    ("leg_accelerations", "accel", lambda v: _P.leg_accelerations(HOME, _Z, v), _Z),
    ("forward_kinematics.lengths", "lengths", lambda v: _P.forward_kinematics(v), _Q),
    ("forward_kinematics.guess", "guess", lambda v: _P.forward_kinematics(_Q, v), HOME),
    ("condition_number", "pose", lambda v: _P.condition_number(v), HOME),
    ("stroke_violations", "lengths", lambda v: _P.stroke_violations(v), _Q),
    ("check_pose", "pose", lambda v: _P.check_pose(v), HOME),
    ("rotation_matrix", "angles", lambda v: stewart.rotation_matrix(v), _E),
    ("euler_angles", "rotation", lambda v: stewart.euler_angles(v), np.eye(3)),
    ("euler_rates.rates", "rates", lambda v: stewart.euler_rates_to_angular_velocity(_E, v), _E),
    ("euler_rates.angles", "angles", lambda v: stewart.euler_rates_to_angular_velocity(v, _E), _E),
    ("angular_velocity", "omega", lambda v: stewart.angular_velocity_to_euler_rates(_E, v), _E),
    ("kane.start", "start", lambda v: stewart.Trajectory.kane(v, HOME), HOME),
    ("kane.end", "end", lambda v: stewart.Trajectory.kane(HOME, v), HOME),
    ("hold", "pose", lambda v: stewart.Trajectory.hold(v), HOME),
    ("ramp_sine", "b", lambda v: stewart.Trajectory.ramp_sine(HOME, _Z, v), _Z),
    ("case2_printed", "home", lambda v: stewart.Trajectory.case2_printed(v), HOME),
    ("sample", "t", lambda v: _T.sample(v), np.array([0.5])),
    ("task", "t", lambda v: _T.task(v), np.array([0.5])),
    ("joint_references", "times", lambda v: _T.joint_references(_P, v), np.array([0.5])),
]


def _bad_values(good: np.ndarray) -> dict[str, object]:
    nan = np.array(good, dtype=float)
    nan.flat[-1] = np.nan
    inf = np.array(good, dtype=float)
    inf.flat[0] = -np.inf
    wrong: np.ndarray = np.zeros(good.size + 1) if good.ndim == 1 else np.zeros(3)
    if good.shape == (1,):  # times: any 1-D length is fine, so a 2-D array is the wrong shape
        wrong = np.zeros((2, 2))
    return {"nan": nan, "inf": inf, "wrong shape": wrong, "string": "not numbers"}


@pytest.mark.parametrize("kind", ["nan", "inf", "wrong shape", "string"])
@pytest.mark.parametrize(("label", "name", "call", "good"), CALLS, ids=[c[0] for c in CALLS])
def test_bad_array_inputs_raise_input_error_naming_the_argument(label, name, call, good, kind):
    call(good)  # the good value is accepted
    with pytest.raises(stewart.InputError, match=re.escape(f"`{name}`")) as info:
        call(_bad_values(good)[kind])
    assert isinstance(info.value, ValueError)


def test_batched_pose_arguments_of_three_dimensions_are_refused():
    with pytest.raises(stewart.InputError, match="`pose`"):
        PLATFORM.inverse_kinematics(np.zeros((2, 2, 6)))


def test_forward_kinematics_refuses_a_tolerance_that_is_not_positive():
    for tolerance in (0.0, -1e-12, math.nan, math.inf):
        with pytest.raises(stewart.InputError, match="`tolerance`"):
            PLATFORM.forward_kinematics(_Q, tolerance=tolerance)


def test_kane_transition_refuses_an_end_time_not_after_the_start():
    for tf in (0.0, -1.0, math.nan):
        with pytest.raises(stewart.InputError, match="`tf`"):
            stewart.Trajectory.kane(HOME, CASE1_TARGET, 0.0, tf)


def test_sampled_trajectory_refuses_times_that_do_not_increase_or_do_not_match_the_poses():
    poses = np.tile(HOME, (3, 1))
    with pytest.raises(stewart.InputError, match="`times`.*increasing"):
        stewart.Trajectory.sampled([0.0, 1.0, 1.0], poses)
    with pytest.raises(stewart.InputError, match="`times`"):
        stewart.Trajectory.sampled([0.0, 1.0], poses)
    with pytest.raises(stewart.InputError, match="`times`"):
        stewart.Trajectory.sampled([0.0], poses[:1])
    with pytest.raises(stewart.InputError, match="`times`"):
        stewart.Trajectory.sampled(0.0, poses[:1])
    bad = poses.copy()
    bad[1, 2] = np.nan
    with pytest.raises(stewart.InputError, match="`poses"):
        stewart.Trajectory.sampled([0.0, 1.0, 2.0], bad)


@pytest.mark.parametrize(
    "call",
    [
        lambda k: PLATFORM.check_pose(HOME, kappa_max=k),
        lambda k: PLATFORM.forward_kinematics(_Q, kappa_max=k),
    ],
    ids=["check_pose", "forward_kinematics"],
)
def test_a_non_finite_kappa_max_is_refused_naming_it(call):
    with pytest.raises(stewart.InputError, match="`kappa_max`"):
        call(math.nan)


def test_joint_reference_at_a_non_finite_time_names_the_time():
    with pytest.raises(stewart.InputError, match="`t`"):
        stewart.Trajectory.case2_printed().joint_reference(PLATFORM, math.nan)


def test_leg_unit_vectors_are_the_leg_vectors_over_their_lengths():
    pose = HOME + np.array([0.01, -0.005, 0.008, 0.05, -0.04, 0.1])
    vectors = PLATFORM.leg_vectors(pose)
    lengths = PLATFORM.inverse_kinematics(pose)
    units = PLATFORM.leg_unit_vectors(pose)
    np.testing.assert_allclose(np.linalg.norm(units, axis=1), 1.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(units * lengths[:, None], vectors, rtol=0, atol=1e-16)
