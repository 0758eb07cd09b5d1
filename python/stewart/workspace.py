"""Workspace: where a platform can go.

Every limit of a pose — the stroke, the bending of the base and platform joints, leg–leg
interference and the conditioning κ — is checked in Rust, in parallel with the GIL released
(:meth:`stewart.Platform.check_poses`, :meth:`stewart.Platform.check_trajectory`). This module
wraps the results into named arrays and builds the workspaces from them: constant-orientation
maps, orientation workspaces, dexterous workspaces, Monte-Carlo volumes, boundaries by ray
bisection, the inscribed ball, the travel ranges of a data sheet and the maps that the
figures of ``stewart workspace`` draw (:mod:`stewart.figures.workspace`,
:mod:`stewart.report.workspace`). ``docs/workspace.md`` defines every margin.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from stewart import _core
from stewart.errors import InputError, SingularityError, UnreachablePoseError
from stewart.options import RunOptions, run_options

#: The limits by code, as ``binding`` numbers them.
LIMITS: tuple[str, ...] = ("stroke", "base_angle", "platform_angle", "interference", "kappa")
#: The pose coordinates.
AXES: tuple[str, ...] = ("x", "y", "z", "roll", "pitch", "yaw")
#: Default refusal size of a result (bytes).
MAX_MEMORY = 1 << 31


@dataclass(frozen=True, repr=False)
class PoseChecks:
    """Every margin of N poses (arrays of N rows; one pose gives rows of one less dimension).

    Margins are positive inside their limit: ``stroke_margin = min(L - L_min, L_max - L)`` (m),
    ``base_margin``/``platform_margin`` = limit − angle (rad, ``inf`` without a limit),
    ``clearance`` = smallest segment distance between two legs − 2 ``leg_radius`` (m, ``inf``
    without a leg radius) with its ``pair`` of legs (1–6), ``kappa_margin = kappa_max − κ``.
    ``binding`` is the code (index into :data:`LIMITS`) of the limit with the smallest relative
    margin, ``binding_leg`` its leg (0 for κ; the pair for interference in ``binding_pair``).
    """

    lengths: np.ndarray
    stroke_margin: np.ndarray
    base_angle: np.ndarray
    base_margin: np.ndarray
    platform_angle: np.ndarray
    platform_margin: np.ndarray
    clearance: np.ndarray
    pair: np.ndarray
    kappa: np.ndarray
    kappa_margin: np.ndarray
    binding: np.ndarray
    binding_leg: np.ndarray
    binding_pair: np.ndarray
    relative_margin: np.ndarray
    reachable: np.ndarray

    @property
    def binding_name(self) -> np.ndarray:
        """The binding limit's name per pose."""
        names: np.ndarray = np.asarray(LIMITS, dtype=object)[self.binding]
        return names

    def __len__(self) -> int:
        return 1 if self.reachable.ndim == 0 else len(self.reachable)

    def __repr__(self) -> str:
        """A summary of bounded length (the arrays are the attributes): how many poses, how
        many reachable, which limits bind and the smallest margins."""
        n = len(self)
        reach = int(np.count_nonzero(self.reachable))
        codes, counts = np.unique(np.atleast_1d(self.binding), return_counts=True)
        binding = ", ".join(
            f"{LIMITS[int(c)]} {int(k)}" for c, k in zip(codes, counts, strict=True)
        )
        stroke = float(np.min(self.stroke_margin))
        kappa = float(np.min(self.kappa_margin))
        return (
            f"PoseChecks({n} pose{'s' if n != 1 else ''}, {reach} reachable; binding: "
            f"{binding}; smallest stroke margin {stroke:.4g} m, kappa margin {kappa:.4g})"
        )


