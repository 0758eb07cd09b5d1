"""The Stewart platform as a MuJoCo multibody model, for an independent check of the dynamics.

:func:`build_model` turns a parameter dict (docs/parameters.md) into MJCF: a free platform body,
and per
leg a lower body hung from the world at ``b_i`` by a universal joint (two hinges), a slide joint
along the leg axis to the upper body, and a ``connect`` equality that closes the loop at ``p_i``.
MuJoCo then knows nothing of the closed-form model of docs/equations.md §2: it has 24 generalised
coordinates (6 free + 6 x (2 hinges + 1 slide)) and 18 constraint rows.

:func:`rigid_forward_dynamics` solves the constrained dynamics exactly (a KKT system built from
MuJoCo's own mass matrix, bias forces, constraint Jacobian and its time derivative);
:func:`soft_forward_dynamics` is what MuJoCo's own soft-constraint solver gives.

Modelling choices, with their effect on the comparison:

* Axial inertia. The model neglects leg spin (zero axial inertia), but MuJoCo refuses a principal
  inertia below ``mjMINVAL = 1e-15``. A universal joint gives the leg an axial angular velocity
  ``θ̇₁ sin θ₂``, so an axial inertia ``I_a`` adds ``I_a (θ̇₁ sin θ₂)²/2`` of kinetic energy that
  the model lacks. The effect is linear in ``I_a``: measured, about 1.4e-5 x (axial/transverse)
  relative on the tested states. The default ``AXIAL_INERTIA_RATIO = 1e-9`` (1e-13 kg·m² for
  the default lower leg) puts it near 1e-14, below round-off. The mass matrix does not need the
  axial inertia to be positive definite: the transverse inertias alone fix both hinge rates,
  since the leg is never aligned with the first hinge.
* Massless legs. MuJoCo also refuses a moving body of mass below 1e-15 kg. A leg body whose mass
  is below ``TINY_MASS`` (1e-12 kg) gets that mass and at least ``TINY_INERTIA`` (1e-14 kg·m²)
  of transverse inertia. The perturbation is linear in the tiny mass, measured about
  8 x TINY_MASS/kg relative (8e-12), against the 1e-9 target. The null-space solve below never
  divides by these tiny masses, so it stays well conditioned.
* Friction is slide-joint ``damping``; leg forces are ``motor`` actuators on the slides
  (``ctrl`` = force, positive lengthens the leg = pushes the platform away).
* The platform body's frame is T (so its free joint's position is P), and its inertia is given
  about the COM with ``fullinertia``. MuJoCo's free-joint velocity is ``[v; ω_body]``: ``v`` the
  velocity of the body frame's origin in the world, ``ω`` in the body frame; ``qacc`` is its
  derivative, so ``dw/dt`` in B is ``R · qacc[3:6]`` (the ``Ṙ ω_body = w × w`` term vanishes).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

import numpy_reference as nr

AXIAL_INERTIA_RATIO = 1e-9
TINY_MASS = 1e-12
TINY_INERTIA = 1e-14
MIN_INERTIA = 1e-15  # mjMINVAL: MuJoCo refuses a smaller principal inertia on a moving body

# Stiff, nearly hard soft-constraint settings for the connect equalities. solimp's d is capped at
# 0.9999 by MuJoCo; solref's time constant must be >= 2 timesteps unless refsafe is disabled.
STIFF_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
STIFF_DAMPRATIO = 1.0


def _num(x: float) -> str:
    return repr(float(x))


def _vec(a) -> str:
    return " ".join(_num(x) for x in np.ravel(a))


def _leg_frame(n0: np.ndarray) -> np.ndarray:
    """A right-handed frame [x y z] (columns) with z along the home leg axis ``n0``."""
    ref = np.array([0.0, 0.0, 1.0])
    x = np.cross(ref, n0)
    if np.linalg.norm(x) < 1e-6:  # a vertical leg: any horizontal x will do
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(n0, x)
    return np.column_stack([x, y, n0])


@dataclass
class StewartMujoco:
    """Indices into a built model and the maps between the project's state and MuJoCo's."""

    params: nr.Model
    platform_body: int
    free_qpos: int  # qpos address of the platform's free joint (7 numbers)
    free_dof: int  # dof address of the platform's free joint (6 numbers)
    hinge1_qpos: np.ndarray  # (6,) per leg
    hinge2_qpos: np.ndarray
    slide_qpos: np.ndarray
    hinge1_dof: np.ndarray
    hinge2_dof: np.ndarray
    slide_dof: np.ndarray
    upper_body: np.ndarray  # (6,) body ids
    upper_site: np.ndarray  # (6,) site at the upper body's end (the platform joint centre)
    platform_site: np.ndarray  # (6,) site at p_i on the platform
    eq_ids: np.ndarray  # (6,) connect equality ids
    R0: np.ndarray  # (6, 3, 3) lower bodies' reference frames (z = home leg axis), in B
    base: np.ndarray  # (6, 3) b_i, as compiled

    # ---------------------------------------------------------------- state maps

    def set_state(self, model, data, pose6, twist6) -> None:
        """Write a platform state into ``data.qpos``/``data.qvel``, legs assembled consistently.

        Each leg's hinge angles follow from the leg direction ``n`` in its lower body's frame,
        ``n' = R0ᵀ n = Rx(θ₁) Ry(θ₂) e_z = [sin θ₂, −sin θ₁ cos θ₂, cos θ₁ cos θ₂]``, the slide
        coordinate is the leg length ``L`` (its ``ref`` is the home length), and the rates follow
        from ``ṅ = Π ṡ / L`` and ``L̇ = n·ṡ`` with ``ṡ = v + w × r``.
        """
        pose = np.asarray(pose6, dtype=float)
        t = np.asarray(twist6, dtype=float)
        v, w = t[:3], t[3:]
        R = nr.rotation(*pose[3:6])
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, R.ravel())
        qpos, qvel = data.qpos, data.qvel
        qpos[self.free_qpos : self.free_qpos + 3] = pose[:3]
        qpos[self.free_qpos + 3 : self.free_qpos + 7] = quat
        qvel[self.free_dof : self.free_dof + 3] = v
        qvel[self.free_dof + 3 : self.free_dof + 6] = R.T @ w

        r = self.params.plat @ R.T
        s = pose[:3] + r
        leg = s - self.base
        L = np.linalg.norm(leg, axis=1)
        n = leg / L[:, None]
        s_dot = v + np.cross(w, r)
        L_dot = np.einsum("ia,ia->i", n, s_dot)
        n_dot = (s_dot - L_dot[:, None] * n) / L[:, None]
        nl = np.einsum("iba,ib->ia", self.R0, n)  # R0ᵀ n
        nl_dot = np.einsum("iba,ib->ia", self.R0, n_dot)
        th2 = np.arcsin(np.clip(nl[:, 0], -1.0, 1.0))
        th1 = np.arctan2(-nl[:, 1], nl[:, 2])
        th2_dot = nl_dot[:, 0] / np.cos(th2)
        th1_dot = (nl[:, 1] * nl_dot[:, 2] - nl[:, 2] * nl_dot[:, 1]) / (
            nl[:, 1] ** 2 + nl[:, 2] ** 2
        )
        qpos[self.hinge1_qpos], qpos[self.hinge2_qpos], qpos[self.slide_qpos] = th1, th2, L
        qvel[self.hinge1_dof], qvel[self.hinge2_dof], qvel[self.slide_dof] = th1_dot, th2_dot, L_dot

    def get_state(self, data) -> tuple[np.ndarray, np.ndarray]:
        """The platform's ``(pose6, twist6)`` in the project's conventions, from ``data``."""
        P = np.array(data.qpos[self.free_qpos : self.free_qpos + 3])
        R = self.platform_rotation(data)
        v = np.array(data.qvel[self.free_dof : self.free_dof + 3])
        w = R @ data.qvel[self.free_dof + 3 : self.free_dof + 6]
        return np.concatenate([P, nr.euler_from_rotation(R)]), np.concatenate([v, w])

    def platform_rotation(self, data) -> np.ndarray:
        quat = np.array(data.qpos[self.free_qpos + 3 : self.free_qpos + 7])
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, quat / np.linalg.norm(quat))
        return R.reshape(3, 3)

    def set_leg_forces(self, data, leg_forces6) -> None:
        """Axial leg forces ``u`` (N) onto the slide actuators (gear 1, so ``ctrl`` = force)."""
        data.ctrl[:6] = np.asarray(leg_forces6, dtype=float)

    def platform_acceleration(self, data, qacc: np.ndarray) -> np.ndarray:
        """``[dv/dt; dw/dt]`` in B from a MuJoCo ``qacc`` (see the module docstring)."""
        R = self.platform_rotation(data)
        a = qacc[self.free_dof : self.free_dof + 6]
        return np.concatenate([a[:3], R @ a[3:]])

    # ---------------------------------------------------------------- constraints

    def equality_rows(self, data) -> np.ndarray:
        """Indices of the connect constraints' rows in ``efc_*``, in leg order (3 per leg)."""
        eq_rows = np.flatnonzero(data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        ids = data.efc_id[eq_rows]
        return np.concatenate([eq_rows[ids == e] for e in self.eq_ids])

    def connect_residual(self, data) -> np.ndarray:
        """(6, 3) loop-closure residuals (upper leg end minus platform joint), m, from site_xpos.

        Needs positions computed (``mj_kinematics`` / ``mj_forward`` / after ``mj_step`` the
        positions of the previous step's start; call ``mj_kinematics`` to refresh).
        """
        return data.site_xpos[self.upper_site] - data.site_xpos[self.platform_site]

    def constraint_jacobian_and_bias(self, model, data) -> tuple[np.ndarray, np.ndarray]:
        """Constraint Jacobian ``Jc`` (18, nv), from ``efc_J``, and ``J̇c q̇`` (18,).

        ``J̇c q̇`` comes from ``mj_jacDot`` at the two sites of each connect (MuJoCo's analytic
        Jacobian derivative, the same point and sign as the ``efc_J`` rows: upper minus platform).
        """
        rows = self.equality_rows(data)
        # Dense layout (nefc x nv, flattened): build_model sets <option jacobian="dense">.
        efc_J = np.asarray(data.efc_J).reshape(data.nefc, model.nv)
        Jc = efc_J[rows]
        jdot_qvel = np.empty(3 * len(self.eq_ids))
        jp1 = np.zeros((3, model.nv))
        jp2 = np.zeros((3, model.nv))
        for k in range(len(self.eq_ids)):
            s1, s2 = self.upper_site[k], self.platform_site[k]
            mujoco.mj_jacDot(model, data, jp1, None, data.site_xpos[s1], model.site_bodyid[s1])
            mujoco.mj_jacDot(model, data, jp2, None, data.site_xpos[s2], model.site_bodyid[s2])
            jdot_qvel[3 * k : 3 * k + 3] = (jp1 - jp2) @ data.qvel
        return Jc, jdot_qvel


def build_model(
    params: dict,
    *,
    timestep: float = 1e-3,
    integrator: str = "RK4",
    solref: tuple[float, float] | None = None,
    solimp: tuple[float, ...] = STIFF_SOLIMP,
    spring_stiffness: float = 0.0,
    axial_inertia_ratio: float = AXIAL_INERTIA_RATIO,
    refsafe: bool = True,
) -> tuple[mujoco.MjModel, StewartMujoco]:
    """MuJoCo model of the platform described by a docs/parameters.md parameter dict.

    Args:
        params: parameter dict (missing keys take :func:`numpy_reference.default_params`).
        timestep, integrator: MuJoCo ``<option>`` values, used by ``mj_step`` only.
        solref: ``(timeconst, dampratio)`` of the connect equalities; default two timesteps
            (the stiffest MuJoCo accepts with ``refsafe``) and critical damping.
        solimp: impedance of the connect equalities; default the hardest MuJoCo allows.
        spring_stiffness: per-leg spring ``−K (L − L_home)`` as slide stiffness (N/m).
        axial_inertia_ratio: axial / transverse inertia of the leg bodies (see module docstring).
        refsafe: keep MuJoCo's ``timeconst >= 2 timestep`` safeguard.

    Returns:
        ``(model, helper)``; ``helper`` maps states and forces, see :class:`StewartMujoco`.
    """
    mdl = nr.parse(params)
    home = mdl.home
    kin = nr.inverse_kinematics(mdl, home)
    if solref is None:
        solref = (2.0 * timestep, STIFF_DAMPRATIO)

    def leg_inertia(mass: float, transverse: float) -> tuple[float, float, float]:
        if mass < TINY_MASS:
            mass = TINY_MASS
        transverse = max(transverse, TINY_INERTIA)
        return mass, transverse, max(axial_inertia_ratio * transverse, MIN_INERTIA)

    m1, I1, A1 = leg_inertia(mdl.m1, mdl.I1)
    m2, I2, A2 = leg_inertia(mdl.m2, mdl.I2)
    Ip = mdl.I_p
    full = [Ip[0, 0], Ip[1, 1], Ip[2, 2], Ip[0, 1], Ip[0, 2], Ip[1, 2]]
    R0 = np.stack([_leg_frame(n0) for n0 in kin.n])
    quat_home = np.empty(4)
    mujoco.mju_mat2Quat(quat_home, kin.R.ravel())

    sites = "\n".join(
        f'      <site name="platform_joint{i}" pos="{_vec(mdl.plat[i])}"/>' for i in range(6)
    )
    legs = []
    for i in range(6):
        q0 = np.empty(4)
        mujoco.mju_mat2Quat(q0, R0[i].ravel())
        L0 = kin.L[i]
        legs.append(
            f"""    <body name="lower{i}" pos="{_vec(mdl.base[i])}" quat="{_vec(q0)}">
      <joint name="u{i}_1" type="hinge" axis="1 0 0"/>
      <joint name="u{i}_2" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 {_num(mdl.e1)}" mass="{_num(m1)}" diaginertia="{_vec([I1, I1, A1])}"/>
      <body name="upper{i}" pos="0 0 {_num(L0)}">
        <joint name="slide{i}" type="slide" axis="0 0 1" ref="{_num(L0)}"
               damping="{_num(mdl.c_v)}" stiffness="{_num(spring_stiffness)}"
               springref="{_num(L0)}"/>
        <inertial pos="0 0 {_num(-mdl.e2)}" mass="{_num(m2)}" diaginertia="{_vec([I2, I2, A2])}"/>
        <site name="leg_end{i}" pos="0 0 0"/>
      </body>
    </body>"""
        )
    eqs = "\n".join(
        f'    <connect name="loop{i}" site1="leg_end{i}" site2="platform_joint{i}"'
        f' solref="{_vec(solref)}" solimp="{_vec(solimp)}"/>'
        for i in range(6)
    )
    motors = "\n".join(
        f'    <motor name="leg{i}" joint="slide{i}" gear="1" ctrllimited="false"/>'
        for i in range(6)
    )
    xml = f"""<mujoco model="stewart">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{_num(timestep)}" gravity="{_vec(mdl.gravity)}" integrator="{integrator}"
          jacobian="dense" tolerance="1e-15" iterations="200">
    <flag contact="disable" refsafe="{"enable" if refsafe else "disable"}"/>
  </option>
  <worldbody>
    <body name="platform" pos="{_vec(home[:3])}" quat="{_vec(quat_home)}">
      <freejoint name="platform"/>
      <inertial pos="{_vec(mdl.c_p)}" mass="{_num(mdl.m_p)}" fullinertia="{_vec(full)}"/>
{sites}
    </body>
{chr(10).join(legs)}
  </worldbody>
  <equality>
{eqs}
  </equality>
  <actuator>
{motors}
  </actuator>
</mujoco>
"""
    model = mujoco.MjModel.from_xml_string(xml)

    def jid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def ids(obj, fmt: str) -> np.ndarray:
        return np.array([mujoco.mj_name2id(model, obj, fmt.format(i)) for i in range(6)])

    h1 = ids(mujoco.mjtObj.mjOBJ_JOINT, "u{}_1")
    h2 = ids(mujoco.mjtObj.mjOBJ_JOINT, "u{}_2")
    sl = ids(mujoco.mjtObj.mjOBJ_JOINT, "slide{}")
    lower = ids(mujoco.mjtObj.mjOBJ_BODY, "lower{}")
    # Read the lower bodies' frames back from the compiled model, so the state map uses exactly
    # the orientation MuJoCo holds (after its quaternion normalisation).
    R0c = np.empty((6, 3, 3))
    for i in range(6):
        buf = np.empty(9)
        mujoco.mju_quat2Mat(buf, model.body_quat[lower[i]])
        R0c[i] = buf.reshape(3, 3)
    free = jid("platform")
    helper = StewartMujoco(
        params=mdl,
        platform_body=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "platform"),
        free_qpos=int(model.jnt_qposadr[free]),
        free_dof=int(model.jnt_dofadr[free]),
        hinge1_qpos=model.jnt_qposadr[h1],
        hinge2_qpos=model.jnt_qposadr[h2],
        slide_qpos=model.jnt_qposadr[sl],
        hinge1_dof=model.jnt_dofadr[h1],
        hinge2_dof=model.jnt_dofadr[h2],
        slide_dof=model.jnt_dofadr[sl],
        upper_body=ids(mujoco.mjtObj.mjOBJ_BODY, "upper{}"),
        upper_site=ids(mujoco.mjtObj.mjOBJ_SITE, "leg_end{}"),
        platform_site=ids(mujoco.mjtObj.mjOBJ_SITE, "platform_joint{}"),
        eq_ids=ids(mujoco.mjtObj.mjOBJ_EQUALITY, "loop{}"),
        R0=R0c,
        base=np.array(model.body_pos[lower]),
    )
    return model, helper


