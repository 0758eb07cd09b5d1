"""Calibration benchmark: the targets of kinematic calibration, measured (docs/calibration.md).

    python3 benches/bench_calibration.py [--seeds N] [--rounds N] [--json PATH]

For each seed, a true platform is drawn around Case 2's (every joint coordinate and leg offset
uniform ±0.5 mm) and measured with 10 µm / 10 µrad pose noise and 1 µm leg quantization at 30
poses selected among 1,000 random reachable ones, at 30 random reachable ones and at 30 random
ones in a ±30 mm / ±7° box (``stewart.report.calibration.study``). Printed per seed and as
medians: the joint error RMS against the truth, the held-out position residual (predicted minus
measured, per coordinate, 100 other random poses) over the noise, the selected poses'
condition number over the median of 30 random sets of 30 candidates, and, for the first seed,
the robustness case "base joints ±0.5 mm" rerun with the calibrated model as the controller's
model (max platform position error). Then the wall times, medians over ``--rounds``: one
calibration from the 30 selected poses, and one 1,000-candidate selection (after a warm-up
run of each; the load average is printed, as the machine may be shared).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

from stewart import calibration as cal
from stewart.report import calibration as cr

TARGETS = {
    "heldout_over_noise": 2.0,
    "joint_rms_selected": 15e-6,
    "condition_ratio": 0.5,
    "rerun_position_error": 20e-6,
    "calibrate_time": 1.0,
    "select_time": 10.0,
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()}")
    rows = []
    first = None
    for seed in range(1, args.seeds + 1):
        s = cr.study(seed=seed, rerun_case=seed == 1, laws=("pd_plus", "slotine_li",
                                                             "computed_torque"))  # fmt: skip
        first = first or s
        sel = s.selection
        row = {
            "seed": seed,
            "joint_rms": s.joint_rms,
            "offset_rms": s.offset_rms,
            "heldout_over_noise": {
                k: v.position_rms / cr.NOISE["position_noise"] for k, v in s.heldout.items()
            },
            "heldout_truth": s.heldout_truth,
            "condition": {k: c.identifiability.condition_number for k, c in s.results.items()},
            "selection_condition": sel.condition_number,
            "random_condition_median": sel.random_condition,
            "condition_ratio": sel.condition_number / sel.random_condition,
            "o1_gain": sel.gain,
        }
        rows.append(row)
        print(
            f"seed {seed}: joint RMS selected {s.joint_rms['selected'] * 1e6:.1f} µm, random "
            f"{s.joint_rms['random'] * 1e6:.1f} µm, small box {s.joint_rms['small box'] * 1e6:.0f}"
            f" µm; held-out/noise selected {row['heldout_over_noise']['selected']:.2f}, random "
            f"{row['heldout_over_noise']['random']:.2f}; condition selected "
            f"{sel.condition_number:.1f} / random median {sel.random_condition:.1f} = "
            f"{row['condition_ratio']:.2f}; O1 gain {sel.gain:.2f}"
        )
    assert first is not None
    for r in first.rerun:
        print(
            f"robustness 'base joints ±0.5 mm', {r.law}: max position error "
            f"{r.nominal_position_error * 1e6:.1f} µm with the nominal model, "
            f"{r.calibrated_position_error * 1e6:.1f} µm with the calibrated one, "
            f"{r.perfect_position_error * 1e6:.1f} µm with plant = model ({r.status})"
        )
    # Timings: one calibration from the 30 selected poses; one 1,000-candidate selection.
    nominal = first.nominal
    true, offsets = cr.true_platform(nominal, 1)
    m = cal.simulate_measurements(true, first.selection.poses, leg_offsets=offsets, **cr.NOISE)
    cand = cal.random_poses(nominal, 1000, seed=1)
    cal.calibrate(m, nominal)
    t_cal, t_sel = [], []
    for _ in range(args.rounds):
        t0 = time.perf_counter()
        cal.calibrate(m, nominal)
        t_cal.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        cal.select_poses(nominal, cand, 30)
        t_sel.append(time.perf_counter() - t0)
    pm = cal.simulate_measurements(true, first.selection.poses, "point", leg_offsets=offsets,
                                   **cr.NOISE)  # fmt: skip
    t_point = []
    for _ in range(args.rounds):
        t0 = time.perf_counter()
        cal.calibrate(pm, nominal)
        t_point.append(time.perf_counter() - t0)
    med = statistics.median
    summary = {
        "joint_rms_selected": med(r["joint_rms"]["selected"] for r in rows),
        "joint_rms_random": med(r["joint_rms"]["random"] for r in rows),
        "joint_rms_small_box": med(r["joint_rms"]["small box"] for r in rows),
        "heldout_over_noise": med(r["heldout_over_noise"]["selected"] for r in rows),
        "heldout_over_noise_max": max(r["heldout_over_noise"]["selected"] for r in rows),
        "condition_ratio": med(r["condition_ratio"] for r in rows),
        "condition_ratio_max": max(r["condition_ratio"] for r in rows),
        "rerun_position_error": max(
            r.calibrated_position_error for r in first.rerun if r.law != "pd_gravity"
        ),
        "calibrate_time": med(t_cal),
        "calibrate_point_time": med(t_point),
        "select_time": med(t_sel),
    }
    print()
    print("| figure | measured | target |")
    print("|---|---|---|")
    lines = [
        ("held-out position residual / noise (median; worst)", "heldout_over_noise",
         f"{summary['heldout_over_noise']:.2f}; {summary['heldout_over_noise_max']:.2f}", "≤ 2"),
        ("joint error RMS, selected poses (median)", "joint_rms_selected",
         f"{summary['joint_rms_selected'] * 1e6:.1f} µm (random "
         f"{summary['joint_rms_random'] * 1e6:.1f} µm, small box "
         f"{summary['joint_rms_small_box'] * 1e6:.0f} µm)", "≤ 15 µm"),
        ("condition number, selected / random (median; worst)", "condition_ratio",
         f"{summary['condition_ratio']:.2f}; {summary['condition_ratio_max']:.2f}", "≤ 0.5"),
        ("robustness case rerun, max position error (worst tracking law)",
         "rerun_position_error", f"{summary['rerun_position_error'] * 1e6:.1f} µm", "≤ 20 µm"),
        ("calibration from 30 poses (median wall time)", "calibrate_time",
         f"{summary['calibrate_time']:.3f} s (forward method {summary['calibrate_point_time']:.3f}"
         " s)", "≤ 1 s"),
        ("1,000-candidate selection of 30 (median wall time)", "select_time",
         f"{summary['select_time']:.2f} s", "≤ 10 s"),
    ]  # fmt: skip
    ok = True
    for label, key, text, target in lines:
        met = summary[key] <= TARGETS[key]
        ok &= met
        print(f"| {label} | {text} | {target} {'met' if met else 'MISSED'} |")
    if args.json is not None:
        args.json.write_text(
            json.dumps(
                {
                    "rows": rows,
                    "summary": summary,
                    "targets": TARGETS,
                    "times": {"calibrate": t_cal, "select": t_sel, "point": t_point},
                    "load": os.getloadavg(),
                },
                indent=1,
                default=float,
            )  # fmt: skip
        )
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