def _pose_checks(
    values: np.ndarray,
    pair: np.ndarray,
    binding: np.ndarray,
    legs: np.ndarray,
    reachable: np.ndarray,
    batched: bool,
) -> PoseChecks:
    """Named views of the core's outputs: the (N, 40) float table, the (N, 2) leg pairs, the
    (N,) binding codes, the (N, 2) binding legs and the (N,) reachable flags."""
    t = values

    def legs6(k: int) -> np.ndarray:
        return t[:, k : k + 6]

    checks = PoseChecks(
        lengths=legs6(0),
        stroke_margin=legs6(6),
        base_angle=legs6(12),
        base_margin=legs6(18),
        platform_angle=legs6(24),
        platform_margin=legs6(30),
        clearance=t[:, 36],
        pair=pair,
        kappa=t[:, 37],
        kappa_margin=t[:, 38],
        binding=binding,
        binding_leg=legs[:, 0],
        binding_pair=legs,
        relative_margin=t[:, 39],
        reachable=reachable,
    )
    if batched:
        return checks
    return PoseChecks(**{k: v[0] for k, v in checks.__dict__.items()})


@dataclass(frozen=True)
class TrajectoryCheck:
    """The first crossing of a limit along a trajectory (``ok`` when there is none).

    ``time`` is the first unreachable time to 1e-9 s (between the last reachable tick and the
    first unreachable one, ``tick_time``); ``limit``, ``leg`` (or ``pair``), ``margin`` (in the
    limit's unit, negative) and ``value`` (the length, angle, clearance or κ) describe it at
    ``pose``. When ``ok``, they describe the tightest tick instead.
    """

    ok: bool
    ticks: int
    time: float | None
    tick_time: float | None
    limit: str
    leg: int | None
    pair: tuple[int, int] | None
    margin: float
    value: float
    pose: np.ndarray
    min_relative_margin: float
    duration: float
    rate: float
    kappa_max: float

    def describe(self, platform: Any = None) -> str:
        """One sentence: where the reference first leaves the workspace (or that it stays)."""
        if self.ok:
            return (
                f"every one of the {self.ticks} ticks is reachable; tightest limit {self.limit} "
                f"(margin {self.margin:.4g})"
            )
        t = f"at t = {self.time:.6f} s"
        if self.limit == "stroke":
            span = ""
            if platform is not None:
                lo, hi = platform.stroke
                span = f", outside the stroke [{lo}, {hi}] m"
            return f"the reference needs leg {self.leg} = {self.value:.6f} m {t}{span}"
        if self.limit in ("base_angle", "platform_angle"):
            joint = self.limit.split("_")[0]
            key = f"joints.{joint}_max_angle"
            return (
                f"the reference bends {joint} joint {self.leg} by {self.value:.6f} rad {t}, "
                f"{-self.margin:.3g} rad beyond {key}"
            )
        if self.limit == "interference":
            assert self.pair is not None
            return (
                f"the reference makes legs {self.pair[0]} and {self.pair[1]} interfere {t} "
                f"(clearance {self.value:.3e} m)"
            )
        return (
            f"the reference reaches κ = {self.value:.4g} {t}, above kappa_max = {self.kappa_max:g}"
        )

    def raise_if_failed(self, platform: Any = None, prefix: str = "") -> None:
        """Raises :class:`~stewart.UnreachablePoseError` (κ: :class:`~stewart.SingularityError`)
        naming the time and the leg or pair when a limit is crossed."""
        if self.ok:
            return
        cls = SingularityError if self.limit == "kappa" else UnreachablePoseError
        raise cls(prefix + self.describe(platform))


def _trajectory_check(d: dict[str, Any]) -> TrajectoryCheck:
    leg, leg2 = d["leg"], d["leg2"]
    return TrajectoryCheck(
        ok=d["time"] is None,
        ticks=d["ticks"],
        time=d["time"],
        tick_time=d["tick_time"],
        limit=d["limit"],
        leg=leg,
        pair=(leg, leg2) if leg2 is not None else None,
        margin=d["margin"],
        value=d["value"],
        pose=d["pose"],
        min_relative_margin=d["min_relative_margin"],
        duration=d["duration"],
        rate=d["rate"],
        kappa_max=d["kappa_max"],
    )


