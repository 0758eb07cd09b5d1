"""Identification of the inertial, drive and friction parameters from a recorded motion.

The dynamics are linear in θ (``Platform.parameters``; names and units from
``Platform.parameter_names``): ``Y(q, q̇, q̇, q̈) θ = u`` with ``Y`` the joint-space regressor
(``Platform.regressor``). Stacked over a record this is ``W θ = u``; only the base parameters
(``Platform.base_parameters``: the upper leg bodies merge into the platform as point masses at
its joints) are determined by any motion. This module

- turns a record into samples ``(q, q̇, q̈, u)``: a :class:`~stewart.SimulationResult` or HIL
  session (:func:`record_from_result`), or plain arrays from hardware
  (:func:`record_from_arrays`, forces or currents × ``N k_T``); rates and accelerations, when not
  given, by a zero-phase Butterworth low-pass of the lengths and the forces alike (scipy's
  ``filtfilt``, order 4, forward and backward) then second-order central differences;
- solves weighted least squares per leg over the base parameters (:func:`identify`): θ̂, standard
  errors ``σ̂² (WᵀW)⁻¹``, relative standard deviations, the condition number of the
  column-scaled ``W``, residual RMS per leg and the identified :class:`~stewart.Platform` (or,
  with ``consistent=True``, a nonlinear least-squares fit through a log-Cholesky
  parameterization of the pseudo-inertia, so that the result is always physical);
- designs excitation trajectories (:func:`excitation`): a finite Fourier series per pose
  coordinate, starting and ending at rest, optimised for the condition number of ``W`` under
  every workspace limit and leg speed and force limits.

scipy is an optional extra (``pip install stewart[identification]``).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stewart import _core
from stewart.errors import InputError, ParameterError, StewartError, UnobservableError

__all__ = [
    "Excitation",
    "Identification",
    "Record",
    "excitation",
    "identify",
    "predict_forces",
    "record_from_arrays",
    "record_from_result",
]

#: Default cutoff of the zero-phase low-pass, Hz.
DEFAULT_CUTOFF = 25.0
#: Butterworth order of the low-pass (applied twice: forward and backward).
FILTER_ORDER = 4
#: The size of a parameter whose prior is zero, by unit (for the rank test of :func:`identify`).
_UNIT_FLOOR = {"kg": 0.01, "kg·m": 1e-4, "kg·m²": 1e-6, "N·s/m": 0.1, "N": 0.1}


def _scipy() -> Any:
    try:
        import scipy.linalg
        import scipy.optimize
        import scipy.signal
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "stewart.identification needs scipy: pip install 'stewart[identification]'"
        ) from e
    return scipy


def _array(name: str, value: Any, shape: tuple[int | None, ...]) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise InputError(f"invalid `{name}`: not an array of numbers ({e})") from None
    if a.ndim != len(shape) or any(
        s is not None and s != n for s, n in zip(shape, a.shape, strict=False)
    ):
        want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise InputError(f"invalid `{name}`: expected shape {want}, got {a.shape}")
    bad = np.argwhere(~np.isfinite(a))
    if len(bad):
        idx = tuple(int(i) for i in bad[0])
        raise InputError(f"invalid `{name}`: sample {idx} is {a[idx]} (not finite)")
    return a


# ---------------------------------------------------------------------------------------------
# Small dense least squares through the Gram matrix of the column-scaled W (a few dgemm and a
# 17 × 17 eigendecomposition: fast, and unaffected by threaded LAPACK on a busy machine).


def _scaled_gram(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Column norms of ``w`` and the Gram matrix of the column-scaled ``w``."""
    g = w.T @ w
    sc = np.sqrt(np.maximum(np.diag(g), 1e-300))
    return sc, g / np.outer(sc, sc)


def _singular(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Singular values (descending) and right singular vectors (rows) from a Gram matrix."""
    ev, vec = np.linalg.eigh(g)
    order = np.argsort(ev)[::-1]
    return np.sqrt(np.maximum(ev[order], 0.0)), vec[:, order].T


def _lstsq(w: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Least squares by the normal equations of the column-scaled ``w``, with one step of
    iterative refinement (accurate to rounding for the condition numbers met here)."""
    sc, g = _scaled_gram(w)
    gi = np.linalg.inv(g)
    x = gi @ ((w.T @ b) / sc)
    r = b - w @ (x / sc)
    x = x + gi @ ((w.T @ r) / sc)
    out: np.ndarray = x / sc
    return out


# ---------------------------------------------------------------------------------------------
# Records


@dataclass(frozen=True)
class Record:
    """Samples for identification: ``time`` (N,), leg lengths ``q``, rates ``qd``, accelerations
    ``qdd`` and leg forces ``force`` (N, 6), with ``method`` saying how the rates and
    accelerations were obtained."""

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    force: np.ndarray
    method: str
    pose_guess: np.ndarray | None = None
    raw_force: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.time)


def _lowpass(x: np.ndarray, fs: float, cutoff: float) -> np.ndarray:
    sp = _scipy()
    b, a = sp.signal.butter(FILTER_ORDER, cutoff, fs=fs)
    # Odd extension at both ends (slope kept, no kink), three cutoff periods long.
    pad = min(len(x) - 1, int(3 * fs / cutoff))
    out: np.ndarray = sp.signal.filtfilt(b, a, x, axis=0, padtype="odd", padlen=pad)
    return out


def record_from_arrays(
    time: Any,
    q: Any,
    *,
    forces: Any = None,
    currents: Any = None,
    force_constant: float | None = None,
    qd: Any = None,
    qdd: Any = None,
    cutoff: float = DEFAULT_CUTOFF,
    held: bool = False,
    trim: int | None = None,
    pose_guess: Any = None,
) -> Record:
    """A :class:`Record` from plain arrays (hardware): ``time`` (N,) strictly increasing and
    evenly spaced, ``q`` (N, 6) m, and either ``forces`` (N, 6) N or ``currents`` (N, 6) A with
    ``force_constant = N k_T`` (N/A). ``qd``/``qdd`` are used as given when both are; otherwise
    ``q`` and the forces pass the same zero-phase Butterworth low-pass (order 4, ``cutoff``
    Hz, forward and backward) and ``q̇``, ``q̈`` are its second-order central differences.
    ``held`` says that ``forces[k]`` is a command held over ``[t_k, t_k+1)``: the force that
    acts around ``t_k`` is then ``(u_{k-1} + u_k)/2``. ``trim`` samples (default: one cutoff
    period) are dropped at both ends after filtering. Raises ``InputError`` naming the array
    for mismatched lengths, non-finite samples or an uneven clock."""
    t = _array("time", time, (None,))
    n = len(t)
    qa = _array("q", q, (n, 6)) if np.ndim(q) == 2 and len(q) == n else None
    if qa is None:
        shape = np.shape(q)
        raise InputError(f"invalid `q`: expected shape ({n}, 6) to match `time`, got {shape}")
    if (forces is None) == (currents is None):
        raise InputError("invalid `forces`: give exactly one of `forces` and `currents`")
    if currents is not None:
        if force_constant is None or not (math.isfinite(force_constant) and force_constant > 0):
            raise InputError(
                f"invalid `force_constant`: {force_constant}; currents need N k_T > 0 (N/A)"
            )
        u = _array("currents", currents, (n, 6)) * float(force_constant)
    else:
        u = _array("forces", forces, (n, 6))
    if n < 8:
        raise InputError(f"invalid `time`: {n} samples are too few to differentiate")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        raise InputError(f"invalid `time`: not strictly increasing at sample {k + 1}")
    h = float(np.mean(dt))
    if np.max(np.abs(dt - h)) > 1e-6 * h:
        raise InputError("invalid `time`: samples must be evenly spaced (resample first)")
    if held:
        u = np.vstack([u[:1], 0.5 * (u[1:] + u[:-1])])
    guess = None if pose_guess is None else _array("pose_guess", pose_guess, (6,))
    if qd is not None and qdd is not None:
        qda = _array("qd", qd, (n, 6))
        qdda = _array("qdd", qdd, (n, 6))
        return Record(t, qa, qda, qdda, u, "rates and accelerations as given", guess, u)
    fs = 1.0 / h
    if not (0 < cutoff < 0.5 * fs):
        raise InputError(f"invalid `cutoff`: {cutoff} Hz must be in (0, {0.5 * fs}) Hz")
    qf = _lowpass(qa, fs, cutoff)
    uf = _lowpass(u, fs, cutoff)
    qdf = (
        np.gradient(qf, h, axis=0) if qd is None else _lowpass(_array("qd", qd, (n, 6)), fs, cutoff)
    )
    qddf = np.gradient(qdf, h, axis=0)
    m = int(round(fs / cutoff)) if trim is None else int(trim)
    if n - 2 * m < 8:
        raise InputError(
            f"invalid `time`: {n} samples leave {n - 2 * m} after trimming {m} at each end"
        )
    sl = slice(m, n - m)
    method = (
        f"zero-phase Butterworth low-pass (order {FILTER_ORDER}, forward and backward, "
        f"cutoff {cutoff:g} Hz) of lengths and forces, then central differences; "
        f"{m} samples trimmed at each end"
    )
    return Record(t[sl], qf[sl], qdf[sl], qddf[sl], uf[sl], method, guess, u[sl])


