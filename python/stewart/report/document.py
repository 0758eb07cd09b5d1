"""``stewart report``: the paper's scenarios run, and its numbers set beside ours.

:func:`write_report` runs the built-in paper scenarios, writes ``report.md`` with a table of the
paper's claims and our values, the scenario checks, and (with matplotlib) the figures in the
layout of the paper's, plus the results as ``.npz`` files.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stewart._core import __version__
from stewart._progress import Progress
from stewart.results import SimulationResult
from stewart.scenarios import Check, Scenario, load_scenario, settling_time

__all__ = [
    "PAPER",
    "SCENARIOS",
    "Report",
    "Run",
    "compare",
    "render",
    "run_scenarios",
    "write_report",
]

#: The built-in scenarios the report runs, in this order.
SCENARIOS = ("case1", "case1_disturbed", "case1_fast", "case2", "case2_disturbed", "case2_kane")

#: The paper's numbers (its §VIII and abstract).
PAPER: dict[str, Any] = {
    "case1_track_time": 0.4,  # s, "tracks the set point value at 0.4 sec" (Fig. 7)
    "case2_error": 0.006,  # m, 0.3–0.8 s (Fig. 8) and after 0.8 s with the disturbance
    "leg_speeds": (0.43, 0.49, 0.48, 0.50, 0.50, 0.49),  # m/s, "achieved at 0.6 sec"
    "leg_speed_time": 0.6,  # s
    "force_range": (-15.0, 22.0),  # N, Fig. 14
}


@dataclass
class Run:
    """A scenario and its result (and checks)."""

    scenario: Scenario
    result: SimulationResult
    checks: list[Check] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)


@dataclass
class Report:
    """What :func:`write_report` wrote: the report's path, the figures and the runs."""

    path: Path
    runs: dict[str, Run]
    numbers: dict[str, Any]
    figures: list[Path] = field(default_factory=list)
    notices: list[str] = field(default_factory=list)


def run_scenarios(
    names: tuple[str, ...] = SCENARIOS, progress: Progress | None = None
) -> dict[str, Run]:
    """Runs the named built-in scenarios (checking each against its ``[expect]``)."""
    import time

    runs: dict[str, Run] = {}
    for name in names:
        if progress is not None:
            progress.start(f"run {name}")
        scenario = load_scenario(name)
        t0 = time.perf_counter()
        result = scenario.run()
        runs[name] = Run(scenario, result, scenario.check(result), time.perf_counter() - t0)
        if progress is not None:
            progress.advance()
    return runs


# ---------------------------------------------------------------------------------------------
# Numbers


def _saturation(run: Run) -> tuple[float, float, float] | None:
    """(duration, first, last) in s of the ticks with a drive at its voltage limit."""
    params = run.scenario.platform.to_dict()
    actuator = params.get("actuator")
    if not actuator:
        return None
    vmax = float(actuator["max_voltage"])
    sat = (np.abs(run.result.arrays["voltage"]) >= vmax * (1 - 1e-9)).any(axis=1)
    if not sat.any():
        return (0.0, math.nan, math.nan)
    t = run.result.arrays["time"]
    return (sat.sum() / run.scenario.control_rate, float(t[sat][0]), float(t[sat][-1]))


def _no_load_speed(scenario: Scenario) -> float | None:
    """The leg speed at which the back-EMF uses the whole supply voltage (m/s), DC motors only."""
    actuator = scenario.platform.to_dict().get("actuator")
    if not actuator:
        return None
    n = 2 * math.pi / float(actuator["screw_lead"])
    return float(actuator["max_voltage"]) / (float(actuator["back_emf_constant"]) * n)


def _offset(run: Run) -> float | None:
    """The steady offset d0/Kp that PD+ leaves under the scenario's step disturbance (m)."""
    dist = run.scenario.data.get("disturbance", {})
    kp = run.scenario.gains.get("kp")
    if dist.get("kind") != "step" or kp is None:
        return None
    amplitude = np.asarray(dist.get("amplitude", 1.0), dtype=float)
    return float(np.max(np.abs(amplitude / np.asarray(kp, dtype=float))))