def check_reference(
    platform: _core.Platform,
    trajectory: _core.Trajectory,
    duration: float | None = None,
    *,
    options: RunOptions | None = None,
    control_rate: float | None = None,
    kappa_max: float | None = None,
    initial_pose: Any = None,
    prefix: str = "",
) -> TrajectoryCheck:
    """Refuses a reference (and an initial pose) that crosses any limit at a control tick;
    used by :func:`stewart.simulate` with ``check_reference=True`` and by ``stewart run``.
    The run is ``options`` (a :class:`~stewart.RunOptions`) with ``duration``,
    ``control_rate``, ``kappa_max`` and ``initial_pose`` on top when given; it reads those
    four."""
    opts = run_options(
        options,
        duration=duration,
        control_rate=control_rate,
        kappa_max=kappa_max,
        initial_pose=initial_pose,
    )
    duration, control_rate, kappa_max = opts.duration, opts.control_rate, opts.kappa_max
    initial_pose = opts.initial_pose
    result: TrajectoryCheck = platform.check_trajectory(
        trajectory, duration, rate=control_rate, kappa_max=kappa_max
    )
    result.raise_if_failed(platform, prefix)
    if initial_pose is not None:
        c = platform.check_poses(np.asarray(initial_pose, dtype=float), kappa_max=kappa_max)
        if not c.reachable:
            name = LIMITS[int(c.binding)]
            cls = SingularityError if name == "kappa" else UnreachablePoseError
            raise cls(
                f"{prefix}the initial pose is not reachable: {name} (leg {int(c.binding_leg)}), "
                f"relative margin {float(c.relative_margin):.3g}"
            )
    return result


# ---------------------------------------------------------------------------------------------
# Maps


Range = float | tuple[float, float, int]


def _axis(name: str, r: Range) -> tuple[float, float, int]:
    if isinstance(r, (int, float, np.integer, np.floating)):
        v = float(r)
        return (v, v, 1)
    try:
        lo, hi, n = r
    except (TypeError, ValueError):
        raise InputError(f"invalid `{name}`: expected a number or (lo, hi, n), got {r!r}") from None
    if int(n) != n or n < 1:
        raise InputError(f"invalid `{name}`: n = {n} must be a positive integer")
    return (float(lo), float(hi), int(n))


@dataclass
class WorkspaceMap:
    """A grid of poses with, per point, ``reachable``, the ``binding`` limit code, its ``leg``
    (``leg2``: the second leg of an interfering pair) and the ``relative_margin``; arrays have
    one dimension per varying axis (``axes`` names them, ``values`` gives their values).

    ``volume`` is the reachable count times the grid cell (m³, or rad³ for orientations) and
    ``volume_error`` half a cell for each grid point on the boundary (a point whose neighbour
    along an axis differs): the discretisation error, not a statistical one.
    """

    axes: tuple[str, ...]
    values: tuple[np.ndarray, ...]
    reachable: np.ndarray
    binding: np.ndarray
    leg: np.ndarray
    leg2: np.ndarray
    relative_margin: np.ndarray
    fixed: dict[str, float] = field(default_factory=dict)

    @property
    def cell(self) -> float:
        """The measure of one grid cell (product of the spacings)."""
        return float(np.prod([v[1] - v[0] for v in self.values if len(v) > 1]))

    @property
    def volume(self) -> float:
        return float(self.reachable.sum()) * self.cell

    @property
    def volume_error(self) -> float:
        r = self.reachable
        edge = np.zeros(r.shape, dtype=bool)
        for ax in range(r.ndim):
            if r.shape[ax] < 2:
                continue
            diff = np.diff(r, axis=ax) != 0
            pad_lo = [(0, 0)] * r.ndim
            pad_hi = [(0, 0)] * r.ndim
            pad_lo[ax] = (1, 0)
            pad_hi[ax] = (0, 1)
            edge |= np.pad(diff, pad_lo) | np.pad(diff, pad_hi)
        return 0.5 * float(edge.sum()) * self.cell

    @property
    def binding_name(self) -> np.ndarray:
        names: np.ndarray = np.asarray(LIMITS, dtype=object)[self.binding]
        return names


