"""Task- and joint-space dynamics (dynamics.md §2, §7): structure, energy and round trips.

Expected values are built independently here (per-body energies, the rigid-body Newton–Euler
equations, finite differences) or quoted from dynamics.md.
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

DEFAULT = stewart.Platform.default()

# Offset centre of mass, a full inertia matrix and viscous friction (ideal actuators).
RICH_PARAMS = {
    "platform": {
        "mass": 1.8,
        "com": [0.004, -0.003, 0.012],
        "inertia": [[3e-3, 2e-4, -1e-4], [2e-4, 2.6e-3, 1.5e-4], [-1e-4, 1.5e-4, 4.8e-3]],
    },
    "legs": {
        "viscous_friction": 0.8,
        "lower_mass": 0.4,
        "lower_inertia": 1e-4,
        "upper_inertia": 6e-5,
    },
}
RICH = stewart.Platform.from_dict(RICH_PARAMS)
PLATFORMS = {"default": DEFAULT, "rich": RICH}

CASE1_TARGET = HOME + np.array([0.07, 0.06, 0.05, 0.0, 0.0, 0.0])

leg_forces = st.lists(st.floats(-40.0, 40.0), min_size=6, max_size=6).map(np.array)
platform_names = st.sampled_from(sorted(PLATFORMS))


# --- independent reference implementations -------------------------------------------------


def skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def exp_so3(phi: np.ndarray) -> np.ndarray:
    theta = float(np.linalg.norm(phi))
    k = skew(phi)
    if theta < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + math.sin(theta) / theta * k + (1.0 - math.cos(theta)) / theta**2 * k @ k


def rotation(pose: np.ndarray) -> np.ndarray:
    a, b, g = pose[3:]
    rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    rz = np.array([[math.cos(g), -math.sin(g), 0], [math.sin(g), math.cos(g), 0], [0, 0, 1]])
    return rz @ ry @ rx


def along(pose: np.ndarray, twist: np.ndarray, accel: np.ndarray, s: float):
    """Pose and twist at time `s` of a motion with this twist and acceleration at s = 0."""
    p = pose[:3] + s * twist[:3] + 0.5 * s * s * accel[:3]
    r = exp_so3(s * twist[3:] + 0.5 * s * s * accel[3:]) @ rotation(pose)
    return np.concatenate([p, stewart.euler_angles(r)]), twist + s * accel


def params_of(platform: stewart.Platform) -> dict:
    return platform.to_dict()


def kinetic_energy(platform: stewart.Platform, pose: np.ndarray, twist: np.ndarray) -> float:
    """Platform plus two bodies per leg, each body's ½ m |v_c|² + ½ ωᵀ I ω (model.md §3)."""
    d = params_of(platform)
    m, com, inertia = d["platform"]["mass"], d["platform"]["com"], d["platform"]["inertia"]
    legs = d["legs"]
    r = rotation(pose)
    v, w = twist[:3], twist[3:]
    rho = r @ np.array(com)
    inertia_b = r @ np.array(inertia) @ r.T
    energy = 0.5 * m * np.sum((v + np.cross(w, rho)) ** 2) + 0.5 * w @ inertia_b @ w
    for p_i, b_i in zip(platform.platform_joints, platform.base_joints, strict=True):
        r_i = r @ p_i
        l_i = pose[:3] + r_i - b_i
        length = np.linalg.norm(l_i)
        n = l_i / length
        s_dot = v + np.cross(w, r_i)
        l_dot = n @ s_dot
        n_dot = (s_dot - l_dot * n) / length
        omega = np.cross(n, s_dot) / length
        v1 = legs["lower_com"] * n_dot
        v2 = l_dot * n + (length - legs["upper_com"]) * n_dot
        energy += 0.5 * legs["lower_mass"] * v1 @ v1 + 0.5 * legs["lower_inertia"] * omega @ omega
        energy += 0.5 * legs["upper_mass"] * v2 @ v2 + 0.5 * legs["upper_inertia"] * omega @ omega
    return float(energy)


