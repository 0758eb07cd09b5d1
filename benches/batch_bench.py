"""Benchmark of batches and sweeps (docs/batch.md), in one process with its own baselines.

Run from the repository root (the extension built with the release profile)::

    python3 benches/batch_bench.py [--quick] [--json PATH] [--skip-dask] [--skip-memory]

Every run is Case 2 (the printed time law) on the default platform with ideal actuators,
PD+ (Kp = 4000 N/m, Kd = 150 N·s/m), 1 s at 1 kHz, ``record="summary"``, started at rest 2 mm
above the reference. What each section times (wall clock, ``time.perf_counter``, garbage
collection off; the groups that compare run their cases round-robin so that a change of the
machine's load hits both alike, and a ratio is the median of the per-round ratios):

1. ``throughput``: ``simulate_batch`` of N runs on 1 and on 2 threads; runs per second and
   the 2-thread / 1-thread ratio (target ≥ 1.8), and the time of 10,000 runs on 2 threads
   (target ≤ 30 s; in ``--quick`` extrapolated from N).
2. ``overhead``: per run, ``simulate_batch`` on 1 thread against a Python loop of
   ``stewart._core.simulate(..., record="summary")`` over the same cases (the bare core loop
   plus one Python call per run, about 20 µs of a 7 ms run). Target: batch ≤ 1.05 × loop.
3. ``memory``: peak RSS (``VmHWM``) of a fresh interpreter that runs one ``record="summary"``
   run of 1 s and one of 3600 s (target: flat), and of a ``record="full"`` run of 60 s for
   scale.
4. ``dask``: ``stewart.sweep`` of ≥ 2,000 runs through a Dask ``LocalCluster`` of 2 worker
   processes of 1 thread (cluster start not timed) against the same sweep as one local batch
   on 2 threads; target: within 25 % of the local throughput.
5. ``interrupt``: the time from SIGINT to ``KeyboardInterrupt`` out of a running batch
   (target ≤ 50 ms), median of 5.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform as pyplatform
import signal
import statistics
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np

import stewart
from stewart import _core

ROOT = Path(__file__).resolve().parent.parent


def case(kp: float = 4000.0, duration: float = 1.0) -> stewart.Case:
    p = stewart.Platform.default().with_ideal_actuators()
    traj = stewart.Trajectory.case2_printed(p.home_pose)
    start, _, _ = traj.task(0.0)
    return stewart.Case(
        platform=p,
        trajectory=traj,
        controller=stewart.Controller.pd_plus(kp, 150.0),
        duration=duration,
        initial_pose=start + np.array([0.0, 0.0, 0.002, 0.0, 0.0, 0.0]),
        record="summary",
    )


def cases(n: int) -> list[stewart.Case]:
    return [case(3000.0 + 2000.0 * i / max(1, n - 1)) for i in range(n)]


def timed(f) -> float:
    return timed_cpu(f)[0]


def timed_cpu(f) -> tuple[float, float]:
    """Wall and CPU time (all threads of this process) of ``f()``."""
    gc.collect()
    gc.disable()
    try:
        c0, t0 = time.process_time(), time.perf_counter()
        f()
        return time.perf_counter() - t0, time.process_time() - c0
    finally:
        gc.enable()


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"{one:.2f} (1 min), {five:.2f} (5 min) on {os.cpu_count()} cores"


def throughput(n: int, rounds: int) -> dict:
    cs = cases(n)
    stewart.simulate_batch(cs[:4], threads=2, progress=False)  # warm-up
    t1, t2, c1, c2 = [], [], [], []
    for _ in range(rounds):
        w, c = timed_cpu(lambda: stewart.simulate_batch(cs, threads=1, progress=False))
        t1.append(w)
        c1.append(c)
        w, c = timed_cpu(lambda: stewart.simulate_batch(cs, threads=2, progress=False))
        t2.append(w)
        c2.append(c)
    ratio = statistics.median(a / b for a, b in zip(t1, t2, strict=True))
    cpu_ratio = statistics.median(b / a for a, b in zip(c1, c2, strict=True))
    per_run_2 = statistics.median(t2) / n
    return {
        # CPU time per run does not depend on the machine's load: with 2 free cores the
        # 2-thread batch would take CPU(2 threads) / 2 of wall time, a speedup of
        # 2 CPU(1) / CPU(2) if the threads never wait on each other.
        "cpu_per_run_ms_1": 1e3 * statistics.median(c1) / n,
        "cpu_per_run_ms_2": 1e3 * statistics.median(c2) / n,
        "cpu_2_over_1": cpu_ratio,
        "speedup_2_over_1_from_cpu": 2.0 / cpu_ratio,
        "ten_thousand_runs_s_from_cpu": statistics.median(c2) / n * 10_000 / 2,
        "runs": n,
        "rounds": rounds,
        "one_thread_s": statistics.median(t1),
        "two_threads_s": statistics.median(t2),
        "runs_per_s_1": n / statistics.median(t1),
        "runs_per_s_2": n / statistics.median(t2),
        "speedup_2_over_1": ratio,
        "ten_thousand_runs_s": per_run_2 * 10_000,
    }


def ten_thousand() -> dict:
    cs = cases(10_000)
    t, c = timed_cpu(lambda: stewart.simulate_batch(cs, threads=2, progress=False))
    return {"runs": 10_000, "two_threads_s": t, "cpu_s": c, "load_after": load()}


def overhead(n: int, rounds: int) -> dict:
    cs = cases(n)
    args = [c.core_arguments() for c in cs]

    def loop() -> None:
        for a in args:
            _core.simulate(
                a["platform"],
                a["trajectory"],
                a["controller"],
                a["duration"],
                control_rate=a["control_rate"],
                initial_pose=a["initial_pose"],
                record="summary",
            )

    def batch() -> None:
        stewart.simulate_batch(cs, threads=1, progress=False)

    loop()
    batch()
    tl, tb, cl, cb = [], [], [], []
    for _ in range(rounds):
        w, c = timed_cpu(loop)
        tl.append(w)
        cl.append(c)
        w, c = timed_cpu(batch)
        tb.append(w)
        cb.append(c)
    ratio = statistics.median(b / a for a, b in zip(tl, tb, strict=True))
    return {
        "batch_over_loop_cpu": statistics.median(b / a for a, b in zip(cl, cb, strict=True)),
        "runs": n,
        "rounds": rounds,
        "loop_per_run_ms": 1e3 * statistics.median(tl) / n,
        "batch_per_run_ms": 1e3 * statistics.median(tb) / n,
        "batch_over_loop": ratio,
    }


_CHILD = textwrap.dedent(
    """
    import sys, time
    import numpy as np, stewart
    duration, record = float(sys.argv[1]), sys.argv[2]
    p = stewart.Platform.default().with_ideal_actuators()
    traj = stewart.Trajectory.hold(p.home_pose)
    t0 = time.perf_counter()
    r = stewart.simulate(p, traj, stewart.Controller.pd_plus(4000.0, 150.0), duration,
                         initial_pose=p.home_pose + np.array([0, 0, 0.002, 0, 0, 0]),
                         record=record)
    wall = time.perf_counter() - t0
    hwm = next(l for l in open("/proc/self/status") if l.startswith("VmHWM"))
    print(int(hwm.split()[1]), wall, r.summary["ticks"], r.status)
    """
)


def memory(long_duration: float) -> dict:
    out = {}
    for label, duration, record in (
        ("summary_1s", 1.0, "summary"),
        (f"summary_{long_duration:g}s", long_duration, "summary"),
        ("full_60s", 60.0, "full"),
    ):
        res = subprocess.run(
            [sys.executable, "-c", _CHILD, str(duration), record],
            capture_output=True,
            text=True,
            check=True,
            timeout=3600,
        )
        kb, wall, ticks, status = res.stdout.split()
        out[label] = {
            "peak_rss_mb": int(kb) / 1024,
            "wall_s": float(wall),
            "ticks": int(ticks),
            "status": status,
        }
    return out


def dask_section(n: int, rounds: int) -> dict:
    import distributed

    from stewart.sweep import local_cluster, uniform

    vary = {"controller.kp": uniform(3000.0, 5000.0)}
    base = case()
    with (
        local_cluster(2) as cluster,
        distributed.Client(cluster, timeout="60s") as client,
    ):
        client.wait_for_workers(2, timeout=120)
        ex = client.get_executor()
        stewart.sweep(base, vary, samples=8, seed=1, executor=ex, chunk_size=2)  # warm-up
        tl, td = [], []
        for _ in range(rounds):
            # Local: one batch on 2 threads; Dask: 2 worker processes of 1 thread.
            tl.append(
                timed(
                    lambda: stewart.sweep(base, vary, samples=n, seed=1, threads=2, progress=False)
                )
            )
            td.append(
                timed(
                    lambda: stewart.sweep(
                        base, vary, samples=n, seed=1, executor=ex, progress=False
                    )
                )
            )
    ratio = statistics.median(a / b for a, b in zip(tl, td, strict=True))
    return {
        "runs": n,
        "rounds": rounds,
        "local_s": statistics.median(tl),
        "dask_s": statistics.median(td),
        "dask_throughput_over_local": ratio,
    }


def interrupt(repeats: int) -> dict:
    latencies = []
    cs = [case(duration=2.0)] * 200
    for _ in range(repeats):
        sent: list[float] = []

        def fire(sent: list[float] = sent) -> None:
            sent.append(time.perf_counter())
            os.kill(os.getpid(), signal.SIGINT)

        timer = threading.Timer(0.3, fire)
        timer.start()
        try:
            stewart.simulate_batch(cs, threads=2, progress=False)
        except KeyboardInterrupt:
            latencies.append(time.perf_counter() - sent[0])
        finally:
            timer.cancel()
    return {
        "repeats": repeats,
        "median_ms": 1e3 * statistics.median(latencies),
        "max_ms": 1e3 * max(latencies),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    ap.add_argument("--json", type=Path, default=ROOT / "benches" / "batch_results.json")
    ap.add_argument("--skip-dask", action="store_true")
    ap.add_argument("--skip-memory", action="store_true")
    ap.add_argument("--skip-10k", action="store_true", help="extrapolate the 10,000 runs")
    args = ap.parse_args()
    q = args.quick
    res: dict = {
        "machine": f"{pyplatform.processor() or pyplatform.machine()}, {os.cpu_count()} cores",
        "load_before": load(),
    }
    print(f"load before: {res['load_before']}", flush=True)
    res["throughput"] = throughput(100 if q else 400, 2 if q else 5)
    print("throughput", json.dumps(res["throughput"], indent=1), flush=True)
    if not (q or args.skip_10k):
        res["ten_thousand"] = ten_thousand()
        print("10k", json.dumps(res["ten_thousand"]), flush=True)
    res["overhead"] = overhead(100 if q else 300, 2 if q else 5)
    print("overhead", json.dumps(res["overhead"], indent=1), flush=True)
    res["interrupt"] = interrupt(2 if q else 5)
    print("interrupt", json.dumps(res["interrupt"]), flush=True)
    if not args.skip_memory:
        res["memory"] = memory(60.0 if q else 3600.0)
        print("memory", json.dumps(res["memory"], indent=1), flush=True)
    if not args.skip_dask:
        res["dask"] = dask_section(400 if q else 2000, 1 if q else 3)
        print("dask", json.dumps(res["dask"], indent=1), flush=True)
    res["load_after"] = load()
    args.json.write_text(json.dumps(res, indent=2))
    print(f"load after: {res['load_after']}; wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
