"""The dynamics agree with an independent multibody engine, MuJoCo (docs/equations.md §7.11).

MuJoCo sees the platform only as bodies, joints and loop-closure constraints (see
``mujoco_model.py``); the closed-form task-space model of docs/equations.md §2 is in
``numpy_reference.py`` (NumPy, written from the spec) and in the project's Rust core (through
``stewart.Platform``). Accelerations are compared in the scaled norm ``‖D a‖∞`` with
``D = diag(1, 1, 1, ℓ, ℓ, ℓ)``, ``ℓ`` the platform radius, so that linear (m/s²) and angular
(rad/s²) parts weigh alike.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

mujoco = pytest.importorskip(
    "mujoco",
    reason="the independent multibody check (docs/equations.md §7.11) needs MuJoCo: "
    "pip install mujoco (it is in the project's 'test' extra)",
)

import mujoco_model as mm  # noqa: E402  (needs mujoco, imported above)
import numpy_reference as nr  # noqa: E402

N_STATES = 200
RTOL_RIGID = 1e-9  # §7.11: the prototype reached 2.7e-12 (default) and 1.1e-12 (demanding)
K_SPRING = 2000.0  # N/m, the conservative leg spring of §7.5
PARAMS = {"default": nr.default_params, "demanding": nr.demanding_params}


# ------------------------------------------------------------------------------ helpers


def platform_radius(params: dict) -> float:
    return float(np.mean(np.linalg.norm(nr.parse(params).plat[:, :2], axis=1)))


def random_states(params: dict, n: int, seed: int):
    """States within ±2 cm and ±0.15 rad of home, |v| ≤ 0.35 m/s, |w| ≤ 1.7 rad/s (§7)."""
    rng = np.random.default_rng(seed)
    home = nr.parse(params).home
    hold = nr.gravity_hold(params)

    def ball(radius: float) -> np.ndarray:
        d = rng.normal(size=3)
        return d / np.linalg.norm(d) * radius * rng.uniform() ** (1 / 3)

    for _ in range(n):
        pose = home + np.concatenate([rng.uniform(-0.02, 0.02, 3), rng.uniform(-0.15, 0.15, 3)])
        twist = np.concatenate([ball(0.35), ball(1.7)])
        forces = hold + rng.uniform(-25.0, 25.0, 6)
        yield pose, twist, forces


class Agreement:
    """Largest differences between two acceleration sources over many states."""

    def __init__(self, ell: float):
        self.D = np.array([1.0, 1.0, 1.0, ell, ell, ell])
        self.rel = self.lin = self.ang = 0.0
        self.n = 0

    def add(self, a: np.ndarray, ref: np.ndarray) -> None:
        diff = np.abs(a - ref)
        self.rel = max(self.rel, np.max(self.D * diff) / np.max(np.abs(self.D * ref)))
        self.lin = max(self.lin, diff[:3].max())
        self.ang = max(self.ang, diff[3:].max())
        self.n += 1

    def __str__(self) -> str:
        return (
            f"{self.n} states: max scaled rel {self.rel:.2e}, "
            f"max abs dv/dt {self.lin:.2e} m/s², dw/dt {self.ang:.2e} rad/s²"
        )


def mujoco_rigid(params: dict):
    model, helper = mm.build_model(params)
    data = mujoco.MjData(model)
    return lambda pose, twist, u: mm.rigid_forward_dynamics(model, data, helper, pose, twist, u)


def massless(params: dict) -> dict:
    p = nr.complete_params(params)
    p["legs"].update(lower_mass=0.0, upper_mass=0.0, lower_inertia=0.0, upper_inertia=0.0)
    return p


def exp_so3(phi: np.ndarray) -> np.ndarray:
    """Rodrigues: the rotation ``exp([phi]×)``."""
    angle = np.linalg.norm(phi)
    K = nr.skew(phi)
    if angle < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(angle) / angle * K + (1 - np.cos(angle)) / angle**2 * K @ K


def quat_left(q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """Hamilton product ``q_a ⊗ q_b`` (scalar first)."""
    a0, a = q_a[0], q_a[1:]
    b0, b = q_b[0], q_b[1:]
    return np.concatenate([[a0 * b0 - a @ b], a0 * b + b0 * a + np.cross(a, b)])


def pose_of(P: np.ndarray, R: np.ndarray) -> np.ndarray:
    return np.concatenate([P, nr.euler_from_rotation(R)])


def rk4_run(fd, force_law, pose0, twist0, h: float, duration: float, every: int):
    """Classic RK4 on (P, unit quaternion, v, w), ``q̇ = ½ [0; w] ⊗ q`` (w in B, §6).

    ``fd(pose6, twist6, u)`` is the forward dynamics and ``force_law(pose6)`` the leg forces,
    evaluated afresh at every stage (continuous control). Returns sample times and the
    platform's positions (n, 3) and rotations (n, 3, 3).
    """
    R0 = nr.rotation(*pose0[3:])
    y = np.concatenate([pose0[:3], nr.quaternion_from_rotation(R0), twist0])

    def rhs(y: np.ndarray) -> np.ndarray:
        q = y[3:7] / np.linalg.norm(y[3:7])  # stages see a unit quaternion in R(q)
        pose = pose_of(y[:3], nr.rotation_from_quaternion(q))
        t = y[7:]
        accel = fd(pose, t, force_law(pose))
        q_dot = 0.5 * quat_left(np.concatenate([[0.0], t[3:]]), y[3:7])
        return np.concatenate([t[:3], q_dot, accel])

    steps = round(duration / h)
    times, Ps, Rs = [0.0], [y[:3].copy()], [R0]
    for k in range(1, steps + 1):
        k1 = rhs(y)
        k2 = rhs(y + 0.5 * h * k1)
        k3 = rhs(y + 0.5 * h * k2)
        k4 = rhs(y + h * k3)
        y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        y[3:7] /= np.linalg.norm(y[3:7])  # normalise after the full step only
        if k % every == 0:
            times.append(k * h)
            Ps.append(y[:3].copy())
            Rs.append(nr.rotation_from_quaternion(y[3:7]))
    return np.array(times), np.array(Ps), np.array(Rs)


def mujoco_run(params: dict, pose0, twist0, h: float, duration: float, every: int):
    """MuJoCo's RK4 on the loop-closed multibody, leg spring as slide stiffness, constant G_home.

    Returns sample times, positions, rotations and the largest loop-closure residual (m) over
    every step.
    """
    model, helper = mm.build_model(params, timestep=h, integrator="RK4", spring_stiffness=K_SPRING)
    data = mujoco.MjData(model)
    helper.set_state(model, data, pose0, twist0)
    helper.set_leg_forces(data, nr.gravity_hold(params))
    mujoco.mj_kinematics(model, data)
    worst = float(np.abs(helper.connect_residual(data)).max())
    times, Ps, Rs = [0.0], [np.array(pose0[:3])], [nr.rotation(*pose0[3:])]
    for k in range(1, round(duration / h) + 1):
        mujoco.mj_step(model, data)
        mujoco.mj_kinematics(model, data)  # refresh positions at the new state
        worst = max(worst, float(np.linalg.norm(helper.connect_residual(data), axis=1).max()))
        if k % every == 0:
            times.append(data.time)
            Ps.append(np.array(data.qpos[helper.free_qpos : helper.free_qpos + 3]))
            Rs.append(helper.platform_rotation(data))
    return np.array(times), np.array(Ps), np.array(Rs), worst


def spring_law(params: dict):
    """``u = G_home − K (q − q_home)``: a conservative spring about the gravity hold (§7.5)."""
    home = nr.parse(params).home
    hold = nr.gravity_hold(params)
    q_home = nr.inverse_kinematics(params, home).L
    return lambda pose: hold - K_SPRING * (nr.inverse_kinematics(params, pose).L - q_home)


def rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """Angles (rad) of the rotations ``Ra Rbᵀ`` of two stacks, accurate for small angles too."""
    E = np.einsum("kij,klj->kil", Ra, Rb)
    sin_vec = 0.5 * np.stack(
        [E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]]
    )
    cos_angle = 0.5 * (np.trace(E, axis1=1, axis2=2) - 1.0)
    return np.arctan2(np.linalg.norm(sin_vec, axis=0), cos_angle)


def trajectory_gap(run_a, run_b) -> tuple[float, float]:
    """Largest position gap (m) and orientation gap (rad) between two sampled runs."""
    (ta, Pa, Ra), (tb, Pb, Rb) = run_a[:3], run_b[:3]
    np.testing.assert_allclose(ta, tb, atol=1e-12)
    dP = np.linalg.norm(Pa - Pb, axis=1).max()
    return float(dP), float(rotation_angle(Ra, Rb).max())


PERTURBED_POSE = np.array([2.0e-3, -1.5e-3, 1.0e-3, 3.0e-3, -2.0e-3, 2.5e-3])
PERTURBED_TWIST = np.array([0.010, -0.008, 0.005, 0.05, 0.03, -0.04])
DURATION = 1.0
H_RK4 = 1e-3  # our RK4: the motion is a ~10 Hz oscillation, so ωh ≈ 0.07
H_MUJOCO = 2.5e-4  # MuJoCo: smaller, so its Baumgarte time constant (2h) is short
SAMPLE = 0.01  # s


# ------------------------------------------------------------------------------ the project


@pytest.fixture(scope="module")
def stewart_platform():
    """``stewart.Platform`` once it has ``forward_dynamics``; otherwise skip with the reason."""
    stewart = pytest.importorskip("stewart", reason="the stewart package is not installed")
    platform = getattr(stewart, "Platform", None)
    if platform is None or not hasattr(platform, "forward_dynamics"):
        pytest.skip(
            "stewart.Platform.forward_dynamics is not exposed yet "
            "(the Python API of the dynamics is being written)"
        )
    return platform


def project_fd(platform):
    return lambda pose, twist, u: np.asarray(
        platform.forward_dynamics(pose, twist, u), dtype=float
    ).reshape(6)


def project_params(Platform, name: str) -> dict:
    """The project's own parameter dict: its default, or the demanding set through from_dict."""
    if name == "default":
        return Platform.default().to_dict()
    return Platform.from_dict(nr.demanding_params()).to_dict()


