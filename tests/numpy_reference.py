"""A plain NumPy reference for the Stewart platform's kinematics and task-space dynamics.

Written from docs/equations.md (§1.2-1.4, §2.1-2.3) and docs/parameters.md alone, independently
of the Rust core, so that it can check the core, be checked against MuJoCo, and serve as the
baseline of the forward-dynamics benchmark.

Conventions (docs/conventions.md): pose ``x = [px, py, pz, roll, pitch, yaw]`` with
``R = Rz(yaw) Ry(pitch) Rx(roll)``; twist ``t = [v; w]`` with ``v`` the velocity of the
platform frame's origin and ``w`` the angular velocity, both in the base frame; acceleration
``[dv/dt; dw/dt]`` in the base frame; ``q`` the six leg lengths and ``u`` the six axial leg
forces (positive pushes the platform away from the base). SI units throughout.

Parameters are a dict in the schema of docs/parameters.md (the ``actuator`` table is ignored: the
functions here take leg forces). Missing keys take the values of :func:`default_params`.

Every per-leg quantity is an array with the leg as its first axis, so each step below is one
vectorised NumPy expression over the six legs.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from math import acos, cos, radians, sin

import numpy as np

__all__ = [
    "Legs",
    "Model",
    "complete_params",
    "cross",
    "default_params",
    "demanding_params",
    "energy",
    "euler_from_rotation",
    "forward_dynamics",
    "gravity_hold",
    "inverse_kinematics",
    "jacobian",
    "parse",
    "quaternion_from_rotation",
    "rotation",
    "rotation_from_quaternion",
    "skew",
    "task_space_dynamics",
]


# --------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------


def _default_geometry() -> tuple[np.ndarray, np.ndarray]:
    """The default symmetric 6-6 geometry of docs/parameters.md §2, with legs of 0.22 m at home."""
    rb, rp, z_home, l_home = 0.10, 0.08, 0.21, 0.22
    # Base joint at 10 deg, platform joint at 60 deg - a_p: the chord between them, projected on
    # the base plane, has length sqrt(l^2 - z^2), which fixes the angle between them.
    a_p = radians(50.0) - acos((rb**2 + rp**2 - (l_home**2 - z_home**2)) / (2.0 * rb * rp))
    base_deg = np.array([-10.0, 10.0, 110.0, 130.0, 230.0, 250.0])
    a = np.degrees(a_p)
    plat_deg = np.array([300.0 + a, 60.0 - a, 60.0 + a, 180.0 - a, 180.0 + a, 300.0 - a])

    def ring(radius: float, deg: np.ndarray) -> np.ndarray:
        ang = np.radians(deg)
        return np.column_stack([radius * np.cos(ang), radius * np.sin(ang), np.zeros(6)])

    return ring(rb, base_deg), ring(rp, plat_deg)


def default_params() -> dict:
    """The parameter dict (docs/parameters.md schema) of the default platform, for standalone use.

    Geometry of docs/parameters.md §2; a 1.5 kg platform modelled as a thin disc of radius 0.08 m
    (inertia diag(m r²/4, m r²/4, m r²/2) about its centre); massive two-body legs; no friction.
    """
    base, plat = _default_geometry()
    m, r = 1.5, 0.08
    return {
        "gravity": [0.0, 0.0, -9.81],
        "geometry": {
            "base_joints": base.tolist(),
            "platform_joints": plat.tolist(),
            "home_pose": [0.0, 0.0, 0.21, 0.0, 0.0, 0.0],
        },
        "platform": {
            "mass": m,
            "com": [0.0, 0.0, 0.0],
            "inertia": np.diag([m * r**2 / 4, m * r**2 / 4, m * r**2 / 2]).tolist(),
        },
        "legs": {
            "lower_mass": 0.3,
            "lower_com": 0.05,
            "lower_inertia": 1.0e-4,
            "upper_mass": 0.15,
            "upper_com": 0.05,
            "upper_inertia": 4.0e-5,
            "viscous_friction": 0.0,
            "stroke": [0.18, 0.32],
        },
    }


def demanding_params() -> dict:
    """A harder variant of the default: every term of §2 that the default leaves at zero is on.

    Offset platform COM, a full non-diagonal inertia (positive definite, with the triangle
    inequality of a real body), heavier legs with different lower/upper COMs and viscous
    friction in the prismatic joints.
    """
    p = default_params()
    p["platform"]["mass"] = 2.3
    p["platform"]["com"] = [0.012, -0.008, 0.021]
    p["platform"]["inertia"] = [
        [6.1e-3, 4.0e-4, -3.0e-4],
        [4.0e-4, 5.2e-3, 2.5e-4],
        [-3.0e-4, 2.5e-4, 9.4e-3],
    ]
    p["legs"].update(
        lower_mass=0.65,
        lower_com=0.07,
        lower_inertia=3.1e-4,
        upper_mass=0.4,
        upper_com=0.035,
        upper_inertia=1.2e-4,
        viscous_friction=7.5,
    )
    return p


@dataclass(frozen=True)
class Model:
    """The parameter dict unpacked into arrays (SI units; the symbols of docs/parameters.md §3)."""

    gravity: np.ndarray  # (3,) m/s², in B
    base: np.ndarray  # (6, 3) b_i, in B
    plat: np.ndarray  # (6, 3) p_i, in T
    home: np.ndarray  # (6,) home pose
    m_p: float  # platform mass, kg
    c_p: np.ndarray  # (3,) platform COM, in T
    I_p: np.ndarray  # (3, 3) platform inertia about its COM, in T
    m1: float  # lower leg body: mass, COM distance from b_i, transverse inertia
    e1: float
    I1: float
    m2: float  # upper leg body: mass, COM distance from p_i towards the base, inertia
    e2: float
    I2: float
    c_v: float  # viscous friction of each prismatic joint, N·s/m


def complete_params(params: dict) -> dict:
    """A deep copy of ``params`` with every missing key (one table level deep) from the default."""
    out = default_params()
    for key, value in params.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = {**out[key], **copy.deepcopy(value)}
        else:
            out[key] = copy.deepcopy(value)
    return out


def parse(params: dict | Model) -> Model:
    """Unpack a parameter dict (docs/parameters.md; missing keys: the defaults) into a Model."""
    if isinstance(params, Model):
        return params
    p = complete_params(params)
    g, pl, lg = p["geometry"], p["platform"], p["legs"]
    f = float
    return Model(
        gravity=np.asarray(p["gravity"], dtype=float).reshape(3),
        base=np.asarray(g["base_joints"], dtype=float).reshape(6, 3),
        plat=np.asarray(g["platform_joints"], dtype=float).reshape(6, 3),
        home=np.asarray(g["home_pose"], dtype=float).reshape(6),
        m_p=f(pl["mass"]),
        c_p=np.asarray(pl["com"], dtype=float).reshape(3),
        I_p=np.asarray(pl["inertia"], dtype=float).reshape(3, 3),
        m1=f(lg["lower_mass"]),
        e1=f(lg["lower_com"]),
        I1=f(lg["lower_inertia"]),
        m2=f(lg["upper_mass"]),
        e2=f(lg["upper_com"]),
        I2=f(lg["upper_inertia"]),
        c_v=f(lg["viscous_friction"]),
    )


# --------------------------------------------------------------------------------------------
# Rotations
# --------------------------------------------------------------------------------------------


def skew(a: np.ndarray) -> np.ndarray:
    """``[a]×`` for one vector (3,) or a stack (..., 3) of them."""
    a = np.asarray(a, dtype=float)
    out = np.zeros(a.shape + (3,))
    out[..., 0, 1], out[..., 0, 2] = -a[..., 2], a[..., 1]
    out[..., 1, 0], out[..., 1, 2] = a[..., 2], -a[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -a[..., 1], a[..., 0]
    return out


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` over the last axis, with broadcasting (``np.cross`` without its set-up cost)."""
    out = np.empty(np.broadcast_shapes(np.shape(a), np.shape(b)))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``R = Rz(yaw) · Ry(pitch) · Rx(roll)`` (docs/conventions.md, docs/equations.md §1.1)."""
    ca, sa, cb, sb, cg, sg = cos(roll), sin(roll), cos(pitch), sin(pitch), cos(yaw), sin(yaw)
    return np.array(
        [
            [cb * cg, cg * sa * sb - ca * sg, ca * cg * sb + sa * sg],
            [cb * sg, ca * cg + sa * sb * sg, ca * sb * sg - cg * sa],
            [-sb, cb * sa, ca * cb],
        ]
    )


def euler_from_rotation(R: np.ndarray) -> np.ndarray:
    """``[roll, pitch, yaw]`` from ``R`` (docs/equations.md §1.1); pitch in [-90°, 90°]."""
    pitch = -np.arcsin(np.clip(R[2, 0], -1.0, 1.0))
    return np.array([np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])])


def rotation_from_quaternion(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion ``[q0, q1, q2, q3]`` (scalar first)."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_from_rotation(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (scalar first, q0 >= 0) of a rotation matrix (Shepperd's method)."""
    tr = np.trace(R)
    diag = np.diag(R)
    i = int(np.argmax(np.concatenate([[tr], diag])))
    if i == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        a = i - 1
        b, c = (a + 1) % 3, (a + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[a, a] - R[b, b] - R[c, c])
        q = np.empty(4)
        q[0] = (R[c, b] - R[b, c]) / s
        q[1 + a] = 0.25 * s
        q[1 + b] = (R[b, a] + R[a, b]) / s
        q[1 + c] = (R[c, a] + R[a, c]) / s
    q = np.asarray(q, dtype=float)
    return q if q[0] >= 0 else -q


