"""The calibration study (the report's section, the benchmark) and the files and figures that
``stewart calibrate`` (:mod:`stewart.cli.calibrate`) writes (docs/calibration.md).

:func:`study` draws a "true" platform around a nominal one, measures it at poses chosen by
:func:`stewart.calibration.select_poses` and at random ones, calibrates from each, scores the
estimates against the truth and on held-out poses, and reruns the robustness study's case "base
joints ±0.5 mm" with the calibrated platform as the controller's model.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stewart import _core
from stewart import calibration as cal

__all__ = [
    "NOISE",
    "measure",
    "RerunRow",
    "Study",
    "figures",
    "rerun",
    "section",
    "study",
    "true_platform",
    "write",
]

#: The measurement noise of the study: 10 µm and 10 µrad on the pose (per coordinate and
#: axis, standard deviations), leg readings quantized to 1 µm.
NOISE: dict[str, float] = {"position_noise": 10e-6, "angle_noise": 10e-6, "quantization": 1e-6}
#: Half-width of the uniform draws of every joint coordinate and leg offset (m).
SPREAD = 0.5e-3
#: The small box of the comparison: ±30 mm, ±7° about home.
SMALL_BOX = (0.03, 0.03, 0.03, math.radians(7.0), math.radians(7.0), math.radians(7.0))


def measure(
    platform: _core.Platform, poses: np.ndarray, *, seed: int, leg_offsets: Any = None
) -> cal.MeasurementSet:
    """Full-pose measurements of ``platform`` at ``poses`` with the study's :data:`NOISE`."""
    return cal.simulate_measurements(
        platform,
        poses,
        leg_offsets=leg_offsets,
        seed=seed,
        position_noise=NOISE["position_noise"],
        angle_noise=NOISE["angle_noise"],
        quantization=NOISE["quantization"],
    )


def true_platform(
    nominal: _core.Platform, seed: int, spread: float = SPREAD
) -> tuple[_core.Platform, np.ndarray]:
    """``nominal`` with every joint coordinate drawn uniformly ±``spread`` (m) by
    ``Platform.perturbed(seed, ...)``, and six leg offsets drawn uniformly ±``spread`` by NumPy's
    ``default_rng(seed)``."""
    true = nominal.perturbed(
        seed,
        {
            "geometry.base_joints": {"absolute": spread},
            "geometry.platform_joints": {"absolute": spread},
        },
    )
    offsets = np.random.default_rng(seed).uniform(-spread, spread, 6)
    return true, offsets


@dataclass(frozen=True)
class RerunRow:
    """One law on Case 2 with the plant's base joints mis-measured: the largest position error
    of the platform (m) with the nominal model and with the calibrated one, and the status;
    ``perfect_position_error`` is the same law's with a plant that is its model (its tracking
    error alone)."""

    law: str
    nominal_position_error: float
    calibrated_position_error: float
    status: str
    perfect_position_error: float = math.nan


@dataclass(frozen=True)
class Study:
    """What :func:`study` measured. Joint errors are RMS over the 36 joint coordinates (m), offset
    errors over the six offsets (m), against the truth; ``heldout`` are held-out residuals
    (predicted minus measured, :class:`stewart.calibration.Validation`) and ``heldout_truth``
    the RMS per coordinate of the predicted minus the true position of T (m). ``calibrate_time``
    and ``select_time`` are wall times (s)."""

    nominal: _core.Platform
    true: _core.Platform
    true_offsets: np.ndarray
    seed: int
    candidates: int
    selection: cal.Selection
    results: dict[str, cal.Calibration]
    joint_rms: dict[str, float]
    offset_rms: dict[str, float]
    heldout: dict[str, cal.Validation]
    heldout_truth: dict[str, float]
    nominal_joint_rms: float
    calibrate_time: float
    select_time: float
    rerun: list[RerunRow]
    rerun_calibration: cal.Calibration | None