def _map(
    table: np.ndarray, axes: list[tuple[float, float, int]], fixed_names: Sequence[str]
) -> WorkspaceMap:
    shape = tuple(a[2] for a in axes)
    varying = [i for i, a in enumerate(axes) if a[2] > 1]
    out_shape = tuple(shape[i] for i in varying)
    cols = [table[:, k].reshape(shape).reshape(out_shape) for k in range(5)]
    return WorkspaceMap(
        axes=tuple(AXES[i] for i in varying),
        values=tuple(np.linspace(axes[i][0], axes[i][1], axes[i][2]) for i in varying),
        reachable=cols[0] == 1.0,
        binding=cols[1].astype(np.int64),
        leg=cols[2].astype(np.int64),
        leg2=cols[3].astype(np.int64),
        relative_margin=cols[4],
        fixed={AXES[i]: axes[i][0] for i in range(6) if axes[i][2] == 1 and AXES[i] in fixed_names},
    )


def grid(
    platform: _core.Platform,
    x: Range,
    y: Range,
    z: Range,
    roll: Range = 0.0,
    pitch: Range = 0.0,
    yaw: Range = 0.0,
    *,
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
    threads: int | None = None,
    max_memory: int = MAX_MEMORY,
) -> WorkspaceMap:
    """Every pose of a grid: each coordinate a number or ``(lo, hi, n)`` (``n`` values from
    ``lo`` to ``hi``). A grid whose result would exceed ``max_memory`` bytes is refused."""
    axes = [_axis(n, r) for n, r in zip(AXES, (x, y, z, roll, pitch, yaw), strict=True)]
    table = _core.workspace_grid(
        platform, axes, kappa_max=kappa_max, threads=threads, max_memory=max_memory
    )
    return _map(table, axes, AXES)


def constant_orientation(
    platform: _core.Platform,
    x: Range,
    y: Range,
    z: Range,
    orientation: Sequence[float] = (0.0, 0.0, 0.0),
    **kw: Any,
) -> WorkspaceMap:
    """The constant-orientation workspace on a grid of positions at ``orientation``
    ``[roll, pitch, yaw]`` (rad)."""
    o = _three("orientation", orientation)
    return grid(platform, x, y, z, o[0], o[1], o[2], **kw)


def orientation_workspace(
    platform: _core.Platform,
    position: Sequence[float] | np.ndarray,
    roll: Range,
    pitch: Range,
    yaw: Range,
    **kw: Any,
) -> WorkspaceMap:
    """The orientation workspace at ``position`` on a grid of Z-Y-X angles (rad)."""
    p = _three("position", position)
    return grid(platform, p[0], p[1], p[2], roll, pitch, yaw, **kw)


def orientation_box(
    half_widths: Sequence[float], n: int = 3, centre: Sequence[float] = (0.0, 0.0, 0.0)
) -> np.ndarray:
    """``n³`` orientations on a grid over ``centre ± half_widths`` (corners included), (K, 3)."""
    h = _three("box", half_widths)
    if (h < 0).any():
        raise InputError(f"invalid `box`: half-widths {h.tolist()} must not be negative")
    c = _three("centre", centre)
    if int(n) != n or n < 1:
        raise InputError(f"invalid `n`: {n} must be a positive integer")
    ticks = [
        np.linspace(c[i] - h[i], c[i] + h[i], n) if n > 1 else np.array([c[i]]) for i in range(3)
    ]
    g = np.meshgrid(*ticks, indexing="ij")
    return np.stack([a.ravel() for a in g], axis=1)


def dexterous(
    platform: _core.Platform,
    x: Range,
    y: Range,
    z: Range,
    box: Sequence[float] = (np.radians(5.0),) * 3,
    *,
    per_axis: int = 3,
    centre_orientation: Sequence[float] = (0.0, 0.0, 0.0),
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
    threads: int | None = None,
    max_memory: int = MAX_MEMORY,
) -> WorkspaceMap:
    """The dexterous (total-orientation) workspace: the positions at which every orientation
    of the box ``centre_orientation ± box`` (rad) is reachable, the box sampled at
    ``per_axis³`` orientations including its corners. At an unreachable position the map keeps
    the first failing orientation's limit."""
    axes = [_axis(n, r) for n, r in zip(AXES[:3], (x, y, z), strict=True)] + [(0.0, 0.0, 1)] * 3
    o = orientation_box(box, per_axis, centre_orientation)
    table = _core.workspace_dexterous(
        platform, axes, o, kappa_max=kappa_max, threads=threads, max_memory=max_memory
    )
    return _map(table, axes, AXES[:3])