# ------------------------------------------------------------------------------ the reference


def test_reference_gravity_hold_at_home_is_the_documented_leg_force():
    np.testing.assert_allclose(nr.gravity_hold(nr.default_params()), 4.142, atol=5e-4)
    np.testing.assert_allclose(nr.gravity_hold(massless(nr.default_params())), 2.569, atol=5e-4)


def test_reference_task_space_inertia_at_home_has_the_documented_eigenvalues():
    params = nr.default_params()
    M_x = nr.task_space_dynamics(params, nr.parse(params).home, np.zeros(6))[0]
    np.testing.assert_allclose(M_x, M_x.T, atol=1e-16)
    expected = [5.21e-3, 5.21e-3, 9.09e-3, 2.159, 2.159, 2.378]
    np.testing.assert_allclose(np.linalg.eigvalsh(M_x), expected, rtol=1e-3)


def test_reference_energy_rate_is_the_power_of_the_leg_forces_less_friction():
    """dE/dt = uᵀq̇ − c_v|q̇|² (§2.3, §7.6), by central differences along the motion."""
    params = nr.demanding_params()
    c_v = nr.parse(params).c_v
    eps = 1e-6
    for pose, twist, u in random_states(params, 20, seed=6):
        accel = nr.forward_dynamics(params, pose, twist, u)
        R = nr.rotation(*pose[3:])

        def energy_at(tau: float, pose=pose, twist=twist, accel=accel, R=R) -> float:
            P = pose[:3] + tau * twist[:3] + 0.5 * tau**2 * accel[:3]
            R_tau = exp_so3(tau * twist[3:] + 0.5 * tau**2 * accel[3:]) @ R
            return nr.energy(params, pose_of(P, R_tau), twist + tau * accel)

        rate = (energy_at(eps) - energy_at(-eps)) / (2 * eps)
        q_dot = nr.jacobian(params, pose) @ twist
        power = u @ q_dot - c_v * q_dot @ q_dot
        assert abs(rate - power) <= 1e-7 * (abs(power) + 1.0)