def _score(
    c: cal.Calibration, x_true: np.ndarray, held: np.ndarray, held_set: cal.MeasurementSet
) -> tuple[float, float, cal.Validation, float]:
    err = c.geometry.vector() - x_true
    pred = c.predict(held_set.lengths)
    truth = float(np.sqrt(np.mean((pred[:, :3] - held[:, :3]) ** 2)))
    return (
        float(np.sqrt(np.mean(err[:36] ** 2))),
        float(np.sqrt(np.mean(err[36:] ** 2))),
        c.validate(held_set),
        truth,
    )


_Scores = tuple[
    dict[str, cal.Calibration],
    dict[str, float],
    dict[str, float],
    dict[str, cal.Validation],
    dict[str, float],
]


def _calibrate_sets(
    nominal: _core.Platform,
    true: _core.Platform,
    offsets: np.ndarray,
    sets: dict[str, np.ndarray],
    held: np.ndarray,
    seed: int,
) -> tuple[_Scores, float]:
    """Measures ``true`` at each pose set, calibrates (the selected set also unweighted) and
    scores each result: ``((results, joint RMS, offset RMS, held-out, against the truth),
    the selected set's calibration time)``."""
    x_true = cal.Geometry.of(true, offsets).vector()
    held_set = measure(true, held, leg_offsets=offsets, seed=seed + 4)
    out: _Scores = ({}, {}, {}, {}, {})
    calibrate_time = math.nan
    for k, (name, poses) in enumerate(sets.items()):
        m = measure(true, poses, leg_offsets=offsets, seed=seed + 10 + k)
        t0 = time.perf_counter()
        runs = {name: cal.calibrate(m, nominal)}
        if name == "selected":
            calibrate_time = time.perf_counter() - t0
            runs["selected, unweighted"] = cal.calibrate(m, nominal, weighted=False)
        for key, c in runs.items():
            out[0][key] = c
            out[1][key], out[2][key], out[3][key], out[4][key] = _score(c, x_true, held, held_set)
    return out, calibrate_time


def study(
    nominal: _core.Platform | None = None,
    *,
    seed: int = 1,
    n: int = 30,
    candidates: int = 1000,
    heldout: int = 100,
    laws: tuple[str, ...] | None = None,
    duration: float = 1.0,
    rerun_case: bool = True,
    nominal_errors: dict[str, float] | None = None,
    perfect_errors: dict[str, float] | None = None,
) -> Study:
    """The calibration study on ``nominal`` (default: Case 2's platform): a true platform drawn
    by :func:`true_platform`, measured with :data:`NOISE` at ``n`` poses selected among
    ``candidates`` random reachable ones, at ``n`` random reachable ones and at ``n`` random
    ones in the small box ``±30 mm, ±7°``; each calibrated from ``nominal``, scored against the
    truth and on ``heldout`` other random poses. With ``rerun_case``, the robustness case "base
    joints ±0.5 mm" is rerun (:func:`rerun`) for ``laws`` (default: all four; ``nominal_errors``
    as there)."""
    import scipy.optimize  # noqa: F401  (imported before the timing, as a user's session has)

    from stewart.scenarios import load_scenario

    if nominal is None:
        nominal = load_scenario("case2").platform
    true, offsets = true_platform(nominal, seed)
    x_true = cal.Geometry.of(true, offsets).vector()
    cand = cal.random_poses(nominal, candidates, seed=seed)
    t0 = time.perf_counter()
    sel = cal.select_poses(nominal, cand, n, seed=seed)
    select_time = time.perf_counter() - t0
    sets = {
        "selected": sel.poses,
        "random": cand[np.random.default_rng(seed + 1).choice(candidates, n, replace=False)],
        "small box": cal.random_poses(nominal, n, seed=seed + 2, box=SMALL_BOX),
    }
    held = cal.random_poses(nominal, heldout, seed=seed + 3)
    scores, calibrate_time = _calibrate_sets(nominal, true, offsets, sets, held, seed)
    results, joint_rms, offset_rms, validations, truth = scores
    x0 = cal.Geometry.of(nominal).vector()
    rows: list[RerunRow] = []
    rerun_cal = None
    if rerun_case:
        rows, rerun_cal = rerun(
            nominal, cand, sel, laws=laws, duration=duration, seed=seed,
            nominal_errors=nominal_errors, perfect_errors=perfect_errors,
        )  # fmt: skip
    return Study(
        nominal=nominal,
        true=true,
        true_offsets=offsets,
        seed=seed,
        candidates=candidates,
        selection=sel,
        results=results,
        joint_rms=joint_rms,
        offset_rms=offset_rms,
        heldout=validations,
        heldout_truth=truth,
        nominal_joint_rms=float(np.sqrt(np.mean((x0 - x_true)[:36] ** 2))),
        calibrate_time=calibrate_time,
        select_time=select_time,
        rerun=rows,
        rerun_calibration=rerun_cal,
    )