@dataclass(frozen=True)
class Volume:
    """A Monte-Carlo volume with one standard error (binomial: ``V_box sqrt(p(1-p)/N)``)."""

    volume: float
    std_error: float
    samples: int
    hits: int

    @property
    def saturated(self) -> bool:
        """Every sample was reachable: the box lies inside the workspace, so ``volume`` is the
        box's and says nothing about the workspace (a bigger box is needed)."""
        return self.hits == self.samples


def volume(
    platform: _core.Platform,
    kind: str,
    lo: Sequence[float] | np.ndarray,
    hi: Sequence[float] | np.ndarray,
    *,
    orientation: Sequence[float] = (0.0, 0.0, 0.0),
    position: Sequence[float] | None = None,
    box: Sequence[float] = (np.radians(5.0),) * 3,
    per_axis: int = 3,
    samples: int = 100_000,
    seed: int = 0,
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
    threads: int | None = None,
) -> Volume:
    """The volume of a workspace inside the box ``[lo, hi]`` from ``samples`` uniform points:
    ``kind`` is ``"constant_orientation"`` (positions at ``orientation``), ``"orientation"``
    (angles at ``position``, rad³) or ``"dexterous"`` (positions where the orientation box
    ``orientation ± box`` holds)."""
    lo3, hi3 = _three("lo", lo), _three("hi", hi)
    if (hi3 < lo3).any():
        raise InputError(
            f"invalid `box`: hi {hi3.tolist()} below lo {lo3.tolist()} (negative extent)"
        )
    if kind == "constant_orientation":
        fixed: Any = _three("orientation", orientation)
    elif kind == "orientation":
        if position is None:
            raise InputError("invalid `position`: the orientation workspace needs a position")
        fixed = _three("position", position)
    elif kind == "dexterous":
        fixed = orientation_box(box, per_axis, orientation)
    else:
        raise InputError(
            f"invalid `kind`: {kind!r}; expected constant_orientation, orientation or dexterous"
        )
    if int(samples) != samples or samples < 1:
        raise InputError(f"invalid `samples`: {samples} must be a positive integer")
    v, e, n, h = _core.workspace_volume(
        platform,
        kind,
        tuple(lo3),
        tuple(hi3),
        fixed,
        int(samples),
        seed=int(seed),
        kappa_max=kappa_max,
        threads=threads,
    )
    return Volume(v, e, n, h)


# ---------------------------------------------------------------------------------------------
# Boundaries, inscribed ball, travel ranges


@dataclass(frozen=True)
class Boundary:
    """Ray bisection from ``centre`` along each direction: the last reachable parameter ``t``
    (pose ``poses``), the first unreachable ``t_out`` (``inf`` if the ray stayed inside up to
    ``t_max``) and the limit crossed there (``binding`` code, ``leg``, ``leg2``)."""

    centre: np.ndarray
    directions: np.ndarray
    t: np.ndarray
    t_out: np.ndarray
    poses: np.ndarray
    binding: np.ndarray
    leg: np.ndarray
    leg2: np.ndarray

    @property
    def binding_name(self) -> np.ndarray:
        names: np.ndarray = np.asarray(LIMITS, dtype=object)[self.binding]
        return names


def _home(platform: _core.Platform, centre: Any) -> np.ndarray:
    return platform.home_pose if centre is None else np.asarray(centre, dtype=float)