def potential_energy(platform: stewart.Platform, pose: np.ndarray) -> float:
    d = params_of(platform)
    g = np.array(d["gravity"])
    legs = d["legs"]
    r = rotation(pose)
    energy = -d["platform"]["mass"] * g @ (pose[:3] + r @ np.array(d["platform"]["com"]))
    for p_i, b_i in zip(platform.platform_joints, platform.base_joints, strict=True):
        l_i = pose[:3] + r @ p_i - b_i
        length = np.linalg.norm(l_i)
        n = l_i / length
        c1 = b_i + legs["lower_com"] * n
        c2 = b_i + (length - legs["upper_com"]) * n
        energy -= g @ (legs["lower_mass"] * c1 + legs["upper_mass"] * c2)
    return float(energy)


def newton_euler(platform, pose, twist, forces):
    """Rigid platform on massless legs: Newton about the COM, Euler about the COM."""
    d = params_of(platform)
    m = d["platform"]["mass"]
    g = np.array(d["gravity"])
    c_v = d["legs"]["viscous_friction"]
    r = rotation(pose)
    rho = r @ np.array(d["platform"]["com"])
    inertia_b = r @ np.array(d["platform"]["inertia"]) @ r.T
    v, w = twist[:3], twist[3:]
    force, moment = np.zeros(3), np.zeros(3)  # on the platform, moment about T's origin
    for i, (p_i, b_i) in enumerate(
        zip(platform.platform_joints, platform.base_joints, strict=True)
    ):
        r_i = r @ p_i
        l_i = pose[:3] + r_i - b_i
        n = l_i / np.linalg.norm(l_i)
        l_dot = n @ (v + np.cross(w, r_i))
        f_i = (forces[i] - c_v * l_dot) * n
        force += f_i
        moment += np.cross(r_i, f_i)
    # m (v̇ + ẇ × ρ + w × (w × ρ)) = F + m g;  I ẇ + w × I w = τ_O − ρ × F
    a = np.zeros((6, 6))
    a[:3, :3] = m * np.eye(3)
    a[:3, 3:] = -m * skew(rho)
    a[3:, 3:] = inertia_b
    rhs = np.concatenate(
        [
            force + m * g - m * np.cross(w, np.cross(w, rho)),
            moment - np.cross(rho, force) - np.cross(w, inertia_b @ w),
        ]
    )
    return np.linalg.solve(a, rhs)


# --- mass matrices ---------------------------------------------------------------------------


@given(platform_names, workspace_poses)
def test_mass_matrices_are_symmetric_positive_definite_over_the_workspace(name, pose):
    platform = PLATFORMS[name]
    m_x = platform.mass_matrix(pose)
    m_q = platform.joint_mass_matrix(pose)
    for m in (m_x, m_q):
        assert np.abs(m - m.T).max() <= 1e-14 * np.abs(m).max()
        assert np.linalg.eigvalsh(m).min() > 0
    if name == "default":
        assert np.linalg.eigvalsh(m_q).min() >= 0.29  # dynamics.md §7.2
    # M_q = J⁻ᵀ M_x J⁻¹
    j_inv = np.linalg.inv(platform.jacobian(pose))
    np.testing.assert_allclose(m_q, j_inv.T @ m_x @ j_inv, rtol=1e-9, atol=1e-9)


def test_mass_matrices_at_home_have_the_reference_eigenvalues():
    m_x = np.linalg.eigvalsh(DEFAULT.mass_matrix(HOME))
    np.testing.assert_allclose(m_x, [5.21e-3, 5.21e-3, 9.09e-3, 2.159, 2.159, 2.378], rtol=1e-3)
    m_q = DEFAULT.joint_mass_matrix(HOME)
    np.testing.assert_allclose(np.diag(m_q), 3.330, atol=5e-4)
    eig = np.linalg.eigvalsh(m_q)
    assert eig.min() == pytest.approx(0.298, abs=5e-4)
    assert eig.max() == pytest.approx(8.14, abs=5e-3)