def rerun(
    nominal: _core.Platform,
    candidates: np.ndarray,
    selection: cal.Selection | None = None,
    *,
    laws: tuple[str, ...] | None = None,
    duration: float = 1.0,
    seed: int = 1,
    nominal_errors: dict[str, float] | None = None,
    perfect_errors: dict[str, float] | None = None,
) -> tuple[list[RerunRow], cal.Calibration]:
    """The robustness study's case "base joints ±0.5 mm" (docs/realism.md) with the platform
    calibrated from measurements of that case's plant (:data:`NOISE`, at ``selection``'s poses
    or 30 selected among ``candidates``) as the controller's model, and the readings corrected
    by the calibrated offsets (the plant's sensors given ``bias = ΔL̂``). ``nominal_errors``
    and ``perfect_errors`` (law → m, from the robustness study's "base joints" and "nominal"
    cases) save rerunning those runs."""
    from stewart import robustness as rb
    from stewart.scenarios import load_scenario
    from stewart.simulation import simulate

    sc = load_scenario("case2")
    case = next(c for c in rb.CASES if c.name == "base_joints")
    plant = case.plant(nominal)
    if selection is None:
        selection = cal.select_poses(nominal, candidates, 30, seed=seed)
    m = measure(plant, selection.poses, seed=seed + 20)
    c = cal.calibrate(m, nominal)
    kp, kd = float(sc.gains["kp"]), float(sc.gains["kd"])
    m_eff = nominal.effective_leg_mass()
    rows: list[RerunRow] = []
    for law in laws if laws is not None else rb.LAWS:
        errors: dict[str, float] = {}
        status = "completed"
        given = {"nominal": nominal_errors or {}, "perfect": perfect_errors or {}}
        for which, model, sensors in (
            ("perfect", nominal, None),
            ("nominal", nominal, None),
            ("calibrated", c.platform, _core.Sensors(bias=c.leg_offsets)),
        ):
            if law in given.get(which, {}):
                errors[which] = given[which][law]
                continue
            r = simulate(
                nominal if which == "perfect" else plant,
                sc.trajectory,
                rb._controller(law, kp, kd, m_eff),
                duration,
                control_rate=sc.control_rate,
                substeps=sc.substeps,
                sensors=sensors,
                model=model,
                on_event="return",
            )
            pos, _ = rb.task_errors(r, sc.trajectory)
            errors[which] = float(pos.max())
            if r.status != "completed":
                status = f"{which}: {r.status}"
        rows.append(
            RerunRow(law, errors["nominal"], errors["calibrated"], status, errors["perfect"])
        )
    return rows, c


def _law_name(law: str) -> str:
    from stewart.robustness import _NAMES

    name = _NAMES.get(law, law)
    return name[0].upper() + name[1:]