def _index(result: SimulationResult, t: float) -> int:
    return int(np.argmin(np.abs(result.arrays["time"] - t)))


def compare(runs: dict[str, Run]) -> dict[str, Any]:
    """The numbers of the report's table, from the runs of :func:`run_scenarios`."""
    out: dict[str, Any] = {}
    for name in ("case1", "case1_disturbed", "case1_fast"):
        if name in runs:
            run1 = runs[name]
            out[name] = {
                "settling": settling_time(run1.result, 0.02),
                "tf": run1.scenario.data["trajectory"].get("tf"),
                "max_error": run1.result.max_abs_error(),
                "saturation": _saturation(run1),
            }
    for name in ("case2", "case2_disturbed", "case2_kane"):
        if name in runs:
            r = runs[name].result
            out[name] = {
                "error_03_08": r.max_abs_error(0.3, 0.8),
                "error_00_08": r.max_abs_error(0.0, 0.8),
                "error_after_08": r.max_abs_error(0.8),
            }
    for name, run in runs.items():
        f = run.result.arrays["force"]
        out.setdefault(name, {})["force"] = (float(f.min()), float(f.max()))
        out[name]["offset"] = _offset(run)
    speeds_from = "case2" if "case2" in runs else None
    if speeds_from is not None:
        r = runs[speeds_from].result
        qd_d = r.arrays["qd_desired"]
        k = np.abs(qd_d).argmax(axis=0)
        t = r.arrays["time"]
        out["speeds"] = {
            "desired_max": np.abs(qd_d).max(axis=0),
            "desired_max_time": t[k],
            "desired_at": np.abs(qd_d[_index(r, PAPER["leg_speed_time"])]),
            "actual_max": np.abs(r.arrays["qd"]).max(axis=0),
            "start": qd_d[0],
        }
        if "case2_kane" in runs:
            out["speeds"]["kane_max"] = np.abs(runs["case2_kane"].result.arrays["qd_desired"]).max(
                axis=0
            )
    # Linearization (stewart.report.linearize): the Case 2 platform and controller at home.
    if "case2" in runs:
        from stewart.report import linearize as lr

        out["linearization"] = lr.for_scenario(runs["case2"].scenario)
    return out


# ---------------------------------------------------------------------------------------------
# Markdown


def _sci(x: float | None, unit: str = "m") -> str:
    if x is None or not math.isfinite(x):
        return "—"
    if x == 0:
        return f"0 {unit}"
    mant, exp = f"{x:.2e}".split("e")
    e = int(exp)
    if -2 <= e <= 2:
        return f"{x:.3g} {unit}"
    return f"{float(mant):.2g}e{e} {unit}"


def _s(x: float | None) -> str:
    return "never" if x is None else f"{x:.2f} s"


def _forces(f: tuple[float, float]) -> str:
    return f"{f[0]:.1f} to {f[1]:.1f} N"


def _vec(v: Any, fmt: str = "{:.3f}") -> str:
    return ", ".join(fmt.format(x) for x in v)