def record_from_result(
    result: Any,
    platform: _core.Platform,
    *,
    lengths: str = "measured",
    force_noise: float = 0.0,
    seed: int = 0,
    cutoff: float = DEFAULT_CUTOFF,
    exact_rates: bool = False,
) -> Record:
    """A :class:`Record` from a :class:`~stewart.SimulationResult` or a HIL session's result.

    The force is ``N k_T i`` from the recorded currents with DC motors, else the commanded
    force held over the tick (``held`` in :func:`record_from_arrays`). ``lengths`` is
    ``"measured"`` (what the sensors gave, quantized and noisy) or ``"true"``. ``force_noise``
    adds seeded Gaussian noise of that relative size (of each leg's force RMS) to the forces,
    as a force sensor would. ``exact_rates`` uses the recorded true rates and the filter's
    accelerations only (for checks)."""
    arrays = getattr(result, "arrays", None)
    if not isinstance(arrays, Mapping):
        raise InputError("invalid `result`: expected a SimulationResult with per-tick arrays")
    key = {"measured": "q_measured", "true": "q"}.get(lengths)
    if key is None:
        raise InputError(f"invalid `lengths`: {lengths!r}; expected 'measured' or 'true'")
    for k in ("time", key):
        if k not in arrays:
            raise InputError(f"invalid `result`: it has no `{k}` array (a summary-only record?)")
    # Actuators with states of their own (the DC motors' currents, as the core's actuator
    # says) are measured by their currents, which give the forces as N k_T i; the others'
    # forces are the commands, held over each period.
    states = platform.actuator_states
    if states:
        force = np.asarray(arrays["current"], dtype=float) * _force_constant(platform)
    else:
        force = np.asarray(arrays["force"], dtype=float)
    if force_noise:
        rng = np.random.default_rng(seed)
        scale = np.sqrt(np.mean(force**2, axis=0))
        force = force + rng.standard_normal(force.shape) * scale * float(force_noise)
    qd = arrays["qd"] if exact_rates else None
    return record_from_arrays(
        arrays["time"],
        arrays[key],
        forces=force,
        qd=qd,
        cutoff=cutoff,
        held=not states,
        pose_guess=arrays["pose"][0] if "pose" in arrays else None,
    )


def _force_constant(platform: _core.Platform) -> float:
    a = platform.to_dict()["actuator"]
    return float(2 * math.pi / a["screw_lead"] * a["torque_constant"])


# ---------------------------------------------------------------------------------------------
# Identification


@dataclass
class Identification:
    """The result of :func:`identify`.

    ``names``/``units`` and ``theta`` describe the base parameters (``theta`` = θ̂_b),
    ``std_errors`` their standard errors and ``relative_std`` = σ/|θ̂| (%, as a fraction);
    ``full_theta`` is a full θ consistent with θ̂_b (the merged parameters at the prior's value),
    ``platform`` the identified platform (``None`` when θ̂ is not physical: ``problem`` says
    which parameter, and ``consistent=True`` fits a physical one). ``condition_number`` is that
    of the column-scaled weighted ``W``; ``residual_rms`` per leg (N); ``sigma`` the leg weights'
    noise estimates (N); ``merged`` what the base-parameter reduction merged or dropped.
    """

    names: list[str]
    units: list[str]
    theta: np.ndarray
    std_errors: np.ndarray
    relative_std: np.ndarray
    condition_number: float
    residual_rms: np.ndarray
    sigma: np.ndarray
    samples: int
    method: str
    sharing: str
    full_theta: np.ndarray
    platform: _core.Platform | None
    problem: str
    merged: list[str]
    independent: list[int]
    combination: np.ndarray
    dependent: list[int]
    consistent: bool = False
    known: dict[str, float] = field(default_factory=dict)
    covariance: np.ndarray | None = None
    constraints: list[str] = field(default_factory=list)

    def base_of(self, platform: _core.Platform) -> np.ndarray:
        """The base parameters of another platform (the truth, the prior) in this layout."""
        th = platform.parameters(self.sharing)
        out: np.ndarray = th[self.independent] + self.combination @ th[self.dependent]
        return out

    def predict(self, prior: _core.Platform, record: Record) -> np.ndarray:
        """The leg forces (N, 6) the identified base parameters predict along ``record``
        (``prior`` gives the geometry; no physical platform is needed)."""
        y, _ = prior.regressor_at_lengths(
            record.q,
            record.qd,
            record.qd,
            record.qdd,
            guess=record.pose_guess,
            sharing=self.sharing,
        )
        names = [n for n, _ in _core.Platform.parameter_names(self.sharing)]
        out: np.ndarray = y[:, :, self.independent] @ self.theta
        for name, value in self.known.items():
            out = out + y[:, :, names.index(name)] * value
        return out

    def require_platform(self) -> _core.Platform:
        """The identified platform, or ``ParameterError`` naming the non-physical parameter."""
        if self.platform is None:
            raise ParameterError(
                f"the identified parameters are not physical: {self.problem}; "
                "identify(..., consistent=True) fits a physically consistent set"
            )
        return self.platform

    def table(self, truth: _core.Platform | None = None) -> list[dict[str, Any]]:
        """One row per base parameter: name, unit, estimate, standard error (and the truth)."""
        rows = []
        ref = None if truth is None else self.base_of(truth)
        for k, name in enumerate(self.names):
            row: dict[str, Any] = {
                "name": name,
                "unit": self.units[k],
                "estimate": float(self.theta[k]),
                "std_error": float(self.std_errors[k]),
            }
            if ref is not None:
                row["true"] = float(ref[k])
            rows.append(row)
        return rows

    def to_dict(self) -> dict[str, Any]:
        """Plain values (for JSON)."""
        return {
            "sharing": self.sharing,
            "method": self.method,
            "samples": self.samples,
            "consistent": self.consistent,
            "condition_number": self.condition_number,
            "residual_rms": self.residual_rms.tolist(),
            "sigma": self.sigma.tolist(),
            "merged": self.merged,
            "known": self.known,
            "problem": self.problem,
            "parameters": self.table(),
            "full_theta": self.full_theta.tolist(),
        }

    def save(self, path: str | Path) -> Path:
        """Writes the fit as JSON."""
        p = Path(path)
        p.write_text(json.dumps(self.to_dict(), indent=2))
        return p


def _known_defaults(platform: _core.Platform, sharing: str) -> dict[str, float]:
    # Actuators without states of their own have no rotor: its inertia J_r is known to be 0.
    if not platform.actuator_states:
        names = [n for n, _ in _core.Platform.parameter_names(sharing) if n.endswith(".J_r")]
        return {n: 0.0 for n in names}
    return {}


