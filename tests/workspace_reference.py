"""A plain NumPy reference of the workspace limits, written from the workspace definitions
(docs/workspace.md) independently of the Rust core: every margin of a pose, by brute force.

Parameters come from the parameter file's keys (``Platform.to_dict()``). The segment distance
takes the minimum over the candidates of the convex problem on the unit square: the
stationary point of the two lines when it lies inside, and the four point-to-segment
distances of the square's edges.
"""

from __future__ import annotations

import numpy as np

LIMITS = ("stroke", "base_angle", "platform_angle", "interference", "kappa")


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cx, sx = np.cos(roll), np.sin(roll)
    cy, sy = np.cos(pitch), np.sin(pitch)
    cz, sz = np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = b - a
    dd = d @ d
    t = 0.0 if dd == 0 else min(max((p - a) @ d / dd, 0.0), 1.0)
    return float(np.linalg.norm(p - (a + t * d)))


def segment_distance(p0, p1, q0, q1) -> float:
    p0, p1, q0, q1 = (np.asarray(v, dtype=float) for v in (p0, p1, q0, q1))
    cands = [
        point_segment(p0, q0, q1),
        point_segment(p1, q0, q1),
        point_segment(q0, p0, p1),
        point_segment(q1, p0, p1),
    ]
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    m = np.array([[d1 @ d1, -(d1 @ d2)], [-(d1 @ d2), d2 @ d2]])
    if abs(np.linalg.det(m)) > 1e-14 * (d1 @ d1) * (d2 @ d2) and (d1 @ d1) > 0 and (d2 @ d2) > 0:
        s, t = np.linalg.solve(m, [-(d1 @ r), d2 @ r])
        if 0 <= s <= 1 and 0 <= t <= 1:
            cands.append(float(np.linalg.norm(p0 + s * d1 - q0 - t * d2)))
    return min(cands)


def angle(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b))


class Reference:
    """The limits of one parameter dict (``Platform.to_dict()``)."""

    def __init__(self, params: dict, kappa_max: float = 1e3) -> None:
        g = params["geometry"]
        self.b = np.asarray(g["base_joints"], dtype=float)
        self.p = np.asarray(g["platform_joints"], dtype=float)
        self.home = np.asarray(g["home_pose"], dtype=float)
        self.lo, self.hi = params["legs"]["stroke"]
        self.radius = params["legs"].get("leg_radius")
        j = params.get("joints", {})
        self.base_max = j.get("base_max_angle")
        self.platform_max = j.get("platform_max_angle")
        r0 = rotation(*self.home[3:])
        n0 = self._legs(self.home)[1]
        self.a = np.asarray(j["base_axes"], dtype=float) if "base_axes" in j else n0
        self.s = (
            np.asarray(j["platform_axes"], dtype=float) if "platform_axes" in j else n0 @ r0
        )  # rows R0ᵀ n_i
        self.ell = np.mean(np.linalg.norm(self.p, axis=1))
        self.kappa_max = kappa_max

    def _legs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        R = rotation(*x[3:])
        tops = (R @ self.p.T).T + x[:3]
        vec = tops - self.b
        return vec, vec / np.linalg.norm(vec, axis=1)[:, None], R

    def check(self, x: np.ndarray) -> dict:
        x = np.asarray(x, dtype=float)
        vec, n, R = self._legs(x)
        L = np.linalg.norm(vec, axis=1)
        out: dict = {"lengths": L, "stroke_margin": np.minimum(L - self.lo, self.hi - L)}
        out["base_angle"] = np.array([angle(n[i], self.a[i]) for i in range(6)])
        out["platform_angle"] = np.array([angle(R.T @ n[i], self.s[i]) for i in range(6)])
        inf = np.full(6, np.inf)
        out["base_margin"] = self.base_max - out["base_angle"] if self.base_max else inf
        out["platform_margin"] = (
            self.platform_max - out["platform_angle"] if self.platform_max else inf
        )
        if self.radius is None:
            out["clearance"], out["pair"] = np.inf, (0, 0)
        else:
            best = (np.inf, (0, 0))
            out["pairs"] = {}
            for i in range(6):
                for k in range(i + 1, 6):
                    d = segment_distance(
                        self.b[i], self.b[i] + vec[i], self.b[k], self.b[k] + vec[k]
                    )
                    out["pairs"][(i + 1, k + 1)] = d - 2 * self.radius
                    if d - 2 * self.radius < best[0]:
                        best = (d - 2 * self.radius, (i + 1, k + 1))
            out["clearance"], out["pair"] = best
        r = (R @ self.p.T).T
        J = np.hstack([n, np.cross(r, n) / self.ell])
        sv = np.linalg.svd(J, compute_uv=False)
        out["kappa"] = sv[0] / sv[-1]
        out["kappa_margin"] = self.kappa_max - out["kappa"]
        half = 0.5 * (self.hi - self.lo)
        rel = [(m / half, 0, i + 1) for i, m in enumerate(out["stroke_margin"])]
        if self.base_max:
            rel += [(m / self.base_max, 1, i + 1) for i, m in enumerate(out["base_margin"])]
        if self.platform_max:
            rel += [(m / self.platform_max, 2, i + 1) for i, m in enumerate(out["platform_margin"])]
        if self.radius is not None:
            rel.append((out["clearance"] / half, 3, out["pair"][0]))
        rel.append((np.log(self.kappa_max / out["kappa"]) / np.log(self.kappa_max), 4, 0))
        out["relative"] = sorted(rel, key=lambda t: t[0])
        out["reachable"] = bool(
            (out["stroke_margin"] >= 0).all()
            and (out["base_margin"] >= 0).all()
            and (out["platform_margin"] >= 0).all()
            and out["clearance"] >= 0
            and out["kappa_margin"] >= 0
        )
        return out