def _table_rows(runs: dict[str, Run], n: dict[str, Any]) -> list[tuple[str, str, str, str]]:
    rows: list[tuple[str, str, str, str]] = []
    c1 = n.get("case1")
    if c1:
        rows.append(
            (
                "Case 1: the legs track the set point from",
                f"{PAPER['case1_track_time']} s",
                f"{_s(c1['settling'])} (2 % settling; Kane transition over 0–{c1['tf']} s)",
                "case1",
            )
        )
    c1d = n.get("case1_disturbed")
    if c1d:
        rows.append(
            (
                "Case 1 with the unit step disturbance",
                f"{PAPER['case1_track_time']} s",
                f"{_s(c1d['settling'])}; max |e| from 0.1 s after the step: "
                f"{_sci(_after(runs, 'case1_disturbed'))}",
                "case1_disturbed",
            )
        )
    c1f = n.get("case1_fast")
    if c1f:
        sat = c1f["saturation"]
        sat_text = ""
        if sat and sat[0] > 0:
            sat_text = (
                f"; the 24 V drives saturate for {sat[0]:.3f} s ({sat[1]:.2f}–{sat[2]:.2f} s)"
            )
        rows.append(
            (
                f"Case 1 with the paper's timing (transition over 0–{c1f['tf']} s)",
                f"{PAPER['case1_track_time']} s",
                f"{_s(c1f['settling'])}, max |e| {_sci(c1f['max_error'])}{sat_text}",
                "case1_fast",
            )
        )
    c2, c2d = n.get("case2"), n.get("case2_disturbed")
    seed_e = f"{PAPER['case2_error']:g} m"
    if c2:
        rows.append(
            (
                "Case 2: max |e| for 0.3–0.8 s, no disturbance",
                seed_e,
                _sci(c2["error_03_08"]),
                "case2",
            )
        )
        rows.append(
            (
                "Case 2: max |e| after 0.8 s, no disturbance",
                "≈ 0",
                _sci(c2["error_after_08"]),
                "case2",
            )
        )
    if c2d:
        offset = c2d.get("offset")
        pred = f" (d₀/K_p = {_sci(offset)})" if offset else ""
        rows.append(
            (
                "Case 2: max |e| for 0.3–0.8 s, with disturbance",
                seed_e,
                _sci(c2d["error_03_08"]),
                "case2_disturbed",
            )
        )
        rows.append(
            (
                "Case 2: max |e| after 0.8 s, with disturbance",
                seed_e,
                _sci(c2d["error_after_08"]) + pred,
                "case2_disturbed",
            )
        )
    sp = n.get("speeds")
    if sp:
        t_max = np.unique(np.round(sp["desired_max_time"], 3))
        when = ", ".join(f"{x:.2f}" for x in t_max)
        rows.append(
            (
                "Case 2: max leg speeds, legs 1–6 (**not reproducible**, see below)",
                f"{_vec(PAPER['leg_speeds'], '{:.2f}')} m/s at {PAPER['leg_speed_time']} s",
                f"desired {_vec(sp['desired_max'])} m/s at t = {when} s; "
                f"at {PAPER['leg_speed_time']} s: {_vec(sp['desired_at'])} m/s",
                "case2",
            )
        )
    lo, hi = PAPER["force_range"]
    for name in ("case2", "case2_disturbed", "case1"):
        if name in n and "force" in n[name]:
            rows.append(
                (
                    f"Actuator force range, {name}",
                    f"{lo:.0f} to {hi:.0f} N (Fig. 14)",
                    _forces(n[name]["force"]),
                    name,
                )
            )
    return rows


def _row(cells: tuple[str, ...]) -> str:
    """A Markdown table row; a `|` inside a cell (as in |e|) is escaped."""
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def _after(runs: dict[str, Run], name: str) -> float | None:
    run = runs.get(name)
    if run is None:
        return None
    t_d = run.scenario.data.get("disturbance", {}).get("time", 0.0)
    return run.result.max_abs_error(t_d + 0.1)