@given(platform_names, workspace_poses, twists)
def test_kinetic_and_potential_energy_are_the_sums_over_the_bodies(name, pose, twist):
    platform = PLATFORMS[name]
    energy = platform.energy(pose, twist)
    kinetic = kinetic_energy(platform, pose, twist)
    assert energy["kinetic"] == pytest.approx(kinetic, rel=1e-12, abs=1e-15)
    m_x = platform.mass_matrix(pose)
    assert energy["kinetic"] == pytest.approx(0.5 * twist @ m_x @ twist, rel=1e-12, abs=1e-15)
    assert energy["potential"] == pytest.approx(potential_energy(platform, pose), rel=1e-12)
    assert energy["total"] == pytest.approx(energy["kinetic"] + energy["potential"], rel=1e-15)


@given(platform_names, workspace_poses, twists)
def test_gravity_wrench_is_the_gradient_of_the_potential_energy(name, pose, twist):
    platform = PLATFORMS[name]
    h = 1e-6
    zero = np.zeros(6)
    plus = platform.energy(along(pose, twist, zero, h)[0], zero)["potential"]
    minus = platform.energy(along(pose, twist, zero, -h)[0], zero)["potential"]
    rate = platform.gravity_wrench(pose) @ twist
    assert (plus - minus) / (2 * h) == pytest.approx(rate, rel=1e-6, abs=1e-8)


# --- gravity ---------------------------------------------------------------------------------


def test_gravity_hold_at_home_is_4_142_n_per_leg_and_2_569_n_with_massless_legs():
    np.testing.assert_allclose(DEFAULT.gravity_forces(HOME), 4.142, atol=5e-4)
    np.testing.assert_allclose(DEFAULT.with_massless_legs().gravity_forces(HOME), 2.569, atol=5e-4)


def test_gravity_hold_at_the_case_1_target_matches_dynamics_md():
    expected = [15.78, 6.55, -1.86, 13.21, -2.44, -8.25]
    np.testing.assert_allclose(DEFAULT.gravity_forces(CASE1_TARGET), expected, atol=5e-3)


@given(platform_names, workspace_poses)
def test_the_gravity_hold_forces_balance_the_gravity_wrench_and_hold_the_platform_still(name, pose):
    platform = PLATFORMS[name]
    hold = platform.gravity_forces(pose)
    np.testing.assert_allclose(
        platform.jacobian(pose).T @ hold, platform.gravity_wrench(pose), rtol=1e-10, atol=1e-12
    )
    rest = np.zeros(6)
    np.testing.assert_allclose(platform.forward_dynamics(pose, rest, hold), 0.0, atol=1e-9)
    np.testing.assert_allclose(platform.inverse_dynamics(pose, rest, rest), hold, rtol=1e-10)


def test_without_gravity_nothing_needs_holding():
    weightless = stewart.Platform.from_dict({"gravity": [0.0, 0.0, 0.0]})
    np.testing.assert_array_equal(weightless.gravity_forces(CASE1_TARGET), 0.0)
    assert weightless.energy(CASE1_TARGET, np.zeros(6))["potential"] == 0.0


# --- velocity terms and the Christoffel matrix ---------------------------------------------


@given(platform_names, workspace_poses, twists)
def test_mass_matrix_derivative_minus_twice_christoffel_is_skew_symmetric(name, pose, twist):
    platform = PLATFORMS[name]
    # The pose moves by 1e-6 whatever the twist's size: a fixed time step would leave a tiny
    # twist's difference quotient to rounding alone.
    h = 1e-6 / max(float(np.linalg.norm(twist)), 1e-6)
    zero = np.zeros(6)
    m_dot = (
        platform.joint_mass_matrix(along(pose, twist, zero, h)[0])
        - platform.joint_mass_matrix(along(pose, twist, zero, -h)[0])
    ) / (2 * h)
    c = platform.christoffel_matrix(pose, platform.leg_rates(pose, twist))
    s = m_dot - 2 * c
    assert np.linalg.norm(s + s.T) <= 1e-6 * np.linalg.norm(s) + 1e-8
    np.testing.assert_allclose(c + c.T, m_dot, atol=1e-6 * np.abs(m_dot).max() + 1e-8)