def boundary(
    platform: _core.Platform,
    directions: Any,
    centre: Any = None,
    *,
    t_max: float = 1.0,
    step: float = 1e-3,
    tol: float = 1e-9,
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
    threads: int | None = None,
) -> Boundary:
    """The first boundary crossing along ``centre + t d`` for each 6-vector ``d`` (rows of
    ``directions``; 3-vectors move the position only), marching in steps of ``step`` up to
    ``t_max`` and bisecting to ``tol``. ``centre`` (default: home) must be reachable."""
    c = _home(platform, centre)
    d = np.atleast_2d(np.asarray(directions, dtype=float))
    if d.ndim != 2 or d.shape[1] not in (3, 6):
        raise InputError(f"invalid `directions`: expected shape (K, 3) or (K, 6), got {d.shape}")
    if d.shape[1] == 3:
        d = np.hstack([d, np.zeros((len(d), 3))])
    rows, poses = _core.workspace_boundaries(
        platform, c, d, t_max, step, tol, kappa_max=kappa_max, threads=threads
    )
    return Boundary(
        centre=c,
        directions=d,
        t=rows[:, 0],
        t_out=rows[:, 1],
        poses=poses,
        binding=rows[:, 2].astype(np.int64),
        leg=rows[:, 3].astype(np.int64),
        leg2=rows[:, 4].astype(np.int64),
    )