# --------------------------------------------------------------------------------------------
# Kinematics (docs/equations.md §1.2-1.3)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Legs:
    """Inverse kinematics of one pose: per-leg arrays with the leg as the first axis."""

    R: np.ndarray  # (3, 3) platform orientation
    r: np.ndarray  # (6, 3) r_i = R p_i
    s: np.ndarray  # (6, 3) platform joint centres in B
    L: np.ndarray  # (6,) leg lengths
    n: np.ndarray  # (6, 3) unit leg vectors
    J: np.ndarray  # (6, 6) rows [n_iᵀ, (r_i × n_i)ᵀ]


def inverse_kinematics(params: dict | Model, pose: np.ndarray) -> Legs:
    """Leg vectors, lengths, unit vectors and the Jacobian at ``pose`` (equations.md §1.2-1.3)."""
    mdl = parse(params)
    pose = np.asarray(pose, dtype=float)
    R = rotation(*pose[3:6])
    r = mdl.plat @ R.T
    s = pose[:3] + r
    leg = s - mdl.base
    L = np.linalg.norm(leg, axis=1)
    n = leg / L[:, None]
    J = np.hstack([n, cross(r, n)])
    return Legs(R=R, r=r, s=s, L=L, n=n, J=J)


def jacobian(params: dict | Model, pose: np.ndarray) -> np.ndarray:
    """``J`` with ``q̇ = J t`` (docs/equations.md §1.3)."""
    return inverse_kinematics(params, pose).J


