"""The HIL server over loopback UDP: protocol, lockstep identity, realtime, watchdog, bad input.

Every socket read is bounded by a timeout and every loop by a count; servers bind 127.0.0.1
port 0 and report the port the system chose.
"""

from __future__ import annotations

import contextlib
import math
import re
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stewart
from stewart import _core, hil
from stewart.scenarios import load_scenario

ROOT = Path(__file__).resolve().parents[1]
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
six = st.lists(finite, min_size=6, max_size=6)


def pdplus() -> stewart.Controller:
    return stewart.Controller.pd_plus(kp=4000.0, kd=150.0)


# ---------------------------------------------------------------------------------------------
# The protocol: Python's codec (built from the Rust layout) against the Rust codec


@st.composite
def packets(draw: st.DrawFn) -> dict:
    kind = draw(st.sampled_from(["hello", "command", "measurement", "welcome", "refuse", "bye"]))
    u64 = st.integers(0, 2**64 - 2)
    if kind == "hello":
        return {
            "type": "hello",
            "pose": draw(st.none() | six),
            "twist": draw(st.none() | six),
        }
    if kind == "command":
        return {
            "type": "command",
            "seq": draw(u64),
            "kind": draw(st.sampled_from(hil.KINDS)),
            "values": draw(six),
        }
    if kind == "measurement":
        return {
            "type": "measurement",
            "seq": draw(u64),
            "time": draw(finite),
            "applied": draw(st.none() | u64),
            "status": draw(st.integers(0, 2)),
            "leg": draw(st.none() | st.integers(1, 6)),
            "flags": draw(st.integers(0, 7)),
            "fk_iterations": draw(st.integers(0, 65535)),
            "q": draw(six),
            "qd": draw(six),
            "current": draw(six),
            "position": draw(st.lists(finite, min_size=3, max_size=3)),
            "rotation": draw(st.lists(finite, min_size=9, max_size=9)),
        }
    if kind == "welcome":
        return {
            "type": "welcome",
            "control_period": draw(finite),
            "mode": draw(st.integers(0, 1)),
            "command": draw(st.sampled_from(hil.KINDS)),
            "actuator": draw(st.integers(0, 1)),
            "safe_action": draw(st.integers(0, 2)),
            "watchdog": draw(st.integers(0, 2**32 - 1)),
            "command_limit": draw(finite | st.just(math.inf)),
        }
    if kind == "refuse":
        return {"type": "refuse", "reason": draw(st.integers(1, 4))}
    return {"type": "bye"}


@settings(max_examples=150, deadline=None)
@given(packets())
def test_python_and_rust_codecs_agree_byte_for_byte(packet: dict) -> None:
    data = hil.encode(packet)
    assert data == _core.hil_encode(packet)
    assert hil.decode(data) == _core.hil_decode(data) == packet


def test_malformed_datagrams_are_refused_alike() -> None:
    good = hil.encode({"type": "command", "seq": 3, "kind": "force", "values": [1.0] * 6})
    bad = [
        b"",
        good[:15],
        good[:-1],
        good + b"\0",
        b"XXXX" + good[4:],
        good[:4] + (2).to_bytes(2, "little") + good[6:],
        good[:6] + (9).to_bytes(2, "little") + good[8:],
        good[:16] + (3).to_bytes(4, "little") + good[20:],
        good[:20] + (1).to_bytes(4, "little") + good[24:],
    ]
    for x in (math.nan, math.inf, -math.inf):
        bad.append(good[:40] + struct.pack("<d", x) + good[48:])
    for data in bad:
        with pytest.raises(stewart.InputError):
            hil.decode(data)
        with pytest.raises(stewart.InputError):
            _core.hil_decode(data)


def test_docs_table_is_the_layout() -> None:
    """docs/hil.md's table has one row per field, with the layout's offset, type and unit."""
    text = (ROOT / "docs" / "hil.md").read_text()
    rows = re.findall(
        r"^\| `(\w+)` \| (\d+) \| `(\w+)` \| `(\w+(?:\[\d+\])?)` \| ([^|]*) \|", text, re.M
    )
    table = {(p, n): (int(o), t, u.strip()) for p, o, n, t, u in rows}
    expected = {}
    for f in hil.layout():
        ty = f["type"] if f["count"] == 1 else f"{f['type']}[{f['count']}]"
        expected[(f["packet"], f["name"])] = (f["offset"], ty, f["unit"] or "")
    assert table == expected