# ------------------------------------------------------------------------------ MuJoCo model


@pytest.mark.parametrize("name", PARAMS)
def test_mujoco_state_map_closes_every_loop_in_position_and_velocity(name):
    params = PARAMS[name]()
    model, helper = mm.build_model(params)
    data = mujoco.MjData(model)
    for pose, twist, u in random_states(params, 50, seed=1):
        helper.set_state(model, data, pose, twist)
        helper.set_leg_forces(data, u)
        mujoco.mj_forward(model, data)
        Jc, _ = helper.constraint_jacobian_and_bias(model, data)
        assert np.abs(helper.connect_residual(data)).max() < 1e-14
        assert np.abs(data.efc_pos[helper.equality_rows(data)]).max() < 1e-14
        assert np.abs(Jc @ data.qvel).max() < 1e-13
        back_pose, back_twist = helper.get_state(data)
        np.testing.assert_allclose(back_pose, pose, atol=1e-14)
        np.testing.assert_allclose(back_twist, twist, atol=1e-14)


def test_mujoco_connect_jacobian_is_the_site_jacobian_difference_and_its_derivative_is_exact():
    params = nr.demanding_params()
    model, helper = mm.build_model(params)
    data = mujoco.MjData(model)
    pose, twist, u = next(random_states(params, 1, seed=2))
    helper.set_state(model, data, pose, twist)
    helper.set_leg_forces(data, u)
    mujoco.mj_forward(model, data)
    Jc, jdot_qvel = helper.constraint_jacobian_and_bias(model, data)
    j1, j2 = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for k in range(6):
        mujoco.mj_jacSite(model, data, j1, None, helper.upper_site[k])
        mujoco.mj_jacSite(model, data, j2, None, helper.platform_site[k])
        np.testing.assert_allclose(Jc[3 * k : 3 * k + 3], j1 - j2, atol=1e-15)

    def jacobian_after(tau: float) -> np.ndarray:
        d = mujoco.MjData(model)
        d.qpos[:] = data.qpos
        mujoco.mj_integratePos(model, d.qpos, data.qvel, tau)
        mujoco.mj_forward(model, d)
        return helper.constraint_jacobian_and_bias(model, d)[0]

    eps = 1e-5
    fd = (jacobian_after(eps) - jacobian_after(-eps)) / (2 * eps) @ data.qvel
    np.testing.assert_allclose(jdot_qvel, fd, atol=1e-9 * np.abs(jdot_qvel).max())