@given(platform_names, workspace_poses, twists, twists)
def test_christoffel_product_is_symmetric_in_its_two_velocities(name, pose, ta, tb):
    platform = PLATFORMS[name]
    a, b = platform.leg_rates(pose, ta), platform.leg_rates(pose, tb)
    ab = platform.christoffel_product(pose, a, b)
    ba = platform.christoffel_product(pose, b, a)
    # Rounding error scales with the quadratic terms at a ± b, not with their difference.
    scale = max(
        float(np.abs(platform.coriolis_forces(pose, a + b)).max()),
        float(np.abs(platform.coriolis_forces(pose, a - b)).max()),
        1e-300,
    )
    assert np.abs(ab - ba).max() <= 1e-13 * scale
    # The matrix is built from unit columns, so its rounding error scales with c_q(e_j).
    unit = max(float(np.abs(platform.coriolis_forces(pose, e)).max()) for e in np.eye(6))
    column_scale = unit * (1.0 + np.abs(a).max()) ** 2 * np.abs(b).sum()
    error = np.abs(platform.christoffel_matrix(pose, a) @ b - ab).max()
    assert error <= 1e-13 * (column_scale + scale)


@given(platform_names, workspace_poses, twists)
def test_christoffel_matrix_times_the_leg_rates_is_the_coriolis_vector(name, pose, twist):
    platform = PLATFORMS[name]
    qd = platform.leg_rates(pose, twist)
    c_q = platform.coriolis_forces(pose, qd)
    scale = max(float(np.abs(c_q).max()), 1e-9)
    unit = max(float(np.abs(platform.coriolis_forces(pose, e)).max()) for e in np.eye(6))
    column_scale = unit * (1.0 + np.abs(qd).max()) ** 2 * np.abs(qd).sum()
    matrix_product = platform.christoffel_matrix(pose, qd) @ qd
    assert np.abs(matrix_product - c_q).max() <= 1e-13 * column_scale + 1e-12 * scale
    np.testing.assert_allclose(platform.christoffel_product(pose, qd, qd), c_q, atol=1e-12 * scale)
    # c_q is homogeneous quadratic, with no gravity or friction in it.
    np.testing.assert_allclose(platform.coriolis_forces(pose, -qd), c_q, atol=1e-12 * scale)
    np.testing.assert_allclose(platform.coriolis_forces(pose, 2 * qd), 4 * c_q, atol=1e-11 * scale)
    np.testing.assert_array_equal(platform.coriolis_forces(pose, np.zeros(6)), 0.0)


@given(platform_names, workspace_poses, twists)
def test_coriolis_vector_is_the_bias_wrench_mapped_to_joint_space(name, pose, twist):
    platform = PLATFORMS[name]
    j = platform.jacobian(pose)
    m_x = platform.mass_matrix(pose)
    jdot_t = platform.leg_accelerations(pose, twist, np.zeros(6))
    h_x = platform.bias_wrench(pose, twist)
    expected = np.linalg.solve(j.T, h_x - m_x @ np.linalg.solve(j, jdot_t))
    c_q = platform.coriolis_forces(pose, j @ twist)
    np.testing.assert_allclose(c_q, expected, rtol=1e-8, atol=1e-9 * np.abs(expected).max())
    np.testing.assert_allclose(platform.bias_wrench(pose, 2 * twist), 4 * h_x, rtol=1e-12)
    np.testing.assert_array_equal(platform.bias_wrench(pose, np.zeros(6)), 0.0)


# --- forward and inverse dynamics ----------------------------------------------------------


@given(platform_names, workspace_poses, twists, leg_forces)
def test_inverse_dynamics_recovers_the_forces_of_forward_dynamics(name, pose, twist, forces):
    platform = PLATFORMS[name]
    accel = platform.forward_dynamics(pose, twist, forces)
    back = platform.inverse_dynamics(pose, twist, accel)
    np.testing.assert_allclose(back, forces, atol=1e-10 * max(np.abs(forces).max(), 1.0))


