"""Benchmark of the HIL server (stewart.hil) over loopback UDP.

Run from the repository root::

    python3 benches/hil_bench.py [--ticks N] [--realtime S] [--json PATH]

1. Lockstep from the Python client, PD+ along Case 2 with ideal actuators (1 substep): the
   median time per tick seen by the client (measurement received → ``Controller.update`` →
   command sent → next measurement received), and the bare round trip (command sent → next
   measurement, the controller's time excluded). Baseline, same process, same ticks: the
   in-process loop ``controller.update`` + ``Plant.step``; the difference is what the protocol
   and the sockets cost. The real-time factor is ``T_c`` over the time per tick.
2. Lockstep from the compiled Rust client (``crates/stewart-core/examples/hil_pd_plus.rs``,
   built with ``cargo build --release --example hil_pd_plus -p stewart-core`` if missing): the
   same two figures, as it reports them.
3. Realtime at 1 kHz for ``--realtime`` seconds against the Python client, DC motors: the
   period error, lateness and command latency percentiles, overruns and misses. Reported,
   not asserted: this machine has no real-time kernel and is shared.

Medians of per-tick samples timed with ``time.perf_counter`` (GC off for the Python loops);
the load average is printed with the figures.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import subprocess
import time
from pathlib import Path

import numpy as np

import stewart
from stewart import hil

ROOT = Path(__file__).resolve().parents[1]


def pdplus() -> stewart.Controller:
    return stewart.Controller.pd_plus(kp=4000.0, kd=150.0)


def in_process(ticks: int) -> float:
    """Median µs of controller.update + Plant.step, in this process."""
    p = stewart.Platform.default().with_ideal_actuators()
    traj = stewart.Trajectory.case2_printed()
    c = pdplus()
    plant = stewart.Plant(p)
    pose, twist, _ = traj.task(0.0)
    m = plant.reset(pose, twist)
    refs = [traj.joint_reference(p, k * 1e-3) for k in range(ticks + 1)]
    dt = np.empty(ticks)
    gc.disable()
    try:
        for k in range(ticks):
            t0 = time.perf_counter()
            m = plant.step(c.update(m, refs[k]))
            dt[k] = time.perf_counter() - t0
    finally:
        gc.enable()
    return float(np.median(dt) * 1e6)


def python_lockstep(ticks: int) -> dict:
    p = stewart.Platform.default().with_ideal_actuators()
    traj = stewart.Trajectory.case2_printed()
    refs = [traj.joint_reference(p, k * 1e-3) for k in range(ticks + 1)]
    c = pdplus()
    per_tick = np.empty(ticks)
    rtt = np.empty(ticks)
    with hil.Server(p, trajectory=traj, duration=ticks * 1e-3, idle_timeout=5.0) as server:
        with hil.Client(server.address, timeout=2.0) as client:
            pose, twist, _ = traj.task(0.0)
            m = client.hello(pose, twist)
            gc.disable()
            try:
                t_prev = time.perf_counter()
                for k in range(ticks):
                    u = c.update(m.to_measurement(p), refs[k])
                    t_send = time.perf_counter()
                    m = client.step(u)
                    t = time.perf_counter()
                    per_tick[k], rtt[k] = t - t_prev, t - t_send
                    t_prev = t
            finally:
                gc.enable()
            client.step(c.update(m.to_measurement(p), refs[ticks]))
        server.wait(5.0)
    s = server.session
    assert s is not None and s.result.status == "completed", s
    return {
        "tick_us": float(np.median(per_tick) * 1e6),
        "round_trip_us": float(np.median(rtt) * 1e6),
        "server_latency_p50_us": s.stats["latency_us"]["p50"],
    }


def rust_lockstep(ticks: int) -> dict | None:
    exe = ROOT / "target" / "release" / "examples" / "hil_pd_plus"
    if not exe.exists():
        cmd = ["cargo", "build", "--release", "--example", "hil_pd_plus", "-p", "stewart-core"]
        if subprocess.run(cmd, cwd=ROOT).returncode != 0:
            return None
    p = stewart.Platform.default().with_ideal_actuators()
    traj = stewart.Trajectory.case2_printed()
    path = ROOT / "target" / "hil_bench_platform.toml"
    p.to_toml(str(path))
    with hil.Server(p, trajectory=traj, duration=ticks * 1e-3, idle_timeout=5.0) as server:
        host, port = server.address
        out = subprocess.run(
            [
                str(exe),
                f"{host}:{port}",
                "--ticks",
                str(ticks + 10),
                "--platform",
                str(path),
                "--json",
            ],
            capture_output=True,
            text=True,
            timeout=120,
        )
        server.wait(5.0)
    if out.returncode != 0:
        raise RuntimeError(out.stderr)
    return json.loads(out.stdout.strip().splitlines()[-1])


def realtime(seconds: float) -> dict:
    p = stewart.Platform.default()
    traj = stewart.Trajectory.case2_printed()
    with hil.Server(
        p, trajectory=traj, duration=seconds, mode="realtime", idle_timeout=5.0
    ) as server:
        with hil.Client(server.address, timeout=2.0) as client:
            client.run(p, traj, pdplus())
        server.wait(5.0)
    s = server.session
    assert s is not None
    st = s.stats
    keys = ("p50", "p99", "p999", "max")
    return {
        "ticks": st["ticks"],
        "wall_span_s": st["wall_span"],
        "period_error_us": {k: st["period_error_us"][k] for k in keys},
        "lateness_us": {k: st["lateness_us"][k] for k in keys},
        "latency_us": {k: st["latency_us"][k] for k in keys},
        "overruns": st["overruns"],
        "commands": st["commands"],
        "watchdog_trips": st["watchdog"]["trips"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--ticks",
        type=int,
        default=2000,
        help="lockstep ticks (≤ 2500: Case 2 leaves the stroke later)",
    )
    ap.add_argument("--realtime", type=float, default=3.0)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    load = os.getloadavg()
    base = in_process(args.ticks)
    py = python_lockstep(args.ticks)
    rs = rust_lockstep(args.ticks)
    rt = realtime(args.realtime)
    res = {
        "load_average": load,
        "in_process_tick_us": base,
        "python_lockstep": py,
        "rust_lockstep": rs,
        "realtime": rt,
    }
    print(f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} on {os.cpu_count()} cores")
    print(f"in-process controller.update + Plant.step: {base:.1f} µs a tick")
    print(
        f"lockstep, Python client: {py['tick_us']:.1f} µs a tick (target ≤ 40), round trip "
        f"{py['round_trip_us']:.1f} µs; {1e3 / py['tick_us']:.0f}× real time; "
        f"+{py['tick_us'] - base:.1f} µs over in-process"
    )
    if rs is not None:
        print(
            f"lockstep, Rust client: {rs['tick_us']:.1f} µs a tick (target ≤ 15), round trip "
            f"{rs['round_trip_us']:.1f} µs; {1e3 / rs['tick_us']:.0f}× real time"
        )
    for name in ("period_error_us", "lateness_us", "latency_us"):
        p = rt[name]
        print(
            f"realtime {name}: p50 {p['p50']:.1f}, p99 {p['p99']:.1f}, p99.9 {p['p999']:.1f}, "
            f"max {p['max']:.1f}"
        )
    print(f"realtime: {rt['ticks']} ticks, overruns {rt['overruns']}, commands {rt['commands']}")
    if args.json is not None:
        args.json.write_text(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