# --------------------------------------------------------------------------------------------
# Dynamics (docs/equations.md §2.1-2.3)
# --------------------------------------------------------------------------------------------


def _sandwich(S: np.ndarray, M: np.ndarray) -> np.ndarray:
    """``Σ_i S_iᵀ M_i S_i`` for stacks S (6, 3, 6) and M (6, 3, 3)."""
    return np.einsum("iak,iab,ibl->kl", S, M, S)


def task_space_dynamics(
    params: dict | Model, pose: np.ndarray, twist: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, Legs]:
    """``M_x``, ``h_x``, ``g_x`` of docs/equations.md §2.3 and the leg kinematics, at one state.

    ``M_x ṫ + h_x + g_x = Jᵀ (u − c_v q̇)``: ``M_x`` (6, 6) is the task-space inertia about
    T's origin in B, ``h_x`` (6,) the velocity-quadratic terms and ``g_x`` (6,) the gravity
    wrench, each with the platform's and all six massive legs' contributions.
    """
    mdl = parse(params)
    kin = inverse_kinematics(mdl, pose)
    t = np.asarray(twist, dtype=float)
    v, w = t[:3], t[3:]
    R, r, L, n = kin.R, kin.r, kin.L, kin.n
    g = mdl.gravity
    eye = np.eye(3)

    # Platform (§2.2), about T's origin, in B.
    m = mdl.m_p
    rho = R @ mdl.c_p
    I_w = R @ mdl.I_p @ R.T
    rho_x = skew(rho)
    M_p = np.block([[m * eye, -m * rho_x], [m * rho_x, I_w - m * rho_x @ rho_x]])
    w_w_rho = cross(w, cross(w, rho))
    h_p = np.concatenate([m * w_w_rho, cross(w, I_w @ w) + m * cross(rho, w_w_rho)])
    g_p = -np.concatenate([m * g, m * cross(rho, g)])

    # Legs (§1.3-1.4, §2.1), all six at once.
    S = np.concatenate([np.broadcast_to(eye, (6, 3, 3)), -skew(r)], axis=2)  # (6, 3, 6)
    s_dot = v + cross(w, r)
    L_dot = np.einsum("ia,ia->i", n, s_dot)
    s_perp = s_dot - L_dot[:, None] * n
    omega = cross(n, s_dot) / L[:, None]
    Pi = eye - n[:, :, None] * n[:, None, :]
    m1, e1, m2, e2 = mdl.m1, mdl.e1, mdl.m2, mdl.e2
    arm2 = L - e2
    k = m1 * e1**2 + m2 * arm2**2 + mdl.I1 + mdl.I2
    k_prime = 2.0 * m2 * arm2
    mu = m1 * e1 + m2 * arm2
    M_l = m2 * n[:, :, None] * n[:, None, :] + (k / L**2)[:, None, None] * Pi
    q_l = (m2 * e2 * np.einsum("ia,ia->i", omega, omega))[:, None] * n + (
        (k_prime * L - 2.0 * k) * L_dot / L**3
    )[:, None] * s_perp
    g_l = -m2 * (n @ g)[:, None] * n - (mu / L)[:, None] * (Pi @ g)
    centripetal = cross(w, cross(w, r))

    M_x = M_p + _sandwich(S, M_l)
    h_x = h_p + np.einsum("iak,ia->k", S, np.einsum("iab,ib->ia", M_l, centripetal) + q_l)
    g_x = g_p + np.einsum("iak,ia->k", S, g_l)
    return M_x, h_x, g_x, kin


