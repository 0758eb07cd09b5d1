"""``stewart calibrate``: the geometry calibrated from measured poses, or the poses to measure
chosen (``--plan``) (docs/calibration.md), on :mod:`stewart.calibration`; the files it writes
come from :mod:`stewart.report.calibration`."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from stewart import _core
from stewart import calibration as cal
from stewart.report.calibration import poses_figure, write


def add_calibrate_parser(sub: Any) -> None:
    """Adds ``calibrate`` to the ``stewart`` command line's subparsers."""
    p = sub.add_parser(
        "calibrate",
        help="calibrate the 42 geometric parameters from measurements, or plan the poses",
        description="stewart calibrate MEASUREMENTS [--nominal PLATFORM] [--out DIR] fits the "
        "base and platform joints and the leg zero offsets to a measurement set (.csv or .npz, "
        "docs/calibration.md) and writes the calibrated platform.toml, calibration.json, "
        "parameters.csv, residuals.csv and figures. stewart calibrate --plan N PLATFORM "
        "chooses N poses to measure and writes them as plan.csv.",
    )
    p.add_argument(
        "source",
        metavar="MEASUREMENTS|PLATFORM",
        help="a measurement set (.csv or .npz); with --plan, the platform ('default', a "
        "parameter file or a scenario)",
    )
    p.add_argument("--plan", type=int, default=None, metavar="N", help="plan N poses to measure")
    p.add_argument(
        "--nominal",
        default="default",
        help="the nominal platform: 'default', a parameter file or a scenario (default: default)",
    )
    p.add_argument("--out", type=Path, default=None, help="output directory")
    p.add_argument(
        "--holdout", type=int, default=0, help="hold the last K poses out for validation"
    )
    p.add_argument(
        "--device-frame",
        choices=("base", "unknown"),
        default="base",
        help="the device measures in B (base), or in a frame of its own to estimate (unknown)",
    )
    p.add_argument(
        "--target",
        type=float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        default=None,
        help="first guess of the target point in T (m; point measurements)",
    )
    p.add_argument(
        "--max-rms",
        type=float,
        default=cal.DEFAULT_MAX_RMS,
        help=f"largest residual RMS accepted (m; default {cal.DEFAULT_MAX_RMS:g})",
    )
    p.add_argument(
        "--kind",
        choices=("pose", "point"),
        default="pose",
        help="with --plan: what will be measured, the full pose or one target point",
    )
    p.add_argument(
        "--candidates", type=int, default=1000, help="with --plan: random reachable candidates"
    )
    p.add_argument("--seed", type=int, default=0, help="with --plan: seed of the candidates")
    p.add_argument(
        "--kappa-max",
        type=float,
        default=50.0,
        help="with --plan: conditioning limit of the candidates (default 50)",
    )
    p.add_argument("--no-figures", action="store_true", help="write no figures")


def load_platform(target: str) -> tuple[_core.Platform, str]:
    """A platform and its name from 'default', a parameter file, or a scenario (name or file)."""
    from stewart.scenarios import load_target

    platform, name, _ = load_target(target)
    return platform, name


def calibrate_command(args: Any) -> int:
    """Runs ``stewart calibrate``; returns the exit code (bad input: 2, no fit: 1)."""
    import sys

    from stewart.errors import InputError

    try:
        return _calibrate_command(args)
    except InputError as exc:  # a bad file or option: a usage error
        print(f"stewart: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2


def _can_plot(no_figures: bool) -> bool:
    import sys

    if no_figures:
        return False
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("stewart: figures skipped: matplotlib is not installed", file=sys.stderr)
        return False
    return True


def _calibrate_command(args: Any) -> int:
    import sys

    from stewart.errors import InputError

    t0 = time.perf_counter()
    if args.plan is not None:
        platform, name = load_platform(args.source)
        if args.candidates < args.plan:
            raise InputError(
                f"invalid `--candidates`: {args.candidates} candidates for {args.plan} poses"
            )
        out = args.out if args.out is not None else Path("out") / f"calibration_plan_{name}"
        cand = cal.random_poses(platform, args.candidates, seed=args.seed, kappa_max=args.kappa_max)
        sel = cal.select_poses(
            platform, cand, args.plan, kind=args.kind, target=args.target, seed=args.seed,
            device_frame=args.device_frame,
        )  # fmt: skip
        written = [sel.save(Path(out) / "plan.csv", platform)]
        if _can_plot(args.no_figures):
            written.append(poses_figure(sel.poses, Path(out) / "plan.png", others=cand))
        print(
            f"{name}: {args.plan} poses ({'full pose' if args.kind == 'pose' else 'target point'}"
            f" measurements) chosen among {args.candidates} reachable "
            f"candidates: condition number {sel.condition_number:.1f} (random sets: "
            f"{sel.random_condition:.1f}), O1 {sel.observability:.3g} ({sel.gain:.2f}x random); "
            f"wrote {len(written)} files to {out} in {time.perf_counter() - t0:.1f} s"
        )
        return 0
    nominal, _ = load_platform(args.nominal)
    m = cal.MeasurementSet.load(args.source)
    validation = None
    if args.holdout:
        m, validation = m.split(args.holdout)
    c = cal.calibrate(
        m, nominal, target=args.target, device_frame=args.device_frame, validation=validation,
        max_rms=args.max_rms,
    )  # fmt: skip
    out = (
        args.out if args.out is not None else Path("out") / f"calibration_{Path(args.source).stem}"
    )
    written = write(c, out, figures=_can_plot(args.no_figures))
    corr = np.abs(c.estimate - c.nominal)[:42]
    j = int(np.argmax(corr))
    held = ""
    if c.validation is not None:
        held = (
            f"; held out {c.validation.poses} poses: position RMS "
            f"{c.validation.position_rms * 1e6:.1f} um"
        )
    print(
        f"{Path(args.source).name}: {len(m)} {c.kind} measurements, residual RMS "
        f"{c.residual_rms_before * 1e6:.1f} um -> {c.residual_rms * 1e6:.2f} um in "
        f"{c.iterations} iterations; condition number {c.identifiability.condition_number:.1f}, "
        f"O1 {c.identifiability.observability:.3g}; largest correction "
        f"{corr[j] * 1e3:.3f} mm ({c.names[j]}){held}; wrote {len(written)} files to {out} "
        f"in {time.perf_counter() - t0:.1f} s"
    )
    for text in c.identifiability.gauge:
        print(f"stewart: gauge fixed: {text}", file=sys.stderr)
    return 0