# ------------------------------------------------------------------------------ accelerations


@pytest.mark.parametrize("name", PARAMS)
def test_reference_forward_dynamics_matches_mujoco_rigid_kkt(name):
    params = PARAMS[name]()
    mj = mujoco_rigid(params)
    agree = Agreement(platform_radius(params))
    for pose, twist, u in random_states(params, N_STATES, seed=11):
        agree.add(nr.forward_dynamics(params, pose, twist, u), mj(pose, twist, u))
    print(f"\nNumPy reference vs MuJoCo rigid KKT, {name}: {agree}")
    assert agree.rel < RTOL_RIGID


def test_reference_forward_dynamics_matches_mujoco_with_massless_legs():
    params = massless(nr.default_params())
    mj = mujoco_rigid(params)
    agree = Agreement(platform_radius(params))
    for pose, twist, u in random_states(params, 50, seed=12):
        agree.add(nr.forward_dynamics(params, pose, twist, u), mj(pose, twist, u))
    print(f"\nNumPy reference vs MuJoCo rigid KKT, massless legs: {agree}")
    assert agree.rel < RTOL_RIGID  # the 1e-12 kg stand-in masses perturb by ~1e-11


def test_mujoco_soft_solver_tends_to_the_rigid_solution_as_the_impedance_tends_to_one():
    """MuJoCo's soft solution is off by O(1 − d) and extrapolates to the rigid one."""
    params = nr.demanding_params()
    family = mm.build_soft_family(params)
    model, data, helper, _ = family[0]
    soft, extrapolated = Agreement(platform_radius(params)), Agreement(platform_radius(params))
    for pose, twist, u in random_states(params, 20, seed=13):
        rigid = mm.rigid_forward_dynamics(model, data, helper, pose, twist, u)
        soft.add(mm.soft_forward_dynamics(model, data, helper, pose, twist, u), rigid)
        extrapolated.add(mm.extrapolated_soft(family, pose, twist, u), rigid)
    print(f"\nMuJoCo soft (d = 0.9999) vs rigid: {soft}")
    print(f"MuJoCo soft extrapolated to d = 1 vs rigid: {extrapolated}")
    assert 1e-6 < soft.rel < 1e-3  # the regularisation error, of order 1 − d, is there
    assert extrapolated.rel < 1e-9