# ---------------------------------------------------------------------------------------------
# Lockstep


def test_lockstep_session_is_bit_identical_to_simulate() -> None:
    """A Python client running Controller.update on the received measurements drives the plant
    (DC motors, a disturbance) exactly as simulate does; the record is the same run."""
    p = stewart.Platform.default()
    traj = stewart.Trajectory.case2_printed()
    dist = stewart.Disturbance.step(0.1, [1.0, -2.0, 0.5, 0.0, 3.0, -1.0])
    duration = 0.3
    ref = stewart.simulate(p, traj, pdplus(), duration, disturbance=dist)
    with hil.Server(
        p, trajectory=traj, duration=duration, disturbance=dist, idle_timeout=5.0
    ) as server:
        with hil.Client(server.address, timeout=2.0) as client:
            got = client.run(p, traj, pdplus())
        assert server.wait(5.0)
    session = server.stop()
    r = session.result
    assert isinstance(r, stewart.SimulationResult)
    assert r.status == "completed" and len(r) == len(ref) == len(got) == 301
    # The session records every array simulate does (the task-space errors from the
    # trajectory the server was given), and the HIL columns beside them.
    assert set(ref.arrays) <= set(r.arrays)
    for name, arr in ref.arrays.items():
        if name == "lyapunov":
            assert np.isnan(r.arrays[name]).all()  # the plant does not know the law
            continue
        assert np.array_equal(r.arrays[name], arr), name
    assert np.array_equal(r.arrays["command"], ref.force)
    assert (r.arrays["command_seq"] == np.arange(301)).all()
    assert np.array_equal(np.array([m.q for m in got]), ref.q_measured)
    c = session.stats["commands"]
    assert c["accepted"] == 301 and c["missing"] == 0 and c["duplicate"] == 0
    assert session.stats["latency_us"]["count"] == 301


def test_lockstep_answers_a_repeated_command_again() -> None:
    """A command sent twice (its answer lost) gets the same measurement again and does not
    advance the plant twice."""
    p = stewart.Platform.default().with_ideal_actuators()
    with hil.Server(p, idle_timeout=5.0) as server, hil.Client(server.address) as c:
        m0 = c.hello()
        u = p.gravity_forces(p.home_pose)
        c.send(m0.seq, u)
        m1 = c.measurement()
        c.send(m0.seq, u)
        again = c.measurement()
        assert m1 is not None and again is not None
        assert again.seq == m1.seq == 1 and np.array_equal(again.q, m1.q)
        c.bye()
        assert server.wait(5.0)
    s = server.session
    assert s is not None and s.stats["commands"]["duplicate"] == 1
    assert s.stats["ticks"] == 1