def _weighted_rows(
    y: np.ndarray, u: np.ndarray, cols: list[int], known_cols: list[int], known_vals: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per-leg blocks of W (legs, N, n_b) and of u minus the known columns (legs, N)."""
    w = np.transpose(y[:, :, cols], (1, 0, 2))
    rhs = u.T.copy()
    if known_cols:
        rhs -= np.einsum("kin,n->ik", y[:, :, known_cols], known_vals)
    return w, rhs


def identify(
    source: Any,
    platform: _core.Platform,
    *,
    sharing: str = "shared",
    consistent: bool = False,
    known: Mapping[str, float] | None = None,
    cutoff: float = DEFAULT_CUTOFF,
    lengths: str = "measured",
    rank_tolerance: float = 1e-6,
) -> Identification:
    """Identifies the base parameters from ``source``: a :class:`Record`, or a
    :class:`~stewart.SimulationResult`/HIL result (through :func:`record_from_result`).

    ``platform`` is the prior (nominal) model: its geometry, gravity and friction speed ``v_s``
    are taken as known, and the parameters the motion cannot tell apart (merged, see
    :meth:`stewart.Platform.base_parameters`) are set to its values in ``full_theta``.
    ``known`` fixes parameters by name (default: ``drive.J_r = 0`` for ideal actuators).
    Weighted least squares per leg: an ordinary fit estimates each leg's noise, then each
    leg's rows are weighted by its inverse. ``consistent`` refits by nonlinear least squares
    over a physical parameterization (mass and leg parameters positive, the platform's
    pseudo-inertia positive definite through its log-Cholesky factor), starting from the
    linear estimate. A record that does not determine the base parameters raises
    :class:`~stewart.UnobservableError` naming the combinations it leaves free."""
    rec = (
        source
        if isinstance(source, Record)
        else record_from_result(source, platform, cutoff=cutoff, lengths=lengths)
    )
    info = _core.Platform.parameter_names(sharing)
    names_all = [n for n, _ in info]
    base = platform.base_parameters(sharing)
    known_map = dict(_known_defaults(platform, sharing) if known is None else known)
    for name in known_map:
        if name not in names_all:
            raise InputError(f"invalid `known`: {name!r} is not a parameter name")
    known_cols = [names_all.index(n) for n in known_map]
    known_vals = np.array([float(known_map[n]) for n in known_map])
    cols = [j for j in base["independent"] if j not in known_cols]
    nb = len(cols)
    if 6 * len(rec) < 2 * nb:
        raise UnobservableError(
            f"the record is too short: {len(rec)} samples give {6 * len(rec)} equations for "
            f"{nb} base parameters",
            combinations=tuple(names_all[j] for j in cols),
        )
    y, _poses = platform.regressor_at_lengths(
        rec.q, rec.qd, rec.qd, rec.qdd, guess=rec.pose_guess, sharing=sharing
    )
    w, rhs = _weighted_rows(y, rec.force, cols, known_cols, known_vals)
    # Rank: the column-scaled W, all legs together.
    wall = w.reshape(-1, nb)
    norms = np.linalg.norm(wall, axis=0)
    names = [names_all[j] for j in cols]
    dead = [names[k] for k in range(nb) if norms[k] == 0.0]
    if dead:
        raise UnobservableError(
            "the record does not excite " + ", ".join(dead) + " (their regressor columns are "
            "zero over the whole record: no motion, rate or acceleration that acts on them)",
            combinations=tuple(dead),
        )
    # Rank in the forces' own terms: each column times its parameter's size (the prior's, or
    # a floor for its unit), relative to the forces' RMS. A combination whose effect is below
    # `rank_tolerance` of the forces is not determined, whatever the scaling of W.
    prior_theta = platform.parameters(sharing)
    # The size of a parameter: its prior, at least a tenth of the largest prior of its unit
    # (an off-diagonal inertia is compared with the diagonal ones), at least a floor.
    unit_max: dict[str, float] = {}
    for j in cols:
        unit_max[info[j][1]] = max(unit_max.get(info[j][1], 0.0), abs(prior_theta[j]))
    size = np.array(
        [
            max(
                abs(prior_theta[j]),
                0.1 * unit_max[info[j][1]],
                _UNIT_FLOOR.get(info[j][1], 1e-3),
            )
            for j in cols
        ]
    )
    u_rms = max(float(np.sqrt(np.mean(rhs**2))), 1e-300)
    effect = wall * size / (u_rms * math.sqrt(wall.shape[0]))
    s, vt = _singular(effect.T @ effect)
    free = np.nonzero(s < rank_tolerance * max(s[0], 1.0))[0]
    if len(free):
        combos = []
        for k in free:
            v = vt[k]
            big = np.argsort(-np.abs(v))[:4]
            combos.append(" + ".join(f"{v[i]:+.2f}·{names[i]}" for i in big if abs(v[i]) > 0.1))
        raise UnobservableError(
            f"the record is not exciting enough: {len(combos)} combination(s) of the base "
            f"parameters change the forces by less than {rank_tolerance:g} of their RMS "
            f"(smallest {s[-1]:.2e}); not determined: "
            + "; ".join(combos)
            + ". A longer or richer motion (an optimised excitation) determines them",
            combinations=tuple(combos),
        )
    # Ordinary least squares, per-leg noise, then weighted least squares.
    x0 = _lstsq(wall, rhs.reshape(-1))
    res0 = rhs - np.einsum("lnk,k->ln", w, x0)
    dof = max(len(rec) - nb / 6.0, 1.0)
    sigma = np.sqrt(np.sum(res0**2, axis=1) / dof)
    sigma = np.where(sigma > 0, sigma, max(float(np.max(sigma)), 1e-300))
    ww = (w / sigma[:, None, None]).reshape(-1, nb)
    rw = (rhs / sigma[:, None]).reshape(-1)
    theta = _lstsq(ww, rw)
    resid_w = rw - ww @ theta
    s2 = float(resid_w @ resid_w) / max(len(rw) - nb, 1)
    sc, gsc = _scaled_gram(ww)
    sv, _ = _singular(gsc)
    cond = float(sv[0] / sv[-1])
    # (WᵀW)⁻¹ through the scaled columns (better conditioned).
    ginv = np.linalg.inv(gsc) / np.outer(sc, sc)
    se = np.sqrt(s2 * np.diag(ginv))
    resid = rhs - np.einsum("lnk,k->ln", w, theta)
    rms = np.sqrt(np.mean(resid**2, axis=1))
    # A full θ: the merged parameters at the prior's values, the known ones as given.
    prior = platform.parameters(sharing)
    full, problem, ident_platform = _full_theta(
        platform, sharing, base, cols, theta, prior, known_cols, known_vals
    )
    ident = Identification(
        names=names,
        units=[info[j][1] for j in cols],
        theta=theta,
        std_errors=se,
        relative_std=se / np.maximum(np.abs(theta), 1e-300),
        condition_number=cond,
        residual_rms=rms,
        sigma=sigma,
        samples=len(rec),
        method=rec.method,
        sharing=sharing,
        full_theta=full,
        platform=ident_platform,
        problem=problem,
        merged=list(base["description"]),
        independent=cols,
        combination=np.asarray(base["combination"])[[base["independent"].index(j) for j in cols]],
        dependent=list(base["dependent"]),
        known=known_map,
        covariance=s2 * ginv,
    )
    if consistent:
        # ‖W_w θ_b − u_w‖² = ‖F (θ_b − θ̂_b)‖² + its minimum, F the Cholesky factor of the
        # weighted Gram matrix: the consistent fit works on n_b residuals, not 6 N.
        factor = np.linalg.cholesky(gsc).T * sc
        _consistent_fit(ident, platform, factor, len(rw), w, rhs, known_cols, known_vals)
    return ident


def _full_theta(
    platform: _core.Platform,
    sharing: str,
    base: Mapping[str, Any],
    cols: list[int],
    theta_b: np.ndarray,
    prior: np.ndarray,
    known_cols: list[int],
    known_vals: np.ndarray,
) -> tuple[np.ndarray, str, _core.Platform | None]:
    full = prior.copy()
    full[known_cols] = known_vals
    dep = list(base["dependent"])
    comb = np.asarray(base["combination"])
    rows = [base["independent"].index(j) for j in cols]
    full[cols] = theta_b - comb[rows] @ prior[dep]
    try:
        p = platform.with_parameters(full, sharing)
        return full, "", p
    except ParameterError as e:
        return full, str(e), None


# Physically consistent fit -------------------------------------------------------------------


def _pseudo_inertia_theta(x: np.ndarray) -> np.ndarray:
    """The platform's 10 parameters from the log-Cholesky factor of its pseudo-inertia
    ``J = [[Σ, m c], [(m c)ᵀ, m]]`` with ``Σ = ½ tr(Ī) 1 − Ī`` (Ī about T's origin)."""
    u = np.zeros((4, 4))
    u[np.diag_indices(4)] = np.exp(x[:4])
    u[np.triu_indices(4, 1)] = x[4:10]
    j = u @ u.T
    sigma = j[:3, :3]
    ibar = np.trace(sigma) * np.eye(3) - sigma
    m = j[3, 3]
    h = j[:3, 3]
    return np.array([m, *h, ibar[0, 0], ibar[0, 1], ibar[0, 2], ibar[1, 1], ibar[1, 2], ibar[2, 2]])


def _pseudo_inertia_x(th: np.ndarray) -> np.ndarray:
    j = _pseudo_inertia(th)
    # J = U Uᵀ with U upper triangular: reverse-order Cholesky.
    p = np.eye(4)[::-1]
    try:
        lo = np.linalg.cholesky(p @ j @ p)
    except np.linalg.LinAlgError:
        ev, vec = np.linalg.eigh(j)
        lo = np.linalg.cholesky(p @ (vec * np.maximum(ev, 1e-9 * ev.max())) @ vec.T @ p)
    u = p @ lo @ p
    return np.concatenate([np.log(np.diag(u)), u[np.triu_indices(4, 1)]])


def _base_bounds(
    ident: Identification, prior: np.ndarray, dc: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on the base parameters that every physical θ meets: the platform's merged mass
    above the merged leg bodies' share, the legs' moments, the drive and the friction ≥ 0."""
    lo = np.full(len(ident.names), -np.inf)
    merged = ident.combination @ prior[ident.dependent]
    for k, name in enumerate(ident.names):
        # Bounds on the full θ, moved by what the merged parameters add to each base one.
        if name == "platform.m":
            lo[k] = merged[k] + 1e-9
        elif name in ("legs.m2e2", "legs.m1e1", "legs.K0", "drive.viscous", "legs.F_c"):
            lo[k] = merged[k]
        elif name == "drive.J_r":
            lo[k] = merged[k] + (1e-9 if dc else 0.0)
    return lo, np.full(len(ident.names), np.inf)


def _consistent_fit(
    ident: Identification,
    platform: _core.Platform,
    factor: np.ndarray,
    rows: int,
    w: np.ndarray,
    rhs: np.ndarray,
    known_cols: list[int],
    known_vals: np.ndarray,
) -> None:
    """The weighted least-squares fit restricted to physical parameters (shared layout).

    First the bounds every physical θ meets (:func:`_base_bounds`), by bounded-variable least
    squares (exact); if that set is physical (``Platform.with_parameters`` accepts it) it is
    the answer. Otherwise nonlinear least squares over a parameterization that is physical by
    construction: the platform's pseudo-inertia by its log-Cholesky factor (Wensing et al.
    2017: positive definite is mass > 0, inertia positive definite and the triangle
    inequalities), the legs', drive's and friction's non-negative numbers as squares,
    ``K0 = (m2e2)²/m2 + s²``, starting from the bounded fit; the merged parameters are pulled
    weakly to the prior. ``ident.constraints`` names what ended at a bound."""
    sp = _scipy()
    if ident.sharing != "shared":
        raise InputError("invalid `sharing`: the consistent fit supports the shared layout")
    prior = platform.parameters("shared")
    dc = platform.actuator_states  # a rotor, so J_r > 0
    linear = ident.theta.copy()
    comb = ident.combination
    dep = ident.dependent
    cols = ident.independent
    lo, hi = _base_bounds(ident, prior, dc)
    bounded = sp.optimize.lsq_linear(factor, factor @ linear, bounds=(lo, hi), method="bvls")
    tb = np.clip(bounded.x, lo, hi)
    th = prior.copy()
    th[known_cols] = known_vals
    th[cols] = tb - comb @ prior[dep]
    merged = comb @ prior[dep]
    constraints = [
        f"{ident.names[k]} at its bound {lo[k] - merged[k]:.3g} {ident.units[k]} "
        f"(linear estimate {linear[k]:.4g})"
        for k in range(len(tb))
        if tb[k] <= lo[k] and linear[k] < lo[k]
    ]
    try:
        ident.platform = platform.with_parameters(th, "shared")
        ident.problem = ""
    except ParameterError:
        th = _log_cholesky_fit(ident, platform, factor, rows, th, known_cols, known_vals)
        tb = th[cols] + comb @ th[dep]
        constraints = _at_bounds(ident, th, tb, linear, lo)
        try:
            ident.platform = platform.with_parameters(th, "shared")
            ident.problem = ""
        except ParameterError as e:  # pragma: no cover - the parameterization is physical
            ident.platform = None
            ident.problem = str(e)
    ident.theta = tb
    ident.full_theta = th
    ident.consistent = True
    ident.constraints = constraints
    resid = rhs - np.einsum("lnk,k->ln", w, tb)
    ident.residual_rms = np.sqrt(np.mean(resid**2, axis=1))
    ident.relative_std = ident.std_errors / np.maximum(np.abs(tb), 1e-300)


def _at_bounds(
    ident: Identification, th: np.ndarray, tb: np.ndarray, linear: np.ndarray, lo: np.ndarray
) -> list[str]:
    """What the log-Cholesky fit left on the boundary of the physical set."""
    cols = ident.independent
    out = []
    for k, name in enumerate(ident.names):
        if np.isfinite(lo[k]) and tb[k] - lo[k] <= 1e-9 * max(abs(linear[k]), 1e-3):
            out.append(f"{name} at its bound {lo[k] - (tb[k] - th[cols[k]]):.3g} {ident.units[k]}")
    j = _pseudo_inertia(th[:10])
    ev = np.linalg.eigvalsh(j)
    if ev[0] <= 1e-9 * ev[-1]:
        out.append("the platform's pseudo-inertia on the boundary (singular)")
    if th[10] > 0 and th[13] - th[11] ** 2 / th[10] <= 1e-9 * max(th[13], 1e-12):
        out.append("legs.K0 at (m2e2)²/m2")
    return out


def _log_cholesky_fit(
    ident: Identification,
    platform: _core.Platform,
    factor: np.ndarray,
    rows: int,
    start: np.ndarray,
    known_cols: list[int],
    known_vals: np.ndarray,
) -> np.ndarray:
    """Nonlinear least squares over the physical parameterization, from ``start`` (a full θ,
    projected into the physical set first); returns the full θ."""
    sp = _scipy()
    prior = platform.parameters("shared")
    comb = ident.combination
    dep = ident.dependent
    linear = ident.theta
    scale = np.maximum(np.abs(prior), 1e-6)
    # A parameter exactly at 0 has no gradient as a square: start it a little inside.
    floor = 1e-6 * np.maximum(scale, 1e-3)

    def theta_of(x: np.ndarray) -> np.ndarray:
        th = prior.copy()
        th[known_cols] = known_vals
        th[:10] = _pseudo_inertia_theta(x[:10])
        m2 = x[10] ** 2 + 1e-12
        m2e2 = x[11] ** 2
        th[10], th[11], th[12] = m2, m2e2, x[12] ** 2
        th[13] = m2e2**2 / m2 + x[13] ** 2
        for k, j in enumerate((14, 15, 16)):
            if j not in known_cols:
                th[j] = x[14 + k] ** 2
        return th

    def x_of(th: np.ndarray) -> np.ndarray:
        x = np.zeros(17)
        x[:10] = _pseudo_inertia_x(th[:10])
        m2 = max(th[10], floor[10])
        m2e2 = max(th[11], floor[11])
        x[10], x[11], x[12] = math.sqrt(m2), math.sqrt(m2e2), math.sqrt(max(th[12], floor[12]))
        x[13] = math.sqrt(max(th[13] - m2e2**2 / m2, floor[13]))
        for k, j in enumerate((14, 15, 16)):
            x[14 + k] = math.sqrt(max(th[j], floor[j]))
        return x

    reg = 1e-3  # weak pull of the merged parameters towards the prior
    pull = reg * math.sqrt(rows) / scale[dep]

    def residuals(x: np.ndarray) -> np.ndarray:
        th = theta_of(x)
        tb = th[ident.independent] + comb @ th[dep]
        return np.concatenate([factor @ (tb - linear), pull * (th[dep] - prior[dep])])

    sol = sp.optimize.least_squares(
        residuals, x_of(start), method="trf", x_scale="jac", max_nfev=2000
    )
    return theta_of(sol.x)


def _pseudo_inertia(th: np.ndarray) -> np.ndarray:
    """``J = [[½ tr(Ī) 1 − Ī, m c], [(m c)ᵀ, m]]`` from the platform's 10 parameters."""
    m, h = th[0], th[1:4]
    ib = np.array([[th[4], th[5], th[6]], [th[5], th[7], th[8]], [th[6], th[8], th[9]]])
    j = np.zeros((4, 4))
    j[:3, :3] = 0.5 * np.trace(ib) * np.eye(3) - ib
    j[:3, 3] = h
    j[3, :3] = h
    j[3, 3] = m
    return j


def predict_forces(platform: _core.Platform, record: Record) -> np.ndarray:
    """The leg forces (N, 6) the model ``platform`` predicts along a record:
    ``Y(q, q̇, q̇, q̈) θ``."""
    y, _ = platform.regressor_at_lengths(
        record.q, record.qd, record.qd, record.qdd, guess=record.pose_guess
    )
    out: np.ndarray = y @ platform.parameters()
    return out


# ---------------------------------------------------------------------------------------------
# Excitation trajectories


@dataclass
class Excitation:
    """An optimised excitation: ``trajectory`` (a :class:`~stewart.Trajectory`, quintic
    Hermite through the series sampled at ``knot_rate``), the Fourier coefficients ``a``, ``b``
    (6 × harmonics, pose rates in m/s and rad/s), ``period``, ``periods``, ``duration``, the
    condition number of the column-scaled base regressor before and after optimisation, and
    the limits it was held to."""

    trajectory: _core.Trajectory
    a: np.ndarray
    b: np.ndarray
    home: np.ndarray
    period: float
    periods: int
    duration: float
    condition_number: float
    initial_condition_number: float
    max_leg_speed: float
    max_leg_force: float
    min_margin: float
    iterations: int
    evaluations: int = 0

    def sample(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose, pose rate and pose acceleration of the series at times ``t``."""
        return _fourier(self.a, self.b, self.home, self.period, np.asarray(t, dtype=float))


def _fourier(
    a: np.ndarray, b: np.ndarray, home: np.ndarray, period: float, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pose, rate and acceleration (N, 6) of the series at times ``t`` (N,); with ``a``, ``b``
    of shape (K, 6, H), K series at once: (K, N, 6)."""
    w = 2 * math.pi / period
    wl = w * np.arange(1, a.shape[-1] + 1)
    s = np.sin(np.outer(t, wl))
    c = np.cos(np.outer(t, wl))
    at, bt = np.swapaxes(a, -1, -2), np.swapaxes(b, -1, -2)
    x = home + s @ (at / wl[:, None]) - c @ (bt / wl[:, None]) + (b / wl).sum(axis=-1)[..., None, :]
    xd = c @ at + s @ bt
    xdd = -(s * wl) @ at + (c * wl) @ bt
    return x, xd, xdd


def _coefficients(
    p: np.ndarray, harmonics: int, scale: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """a, b (6 × H) from the free parameters, with ``Σ a = 0`` and ``Σ l b_l = 0`` (at rest at
    t = 0 and at every period's end); for ``p`` of shape (K, n_free), (K, 6, H) each."""
    k = harmonics - 1
    p = np.asarray(p, dtype=float)
    lead = p.shape[:-1]
    pa = p[..., : 6 * k].reshape(*lead, 6, k)
    pb = p[..., 6 * k :].reshape(*lead, 6, k)
    a = np.concatenate([pa, -pa.sum(axis=-1, keepdims=True)], axis=-1) * scale[:, None]
    lb = np.arange(1, k + 1)
    b = np.concatenate([pb, -(pb @ lb)[..., None] / harmonics], axis=-1) * scale[:, None]
    return a, b


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` for ``a`` (N, 3) and ``b`` (N, 6, 3): (N, 6, 3)."""
    out = np.empty_like(b)
    ax, ay, az = a[:, 0:1], a[:, 1:2], a[:, 2:3]
    out[:, :, 0] = ay * b[:, :, 2] - az * b[:, :, 1]
    out[:, :, 1] = az * b[:, :, 0] - ax * b[:, :, 2]
    out[:, :, 2] = ax * b[:, :, 1] - ay * b[:, :, 0]
    return out


def _leg_motion(
    base_joints: np.ndarray,
    platform_joints: np.ndarray,
    x: np.ndarray,
    xd: np.ndarray,
    xdd: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Leg lengths, rates and accelerations (N, 6) at poses ``x`` with pose rates ``xd`` and
    pose accelerations ``xdd`` (N, 6; Z-Y-X angles and their rates, docs/conventions.md):
    ``w = E(η) η̇``, ``ẇ = E η̈ + Ė η̇``, ``l̇ = v + w × r``, ``q̇ = n·l̇``,
    ``q̈ = n·l̈ + (|l̇|² − q̇²)/q`` with ``l̈ = v̇ + ẇ × r + w × (w × r)`` (what a
    ``Trajectory``'s ``joint_references`` computes, vectorized over the N states)."""
    roll, pitch, yaw = x[:, 3], x[:, 4], x[:, 5]
    cr, sr, cp, sp_, cy, sy = (
        np.cos(roll),
        np.sin(roll),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(yaw),
        np.sin(yaw),
    )
    rot = np.empty((len(x), 3, 3))
    rot[:, 0, 0] = cy * cp
    rot[:, 0, 1] = cy * sp_ * sr - sy * cr
    rot[:, 0, 2] = cy * sp_ * cr + sy * sr
    rot[:, 1, 0] = sy * cp
    rot[:, 1, 1] = sy * sp_ * sr + cy * cr
    rot[:, 1, 2] = sy * sp_ * cr - cy * sr
    rot[:, 2, 0] = -sp_
    rot[:, 2, 1] = cp * sr
    rot[:, 2, 2] = cp * cr
    dr, dp, dy = xd[:, 3], xd[:, 4], xd[:, 5]
    c1 = np.stack([cy * cp, sy * cp, -sp_], axis=1)
    c2 = np.stack([-sy, cy, np.zeros_like(cy)], axis=1)
    c3 = np.tile([0.0, 0.0, 1.0], (len(x), 1))
    w = c1 * dr[:, None] + c2 * dp[:, None] + c3 * dy[:, None]
    d1 = np.stack([-sy * cp * dy - cy * sp_ * dp, cy * cp * dy - sy * sp_ * dp, -cp * dp], axis=1)
    d2 = np.stack([-cy * dy, -sy * dy, np.zeros_like(cy)], axis=1)
    wd = (
        c1 * xdd[:, 3:4] + c2 * xdd[:, 4:5] + c3 * xdd[:, 5:6] + d1 * dr[:, None] + d2 * dp[:, None]
    )
    r = np.swapaxes(rot @ platform_joints.T, 1, 2)
    leg = x[:, None, :3] + r - base_joints[None]
    q = np.sqrt((leg * leg).sum(axis=2))
    unit = leg / q[:, :, None]
    wr = _cross(w, r)
    ld = xd[:, None, :3] + wr
    qd = (unit * ld).sum(axis=2)
    ldd = xdd[:, None, :3] + _cross(wd, r) + _cross(w, wr)
    qdd = (unit * ldd).sum(axis=2) + ((ld * ld).sum(axis=2) - qd**2) / q
    return q, qd, qdd


@dataclass
class _Design:
    """What an excitation's evaluation holds fixed: the platform, the sample times of one
    period, the base columns, the limits."""

    platform: _core.Platform
    harmonics: int
    scale: np.ndarray
    home: np.ndarray
    period: float
    t: np.ndarray
    cols: list[int]
    theta: np.ndarray
    kappa_max: float
    min_margin: float
    max_leg_speed: float
    max_leg_force: float

    def evaluate(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For each row of ``p`` (K, n_free): the log condition number of the column-scaled
        base regressor over one period (K,) and the three limits' slacks (K, 3; feasible
        when all ≥ 0). K series are evaluated in one pass: one forward map to the legs, one
        workspace check and one regressor call over all K × samples states, a batched
        symmetric eigensolver for the K condition numbers."""
        k, n = len(p), len(self.t)
        a, b = _coefficients(p, self.harmonics, self.scale)
        x, xd, xdd = _fourier(a, b, self.home, self.period, self.t)
        x, xd, xdd = (z.reshape(-1, 6) for z in (x, xd, xdd))
        _, qd, qdd = _leg_motion(self.base_joints, self.platform_joints, x, xd, xdd)
        checks = self.platform.check_poses(x, kappa_max=self.kappa_max)
        margin = np.asarray(checks.relative_margin, dtype=float).reshape(k, n)
        try:
            y = self.platform.regressor(x, qd, qd, qdd, sharing="shared")
        except StewartError:
            if k == 1:
                return np.array([math.log(1e6)]), np.full((1, 3), -1.0)
            parts = [self.evaluate(p[i : i + 1]) for i in range(k)]
            return np.concatenate([v for v, _ in parts]), np.vstack([c for _, c in parts])
        force = (y @ self.theta).reshape(k, -1)
        w = y[:, :, self.cols].reshape(k, n * 6, len(self.cols))
        g = np.swapaxes(w, 1, 2) @ w
        d = np.sqrt(np.maximum(np.diagonal(g, axis1=1, axis2=2), 1e-300))
        ev = np.linalg.eigvalsh(g / (d[:, :, None] * d[:, None, :]))
        log_cond = 0.5 * np.log(ev[:, -1] / np.maximum(ev[:, 0], 1e-300))
        speed = np.abs(qd).reshape(k, -1).max(axis=1)
        cons = np.stack(
            [
                margin.min(axis=1) - self.min_margin,
                1.0 - speed / self.max_leg_speed,
                1.0 - np.abs(force).max(axis=1) / self.max_leg_force,
            ],
            axis=1,
        )
        return log_cond, cons

    @property
    def base_joints(self) -> np.ndarray:
        return np.asarray(self.platform.base_joints, dtype=float)

    @property
    def platform_joints(self) -> np.ndarray:
        return np.asarray(self.platform.platform_joints, dtype=float)

    @functools.cached_property
    def state_derivatives(self) -> np.ndarray:
        """d(state)/d(coefficients) (samples, 18, n_free), the same for every series."""
        nfree = 12 * (self.harmonics - 1)
        ea, eb = _coefficients(np.eye(nfree), self.harmonics, self.scale)
        d = np.concatenate(_fourier(ea, eb, np.zeros(6), self.period, self.t), axis=-1)
        return np.ascontiguousarray(np.transpose(d, (1, 2, 0)))

    def _margins(self, poses: np.ndarray) -> np.ndarray:
        checks = self.platform.check_poses(poses, kappa_max=self.kappa_max)
        return np.asarray(checks.relative_margin, dtype=float).reshape(len(poses))

    def _states(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The states (samples, 18: pose, pose rate, pose acceleration) of one series and
        their derivatives with respect to its free coefficients (samples, 18, n_free): the
        series is affine in them."""
        a, b = _coefficients(p[None, :], self.harmonics, self.scale)
        x = np.concatenate(_fourier(a, b, self.home, self.period, self.t), axis=-1)[0]
        return x, self.state_derivatives

    def objective(self, p: np.ndarray, penalty: float) -> tuple[float, np.ndarray]:
        """``log cond + penalty Σ min(slack, 0)²`` of one series and its gradient in the free
        coefficients, by the chain rule through the states: the regressor's derivatives in
        the 18 state coordinates by forward differences (19 copies of the samples in one
        batch, against n_free + 1 for differences in the coefficients), the condition
        number's derivative in closed form from its extreme eigenpairs; the limits'
        derivatives at the sample that sets them."""
        n, nb = len(self.t), len(self.cols)
        s, ds = self._states(p)
        h = np.array([1e-7] * 12 + [1e-6] * 6)
        batch = np.repeat(s[None], 19, axis=0)
        for c in range(18):
            batch[1 + c, :, c] += h[c]
        flat = batch.reshape(-1, 18)
        _, qd, qdd = _leg_motion(
            self.base_joints, self.platform_joints, flat[:, :6], flat[:, 6:12], flat[:, 12:]
        )
        try:
            y = self.platform.regressor(flat[:, :6], qd, qd, qdd, sharing="shared")
        except StewartError:
            return math.log(1e6) + penalty, np.zeros(len(p))
        margin0 = self._margins(s[:, :6])
        i_m = int(np.argmin(margin0))
        near = s[i_m, :6] + np.diag(h[:6])
        margin = np.vstack([margin0, np.zeros((6, n))])
        margin[1:, i_m] = self._margins(near)
        y = y.reshape(19, n, 6, -1)
        qd = qd.reshape(19, n, 6)
        y0 = y[0]
        dy = (y[1:] - y0) / h[:, None, None, None]
        # The condition number of the column-scaled W and its derivative in W.
        w = y0[:, :, self.cols].reshape(n * 6, nb)
        g = w.T @ w
        dd = np.sqrt(np.maximum(np.diag(g), 1e-300))
        ev, vec = np.linalg.eigh(g / np.outer(dd, dd))
        log_cond = 0.5 * math.log(ev[-1] / max(ev[0], 1e-300))
        dlog = np.zeros_like(w)
        for k, sign in ((-1, 0.5), (0, -0.5)):
            ut = vec[:, k] / dd
            dlam = 2.0 * (np.outer(w @ ut, ut) - ev[k] * w * ut**2)
            dlog += sign * dlam / ev[k]
        ds_cond = (dy[:, :, :, self.cols] * dlog.reshape(1, n, 6, nb)).sum(axis=(2, 3)).T
        grad = np.tensordot(ds_cond, ds, axes=([0, 1], [0, 1]))
        # The limits at the samples that set them.
        force0 = y0 @ self.theta
        dforce = dy @ self.theta
        slack_m = float(margin[0, i_m]) - self.min_margin
        g_m = ((margin[1:, i_m] - margin[0, i_m]) / h[:6]) @ ds[i_m, :6]
        i_s, l_s = np.unravel_index(int(np.argmax(np.abs(qd[0]))), (n, 6))
        slack_s = 1.0 - abs(qd[0, i_s, l_s]) / self.max_leg_speed
        dqd = (qd[1:, i_s, l_s] - qd[0, i_s, l_s]) / h
        g_s = -np.sign(qd[0, i_s, l_s]) / self.max_leg_speed * (dqd @ ds[i_s])
        i_f, l_f = np.unravel_index(int(np.argmax(np.abs(force0))), (n, 6))
        slack_f = 1.0 - abs(force0[i_f, l_f]) / self.max_leg_force
        g_f = -np.sign(force0[i_f, l_f]) / self.max_leg_force * (dforce[:, i_f, l_f] @ ds[i_f])
        value = log_cond
        for slack, gc in ((slack_m, g_m), (slack_s, g_s), (slack_f, g_f)):
            if slack < 0:
                value += penalty * slack**2
                grad = grad + 2.0 * penalty * slack * gc
        return value, grad

    def feasible(
        self, p: np.ndarray, shrink: float = 0.85, tries: int = 60
    ) -> tuple[np.ndarray, float]:
        """``p`` shrunk (towards rest at home) by ``shrink`` until every limit holds, and its
        log condition number; the shrunk series are evaluated a dozen at a time."""
        for start in range(0, tries, 12):
            f = shrink ** np.arange(start, min(start + 12, tries))
            val, c = self.evaluate(p[None, :] * f[:, None])
            ok = np.nonzero(np.all(c >= 0, axis=1))[0]
            if len(ok):
                return p * f[ok[0]], float(val[ok[0]])
        raise InputError("invalid limits: no excitation satisfies them (even a tiny one)")


#: Weight of the squared limit violations in the excitation's objective.
_PENALTY = 100.0
#: Bumped when the design's algorithm changes (it is part of a stored design's key).
_DESIGN_VERSION = 3
#: Designed excitations, keyed by the platform and the settings (one process).
_EXCITATIONS: dict[str, Excitation] = {}


def excitation(
    platform: _core.Platform,
    *,
    period: float = 2.0,
    periods: int = 5,
    harmonics: int = 5,
    max_leg_speed: float | None = None,
    max_leg_force: float = 60.0,
    min_margin: float = 0.05,
    samples: int = 50,
    seed: int = 0,
    max_iterations: int = 30,
    knot_rate: float = 200.0,
    kappa_max: float = _core.DEFAULT_KAPPA_MAX,
    cache: bool = True,
) -> Excitation:
    """A finite Fourier series per pose coordinate (Swevers et al. 1997) about the home pose,
    ``x_j(t) = x_home,j + Σ_l a_jl/(ω l) sin(ω l t) − b_jl/(ω l) (cos(ω l t) − 1)``,
    ``ω = 2π/period``, repeated ``periods`` times; ``Σ_l a_jl = 0`` and ``Σ_l l b_jl = 0``, so it
    starts and ends every period at rest at home. The coefficients minimise the log condition
    number of the column-scaled base regressor over ``samples`` points of a period (L-BFGS-B
    with a quadratic penalty on the limits and a forward-difference gradient whose
    ``n_free + 1`` series are evaluated in one batch, then shrunk towards rest until every
    limit holds) subject to every workspace limit with relative margin ≥ ``min_margin``
    (:meth:`~stewart.Platform.check_poses`: stroke, joint angles, interference, κ), leg speeds
    ≤ ``max_leg_speed`` (default: half the DC motors' no-load speed, or 0.2 m/s) and leg forces
    (inverse dynamics of ``platform``) ≤ ``max_leg_force``. The result's trajectory is checked
    at 1 kHz by :meth:`~stewart.Platform.check_trajectory` (``UnreachablePoseError`` if it
    fails). With ``cache`` a design is kept, keyed by the platform and every argument, for the
    process's life and in a JSON file (``$STEWART_CACHE_DIR``, default
    ``~/.cache/stewart``; an empty ``STEWART_CACHE_DIR`` keeps none): the same call again
    rebuilds it from its coefficients, checks it, and skips the optimisation."""
    sp = _scipy()
    if harmonics < 2:
        raise InputError(f"invalid `harmonics`: {harmonics}; at least 2 (rest at both ends)")
    if not (period > 0 and periods >= 1):
        raise InputError(f"invalid `period`/`periods`: {period}, {periods}")
    if max_leg_speed is None:
        d = platform.to_dict().get("actuator", {})
        if {"screw_lead", "max_voltage", "back_emf_constant"} <= d.keys():
            # Half the no-load speed at the drive's voltage limit, from its parameters.
            n = 2 * math.pi / d["screw_lead"]
            max_leg_speed = 0.5 * d["max_voltage"] / (d["back_emf_constant"] * n)
        else:
            max_leg_speed = 0.2
    settings = dict(
        period=period,
        periods=periods,
        harmonics=harmonics,
        max_leg_speed=max_leg_speed,
        max_leg_force=max_leg_force,
        min_margin=min_margin,
        samples=samples,
        seed=seed,
        max_iterations=max_iterations,
        knot_rate=knot_rate,
        kappa_max=kappa_max,
    )
    key = json.dumps([_DESIGN_VERSION, platform.to_dict(), settings], sort_keys=True, default=str)
    if cache and key in _EXCITATIONS:
        return _EXCITATIONS[key]
    home = np.asarray(platform.home_pose, dtype=float)
    cols = list(platform.base_parameters("shared")["independent"])
    if not platform.actuator_states:  # no rotor: J_r is not identified
        cols = [j for j in cols if j != 14]
    design = _Design(
        platform=platform,
        harmonics=harmonics,
        scale=np.array([0.05, 0.05, 0.05, 0.4, 0.4, 0.4]),
        home=home,
        period=period,
        t=np.linspace(0.0, period, samples, endpoint=False),
        cols=cols,
        theta=platform.parameters("shared"),
        kappa_max=kappa_max,
        min_margin=min_margin,
        max_leg_speed=float(max_leg_speed),
        max_leg_force=max_leg_force,
    )
    # The start and the result are held to the limits on a grid four times as fine.
    fine = dataclasses.replace(design, t=np.linspace(0.0, period, 4 * samples, endpoint=False))
    stored = _load_design(key) if cache else None
    if stored is not None:
        p, val, initial_cond, nit, nfev = stored
    else:
        rng = np.random.default_rng(seed)
        nfree = 12 * (harmonics - 1)
        # A feasible start: random coefficients, shrunk until every limit holds.
        p0, val0 = fine.feasible(rng.uniform(-1, 1, nfree))
        initial_cond = math.exp(val0)
        sol = sp.optimize.minimize(
            design.objective,
            p0,
            args=(_PENALTY,),
            jac=True,
            method="L-BFGS-B",
            options={"maxiter": max_iterations},
        )
        p, val = fine.feasible(sol.x)
        if val > val0:
            p, val = p0, val0
        nit, nfev = int(sol.nit), int(sol.nfev)
    a, b = _coefficients(p, harmonics, design.scale)
    duration = period * periods
    tk = np.arange(0.0, duration + 0.5 / knot_rate, 1.0 / knot_rate)
    x, xd, xdd = _fourier(a, b, home, period, tk)
    tr = _core.Trajectory.hermite(tk, x, xd, xdd)
    check = platform.check_trajectory(
        tr, duration, rate=_core.DEFAULT_CONTROL_RATE, kappa_max=kappa_max
    )
    check.raise_if_failed(platform, "excitation: ")
    ex = Excitation(
        trajectory=tr,
        a=a,
        b=b,
        home=home,
        period=period,
        periods=periods,
        duration=duration,
        condition_number=math.exp(val),
        initial_condition_number=initial_cond,
        max_leg_speed=float(max_leg_speed),
        max_leg_force=float(max_leg_force),
        min_margin=min_margin,
        iterations=nit,
        evaluations=nfev,
    )
    if cache:
        if len(_EXCITATIONS) >= 8:
            _EXCITATIONS.pop(next(iter(_EXCITATIONS)))
        _EXCITATIONS[key] = ex
        if stored is None:
            _store_design(key, p, val, initial_cond, nit, nfev)
    return ex


def _design_path(key: str) -> Path | None:
    """Where a design is kept between processes: ``$STEWART_CACHE_DIR`` (empty: nowhere), else
    ``$XDG_CACHE_HOME/stewart`` or ``~/.cache/stewart``; one JSON file per key's hash."""
    env = os.environ.get("STEWART_CACHE_DIR")
    if env is not None:
        if not env:
            return None
        root = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = (Path(xdg) if xdg else Path.home() / ".cache") / "stewart"
    digest = hashlib.sha256(key.encode()).hexdigest()[:32]
    return root / f"excitation-{digest}.json"


def _load_design(key: str) -> tuple[np.ndarray, float, float, int, int] | None:
    """A stored design for ``key``, or None (absent, unreadable, or for another key)."""
    path = _design_path(key)
    try:
        if path is None or not path.is_file():
            return None
        d = json.loads(path.read_text())
        if d.get("key") != key:
            return None
        p = np.array(d["coefficients"], dtype=float)
        if not np.all(np.isfinite(p)):
            return None
        return p, float(d["log_cond"]), float(d["initial_cond"]), int(d["nit"]), int(d["nfev"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _store_design(key: str, p: np.ndarray, val: float, initial: float, nit: int, nfev: int) -> None:
    """Keeps a design for later processes; a cache that cannot be written is skipped."""
    path = _design_path(key)
    if path is None:
        return
    d = {
        "key": key,
        "coefficients": [float(v) for v in p],
        "log_cond": val,
        "initial_cond": initial,
        "nit": nit,
        "nfev": nfev,
    }
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(d))
        tmp.replace(path)
    except OSError:
        pass


# ---------------------------------------------------------------------------------------------
# The reference experiment (docs/identification.md, the report)

#: The reference payload: 0.5 kg, 2 cm off-axis (the robustness study's).
PAYLOAD_MASS = 0.5
PAYLOAD_COM = (0.02, 0.0, 0.03)
#: The validation motion (the adaptive law's reference of docs/identification.md).
VALIDATION_AMPLITUDE = (0.02, 0.02, 0.015, 0.05, 0.05, 0.08)
VALIDATION_FREQUENCY = (0.5, 0.7, 0.9, 0.6, 0.8, 0.4)


@dataclass
class Experiment:
    """An identification run: the truth (plant), the prior (nominal model), the excitation,
    its simulated record and the fit, and the validation on a different motion."""

    truth: _core.Platform
    prior: _core.Platform
    excitation: Excitation | None
    result: Any
    record: Record
    fit: Identification
    validation: Record
    validation_rms: np.ndarray
    noise: np.ndarray
    payload_mass: float
    payload_com: np.ndarray
    identified_mass: float
    identified_com: np.ndarray
    mass_std_error: float
    com_std_error: np.ndarray
    settings: dict[str, Any]
    timings: dict[str, float] = field(default_factory=dict)


def _run(
    truth: _core.Platform,
    prior: _core.Platform,
    trajectory: _core.Trajectory,
    duration: float,
    quantization: float,
    seed: int,
) -> Any:
    from stewart.simulation import simulate

    ctrl = _core.Controller.pd_plus([4000.0] * 6, [150.0] * 6)
    sensors = _core.Sensors(quantization=quantization, seed=seed)
    return simulate(truth, trajectory, ctrl, duration, sensors=sensors, model=prior)


def payload_of(
    fit: Identification, prior: _core.Platform
) -> tuple[float, np.ndarray, float, np.ndarray]:
    """The payload's mass (kg) and centre of mass (m, in T) from identified base parameters:
    what the identified ``m`` and ``m c`` add to the prior's (the merged leg bodies cancel),
    with their standard errors (the centre of mass's by the delta method)."""
    dm = fit.theta - fit.base_of(prior)
    k = {n: i for i, n in enumerate(fit.names)}
    im = k["platform.m"]
    ic = [k[f"platform.mc_{a}"] for a in "xyz"]
    mass = float(dm[im])
    com = dm[ic] / mass
    cov = fit.covariance if fit.covariance is not None else np.diag(fit.std_errors**2)
    se_com = np.zeros(3)
    for a in range(3):
        # c = h/m: ∂c/∂h = 1/m, ∂c/∂m = −h/m².
        g = np.zeros(len(fit.theta))
        g[ic[a]] = 1.0 / mass
        g[im] = -dm[ic[a]] / mass**2
        se_com[a] = math.sqrt(max(float(g @ cov @ g), 0.0))
    return mass, com, float(fit.std_errors[im]), se_com


def experiment(
    *,
    actuator: str = "dc_motor_ball_screw",
    duration: float = 10.0,
    quantization: float = 1e-6,
    force_noise: float = 0.005,
    cutoff: float = DEFAULT_CUTOFF,
    seed: int = 0,
    excitation_kwargs: Mapping[str, Any] | None = None,
    consistent: bool = False,
    truth: _core.Platform | None = None,
    prior: _core.Platform | None = None,
) -> Experiment:
    """The reference identification: the default platform (``actuator``) carrying the
    reference payload unknown to the prior, an optimised excitation of ``duration`` s (five
    2 s periods by default) run by PD+ on the prior with lengths quantized to
    ``quantization``, rates and accelerations by differences, ``force_noise`` relative force
    noise; validated on the multi-sine of ``VALIDATION_*`` (5 s) run the same way."""
    import time as _time

    base = _core.Platform.default()._with_actuator_kind(actuator)
    prior = base if prior is None else prior
    if truth is None:
        inertia = np.diag([2e-4, 2e-4, 3e-4])
        truth = prior.with_payload(PAYLOAD_MASS, list(PAYLOAD_COM), inertia)
    kw: dict[str, Any] = {"period": 2.0, "periods": max(1, int(round(duration / 2.0)))}
    kw.update(excitation_kwargs or {})
    t0 = _time.perf_counter()
    ex = excitation(prior, seed=seed, **kw)
    t1 = _time.perf_counter()
    result = _run(truth, prior, ex.trajectory, ex.duration, quantization, seed)
    t2 = _time.perf_counter()
    rec = record_from_result(result, truth, force_noise=force_noise, seed=seed + 1, cutoff=cutoff)
    fit = identify(rec, prior, consistent=consistent)
    t3 = _time.perf_counter()
    val_tr = _core.Trajectory.per_axis_sine(
        list(VALIDATION_AMPLITUDE), list(VALIDATION_FREQUENCY), offset=prior.home_pose
    )
    val = _run(truth, prior, val_tr, 5.0, quantization, seed + 2)
    vrec = record_from_result(val, truth, force_noise=force_noise, seed=seed + 3, cutoff=cutoff)
    pred = fit.predict(prior, vrec)
    measured = vrec.force if vrec.raw_force is None else vrec.raw_force
    vrms = np.sqrt(np.mean((pred - measured) ** 2, axis=0))
    raw = (
        val.arrays["current"] * _force_constant(truth)
        if truth.actuator_states
        else val.arrays["force"]
    )
    noise = force_noise * np.sqrt(np.mean(np.asarray(raw) ** 2, axis=0))
    mass, com, se_mass, se_com = payload_of(fit, prior)
    return Experiment(
        truth=truth,
        prior=prior,
        excitation=ex,
        result=result,
        record=rec,
        fit=fit,
        validation=vrec,
        validation_rms=vrms,
        noise=noise,
        payload_mass=PAYLOAD_MASS,
        payload_com=np.array(PAYLOAD_COM),
        identified_mass=mass,
        identified_com=com,
        mass_std_error=se_mass,
        com_std_error=se_com,
        settings={
            "actuator": truth.actuator_kind,
            "duration": ex.duration,
            "quantization": quantization,
            "force_noise": force_noise,
            "cutoff": cutoff,
            "seed": seed,
            "excitation": {k: v for k, v in kw.items()},
        },
        timings={"excitation": t1 - t0, "simulation": t2 - t1, "identification": t3 - t2},
    )