@given(platform_names, workspace_poses, twists, leg_forces)
def test_forward_dynamics_solves_the_task_space_equation_of_motion(name, pose, twist, forces):
    platform = PLATFORMS[name]
    c_v = params_of(platform)["legs"]["viscous_friction"]
    j = platform.jacobian(pose)
    accel = platform.forward_dynamics(pose, twist, forces)
    lhs = (
        platform.mass_matrix(pose) @ accel
        + platform.bias_wrench(pose, twist)
        + platform.gravity_wrench(pose)
    )
    rhs = j.T @ (forces - c_v * j @ twist)
    np.testing.assert_allclose(lhs, rhs, atol=1e-10 * max(np.abs(rhs).max(), 1.0))


@given(platform_names, workspace_poses, twists, leg_forces)
def test_energy_changes_at_the_power_of_the_leg_forces_less_friction(name, pose, twist, forces):
    platform = PLATFORMS[name]
    c_v = params_of(platform)["legs"]["viscous_friction"]
    accel = platform.forward_dynamics(pose, twist, forces)
    h = 1e-5
    plus = platform.energy(*along(pose, twist, accel, h))["total"]
    minus = platform.energy(*along(pose, twist, accel, -h))["total"]
    qd = platform.leg_rates(pose, twist)
    power = forces @ qd - c_v * qd @ qd
    scale = np.abs(forces * qd).sum() + c_v * qd @ qd + abs(platform.gravity_wrench(pose) @ twist)
    assert abs((plus - minus) / (2 * h) - power) <= 1e-6 * scale + 1e-8


def test_friction_adds_c_v_times_the_leg_rates_to_the_forces_and_nothing_else():
    twist = np.array([0.05, -0.02, 0.03, 0.2, -0.1, 0.3])
    accel = np.array([0.3, -0.1, 0.2, 1.0, 2.0, -1.5])
    frictionless = stewart.Platform.from_dict(
        {**RICH_PARAMS, "legs": {**RICH_PARAMS["legs"], "viscous_friction": 0.0}}
    )
    difference = RICH.inverse_dynamics(HOME, twist, accel) - frictionless.inverse_dynamics(
        HOME, twist, accel
    )
    np.testing.assert_allclose(difference, 0.8 * RICH.leg_rates(HOME, twist), rtol=1e-9)
    np.testing.assert_array_equal(RICH.gravity_forces(HOME), frictionless.gravity_forces(HOME))
    qd = RICH.leg_rates(HOME, twist)
    np.testing.assert_array_equal(
        RICH.coriolis_forces(HOME, qd), frictionless.coriolis_forces(HOME, qd)
    )