def forward_dynamics(
    params: dict | Model,
    pose6: np.ndarray,
    twist6: np.ndarray,
    leg_forces6: np.ndarray,
    disturbance6: np.ndarray | None = None,
) -> np.ndarray:
    """Platform acceleration ``[dv/dt; dw/dt]`` (in B) under ideal leg forces (equations.md §2.3).

    Solves ``M_x ṫ = Jᵀ (u − c_v J t + d) − h_x − g_x`` for ``ṫ``, with the massive two-body
    legs of §2.1 and viscous friction ``c_v`` in every prismatic joint.

    Args:
        params: a docs/parameters.md parameter dict, or a :class:`Model` from :func:`parse`. Parse
            once when calling in a loop: parsing a dict costs about as much as the dynamics.
        pose6: ``[px, py, pz, roll, pitch, yaw]``, ``R = Rz(yaw) Ry(pitch) Rx(roll)``.
        twist6: ``[v; w]``, both in B; ``v`` is the velocity of T's origin.
        leg_forces6: axial leg forces ``u`` in N, positive pushing the platform away.
        disturbance6: optional joint-space disturbance ``d`` in N.

    Returns:
        ``(6,)`` array ``[dv/dt; dw/dt]`` in B.
    """
    mdl = parse(params)
    t = np.asarray(twist6, dtype=float)
    M_x, h_x, g_x, kin = task_space_dynamics(mdl, pose6, t)
    joint = np.asarray(leg_forces6, dtype=float) - mdl.c_v * (kin.J @ t)
    if disturbance6 is not None:
        joint = joint + np.asarray(disturbance6, dtype=float)
    # M_x is symmetric positive definite; a 6x6 LU solve is as exact as a Cholesky one here.
    return np.linalg.solve(M_x, kin.J.T @ joint - h_x - g_x)


def energy(params: dict | Model, pose6: np.ndarray, twist6: np.ndarray) -> float:
    """Total mechanical energy ``E = ½ tᵀ M_x t + V`` (docs/equations.md §2.3), in J.

    ``V = −m_p gᵀ(P + R c_p) − Σ_i gᵀ(m1 c1_i + m2 c2_i)``, with the leg COMs
    ``c1 = b + e1 n`` and ``c2 = b + (L − e2) n`` (§2.1), zero at the base plane.
    """
    mdl = parse(params)
    t = np.asarray(twist6, dtype=float)
    M_x, _, _, kin = task_space_dynamics(mdl, pose6, t)
    g = mdl.gravity
    P = np.asarray(pose6, dtype=float)[:3]
    c1 = mdl.base + mdl.e1 * kin.n
    c2 = mdl.base + (kin.L - mdl.e2)[:, None] * kin.n
    V = -mdl.m_p * g @ (P + kin.R @ mdl.c_p) - np.sum((mdl.m1 * c1 + mdl.m2 * c2) @ g)
    return float(0.5 * t @ M_x @ t + V)


def gravity_hold(params: dict | Model, pose6: np.ndarray | None = None) -> np.ndarray:
    """Leg forces that hold the platform still against gravity, ``u = J⁻ᵀ g_x`` (default: home)."""
    mdl = parse(params)
    pose = mdl.home if pose6 is None else np.asarray(pose6, dtype=float)
    _, _, g_x, kin = task_space_dynamics(mdl, pose, np.zeros(6))
    return np.linalg.solve(kin.J.T, g_x)


if __name__ == "__main__":
    prm = default_params()
    home = parse(prm).home
    a_p = 60.0 - np.degrees(np.arctan2(parse(prm).plat[1, 1], parse(prm).plat[1, 0]))
    print(f"a_p = {a_p:.6f} deg")
    print("legs at home:", inverse_kinematics(prm, home).L)
    print("hold at home:", gravity_hold(prm))
    M_x = task_space_dynamics(prm, home, np.zeros(6))[0]
    print("eig(M_x) at home:", np.linalg.eigvalsh(M_x))