def _load(model, data, helper: StewartMujoco, pose, twist, leg_forces) -> None:
    helper.set_state(model, data, pose, twist)
    helper.set_leg_forces(data, leg_forces)
    data.qfrc_applied[:] = 0.0
    data.xfrc_applied[:] = 0.0
    mujoco.mj_forward(model, data)


def rigid_forward_dynamics(
    model, data, helper: StewartMujoco, pose6, twist6, leg_forces6
) -> np.ndarray:
    """Platform ``[dv/dt; dw/dt]`` (in B) of the loop-closed multibody with rigid constraints.

    With MuJoCo's mass matrix ``M`` (``mj_fullM``), smooth forces
    ``τ = qfrc_passive + qfrc_actuator + qfrc_applied − qfrc_bias`` and the connect rows
    ``Jc`` of ``efc_J``, solves ``M q̈ = τ + Jcᵀ λ``, ``Jc q̈ + J̇c q̇ = 0`` by the null-space
    method: ``Jcᵀ = Q [R; 0]``, ``q̈ = q̈_p + N z`` with ``q̈_p = −Q₁ R⁻ᵀ J̇c q̇`` and
    ``N = Q₂``, ``(Nᵀ M N) z = Nᵀ (τ − M q̈_p)``. The reduced matrix is the (well conditioned)
    6x6 inertia of the mechanism, whatever the leg masses.
    """
    _load(model, data, helper, pose6, twist6, leg_forces6)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    tau = data.qfrc_passive + data.qfrc_actuator + data.qfrc_applied - data.qfrc_bias
    Jc, jdot_qvel = helper.constraint_jacobian_and_bias(model, data)
    nc = Jc.shape[0]
    Q, Rq = np.linalg.qr(Jc.T, mode="complete")
    Q1, N = Q[:, :nc], Q[:, nc:]
    qacc_p = -Q1 @ np.linalg.solve(Rq[:nc].T, jdot_qvel)
    z = np.linalg.solve(N.T @ M @ N, N.T @ (tau - M @ qacc_p))
    return helper.platform_acceleration(data, qacc_p + N @ z)