@pytest.mark.parametrize("name", PARAMS)
def test_project_forward_dynamics_matches_mujoco_rigid_kkt(stewart_platform, name):
    params = project_params(stewart_platform, name)
    platform = stewart_platform.from_dict(params)
    fd, mj = project_fd(platform), mujoco_rigid(params)
    agree = Agreement(platform_radius(params))
    for pose, twist, u in random_states(params, N_STATES, seed=21):
        agree.add(fd(pose, twist, u), mj(pose, twist, u))
    print(f"\nstewart vs MuJoCo rigid KKT, {name}: {agree}")
    assert agree.rel < RTOL_RIGID


@pytest.mark.parametrize("name", PARAMS)
def test_project_forward_dynamics_matches_the_reference(stewart_platform, name):
    """Same equations, different code: only round-off should separate them."""
    params = project_params(stewart_platform, name)
    fd = project_fd(stewart_platform.from_dict(params))
    agree = Agreement(platform_radius(params))
    for pose, twist, u in random_states(params, N_STATES, seed=22):
        agree.add(fd(pose, twist, u), nr.forward_dynamics(params, pose, twist, u))
    print(f"\nstewart vs NumPy reference, {name}: {agree}")
    assert agree.rel < 1e-11


# ------------------------------------------------------------------------------ motion


def _params_key(params: dict) -> tuple:
    mdl = nr.parse(params)
    return tuple(np.asarray(getattr(mdl, f)).tobytes() for f in mdl.__dataclass_fields__)


@pytest.fixture(scope="module")
def motion():
    """The 1 s runs from the perturbed state, computed once per parameter set and shared.

    ``motion.reference(params)`` is our RK4 on the NumPy reference, ``motion.mujoco(params)``
    MuJoCo's RK4 on the loop-closed multibody (with the largest loop residual as a 4th item).
    """
    cache: dict = {}

    class Runs:
        @staticmethod
        def reference(params: dict):
            key = ("reference", _params_key(params))
            if key not in cache:
                mdl = nr.parse(params)
                cache[key] = rk4_run(
                    lambda pose, twist, u: nr.forward_dynamics(mdl, pose, twist, u),
                    spring_law(mdl),
                    mdl.home + PERTURBED_POSE,
                    PERTURBED_TWIST,
                    H_RK4,
                    DURATION,
                    round(SAMPLE / H_RK4),
                )
            return cache[key]

        @staticmethod
        def mujoco(params: dict):
            key = ("mujoco", _params_key(params))
            if key not in cache:
                pose0 = nr.parse(params).home + PERTURBED_POSE
                cache[key] = mujoco_run(
                    params, pose0, PERTURBED_TWIST, H_MUJOCO, DURATION, round(SAMPLE / H_MUJOCO)
                )
            return cache[key]

    return Runs