def render(
    runs: dict[str, Run],
    numbers: dict[str, Any],
    figures: dict[str, list[tuple[str, str]]] | None = None,
    notices: list[str] | None = None,
) -> str:
    """The report as Markdown. ``figures`` maps a section title to (caption, relative path)."""
    any_run = next(iter(runs.values()))
    sc = any_run.scenario
    kp = sc.gains.get("kp")
    kd = sc.gains.get("kd")
    t_d = (
        runs["case2_disturbed"].scenario.data["disturbance"]["time"]
        if ("case2_disturbed" in runs)
        else None
    )
    home_legs = sc.platform.inverse_kinematics(sc.platform.home_pose)
    lines: list[str] = []
    add = lines.append
    add("# The paper reproduced: PD+ control of the Stewart platform")
    add("")
    add(
        "Seed: *Passivity Based Control Of Stewart Platform For Trajectory Tracking*. "
        f"Generated by `stewart report` (stewart {__version__})."
    )
    add("")
    add("Set-up, the same for every run (each is a built-in scenario, `stewart run NAME`):")
    add("")
    add(
        f"- default platform ({sc.platform.actuator_kind} actuators, "
        f"stroke {sc.platform.stroke[0]}–{sc.platform.stroke[1]} m), home pose "
        f"[{_vec(sc.platform.home_pose, '{:g}')}], all legs "
        f"{_vec(np.unique(np.round(home_legs, 4)), '{:g}')} m;"
    )
    add(
        f"- PD+ (Paden & Panja, docs/equations.md §4.2) with K_p = {kp:g} N/m and "
        f"K_d = {kd:g} N·s/m "
        "on every leg (the paper states no gains), at "
        f"{sc.control_rate:g} Hz with {sc.substeps} RK4 substeps per period;"
    )
    if t_d is not None:
        add(
            "- the paper's unit step disturbance: d(t) = d₀ H(t − t_d) on every leg in the plant "
            f"only, d₀ = 1 N, t_d = {t_d:g} s (so the figures show the step on its own);"
        )
    add(
        "- Case 1: the set point home + [0.07, 0.06, 0.05, 0, 0, 0] (offsets, docs/conventions.md) "
        "reached through Kane's transition, because PD+ needs a C² reference;"
    )
    add(
        "- Case 2: the paper's printed time law (`Trajectory.case2_printed`), and the exact "
        "Kane law it rounds (`case2_kane`)."
    )
    add("")
    add("## The paper's numbers beside ours")
    add("")
    add("| Quantity | Paper | Ours | Scenario |")
    add("|---|---|---|---|")
    for row in _table_rows(runs, numbers):
        add(_row(row))
    add("")
    sp = numbers.get("speeds")
    if sp:
        add("## The leg speeds: the paper's values do not follow from its trajectory")
        add("")
        claim = np.asarray(PAPER["leg_speeds"])
        ratio = claim / sp["desired_max"]
        add(
            f"The paper reports maximum leg speeds of {_vec(claim, '{:.2f}')} m/s, reached at "
            f"{PAPER['leg_speed_time']} s. The speeds its stated Case 2 trajectory demands are "
            "computed exactly from the inverse kinematics (`q̇_d = J t_d`, docs/equations.md "
            "§5): their "
            f"maxima are {_vec(sp['desired_max'])} m/s, all at the end of the window (t = "
            f"{sp['desired_max_time'].max():.2f} s), and at {PAPER['leg_speed_time']} s they are "
            f"{_vec(sp['desired_at'])} m/s. The claimed values are "
            f"{ratio.min():.0f}–{ratio.max():.0f} times the maxima, so they cannot come from this "
            "trajectory; the legs follow the demanded speeds closely (actual maxima "
            f"{_vec(sp['actual_max'])} m/s)."
        )
        add("")
        if "kane_max" in sp:
            add(
                "The exact Kane law (`case2_kane`) does not explain them either (maxima "
                f"{_vec(sp['kane_max'])} m/s), nor does reading z as absolute "
                "(docs/equations.md §5: "
                "max 0.113 m/s, and legs of 0.015–0.12 m, outside any stroke). The paper's number "
                "is unverified; no test targets it."
            )
            add("")
        add(
            "The paper also blames the non-zero start and end speeds on the modelling. They are "
            "in the reference itself: the printed law is the first half of a Kane transition "
            "with rounded sine coefficients, so it starts with non-zero rates (desired leg rates "
            f"at t = 0: {_vec(sp['start'], '{:+.4f}')} m/s) and ends at its peak speed."
        )
        add("")
    add("## What else differs, and why")
    add("")
    c2d = numbers.get("case2_disturbed", {})
    offset = c2d.get("offset")
    if offset:
        kp_needed = 1.0 / PAPER["case2_error"]
        add(
            "- **Tracking error.** With the exact model, PD+ tracks Case 2 to a few micrometres "
            "(what remains is of the order of the 1 kHz zero-order hold and the current loop). A "
            f"constant 1 N disturbance leaves the offset d₀/K_p = {_sci(offset)} (PD+ has no "
            "integral action), which is what we measure. The paper's 0.006 m would, by the same "
            f"law, need K_p ≈ {kp_needed:.0f} N/m, but it states no gains, so the two cannot be "
            "compared beyond that."
        )
    c1f = numbers.get("case1_fast")
    if c1f and "case1_fast" in runs:
        fast = runs["case1_fast"]
        peak = np.abs(fast.result.arrays["qd_desired"]).max(axis=0)
        leg = int(peak.argmax())
        no_load = _no_load_speed(fast.scenario)
        limit = (
            f", more than the default drives' no-load leg speed at full voltage "
            f"({no_load:.3f} m/s), so they saturate and the legs lag by up to "
            f"{_sci(c1f['max_error'])}"
            if no_load is not None and peak[leg] > no_load
            else ""
        )
        add(
            "- **Case 1 timing.** The paper does not say how the set point is approached. A Kane "
            f"transition over {c1f['tf']} s asks leg {leg + 1} for {peak[leg]:.3f} m/s{limit}. "
            f"The `case1` scenarios use {numbers.get('case1', {}).get('tf', '?')} s, the "
            "shortest transition in steps of 0.1 s that keeps the drives below their voltage "
            "limit; they settle at "
            f"{_s(numbers.get('case1', {}).get('settling'))}."
        )
    ranges = {k: numbers[k]["force"] for k in ("case1", "case2") if "force" in numbers.get(k, {})}
    if ranges:
        lo, hi = PAPER["force_range"]
        ours = "; ".join(f"{k}: {_forces(v)}" for k, v in ranges.items())
        add(
            f"- **Forces.** The paper's {lo:g} to {hi:g} N (Fig. 14) come from its ADAMS model "
            f"under Case 2, with gains it does not state. Ours are {ours}. The Case 2 forces are "
            "mostly the gravity and inertia feed-forward of PD+ (about 4.1 N per leg to hold the "
            "platform at home) and depend little on the gains, since the errors stay tiny."
        )
    add("")
    if notices:
        add("Not produced in this report: " + "; ".join(notices) + ".")
        add("")
    add("## Scenario checks")
    add("")
    add("Each scenario file states the bounds it must meet (`[expect]`); the tests check them.")
    add("")
    add("| Scenario | Check | Measured | Limit | Result |")
    add("|---|---|---|---|---|")
    for name, run in runs.items():
        for c in run.checks:
            add(_row((name, c.name, c.measured, c.limit, "ok" if c.passed else "**FAILED**")))
    add("")
    if figures:
        add("## Figures")
        add("")
        for section, items in figures.items():
            add(f"### {section}")
            add("")
            for caption, rel in items:
                add(f"![{caption}]({rel})")
                add("")
                add(f"*{caption}*")
                add("")
    # Linearization (stewart.report.linearize).
    if "linearization" in numbers:
        from stewart.report import linearize as lr

        lines.extend(lr.markdown(numbers["linearization"]))
    add("## Reproduce")
    add("")
    add("```sh")
    add("stewart report --out report      # this report")
    add("stewart run case2 --plot --out out/case2")
    add("```")
    add("")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# Figures and the whole report