def soft_forward_dynamics(
    model, data, helper: StewartMujoco, pose6, twist6, leg_forces6
) -> np.ndarray:
    """Platform ``[dv/dt; dw/dt]`` (in B) from MuJoCo's own soft-constraint ``mj_forward``.

    At a consistent state (zero residual and constraint velocity) the reference acceleration
    vanishes and the only departure from the rigid solution is the constraints'
    regularisation ``R = ε · diag(A)``, ``ε = (1 − d)/d`` with ``d`` solimp's impedance (at
    most 0.9999): the error is first order in ``ε`` (measured: about 0.2 ε relative, so 2e-5 at
    d = 0.9999 and several per cent at MuJoCo's default d = 0.9). The velocity-product term
    ``J̇c q̇`` is accounted for by MuJoCo: dropping it from the rigid solve moves the result by ~1e-2.
    """
    _load(model, data, helper, pose6, twist6, leg_forces6)
    return helper.platform_acceleration(data, np.array(data.qacc))


def build_soft_family(
    params: dict, impedances: tuple[float, ...] = (0.9999, 0.9998, 0.9997), **kwargs
) -> list[tuple[mujoco.MjModel, mujoco.MjData, StewartMujoco, float]]:
    """Models that differ only in the connects' impedance ``d``, for :func:`extrapolated_soft`.

    Returns ``(model, data, helper, ε)`` per impedance, with ``ε = (1 − d)/d``.
    """
    family = []
    for d in impedances:
        solimp = (d, d, 0.001, 0.5, 2.0)
        model, helper = build_model(params, solimp=solimp, **kwargs)
        family.append((model, mujoco.MjData(model), helper, (1.0 - d) / d))
    return family


def extrapolated_soft(family, pose6, twist6, leg_forces6) -> np.ndarray:
    """MuJoCo's soft accelerations extrapolated to ``ε → 0`` (Richardson, polynomial in ``ε``).

    The soft solution is a smooth function of the regularisation ``ε``; fitting a polynomial of
    degree ``len(family) − 1`` through the members and evaluating it at 0 removes the
    regularisation error order by order (measured: ~4e-9 relative with two members, ~4e-12
    with three), so MuJoCo's own solver then confirms the rigid solution independently of the
    KKT solve above.
    """
    eps = np.array([member[3] for member in family])
    acc = np.array(
        [soft_forward_dynamics(m, d, h, pose6, twist6, leg_forces6) for m, d, h, _ in family]
    )
    vander = np.vander(eps, len(family), increasing=True)
    return np.linalg.solve(vander, acc)[0]