def _um(x: float) -> str:
    return f"{x * 1e6:.1f} µm"


def section(s: Study) -> list[str]:
    """Markdown lines of the report's calibration section (every number from ``s``)."""
    sel = s.selection
    sc = s.results["selected"]
    box_cond = s.results["small box"].identifiability.condition_number
    lines = [
        "## Kinematic calibration",
        "",
        'The robustness study\'s case "base joints ±0.5 mm" shows that no joint-space law can '
        "see a calibration error. `stewart.calibration` estimates the 42 geometric parameters "
        "(18 base joint, 18 platform joint coordinates, 6 leg zero offsets) from measured poses "
        "by Levenberg–Marquardt with the analytic Jacobian (docs/calibration.md). Here a true "
        f"platform is drawn around the nominal one (seed {s.seed}: every joint coordinate and "
        "every leg offset uniform within ±0.5 mm), and its platform frame's pose is measured "
        "with 10 µm / 10 µrad noise, leg readings quantized to 1 µm, at 30 poses: chosen by the "
        f"exchange algorithm among {s.candidates} random reachable poses, 30 random reachable "
        "ones, or 30 random ones in a ±30 mm / ±7° box. Each set is calibrated from the nominal "
        "platform, each pose's residuals weighted by their covariance under the stated noise "
        '(generalised least squares; "unweighted": ordinary least squares), and scored against '
        f"the truth and on {s.heldout['selected'].poses} held-out random poses.",
        "",
        "| Poses | Condition number | O₁ | Joint error RMS | Offset error RMS | Held-out "
        "position residual RMS | Held-out error against the truth |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, c in s.results.items():
        idf = c.identifiability
        lines.append(
            f"| {name} | {idf.condition_number:.1f} | {idf.observability:.3f} "
            f"| {_um(s.joint_rms[name])} | {_um(s.offset_rms[name])} "
            f"| {_um(s.heldout[name].position_rms)} | {_um(s.heldout_truth[name])} |"
        )
    lines += [
        "",
        f"The nominal platform's joints are {_um(s.nominal_joint_rms)} RMS from the truth; "
        f"calibrated from the selected poses they are {_um(s.joint_rms['selected'])} "
        f"(residual RMS {_um(sc.residual_rms_before)} before, {_um(sc.residual_rms)} after, "
        f"{sc.iterations} iterations, {s.calibrate_time:.2f} s). The held-out position residual "
        "(predicted minus measured, per coordinate) is "
        f"{s.heldout['selected'].position_rms / NOISE['position_noise']:.2f}× the measurement "
        f"noise. The selection ({s.select_time:.1f} s, {sel.exchanges} exchanges) has "
        f"condition number {sel.condition_number:.1f} against a median of "
        f"{sel.random_condition:.1f} over {sel.random_draws} random sets of 30 candidates "
        f"({sel.condition_number / sel.random_condition:.2f}×), and O₁ {sel.gain:.2f}× theirs. "
        "Inside the small box a leg's offset and its joints along the leg are nearly collinear: "
        f"the condition number rises to {box_cond:.0f} "
        f"and the joint error to {_um(s.joint_rms['small box'])}.",
        "",
    ]
    if s.rerun:
        lines += _rerun_lines(s)
    return lines


def _rerun_lines(s: Study) -> list[str]:
    """The section's part on the robustness case rerun."""
    joints = (
        f"; the calibrated base joints are {_um(_rerun_joint_rms(s))} RMS from the plant's"
        if s.rerun_calibration is not None
        else ""
    )
    lines = [
        '**The robustness case rerun.** The plant of "base joints ±0.5 mm" (its base '
        "joints drawn, everything else nominal) is measured the same way at the selected "
        "poses and calibrated; Case 2 then runs with the calibrated platform as the "
        "controller's model (its pose estimate by forward kinematics on that geometry, the "
        f"readings corrected by the calibrated offsets){joints}:",
        "",
        "| Law | Max position error, nominal model | Max position error, calibrated model "
        "| Plant = model | Status |",
        "|---|---|---|---|---|",
    ]
    for r in s.rerun:
        lines.append(
            f"| {_law_name(r.law)} | {_um(r.nominal_position_error)} "
            f"| {_um(r.calibrated_position_error)} | {_um(r.perfect_position_error)} "
            f"| {r.status} |"
        )
    lines += [
        "",
        "The last column is each law's own tracking error on Case 2 (the robustness study's "
        "nominal case): what remains with the calibrated model is that error plus the "
        "calibration's. PD + gravity, a set-point law, does not track Case 2 in any case.",
        "",
    ]
    return lines


def _rerun_joint_rms(s: Study) -> float:
    from stewart import robustness as rb

    assert s.rerun_calibration is not None
    case = next(c for c in rb.CASES if c.name == "base_joints")
    plant = case.plant(s.nominal)
    err = s.rerun_calibration.geometry.base_joints - np.asarray(plant.base_joints)
    return float(np.sqrt(np.mean(err**2)))


# ---------------------------------------------------------------------------------------------
# Figures


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def joints_figure(
    c: cal.Calibration,
    path: str | Path,
    truth: np.ndarray | None = None,
) -> Path:
    """The correction of each of the 42 parameters (estimate minus nominal, µm) with ±2
    standard errors, and, with ``truth`` (the true 42 parameters), the true correction."""
    plt = _plt()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    corr = (c.estimate[:42] - c.nominal[:42]) * 1e6
    se = c.std_errors[:42] * 1e6
    x = np.arange(42)
    rows = 1 if truth is None else 2
    fig, axes = plt.subplots(rows, 1, figsize=(11, 3.2 + 2.3 * rows), sharex=True, squeeze=False)
    ax = axes[0, 0]
    ax.errorbar(x, corr, yerr=2 * se, fmt="o", ms=3, capsize=2, label="estimated (±2 SE)")
    if truth is not None:
        ax.plot(x, (truth - c.nominal[:42]) * 1e6, "x", color="k", ms=5, label="true")
        low = axes[1, 0]
        low.errorbar(x, (c.estimate[:42] - truth) * 1e6, yerr=2 * se, fmt="o", ms=3, capsize=2,
                     color="tab:green")  # fmt: skip
        low.axhline(0.0, color="k", lw=0.8)
        low.set_ylabel("estimate − truth (µm)")
        low.grid(True, alpha=0.3)
    ax.set_ylabel("correction from nominal (µm)")
    ax.set_title("Calibrated parameters: base joints, platform joints, leg offsets")
    ax.legend(fontsize=8)
    for a in axes[:, 0]:
        a.axvline(17.5, color="0.7", lw=0.8)
        a.axvline(35.5, color="0.7", lw=0.8)
        a.grid(True, alpha=0.3)
    axes[-1, 0].set_xticks(x, list(c.names[:42]), rotation=90, fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def residuals_figure(c: cal.Calibration, path: str | Path) -> Path:
    """Histograms of the residuals (µm) at the nominal platform and at the estimate."""
    plt = _plt()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    assert c.measurements is not None
    problem = cal.Problem(
        c.measurements,
        cal.Geometry.from_vector(c.nominal[:42]),
        target=c.nominal[42:45] if c.kind == "point" else None,
        device_frame="unknown" if c.device_frame is not None else "base",
        device_guess=c.nominal[-6:] if c.device_frame is not None else None,
    )
    before = problem.residuals(problem.x0) * 1e6
    after = c.residuals * 1e6
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))
    axes[0].hist(before, bins=30, color="tab:red")
    axes[0].set_title(f"nominal: RMS {np.sqrt(np.mean(before**2)):.1f} µm")
    axes[1].hist(after, bins=30, color="tab:green")
    axes[1].set_title(f"calibrated: RMS {np.sqrt(np.mean(after**2)):.2f} µm")
    unit = "leg residual (µm)" if c.kind == "pose" else "point residual (µm)"
    for ax in axes:
        ax.set_xlabel(unit)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("count")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def singular_values_figure(
    curves: dict[str, np.ndarray], path: str | Path, title: str = "Identifiability"
) -> Path:
    """Sorted singular values of the scaled Jacobian, one curve per pose set."""
    plt = _plt()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for name, s in curves.items():
        ax.semilogy(np.arange(1, len(s) + 1), s, ".-", label=name)
    ax.set_xlabel("index")
    ax.set_ylabel("singular value of the scaled Jacobian")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def poses_figure(poses: np.ndarray, path: str | Path, others: np.ndarray | None = None) -> Path:
    """The poses' positions (x–y and x–z, mm) and angles (roll–pitch, yaw), over ``others``."""
    plt = _plt()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.6))
    for ax, (i, j), scale, unit in (
        (axes[0], (0, 1), 1e3, "mm"),
        (axes[1], (0, 2), 1e3, "mm"),
        (axes[2], (3, 4), 180 / math.pi, "°"),
    ):
        if others is not None:
            ax.plot(others[:, i] * scale, others[:, j] * scale, ".", color="0.8", ms=2,
                    label="candidates")  # fmt: skip
        ax.plot(poses[:, i] * scale, poses[:, j] * scale, "o", ms=4, label="selected")
        names = ("x", "y", "z", "roll", "pitch", "yaw")
        ax.set_xlabel(f"{names[i]} ({unit})")
        ax.set_ylabel(f"{names[j]} ({unit})")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Poses to measure")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def figures(s: Study, out: str | Path) -> list[tuple[str, Path]]:
    """The report's figures: (caption, path)."""
    out = Path(out)
    sc = s.results["selected"]
    return [
        (
            "Calibrated corrections with ±2 standard errors (selected poses) beside the true ones",
            joints_figure(
                sc,
                out / "calibration_parameters.png",
                truth=cal.Geometry.of(s.true, s.true_offsets).vector(),
            ),
        ),  # fmt: skip
        (
            "Leg residuals of the selected poses at the nominal and the calibrated platform",
            residuals_figure(sc, out / "calibration_residuals.png"),
        ),
        (
            "Singular values of the scaled Jacobian for each pose set",
            singular_values_figure(
                {
                    k: c.identifiability.singular_values
                    for k, c in s.results.items()
                    if "unweighted" not in k  # the same Jacobian as "selected"
                },
                out / "calibration_singular_values.png",
            ),
        ),
    ]


def write(c: cal.Calibration, out: str | Path, *, figures: bool = True) -> list[Path]:
    """``stewart calibrate``'s files: :meth:`Calibration.save`, ``residuals.csv`` and, with
    ``figures``, ``parameters.png``, ``residuals.png`` and ``singular_values.png``."""
    out = Path(out)
    written = c.save(out)
    path = out / "residuals.csv"
    per = 6 if c.kind == "pose" else 3
    cols = [f"L{i}" for i in range(1, 7)] if c.kind == "pose" else ["x", "y", "z"]
    r = c.residuals.reshape(-1, per)
    with path.open("w") as f:
        f.write("# residuals at the calibrated platform, m: leg lengths (kind pose) or the point "
                "in the device's frame (kind point)\n")  # fmt: skip
        f.write("pose," + ",".join(cols) + "\n")
        for k, row in enumerate(r):
            f.write(f"{k}," + ",".join(repr(float(v)) for v in row) + "\n")
    written.append(path)
    if figures:
        written.append(joints_figure(c, out / "parameters.png"))
        written.append(residuals_figure(c, out / "residuals.png"))
        written.append(
            singular_values_figure(
                {"measured poses": c.identifiability.singular_values}, out / "singular_values.png"
            )
        )
    return written