def _figure_plan(runs: dict[str, Run]) -> list[tuple[str, str, str, Callable[[Path], object]]]:
    """(section, caption, file name, writer) for each figure of the report."""
    from stewart.figures import plotting as pl

    claim = {"claimed": PAPER["leg_speeds"], "claimed_time": PAPER["leg_speed_time"]}
    plan: list[tuple[str, str, str, Callable[[Path], object]]] = []

    def add(section: str, caption: str, fname: str, fn: Callable[[Path], object]) -> None:
        plan.append((section, caption, fname, fn))

    def res(name: str) -> SimulationResult:
        return runs[name].result

    if "case1_disturbed" in runs:
        r = res("case1_disturbed")
        add(
            "Case 1: static reference",
            "Desired and actual leg lengths with the unit step disturbance (the paper's Fig. 7)",
            "case1_disturbed_leg_lengths.png",
            lambda p: pl.leg_lengths(r, p),
        )
        add(
            "Case 1: static reference",
            "Tracking errors with the disturbance from 0.5 s",
            "case1_disturbed_errors.png",
            lambda p: pl.tracking_errors(r, p),
        )
    if "case1" in runs:
        r1 = res("case1")
        plat = runs["case1"].scenario.platform
        add(
            "Case 1: static reference",
            "Actuator forces, voltages and currents",
            "case1_forces.png",
            lambda p: pl.actuator_forces(r1, p),
        )
        add(
            "Case 1: static reference",
            "Lyapunov function and energy",
            "case1_lyapunov.png",
            lambda p: pl.lyapunov_energy(r1, p),
        )
        add(
            "Case 1: static reference",
            "The platform at 0, 0.3 and 1 s",
            "case1_platform.png",
            lambda p: pl.platform_drawing(r1, plat, p, times=(0.0, 0.3, 1.0)),
        )
    if "case1_fast" in runs:
        rf = res("case1_fast")
        add(
            "Case 1: static reference",
            "With the paper's 0.4 s transition: leg lengths lag while the drives saturate",
            "case1_fast_leg_lengths.png",
            lambda p: pl.leg_lengths(rf, p),
        )
        add(
            "Case 1: static reference",
            "With the paper's 0.4 s transition: forces, and voltages at the 24 V limit",
            "case1_fast_forces.png",
            lambda p: pl.actuator_forces(rf, p),
        )
    if "case2_disturbed" in runs:
        rd = res("case2_disturbed")
        add(
            "Case 2: trajectory reference",
            "Desired and actual leg lengths with the unit step disturbance (the paper's Fig. 8)",
            "case2_disturbed_leg_lengths.png",
            lambda p: pl.leg_lengths(rd, p),
        )
        add(
            "Case 2: trajectory reference",
            "Leg speeds with the disturbance (the paper's Fig. 9); "
            "crosses: the paper's claimed maxima at 0.6 s",
            "case2_disturbed_leg_speeds.png",
            lambda p: pl.leg_speeds(rd, p, **claim),
        )
        add(
            "Case 2: trajectory reference",
            "Tracking errors with the disturbance from 0.5 s",
            "case2_disturbed_errors.png",
            lambda p: pl.tracking_errors(rd, p),
        )
    if "case2" in runs:
        r2 = res("case2")
        plat2 = runs["case2"].scenario.platform
        add(
            "Case 2: trajectory reference",
            "Leg speeds without disturbance (the paper's Fig. 13); "
            "crosses: the paper's claimed maxima",
            "case2_leg_speeds.png",
            lambda p: pl.leg_speeds(r2, p, **claim),
        )
        add(
            "Case 2: trajectory reference",
            "Tracking errors without disturbance (the paper's Fig. 12)",
            "case2_errors.png",
            lambda p: pl.tracking_errors(r2, p),
        )
        add(
            "Case 2: trajectory reference",
            "Actuator forces (the paper's Fig. 14), voltages and currents",
            "case2_forces.png",
            lambda p: pl.actuator_forces(r2, p),
        )
        add(
            "Case 2: trajectory reference",
            "Lyapunov function and energy",
            "case2_lyapunov.png",
            lambda p: pl.lyapunov_energy(r2, p),
        )
        add(
            "Case 2: trajectory reference",
            "The platform at 0, 0.5 and 1 s",
            "case2_platform.png",
            lambda p: pl.platform_drawing(r2, plat2, p, times=(0.0, 0.5, 1.0)),
        )
    cases2 = ("case2", "case2_disturbed", "case2_kane")
    group: dict[str, SimulationResult] = {k: res(k) for k in cases2 if k in runs}
    if group:
        lines = {"paper: 0.006 m": PAPER["case2_error"]}
        offset = _offset(runs["case2_disturbed"]) if "case2_disturbed" in runs else None
        if offset:
            lines["d₀/K_p"] = offset
        add(
            "Case 2: trajectory reference",
            "Largest tracking error of the Case 2 runs, log scale, beside the paper's 0.006 m",
            "case2_error_comparison.png",
            lambda p: pl.error_comparison(group, p, reference_lines=lines),
        )
    # Linearization (stewart.report.linearize).
    if "case2" in runs:
        from stewart.report import linearize as lr

        sc2 = runs["case2"].scenario
        for caption, fname, job in lr.figure_jobs(lr.for_scenario(sc2), sc2.platform):
            add("Linearization", caption, fname, job)
    return plan