@given(workspace_poses, twists, leg_forces)
def test_massless_legs_reduce_to_the_rigid_body_newton_euler_equations(pose, twist, forces):
    platform = RICH.with_massless_legs()
    accel = platform.forward_dynamics(pose, twist, forces)
    expected = newton_euler(platform, pose, twist, forces)
    np.testing.assert_allclose(accel, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    d = params_of(platform)
    m, rho = d["platform"]["mass"], rotation(pose) @ np.array(d["platform"]["com"])
    inertia_b = rotation(pose) @ np.array(d["platform"]["inertia"]) @ rotation(pose).T
    m_p = np.block(
        [[m * np.eye(3), -m * skew(rho)], [m * skew(rho), inertia_b - m * skew(rho) @ skew(rho)]]
    )
    np.testing.assert_allclose(platform.mass_matrix(pose), m_p, rtol=1e-13, atol=1e-16)


def test_forward_dynamics_leaves_the_rotor_inertia_to_the_actuator_model():
    twist = np.array([0.05, -0.02, 0.03, 0.2, -0.1, 0.3])
    forces = np.array([5.0, 3.0, 4.0, 6.0, 2.0, 4.5])
    ideal = DEFAULT.with_ideal_actuators()
    np.testing.assert_array_equal(
        DEFAULT.forward_dynamics(HOME, twist, forces), ideal.forward_dynamics(HOME, twist, forces)
    )


# --- batches ---------------------------------------------------------------------------------


@given(st.lists(st.tuples(workspace_poses, twists, leg_forces), min_size=1, max_size=6))
def test_batched_dynamics_equal_a_loop_of_single_calls(states):
    poses, tws, forces = (np.array(column) for column in zip(*states, strict=True))
    accel = RICH.forward_dynamics(poses, tws, forces)
    assert accel.shape == (len(states), 6)
    back = RICH.inverse_dynamics(poses, tws, accel)
    qd = np.einsum("nij,nj->ni", RICH.jacobian(poses), tws)
    batched = {
        "gravity_forces": RICH.gravity_forces(poses),
        "gravity_wrench": RICH.gravity_wrench(poses),
        "bias_wrench": RICH.bias_wrench(poses, tws),
        "coriolis_forces": RICH.coriolis_forces(poses, qd),
        "christoffel_product": RICH.christoffel_product(poses, qd, forces),
        "mass_matrix": RICH.mass_matrix(poses),
        "joint_mass_matrix": RICH.joint_mass_matrix(poses),
    }
    for k in range(len(states)):
        x, t, u = poses[k], tws[k], forces[k]
        np.testing.assert_array_equal(accel[k], RICH.forward_dynamics(x, t, u))
        np.testing.assert_array_equal(back[k], RICH.inverse_dynamics(x, t, accel[k]))
        np.testing.assert_array_equal(batched["gravity_forces"][k], RICH.gravity_forces(x))
        np.testing.assert_array_equal(batched["gravity_wrench"][k], RICH.gravity_wrench(x))
        np.testing.assert_array_equal(batched["bias_wrench"][k], RICH.bias_wrench(x, t))
        np.testing.assert_array_equal(batched["coriolis_forces"][k], RICH.coriolis_forces(x, qd[k]))
        np.testing.assert_array_equal(
            batched["christoffel_product"][k], RICH.christoffel_product(x, qd[k], u)
        )
        np.testing.assert_array_equal(batched["mass_matrix"][k], RICH.mass_matrix(x))
        np.testing.assert_array_equal(batched["joint_mass_matrix"][k], RICH.joint_mass_matrix(x))


def test_a_single_state_broadcasts_against_a_batch_of_forces():
    forces = np.array([[1.0] * 6, [2.0] * 6, [-3.0] * 6])
    twist = np.array([0.05, -0.02, 0.03, 0.2, -0.1, 0.3])
    accel = RICH.forward_dynamics(HOME, twist, forces)
    assert accel.shape == (3, 6)
    for k in range(3):
        np.testing.assert_array_equal(accel[k], RICH.forward_dynamics(HOME, twist, forces[k]))


def test_batches_of_different_lengths_are_refused_naming_the_argument():
    poses = np.tile(HOME, (3, 1))
    with pytest.raises(stewart.InputError, match="`twist`.*2 rows"):
        RICH.forward_dynamics(poses, np.zeros((2, 6)), np.zeros((3, 6)))
    with pytest.raises(stewart.InputError, match="`accel`.*2 rows"):
        RICH.inverse_dynamics(poses, np.zeros(6), np.zeros((2, 6)))


# --- bad inputs ------------------------------------------------------------------------------

_Z = np.zeros(6)
_QD = np.full(6, 0.01)

# (label, argument name, call taking the bad value, a good value)
CALLS = [
    ("forward_dynamics.pose", "pose", lambda v: RICH.forward_dynamics(v, _Z, _Z), HOME),
    ("forward_dynamics.twist", "twist", lambda v: RICH.forward_dynamics(HOME, v, _Z), _Z),
    ("forward_dynamics.leg_forces", "leg_forces", lambda v: RICH.forward_dynamics(HOME, _Z, v), _Z),
    ("inverse_dynamics.pose", "pose", lambda v: RICH.inverse_dynamics(v, _Z, _Z), HOME),
    ("inverse_dynamics.twist", "twist", lambda v: RICH.inverse_dynamics(HOME, v, _Z), _Z),
    ("inverse_dynamics.accel", "accel", lambda v: RICH.inverse_dynamics(HOME, _Z, v), _Z),
    ("mass_matrix", "pose", lambda v: RICH.mass_matrix(v), HOME),
    ("joint_mass_matrix", "pose", lambda v: RICH.joint_mass_matrix(v), HOME),
    ("gravity_wrench", "pose", lambda v: RICH.gravity_wrench(v), HOME),
    ("gravity_forces", "pose", lambda v: RICH.gravity_forces(v), HOME),
    ("bias_wrench.twist", "twist", lambda v: RICH.bias_wrench(HOME, v), _Z),
    ("coriolis_forces.leg_rates", "leg_rates", lambda v: RICH.coriolis_forces(HOME, v), _QD),
    ("christoffel_product.y", "y", lambda v: RICH.christoffel_product(HOME, _QD, v), _QD),
    ("christoffel_matrix.pose", "pose", lambda v: RICH.christoffel_matrix(v, _QD), HOME),
    ("christoffel_matrix.leg_rates", "leg_rates", lambda v: RICH.christoffel_matrix(HOME, v), _QD),
    ("energy.pose", "pose", lambda v: RICH.energy(v, _Z), HOME),
    ("energy.twist", "twist", lambda v: RICH.energy(HOME, v), _Z),
]


def _bad(good: np.ndarray, kind: str) -> object:
    if kind == "string":
        return "six numbers"
    if kind == "short":
        return good[:5]
    if kind == "three-dimensional":
        return np.tile(good, (2, 2, 1))
    bad = np.array(good, dtype=float)
    bad[2] = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}[kind]
    return bad