def sphere_directions(n: int) -> np.ndarray:
    """``n`` unit vectors spread evenly over the sphere (a Fibonacci lattice), (n, 3)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5.0**0.5) * k
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


@dataclass(frozen=True)
class Ball:
    """The largest ball of positions about ``centre`` (at its orientation) found reachable:
    the smallest first-crossing distance over the rays; ``limit`` binds along ``direction``."""

    radius: float
    direction: np.ndarray
    limit: str
    rays: int


def inscribed_ball(
    platform: _core.Platform,
    centre: Any = None,
    *,
    rays: int = 2000,
    tol: float = 1e-9,
    **kw: Any,
) -> Ball:
    """The inscribed ball of positions about ``centre``: every position closer than the
    radius is reachable along each of ``rays`` directions (an upper bound that tightens as
    ``rays`` grows; the ray march step is ``step``)."""
    b = boundary(platform, sphere_directions(rays), centre, tol=tol, **kw)
    k = int(np.argmin(b.t))
    return Ball(float(b.t[k]), b.directions[k, :3], LIMITS[b.binding[k]], rays)


@dataclass(frozen=True)
class TravelRanges:
    """Single-axis travel about ``centre``: for each coordinate (``AXES``) the reachable
    offsets ``negative`` (≤ 0) and ``positive`` (≥ 0), the limit that stops each, and the
    ``combined`` scale: the fraction of the single-axis ranges that holds on every axis at once
    (the box's 3⁶ vertices, edge and face centres). ``*_open`` marks a range that reached the
    end of its search (``reach`` m, ``reach_angle`` rad) without meeting a limit."""

    centre: np.ndarray
    negative: np.ndarray
    positive: np.ndarray
    negative_limit: tuple[str, ...]
    positive_limit: tuple[str, ...]
    negative_pose: np.ndarray
    positive_pose: np.ndarray
    combined: float
    tol: float
    negative_open: np.ndarray
    positive_open: np.ndarray

    def to_markdown(self) -> str:
        """The data-sheet table (mm and degrees)."""
        lines = [
            "| axis | negative | positive | stopped by (−, +) | combined |",
            "|---|---|---|---|---|",
        ]
        for i, name in enumerate(AXES):
            if i < 3:
                unit, f = "mm", 1e3
            else:
                unit, f = "°", float(np.degrees(1.0))
            ge_n = "≤ " if self.negative_open[i] else ""
            ge_p = "≥ " if self.positive_open[i] else ""
            neg = f"{ge_n}{self.negative[i] * f:.2f} {unit}"
            pos = f"{ge_p}+{self.positive[i] * f:.2f} {unit}"
            lines.append(
                f"| {name} | {neg} | {pos} "
                f"| {self.negative_limit[i]}, {self.positive_limit[i]} "
                f"| ±{self.combined * min(-self.negative[i], self.positive[i]) * f:.2f} {unit} |"
            )
        return "\n".join(lines) + "\n"


def position_reach(platform: _core.Platform, centre: Any = None) -> float:
    """A distance (m) no reachable position lies farther from ``centre`` (default: home):
    every leg ``i`` satisfies ``|p + R a_i - b_i| <= L_max``, so
    ``|p - c| <= L_max + max|a_i| + max|b_i| + |c|``. Sizes every search from the platform."""
    c = _home(platform, centre)
    a = float(np.linalg.norm(platform.platform_joints, axis=1).max())
    b = float(np.linalg.norm(platform.base_joints, axis=1).max())
    return float(platform.stroke[1] + a + b + np.linalg.norm(c[:3]))


def march_step(reach_m: float) -> float:
    """The ray-march step (m) for a search out to ``reach_m``: 1 mm up to 1 m of reach, a
    thousandth of the reach beyond (so a big platform costs as many steps as a small one)."""
    return 1e-3 * max(1.0, float(reach_m))


def _limit_label(code: int, leg: int, leg2: int) -> str:
    name = LIMITS[code]
    if name == "kappa":
        return "κ"
    if name == "interference":
        return f"interference {leg}–{leg2}"
    return f"{name} {leg}"


def travel_ranges(
    platform: _core.Platform,
    centre: Any = None,
    *,
    reach: float | None = None,
    reach_angle: float = float(np.pi),
    step_position: float | None = None,
    step_angle: float = float(np.radians(0.5)),
    tol: float = 1e-9,
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
) -> TravelRanges:
    """The travel range of each pose coordinate alone about ``centre`` (default: home), by ray
    bisection to ``tol``, and the combined scale. Positions march in steps of
    ``step_position`` up to ``reach`` m, angles in steps of ``step_angle`` up to
    ``reach_angle`` rad; ``reach`` defaults to :func:`position_reach` (no position lies
    farther) and ``step_position`` to :func:`march_step` of it."""
    c = _home(platform, centre)
    if reach is None:
        reach = max(1.0, position_reach(platform, c))
    if step_position is None:
        step_position = march_step(reach)
    rows, poses = _core.workspace_travel(
        platform, c, reach, reach_angle, step_position, step_angle, tol, kappa_max=kappa_max
    )
    neg, pos = -rows[0::2, 0], rows[1::2, 0]
    open_ = np.isinf(rows[:, 1])
    labels = [
        "search end" if o else _limit_label(int(r[2]), int(r[3]), int(r[4]))
        for r, o in zip(rows, open_, strict=True)
    ]
    combined = _core.workspace_combined(platform, c, -neg, pos, tol=1e-6, kappa_max=kappa_max)
    return TravelRanges(
        centre=c,
        negative=neg,
        positive=pos,
        negative_limit=tuple(labels[0::2]),
        positive_limit=tuple(labels[1::2]),
        negative_pose=poses[0::2],
        positive_pose=poses[1::2],
        combined=combined,
        tol=tol,
        negative_open=open_[0::2],
        positive_open=open_[1::2],
    )


def _three(name: str, v: Any) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,):
        raise InputError(f"invalid `{name}`: expected 3 numbers, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise InputError(f"invalid `{name}`: {a.tolist()} must be finite")
    return a


# ---------------------------------------------------------------------------------------------
# What the figures draw: the limits that bind, the box, the slices


def legend_limits(maps: Sequence[WorkspaceMap]) -> list[int]:
    """The codes of the limits that bind somewhere in ``maps`` (a figure's legend lists only
    these)."""
    codes: set[int] = set()
    for m in maps:
        codes.update(int(c) for c in np.unique(m.binding))
    return sorted(codes)


@dataclass(frozen=True)
class Extent:
    """The box of positions a platform's workspace figures and volumes cover: the bounding
    box of the constant-orientation boundary about home (``rays`` ray bisections out to
    :func:`position_reach`), widened by ``pad`` of its size on every side (and again on each
    face where a ``face_points²`` grid finds a reachable position) and kept above the base
    plane. ``inner_lo``/``inner_hi`` is the boundary's own bounding box."""

    lo: np.ndarray
    hi: np.ndarray
    inner_lo: np.ndarray
    inner_hi: np.ndarray


def home_boundary(
    platform: _core.Platform, rays: int, kappa_max: float = _core.DEFAULT_KAPPA_MAX
) -> Boundary:
    """The constant-orientation workspace's boundary about home: ``rays`` directions of a
    sphere, each bisected out to :func:`position_reach` in steps of :func:`march_step`."""
    r = position_reach(platform)
    return boundary(
        platform,
        sphere_directions(rays),
        t_max=r,
        step=march_step(r),
        tol=1e-6 * max(1.0, r),
        kappa_max=kappa_max,
    )


def extent(
    platform: _core.Platform,
    *,
    rays: int = 400,
    pad: float = 0.1,
    face_points: int = 61,
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
) -> Extent:
    """The :class:`Extent` of ``platform``'s workspace at the home orientation: derived from
    the platform alone, so a big base gets a big box and a small one a small box."""
    p = home_boundary(platform, rays, kappa_max).poses[:, :3]
    lo, hi = p.min(axis=0), p.max(axis=0)
    size = np.maximum(hi - lo, 1e-6)
    lo_p, hi_p = lo - pad * size, hi + pad * size
    lo_p[2] = max(lo_p[2], 0.0)
    # The workspace need not be star-shaped about home: push out every face of the box on
    # which a grid of positions finds a reachable one, until none does.
    for _ in range(20):
        grown = False
        for axis in range(3):
            for side, face in ((0, lo_p), (1, hi_p)):
                spans: list[Range] = [
                    (float(lo_p[k]), float(hi_p[k]), face_points) for k in range(3)
                ]
                spans[axis] = float(face[axis])
                if not grid(platform, *spans, kappa_max=kappa_max).reachable.any():
                    continue
                if side == 0 and axis == 2 and lo_p[2] <= 0.0:
                    continue  # the base plane
                face[axis] += (pad if side else -pad) * size[axis]
                if axis == 2:
                    lo_p[2] = max(lo_p[2], 0.0)
                grown = True
        if not grown:
            break
    return Extent(lo_p, hi_p, lo, hi)


def slice_maps(
    platform: _core.Platform,
    *,
    n: int = 121,
    half_width: float | None = None,
    z_levels: Sequence[float] | None = None,
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
    box: Extent | None = None,
) -> list[tuple[str, WorkspaceMap]]:
    """The maps of ``slices.png`` with their titles: xy slices at four heights and the xz and
    yz slices through home. Every extent comes from the platform's :func:`extent` (the xy
    span is the box's, ``half_width`` m about home if given; the heights are home and
    fractions of the travel below and above it, ``z_levels`` if given)."""
    home = platform.home_pose
    e = box if box is not None else extent(platform, kappa_max=kappa_max)
    if half_width is not None:
        xs = (home[0] - half_width, home[0] + half_width, n)
        ys = (home[1] - half_width, home[1] + half_width, n)
    else:
        w = float(max(home[0] - e.lo[0], e.hi[0] - home[0], home[1] - e.lo[1], e.hi[1] - home[1]))
        xs = (home[0] - w, home[0] + w, n)
        ys = (home[1] - w, home[1] + w, n)
    down, up = home[2] - e.inner_lo[2], e.inner_hi[2] - home[2]
    zs = (
        list(z_levels)
        if z_levels is not None
        else [home[2] - 0.5 * down, home[2], home[2] + 0.4 * up, home[2] + 0.8 * up]
    )
    zspan = (float(e.lo[2]), float(e.hi[2]), n)
    maps: list[tuple[str, WorkspaceMap]] = []
    for z in zs:
        m = constant_orientation(platform, xs, ys, float(z), kappa_max=kappa_max)
        maps.append((f"xy at z = {z * 1e3:.0f} mm (area {m.volume * 1e4:.1f} cm²)", m))
    m = constant_orientation(platform, xs, float(home[1]), zspan, kappa_max=kappa_max)
    maps.append((f"xz at y = {home[1] * 1e3:.0f} mm", m))
    m = constant_orientation(platform, float(home[0]), ys, zspan, kappa_max=kappa_max)
    maps.append((f"yz at x = {home[0] * 1e3:.0f} mm", m))
    return maps
