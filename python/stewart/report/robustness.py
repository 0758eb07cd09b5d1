"""The report's robustness section in words and as a table, from the rows of
:func:`stewart.robustness.study` (docs/realism.md)."""

from __future__ import annotations

import numpy as np

from stewart.robustness import _NAMES, ADAPTIVE_GAMMA, CASES, JOINT_SEED, LAWS, Row


def introduction() -> list[str]:
    """The set-up of the study, in words."""
    return [
        "Each law runs Case 2 (1 s, the default platform with its DC motors, the scenario's "
        "rate and substeps) with the nominal platform as its model, against a plant that "
        "differs in one respect, then in all at once: an unknown 0.5 kg point payload 2 cm "
        "off the platform's axis; lower and upper leg masses (and inertias) 10 % heavier; base "
        f"joints displaced uniformly within ±0.5 mm per coordinate (seed {JOINT_SEED}; the "
        "controller then estimates the pose by forward kinematics on its own geometry); "
        "Coulomb friction of 0.5 N per leg (unknown to the model); a one-tick measurement "
        "delay; rates from backward differences of lengths quantized to 1 µm. Gains: PD+ and "
        "PD + gravity K_p = 4000 N/m, K_d = 150 N·s/m; Slotine–Li Λ = K_p/K_d, K_D = K_d; "
        "computed torque K_p/m_eff, K_d/m_eff (m_eff the smallest effective leg mass, "
        "2.77 kg); adaptive Slotine–Li Slotine–Li's gains and a diagonal Γ that adapts the "
        "platform's ten inertial parameters from the nominal values "
        f"(Γ = {ADAPTIVE_GAMMA[0]:g} for the mass, {ADAPTIVE_GAMMA[1]:g} for the first "
        f"moment, {ADAPTIVE_GAMMA[4]:g} for the inertia, SI units; docs/adaptive.md). "
        "Joint error: true minus desired leg lengths (the model's references); "
        "position and orientation errors: true minus desired pose (the angle of R_dᵀR).",
    ]


def table(rows: list[Row]) -> list[str]:
    """Markdown lines: one row per case and law."""
    labels = {c.name: c.label for c in CASES}
    out = [
        "| Case | Law | Max joint error | Max position error | Max orientation error "
        "| Peak force | Status |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {labels[r.case]} | {_NAMES[r.law]} | {r.joint_error * 1e6:.1f} µm "
            f"| {r.position_error * 1e6:.1f} µm | {r.orientation_error * 1e6:.1f} µrad "
            f"| {r.peak_force:.1f} N | {r.status} |"
        )
    return out


def summary(rows: list[Row]) -> list[str]:
    """What the table shows, in words (every number computed from the rows)."""
    by = {(r.law, r.case): r for r in rows}
    laws = [law for law in LAWS if any(r.law == law for r in rows)]
    tracking = [law for law in laws if law != "pd_gravity"]
    stopped = [f"{_NAMES[r.law]} ({r.case})" for r in rows if r.status != "completed"]

    def x(case: str, law: str = "pd_plus") -> float:
        return by[(law, case)].joint_error / by[(law, "nominal")].joint_error

    def late(r: Row, t: float = 0.3) -> float:
        sel = r.result.time >= t
        return float(np.abs(r.result.error[sel]).max())

    pdp = by[("pd_plus", "nominal")]
    together = by[("pd_plus", "all")]
    fixed = [law for law in tracking if law != "adaptive_slotine_li"]
    best = min(fixed, key=lambda law: by[(law, "all")].joint_error)
    joints = [by[(law, "base_joints")] for law in tracking]
    lines = [
        "**What it shows.** "
        + (
            "Every law stays stable and bounded in every case"
            + (f" except {', '.join(stopped)}" if stopped else "")
            + ". "
        )
        + "The micrometre tracking of the nominal runs (PD+: "
        f"{pdp.joint_error * 1e6:.1f} µm) is a property of a perfect model, not of the law. "
        f"For PD+, an unknown 0.5 kg payload multiplies the largest joint error by "
        f"{x('payload'):.0f}, leg masses 10 % heavier by {x('leg_masses'):.0f}, 0.5 N of "
        f"Coulomb friction by {x('friction'):.0f} and a one-tick measurement delay by "
        f"{x('delay'):.0f}; encoder-difference rates with 1 µm quantization cost a factor "
        f"{x('encoder'):.1f}. All together PD+ ends at {together.joint_error * 1e6:.0f} µm in "
        f"the legs and {together.position_error * 1e3:.2f} mm at the platform.",
        "",
        "With the base joints mis-measured by 0.5 mm the laws still track the model's leg "
        "references (after 0.3 s the joint error is "
        f"{min(late(r) for r in joints) * 1e6:.0f}–{max(late(r) for r in joints) * 1e6:.0f} µm; "
        f"its maximum, {max(r.joint_error for r in joints) * 1e6:.0f} µm, is at the start, "
        "where the platform is at the desired pose and its true legs differ from the model's "
        "references), yet the platform stays "
        f"{min(r.position_error for r in joints) * 1e6:.0f}–"
        f"{max(r.position_error for r in joints) * 1e6:.0f} µm off the desired pose: no "
        "joint-space law can see a calibration error, so calibration bounds the task-space "
        "accuracy whatever the gains.",
        "",
        "So the paper's claim of robustness holds for stability — PD+'s passivity argument "
        "needs no exact model for the errors to stay bounded — but not for accuracy: the "
        "errors are set by the size of the model error against the gains, as for any PD law. "
        "The fixed-model "
        "passivity-based laws are not more robust than computed torque here: with the same "
        f"error dynamics per unit of leg mass, {_NAMES[best]} has the smallest error with "
        f"everything wrong ({by[(best, 'all')].joint_error * 1e6:.0f} µm). PD + gravity, a "
        "set-point law, does not track Case 2 in any case (millimetre errors throughout).",
    ]
    if "adaptive_slotine_li" in laws and "slotine_li" in laws:
        ad, sl = "adaptive_slotine_li", "slotine_li"

        def ratio(case: str) -> float:
            return by[(ad, case)].joint_error / by[(sl, case)].joint_error

        lines += [
            "",
            "Adaptive Slotine–Li, with Slotine–Li's gains, learns the platform's inertial "
            "parameters on line from the nominal values (the figure below shows the estimates): "
            f"with the unknown payload its largest joint error, "
            f"{by[(ad, 'payload')].joint_error * 1e6:.1f} µm against fixed Slotine–Li's "
            f"{by[(sl, 'payload')].joint_error * 1e6:.1f} µm, comes while the estimate "
            f"converges; after 0.3 s it is {late(by[(ad, 'payload')]) * 1e6:.1f} µm against "
            f"{late(by[(sl, 'payload')]) * 1e6:.1f} µm. With the heavier legs (which it does "
            "not adapt: its platform parameters absorb them) "
            f"{ratio('leg_masses'):.2f}× and with everything wrong {ratio('all'):.2f}× fixed "
            "Slotine–Li's error. What it cannot learn it does not remove: the delay, the "
            "encoder's rates and the calibration error (which no joint-space law sees) stay. "
            "docs/adaptive.md has the 5 s periodic run where the estimate converges.",
        ]
    return lines
