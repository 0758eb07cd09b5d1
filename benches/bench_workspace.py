"""Workspace benchmark: every limit on 10⁶ poses, and a 100³ constant-orientation map.

    python3 benches/bench_workspace.py [--rounds N] [--poses N] [--json PATH]

Times, in one process and in interleaved rounds, ``Platform.check_poses`` on 10⁶ poses about
home (every margin of every limit: stroke, both joint bendings, the 15 leg pairs, κ by Jacobi
SVD) on one and on two threads, and ``workspace.constant_orientation`` on a 100³ grid (the
reachable/binding summary, where κ's exact value is computed only when it could bind), on one
and two threads. The platform is the default one with every optional limit set. Each figure is
the median over the rounds of the wall time, with the process CPU time per thread beside it:
on a shared machine the wall time includes waiting for a core, so the load average is printed.
The baseline is the NumPy reference of the tests (``tests/workspace_reference.py``), per pose.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import stewart
from stewart import workspace as ws

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def platform() -> stewart.Platform:
    return stewart.Platform.from_dict(
        {
            "joints": {"base_max_angle": 0.6, "platform_max_angle": 0.8},
            "legs": {"leg_radius": 0.006},
        }
    )


def timed(fn) -> tuple[float, float]:
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w, time.process_time() - c


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--poses", type=int, default=1_000_000)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    p = platform()
    rng = np.random.default_rng(0)
    half = np.array([0.04, 0.04, 0.04, 0.2, 0.2, 0.2])
    x = p.home_pose + rng.uniform(-1, 1, (args.poses, 6)) * half
    span = (-0.08, 0.08, 100)
    cases = {
        "check_poses 1 thread": lambda: p.check_poses(x, threads=1),
        "check_poses 2 threads": lambda: p.check_poses(x, threads=2),
        "100³ map 1 thread": lambda: ws.constant_orientation(
            p, span, span, (0.15, 0.31, 100), threads=1
        ),
        "100³ map 2 threads": lambda: ws.constant_orientation(
            p, span, span, (0.15, 0.31, 100), threads=2
        ),
    }
    samples: dict[str, list[tuple[float, float]]] = {k: [] for k in cases}
    for _ in range(args.rounds):
        for name, fn in cases.items():
            samples[name].append(timed(fn))
    from workspace_reference import Reference

    ref = Reference(p.to_dict())
    n_ref = 300
    t0 = time.perf_counter()
    for k in range(n_ref):
        ref.check(x[k])
    ref_per_pose = (time.perf_counter() - t0) / n_ref
    load = os.getloadavg()
    print(
        f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores; "
        f"{args.rounds} rounds; {args.poses} poses"
    )
    out = {"load": load, "rounds": args.rounds, "poses": args.poses, "results": {}}
    for name, s in samples.items():
        wall = statistics.median(a for a, _ in s)
        cpu = statistics.median(b for _, b in s)
        n = args.poses if name.startswith("check") else 100**3
        print(
            f"{name:<24} wall {wall:7.3f} s (min {min(a for a, _ in s):.3f})  "
            f"cpu {cpu:7.3f} s  {wall / n * 1e6:.3f} µs/pose  "
            f"vs NumPy reference {ref_per_pose / (wall / n):.0f}×"
        )
        out["results"][name] = {"wall_median": wall, "cpu_median": cpu, "samples": s}
    out["numpy_reference_per_pose"] = ref_per_pose
    print(f"NumPy reference: {ref_per_pose * 1e6:.0f} µs/pose")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