def write_report(
    out: str | Path = "report",
    *,
    figures: bool = True,
    animation: bool = True,
    progress: bool | None = None,
    say: Callable[[str], None] | None = None,
) -> Report:
    """Runs the paper's scenarios and writes ``out/report.md``, ``out/figures/*.png`` (with
    matplotlib and ``figures``), ``out/figures/case2_animation.gif`` (with ``animation`` and a
    writer) and ``out/results/*.npz``; returns a :class:`Report`. ``progress`` draws a bar on
    stderr (default: when stderr is a terminal); ``say`` receives one-line notices (a skipped
    animation, say)."""
    out = Path(out)
    (out / "results").mkdir(parents=True, exist_ok=True)
    notices: list[str] = []

    def notice(text: str) -> None:
        notices.append(text)
        if say is not None:
            say(text)

    plan: list[tuple[str, str, str, Callable[[Path], object]]] = []
    written: list[Path] = []
    can_plot = figures
    if figures:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            notice("figures skipped: matplotlib is not installed (pip install 'stewart[plot]')")
            can_plot = False
    writer = None
    if can_plot and animation:
        from stewart.figures.plotting import animation_writer

        writer = animation_writer()
        if writer is None:
            notice("animation skipped: neither pillow (GIF) nor ffmpeg (MP4) is available")
    # The number of figures is known only once the runs exist; count them from the plan size.
    n_figures = 15 if can_plot else 0
    bar = Progress(len(SCENARIOS) + n_figures + (1 if writer else 0) + 1, enabled=progress)
    with bar:
        runs = run_scenarios(SCENARIOS, progress=bar)
        for name, run in runs.items():
            run.result.save(out / "results" / f"{name}.npz")
        numbers = compare(runs)
        figure_index: dict[str, list[tuple[str, str]]] = {}
        if can_plot:
            plan = _figure_plan(runs)
            bar.total = len(SCENARIOS) + len(plan) + (1 if writer else 0) + 1
            for section, caption, fname, fn in plan:
                bar.start(fname)
                path = out / "figures" / fname
                fn(path)  # draws the figure and writes it to path
                written.append(path)
                figure_index.setdefault(section, []).append((caption, f"figures/{path.name}"))
                bar.advance()
            if writer and "case2" in runs:
                from stewart.figures import plotting as pl

                bar.start("case2 animation")
                path = pl.animation(
                    runs["case2"].result,
                    runs["case2"].scenario.platform,
                    out / "figures" / "case2_animation.gif",
                )
                written.append(path)
                figure_index.setdefault("Animation", []).append(
                    ("Case 2: the platform in motion", f"figures/{path.name}")
                )
                bar.advance()
        # The robustness study (its own module): the four laws against plants that are not
        # their model, inserted before "Reproduce".
        from stewart import robustness
        from stewart.figures import robustness as robustness_figures
        from stewart.report import robustness as robustness_text

        bar.total += 1
        bar.start("robustness study")
        rows = robustness.study()
        robust = ["## Robustness: a plant that is not the controller's model", ""]
        robust += robustness_text.introduction() + [""] + robustness_text.table(rows) + [""]
        robust += robustness_text.summary(rows) + [""]
        if can_plot:
            path = robustness_figures.figure(rows, out / "figures" / "robustness.png")
            written.append(path)
            robust += [
                f"![Robustness of the laws on Case 2](figures/{path.name})",
                "",
                "*Robustness of the laws on Case 2: max joint and position error per case "
                "(log scale)*",
                "",
            ]
            est = robustness_figures.estimate_figure(
                rows, out / "figures" / "adaptive_estimates.png"
            )
            if est is not None:
                written.append(est)
                robust += [
                    f"![The adaptive law's estimates](figures/{est.name})",
                    "",
                    "*Adaptive Slotine–Li with the unknown payload: the estimates of the "
                    "platform's mass, first moment and Coulomb level against the plant's "
                    "(dashed)*",
                    "",
                ]
        bar.advance()
        # Kinematic calibration (stewart.report.calibration): the robustness case "base joints
        # ±0.5 mm" rerun with a calibrated model; needs scipy (the calibration extra).
        try:
            import scipy.optimize  # noqa: F401
        except ImportError:
            notice("calibration section skipped: scipy is not installed")
        else:
            from stewart.report import calibration as calibration_report

            bar.total += 1
            bar.start("calibration")
            study = calibration_report.study(
                nominal_errors={r.law: r.position_error for r in rows if r.case == "base_joints"},
                perfect_errors={r.law: r.position_error for r in rows if r.case == "nominal"},
            )
            robust += calibration_report.section(study)
            if can_plot:
                for caption, path in calibration_report.figures(study, out / "figures"):
                    written.append(path)
                    robust += [f"![{caption}](figures/{path.name})", "", f"*{caption}*", ""]
            bar.advance()
        bar.start("report.md")
        text = render(runs, numbers, figure_index, notices=notices)
        text = text.replace("## Reproduce", "\n".join(robust) + "\n## Reproduce", 1)
        # Workspace of the default platform, with Case 1's set point in it.
        if "case1" in runs:
            from stewart.report.workspace import report_section

            sc1 = runs["case1"].scenario
            ws_lines, ws_files = report_section(
                sc1.platform,
                sc1.trajectory.sample(sc1.duration)[0],
                "Case 1",
                out / "figures" if can_plot else None,
                kappa_max=sc1.kappa_max,
            )
            written += ws_files
            text = text.replace("## Reproduce", "\n".join(ws_lines) + "\n## Reproduce", 1)
        # Identification of the payload, legs, drive and friction (stewart.identification).
        try:
            from stewart.report.identification import report_section as identification_section

            id_lines, id_files = identification_section(out / "figures" if can_plot else None)
            written += id_files
            text = text.replace("## Reproduce", "\n".join(id_lines) + "\n## Reproduce", 1)
        except ImportError:
            notice(
                "identification skipped: scipy is not installed "
                "(pip install 'stewart[identification]')"
            )
        # Motion cueing (stewart.report.cueing): the test set through the plant, scored.
        from stewart.report.cueing import report_section as cueing_section

        cue_lines, cue_files = cueing_section(out / "figures" if can_plot else None)
        written += cue_files
        text = text.replace("## Reproduce", "\n".join(cue_lines) + "\n## Reproduce", 1)
        report = out / "report.md"
        report.write_text(text, encoding="utf-8")
        bar.advance()
    return Report(report, runs, numbers, written, notices)
