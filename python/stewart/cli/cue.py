"""``stewart cue``: a vehicle's motion rendered on the platform (motion cueing, docs/cueing.md),
run through the plant, scored and drawn (:mod:`stewart.report.cueing`), or sent live over UDP."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from stewart import _core
from stewart.cueing import CueingParams, Telemetry, run
from stewart.report.cueing import _summary, figures


def add_cue_parser(sub: Any) -> None:
    """Adds ``cue`` to the ``stewart`` command line's subparsers."""
    p = sub.add_parser(
        "cue",
        help="motion cueing: render a manoeuvre or telemetry CSV on the platform and score it",
        description="stewart cue MANOEUVRE|FILE cues a built-in manoeuvre or a telemetry CSV "
        "(time,fx,fy,fz,wx,wy,wz in SI units) with the classical washout and its limiter, runs "
        "the poses through the closed loop (PD+, the platform's actuators) and writes "
        "scores.md, scores.json, cue.csv and the figures (docs/cueing.md).",
    )
    p.add_argument(
        "source", metavar="MANOEUVRE|FILE", nargs="?", default=None,
        help="a built-in manoeuvre or a .csv file (not with --live)",
    )  # fmt: skip
    p.add_argument("--platform", default="default", help="'default' or a parameter file (.toml)")
    p.add_argument(
        "--out", type=Path, default=None, help="output directory (default: out/cue_<name>)"
    )
    p.add_argument("--rate", type=float, default=100.0, help="cue rate (Hz)")
    p.add_argument(
        "--mrp", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "Z"),
        help="motion reference point in the platform frame (m)",
    )  # fmt: skip
    p.add_argument("--no-plant", action="store_true", help="score the kinematic cue only")
    p.add_argument("--no-figures", action="store_true", help="write no figures")
    p.add_argument("--live", action="store_true", help="cue telemetry datagrams arriving over UDP")
    p.add_argument("--bind", default="127.0.0.1:0", help="with --live: HOST:PORT to listen on")
    p.add_argument("--send", default=None, help="with --live: HOST:PORT to send the poses to")
    p.add_argument(
        "--format", choices=("stewart", "outsim"), default="stewart",
        help="with --live: the datagram format",
    )  # fmt: skip
    p.add_argument(
        "--duration", type=float, default=60.0, help="with --live: seconds to serve (wall time)"
    )


def _live(args: argparse.Namespace, platform: _core.Platform) -> int:
    from stewart.cueing_live import LiveCue

    params = CueingParams(mrp=tuple(args.mrp), rate=args.rate)
    with LiveCue(platform, params, bind=args.bind, send=args.send, fmt=args.format) as live:
        host, port = live.address
        print(f"stewart: cueing on udp://{host}:{port} ({args.format}) for {args.duration} s")
        stats = live.serve(args.duration, idle_timeout=args.duration)
    lat = np.asarray(stats.latency)
    med = f", median latency {np.median(lat) * 1e6:.0f} µs" if lat.size else ""
    print(f"received {stats.received}, used {stats.used}, dropped {stats.dropped}{med}")
    return 0


def _telemetry(source: str, rate: float) -> Telemetry:
    from stewart.manoeuvres import MANOEUVRES, manoeuvre

    if source in MANOEUVRES:
        return manoeuvre(source, rate)
    path = Path(source)
    if path.suffix.lower() == ".csv" or path.exists():
        return Telemetry.from_csv(path)
    from stewart.errors import InputError

    raise InputError(
        f"invalid `source`: {source!r} is neither a manoeuvre ({', '.join(MANOEUVRES)}) "
        "nor a CSV file"
    )


def _platform(spec: str) -> _core.Platform:
    if spec == "default":
        return _core.Platform.default()
    return _core.Platform.from_toml(spec)


def cue_command(args: argparse.Namespace) -> int:
    """Runs ``stewart cue``; returns the exit code."""
    import json
    import sys

    from stewart.errors import InputError

    if args.live:
        return _live(args, _platform(args.platform))
    if args.source is None:
        print("stewart: error: cue needs a MANOEUVRE|FILE (or --live)", file=sys.stderr)
        return 2
    try:
        tel = _telemetry(args.source, args.rate)
    except InputError as exc:  # an unknown manoeuvre or a bad record: a usage error
        print(f"stewart: error: {exc}", file=sys.stderr)
        return 2
    platform = _platform(args.platform)
    params = CueingParams(mrp=tuple(args.mrp), rate=args.rate)
    result = run(tel, platform, params, plant=not args.no_plant)
    out = args.out or Path("out") / f"cue_{tel.name}"
    out.mkdir(parents=True, exist_ok=True)
    (out / "scores.md").write_text(
        f"# Cueing scores: {tel.name}\n\n{result.scores.to_markdown()}\n"
        f"Limiter: {result.scores.limiter}\n",
        encoding="utf-8",
    )
    (out / "scores.json").write_text(
        json.dumps(_summary(result), indent=2, allow_nan=False), encoding="utf-8"
    )
    cols = np.column_stack([result.time, result.pose, result.legs, result.action])
    header = "time,px,py,pz,roll,pitch,yaw,L1,L2,L3,L4,L5,L6,action"
    np.savetxt(out / "cue.csv", cols, delimiter=",", header=header, comments="", fmt="%.9g")
    if not args.no_figures:
        figures(result, out)
    print(result.scores.to_markdown(), end="")
    print(f"wrote {out}")
    return 0