# Measured gaps (default / demanding): 9e-9 / 2e-9 m and 3e-8 / 1e-8 rad, against a motion of
# ~3 mm and ~5 mrad; MuJoCo's loop residual stays below 1e-9 m. Both sides contribute:
# - our RK4 at h = 1 ms: ~1e-8 m (the run at 0.5 ms differs from it by that much);
# - MuJoCo's loops are soft. Its constraint error is restored by a Baumgarte term with time
#   constant 2h, and the gap and the loop residual shrink as h² (at h = 1, 0.5, 0.25, 0.125 ms:
#   1.4e-7, 3.2e-8, 7.7e-9, 1.7e-9 m, loop residual 1.5e-8 ... 2.4e-10 m); the impedance
#   d = 0.9999 adds a ~1e-4 regularisation of the constraint forces, which barely moves the
#   platform's path (the extra compliance is along the loop-violating directions).
# The tolerances leave a ten-fold margin; a wrong term in either model gives gaps of the order
# of the motion itself (a dropped J̇t term in the rigid solve moves accelerations by 1 %).
TOL_POSITION = 1e-7  # m
TOL_ORIENTATION = 5e-7  # rad
TOL_LOOP = 1e-8  # m, MuJoCo's largest loop-closure residual over the run


@pytest.mark.parametrize("name", PARAMS)
def test_reference_motion_under_gravity_and_springs_matches_mujoco(motion, name):
    params = PARAMS[name]()
    start = time.perf_counter()
    ours = motion.reference(params)
    mid = time.perf_counter()
    theirs = motion.mujoco(params)
    end = time.perf_counter()
    dP, dR = trajectory_gap(ours, theirs)
    home = nr.parse(params).home
    excursion = np.linalg.norm(ours[1] - home[:3], axis=1).max()
    tilt = rotation_angle(ours[2], np.broadcast_to(nr.rotation(*home[3:]), ours[2].shape)).max()
    print(
        f"\nNumPy RK4 ({mid - start:.2f} s) vs MuJoCo RK4 ({end - mid:.2f} s), {name}: "
        f"max |ΔP| {dP:.2e} m, max angle {dR:.2e} rad (motion {excursion:.2e} m, "
        f"{tilt:.2e} rad); MuJoCo max loop residual {theirs[3]:.2e} m"
    )
    assert dP < TOL_POSITION
    assert dR < TOL_ORIENTATION
    assert theirs[3] < TOL_LOOP


@pytest.mark.parametrize("name", PARAMS)
def test_project_motion_under_gravity_and_springs_matches_mujoco_and_reference(
    stewart_platform, motion, name
):
    params = project_params(stewart_platform, name)
    fd = project_fd(stewart_platform.from_dict(params))
    mdl = nr.parse(params)
    every = round(SAMPLE / H_RK4)
    ours = rk4_run(
        fd, spring_law(mdl), mdl.home + PERTURBED_POSE, PERTURBED_TWIST, H_RK4, DURATION, every
    )
    dP, dR = trajectory_gap(ours, motion.mujoco(params))
    dP_ref, dR_ref = trajectory_gap(ours, motion.reference(params))
    print(
        f"\nstewart RK4 vs MuJoCo RK4, {name}: max |ΔP| {dP:.2e} m, angle {dR:.2e} rad; "
        f"vs NumPy RK4: {dP_ref:.2e} m, {dR_ref:.2e} rad"
    )
    assert dP < TOL_POSITION
    assert dR < TOL_ORIENTATION
    assert dP_ref < 1e-10  # the same integrator on the same equations: round-off only
    assert dR_ref < 1e-9