def test_malformed_packets_are_counted_and_the_session_survives() -> None:
    p = stewart.Platform.default().with_ideal_actuators()
    with hil.Server(p, command_limit=100.0, idle_timeout=5.0, duration=0.05) as server:
        with hil.Client(server.address, timeout=2.0) as c:
            m = c.hello()
            u = p.gravity_forces(p.home_pose)
            good = hil.encode({"type": "command", "seq": 0, "kind": "force", "values": u})
            bad = [
                good[:-3],  # size
                b"\0" * 72,  # magic
                good[:4] + struct.pack("<H", 7) + good[6:],  # version
                good[:6] + struct.pack("<H", 42) + good[8:],  # type
                good[:16] + struct.pack("<I", 5) + good[20:],  # kind code
                good[:24] + struct.pack("<d", math.nan) + good[32:],  # NaN
                good[:32] + struct.pack("<d", math.inf) + good[40:],  # inf
            ]
            for data in bad:
                c.sock.send(data)
            c.send(0, u, kind="voltage")  # not the server's kind
            c.send(0, [500.0] * 6)  # beyond the limit
            c.send(7, u)  # a measurement not sent yet
            # A second client is refused; the first one goes on.
            with hil.Client(server.address, timeout=2.0) as other:
                with pytest.raises(hil.HilError, match="busy"):
                    other.hello(attempts=1)
            n = 0
            while m is not None and n < 100:
                m = c.step(p.gravity_forces(p.home_pose))
                n += 1
        assert server.wait(5.0)
    s = server.session
    assert s is not None
    st_ = s.stats
    mal = st_["malformed"]
    assert (mal["size"], mal["magic"], mal["version"], mal["packet_type"]) == (1, 1, 1, 1)
    assert (mal["kind"], mal["non_finite"], mal["total"]) == (1, 2, 7)
    cmd = st_["commands"]
    assert (cmd["wrong_kind"], cmd["out_of_limits"], cmd["future"]) == (1, 1, 1)
    assert st_["refused"] == 1
    assert s.result.status == "completed" and len(s.result) == 51
    assert np.isfinite(s.result.q).all()