@pytest.mark.parametrize("kind", ["nan", "inf", "-inf", "short", "three-dimensional", "string"])
@pytest.mark.parametrize(("label", "name", "call", "good"), CALLS, ids=[c[0] for c in CALLS])
def test_non_finite_or_misshapen_states_raise_input_error_naming_the_argument(
    label, name, call, good, kind
):
    call(good)  # the good value is accepted
    with pytest.raises(stewart.InputError, match=re.escape(f"`{name}`")):
        call(_bad(good, kind))


@pytest.mark.parametrize(
    "call",
    [
        lambda x: RICH.forward_dynamics(x, _Z, _Z),
        lambda x: RICH.inverse_dynamics(x, _Z, _Z),
        lambda x: RICH.mass_matrix(x),
        lambda x: RICH.joint_mass_matrix(x),
        lambda x: RICH.gravity_forces(x),
        lambda x: RICH.coriolis_forces(x, _QD),
        lambda x: RICH.energy(x, _Z),
    ],
    ids=[
        "forward_dynamics",
        "inverse_dynamics",
        "mass_matrix",
        "joint_mass_matrix",
        "gravity_forces",
        "coriolis_forces",
        "energy",
    ],
)
def test_a_pose_with_a_zero_length_leg_is_refused_naming_the_leg(call):
    # Put platform joint 4 exactly on base joint 4 (no rotation).
    position = RICH.base_joints[3] - RICH.platform_joints[3]
    pose = np.concatenate([position, np.zeros(3)])
    with pytest.raises(stewart.InputError, match=r"`pose`.*leg 4 has zero"):
        call(pose)


def test_a_singular_pose_is_refused_in_joint_space():
    # With the platform in the plane of the base every leg is horizontal: J has no z column.
    flat = np.zeros(6)
    assert np.abs(DEFAULT.jacobian(flat)[:, 2]).max() == 0.0
    for call in (
        DEFAULT.joint_mass_matrix,
        DEFAULT.gravity_forces,
        lambda x: DEFAULT.inverse_dynamics(x, _Z, _Z, check=False),
        lambda x: DEFAULT.coriolis_forces(x, _QD),
    ):
        with pytest.raises(stewart.SingularityError):
            call(flat)


def test_a_singularity_error_reports_the_actual_condition_number_and_limit():
    with pytest.raises(stewart.SingularityError) as info:
        DEFAULT.joint_mass_matrix(np.zeros(6))
    assert "inf exceeds inf" not in str(info.value)


def test_an_empty_batch_of_states_gives_an_empty_batch_of_accelerations():
    accel = RICH.forward_dynamics(np.zeros((0, 6)), np.zeros(6), np.zeros(6))
    assert accel.shape == (0, 6)