def test_stop_ends_the_session_and_keeps_the_record(tmp_path: Path) -> None:
    p = stewart.Platform.default().with_ideal_actuators()
    traj = stewart.Trajectory.case2_printed()
    server = hil.Server(p, trajectory=traj).start()
    with hil.Client(server.address) as c:
        c.run(p, traj, pdplus(), ticks=30)
    # The client's bye ended it; stop() returns what was recorded.
    assert server.wait(5.0)
    s = server.stop()
    assert len(s.result) == 30 and s.result.status == "completed"  # 30 ticks answered
    written = s.save(tmp_path)
    names = {w.name for w in written}
    assert {"result.npz", "result.csv", "hil_stats.json"} <= names
    try:
        import matplotlib  # noqa: F401
    except ImportError:  # pragma: no cover - the test environment has it
        pass
    else:  # drawn by stewart.figures.hil, through the table the API reads
        assert "latency.png" in names
        assert (tmp_path / "latency.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    back = stewart.load(tmp_path / "result.npz")
    assert np.array_equal(back.q, s.result.q)
    # A server stopped with no client records nothing and says so.
    idle = hil.Server(p).start()
    empty = idle.stop()
    assert empty.result.status == "interrupted" and len(empty.result) == 0


def test_bad_settings_and_addresses_are_refused_clearly() -> None:
    p = stewart.Platform.default()
    with pytest.raises(stewart.InputError, match="loopback"):
        hil.Server(p, bind="0.0.0.0:0").start()
    with pytest.raises(stewart.InputError, match="mode"):
        hil.Server(p, mode="fast").start()
    with pytest.raises(stewart.InputError, match="bind"):
        hil.Server(p, bind="localhost").start()
    with pytest.raises(stewart.InputError, match="safe_action"):
        hil.Server(p, safe_action="pray").start()
    with pytest.raises(stewart.InputError, match="command"):
        hil.Server(p.with_ideal_actuators(), command="voltage").start()
    with hil.Server(p) as first:
        with pytest.raises(hil.HilError, match="in use"):
            hil.Server(p, bind=f"127.0.0.1:{first.port}").start()
    assert isinstance(hil.HilError("x"), (stewart.StewartError, OSError))


def test_an_unreachable_start_is_refused() -> None:
    p = stewart.Platform.default()
    with hil.Server(p, idle_timeout=5.0) as server, hil.Client(server.address) as c:
        with pytest.raises(hil.HilError, match="bad start"):
            c.hello(pose=[0.0, 0.0, 0.5, 0.0, 0.0, 0.0], attempts=1)
        m = c.hello()  # the session can still start
        assert m.seq == 0


# ---------------------------------------------------------------------------------------------
# Realtime


def test_realtime_session_keeps_the_wall_clock() -> None:
    """2 s at 1 kHz against the Python client: every period runs, none before its deadline, the
    plant clock advances at the wall clock's rate within 1 %, and the counters add up."""
    # DC motors: their reflected inertia keeps PD+ stable through late and missed periods.
    p = stewart.Platform.default()
    traj = stewart.Trajectory.case2_printed()
    with hil.Server(p, trajectory=traj, duration=2.0, mode="realtime", idle_timeout=5.0) as server:
        t0 = time.monotonic()
        with hil.Client(server.address, timeout=2.0) as c:
            c.run(p, traj, pdplus())
        assert server.wait(5.0)
        wall = time.monotonic() - t0
    s = server.session
    assert s is not None
    r, stats = s.result, s.stats
    T = 1e-3
    assert r.status == "completed" and stats["ticks"] == 2000 and len(r) == 2001
    # The absolute schedule: measurement k leaves at k T after the hello, never before.
    k = np.arange(2001)
    sent = r.arrays["wall_time"]
    assert (sent >= k * T - 1e-6).all()
    # The plant clock against the wall clock: the fitted period of the sends, and the whole span.
    slope = np.polyfit(k, sent, 1)[0]
    assert abs(slope - T) <= 0.01 * T, slope
    assert stats["plant_time"] == pytest.approx(2.0)
    assert 2.0 <= stats["wall_span"] + T and wall >= 2.0
    # Counters are consistent with one another and with the record.
    c = stats["commands"]
    assert c["accepted"] == c["on_time"] + c["late"]
    assert c["received"] == (
        c["accepted"]
        + c["duplicate"]
        + c["out_of_order"]
        + c["future"]
        + c["wrong_kind"]
        + c["out_of_limits"]
    )
    answered = np.isfinite(r.arrays["latency"])
    assert answered.sum() == c["accepted"] + c["out_of_order"]
    assert c["missing"] == 2001 - answered.sum()
    assert stats["latency_us"]["count"] == answered.sum() > 0
    lat = r.arrays["latency"][answered] * 1e6
    assert stats["latency_us"]["max"] == pytest.approx(lat.max())
    assert stats["latency_us"]["p50"] == pytest.approx(np.sort(lat)[math.ceil(0.5 * lat.size) - 1])
    assert stats["lateness_us"]["count"] == 2000
    assert sum(stats["latency_histogram"]["counts"]) == answered.sum()
    # The tracking under realtime is still PD+ (a loose bound: periods may be missed).
    assert np.isfinite(r.q).all() and r.max_abs_error() < 5e-3


def test_watchdog_applies_the_safe_action_when_the_client_goes_silent() -> None:
    """The client answers until 0.15 s, listens without answering until 0.35 s, then answers
    again: the watchdog holds gravity after 10 silent periods, flags it, and lets go."""
    p = stewart.Platform.default()
    watchdog = 10
    flags: dict[int, bool] = {}
    with hil.Server(
        p,
        duration=0.5,
        mode="realtime",
        watchdog_periods=watchdog,
        safe_action="gravity",
        idle_timeout=5.0,
    ) as server:
        with hil.Client(server.address, timeout=2.0) as c:
            m = c.hello()
            for _ in range(2000):
                if m is None or m.final:
                    break
                flags[m.seq] = m.watchdog
                if not 0.15 <= m.time < 0.35:
                    c.send(m.seq, p.gravity_forces(p.home_pose))
                m = c.measurement()
        assert server.wait(5.0)
    s = server.session
    assert s is not None
    wd = s.stats["watchdog"]
    r = s.result
    assert r.status == "completed"
    tripped = r.arrays["watchdog"].astype(bool)
    assert wd["trips"] >= 1 and tripped.sum() == wd["periods"]
    seqs = r.arrays["command_seq"]
    # Each trip follows `watchdog` periods without a fresh command.
    starts = np.flatnonzero(tripped[1:] & ~tripped[:-1]) + 1
    assert len(starts) == wd["trips"]
    for first in starts:
        assert first >= watchdog - 1 and (np.diff(seqs[first - watchdog + 1 : first]) == 0).all()
    # The silent window is covered, and let go once the client speaks again.
    t = r.time
    assert tripped[(t > 0.15 + 0.05) & (t < 0.35)].all()
    event = max(wd["events"], key=lambda e: e["periods"])
    assert event["end"] is not None and 0.15 <= event["start"] <= 0.35 <= event["end"]
    assert not tripped[t >= event["end"]][:1].any()
    # The safe action is the gravity hold at the pose of each tripped period.
    for k in np.flatnonzero(tripped)[::25]:
        g = p.gravity_forces(r.pose[k])
        assert np.allclose(r.arrays["command"][k], g, rtol=1e-9, atol=1e-9)
        assert seqs[k] == -1
    # Measurement k carries the flag exactly when period k - 1 ran under the safe action.
    assert flags and all(flag == bool(tripped[k - 1]) for k, flag in flags.items() if k > 0)


# ---------------------------------------------------------------------------------------------
# The command line


@contextlib.contextmanager
def stewart_serve(*args: str) -> Iterator[tuple[subprocess.Popen[str], int]]:
    """`stewart serve ARGS` in a subprocess and the port it printed; killed if still running
    when the block ends (the block ends it itself, by `communicate`, within its timeout)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "stewart", "serve", *args, "--no-plot"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line: list[str] = []
        assert proc.stdout is not None
        stdout = proc.stdout
        reader = threading.Thread(target=lambda: line.append(stdout.readline()))
        reader.start()
        reader.join(30.0)
        assert line, "no `listening on` line within 30 s"
        found = re.search(r"listening on 127\.0\.0\.1:(\d+)", line[0])
        assert found is not None, line[0]
        yield proc, int(found.group(1))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def test_stewart_serve_runs_a_session_and_writes_it(tmp_path: Path) -> None:
    out = tmp_path / "hil"
    with stewart_serve("case2", "--duration", "0.1", "--out", str(out)) as (proc, port):
        sc = load_scenario("case2")
        with hil.Client(("127.0.0.1", port), timeout=5.0) as c:
            got = c.run(sc.platform, sc.trajectory, sc.controller())
        assert len(got) == 101
        stdout, stderr = proc.communicate(timeout=30.0)
    assert proc.returncode == 0, stderr
    assert "lockstep session: 100 ticks" in stdout
    assert (out / "result.npz").is_file() and (out / "hil_stats.json").is_file()
    r = stewart.load(out / "result.npz")
    sc.duration = 0.1
    assert np.array_equal(r.q, sc.run().q)


def _silent_mid_motion(
    safe_action: str | None, silent_from: float = 0.5
) -> tuple[hil.Session, float]:
    """A realtime session, DC motors: PD+ along a 1 Hz sway and yaw until ``silent_from``
    (the sway's fastest point, 0.19 m/s), then a client that only listens. Returns the
    session and the welcome's command limit."""
    p = stewart.Platform.default()
    home = np.asarray(p.home_pose)
    traj = stewart.Trajectory.per_axis_sine([0.03, 0.0, 0.0, 0.0, 0.0, 0.1], [1.0] * 6, offset=home)
    c = pdplus()
    with hil.Server(
        p,
        trajectory=traj,
        duration=1.2,
        mode="realtime",
        idle_timeout=5.0,
        **({} if safe_action is None else {"safe_action": safe_action}),
    ) as server:
        with hil.Client(server.address, timeout=2.0) as client:
            pose, twist, _ = traj.task(0.0)
            m = client.hello(pose, twist)
            assert client.welcome is not None
            limit = float(client.welcome["command_limit"])
            for _ in range(5000):
                if m is None or m.final or m.stopped:
                    break
                if m.time < silent_from:
                    u = c.update(m.to_measurement(p), traj.joint_reference(p, m.time))
                    client.send(m.seq, u)
                m = client.measurement()
        assert server.wait(5.0)
    assert server.session is not None
    return server.session, limit


def test_the_brake_stops_a_platform_whose_client_goes_silent_mid_motion() -> None:
    """The default safe action brakes: from the watchdog's trip the platform travels at most
    what its rates decaying with τ (after the ramp) allow, and is at rest 0.4 s later; the
    gravity hold, the old default, lets it coast several times as far."""
    p = stewart.Platform.default()
    s, limit = _silent_mid_motion(None)
    r = s.result
    assert r.status == "completed", r.stop_reason
    tripped = r.arrays["watchdog"].astype(bool)
    t = r.time
    trip = int(np.flatnonzero(tripped & (t >= 0.5))[0])
    assert tripped[trip:].all(), "the brake was let go without a command"
    tau, ramp = stewart.DEFAULT_HIL_BRAKE_TIME_CONSTANT, stewart.DEFAULT_HIL_BRAKE_RAMP
    v0 = np.linalg.norm(r.twist[trip, :3])
    w0 = np.linalg.norm(r.twist[trip, 3:])
    travel = np.linalg.norm(r.pose[trip:, :3] - r.pose[trip, :3], axis=1).max()
    turn = np.abs(r.pose[trip:, 3:] - r.pose[trip, 3:]).max()
    assert v0 > 0.05, f"not moving at the trip: {v0} m/s"
    # |x(∞) − x(0)| ≤ v0 (ramp + τ) for rates held up to the ramp's end, then decaying with τ
    # (the rotors' inertia slows the decay: a factor 2 of margin).
    assert travel <= 2.0 * v0 * (ramp + tau), (travel, v0)
    assert turn <= 2.0 * w0 * (ramp + tau) + 1e-3, (turn, w0)
    rest = t >= t[trip] + 0.4
    assert rest.any() and np.abs(r.qd[rest]).max() < 1e-3
    # The command is the gravity hold plus the ramped damping, within the command limit.
    for k in (trip, trip + 10, trip + 50):
        share = min(1.0, (k - trip) * 1e-3 / ramp)
        pose = r.pose[k]
        mass = p.joint_mass_matrix(pose) + p.reflected_inertia * np.eye(6)
        force = p.gravity_forces(pose) - share / tau * mass @ r.qd_measured[k]
        assert np.allclose(r.arrays["command"][k], np.clip(force, -limit, limit), rtol=1e-9)
    # The old default coasts.
    g = _silent_mid_motion("gravity")[0].result
    gtrip = int(np.flatnonzero(g.arrays["watchdog"].astype(bool) & (g.time >= 0.5))[0])
    coast = np.linalg.norm(g.pose[gtrip:, :3] - g.pose[gtrip, :3], axis=1).max()
    assert coast > 3.0 * travel, (coast, travel)


def test_an_event_ends_the_session_with_the_stopped_status() -> None:
    """Pushing the legs out of their stroke stops the plant: a measurement with status 1 and
    the leg, then the bye; the record says so as a simulation's does."""
    p = stewart.Platform.default().with_ideal_actuators()
    push = p.gravity_forces(p.home_pose) + 200.0
    with hil.Server(p, idle_timeout=5.0) as server, hil.Client(server.address) as c:
        m = c.hello()
        for _ in range(1000):
            if m is None or m.stopped:
                break
            m = c.step(push)
        assert m is not None and m.stopped and m.leg in range(1, 7)
        assert c.measurement() is None and c.closed_by_server
        assert server.wait(5.0)
    r = server.session.result
    assert r.status == "stopped" and r.stop_leg == m.leg
    assert r.event is not None and r.event.kind == "stroke_exceeded"
    assert r.stop_time == pytest.approx(m.time + 1e-3)
    assert (r.q.max(axis=1) <= p.stroke[1]).all()


def test_ctrl_c_ends_stewart_serve_cleanly_and_writes_the_record(tmp_path: Path) -> None:
    import signal

    out = tmp_path / "rt"
    args = ("case2", "--mode", "realtime", "--duration", "0", "--out", str(out))
    with stewart_serve(*args) as (proc, port):
        p = stewart.Platform.default()
        with hil.Client(("127.0.0.1", port), timeout=2.0) as c:
            m = c.hello()
            for _ in range(100):
                c.send(m.seq, p.gravity_forces(p.home_pose))
                m = c.measurement()
                assert m is not None
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=30.0)
    assert proc.returncode == 0, stderr
    assert "interrupted" in stderr and "realtime session" in stdout
    r = stewart.load(out / "result.npz")
    assert r.status == "interrupted" and len(r) >= 100
