"""Hardware-in-the-loop serving: the plant in a Rust thread, the controller anywhere.

:class:`Server` runs a :class:`~stewart.Plant` (actuators, disturbance, sensors, events) on
its own Rust thread, which never takes the GIL, and answers one client over UDP:

* ``mode="lockstep"``: the plant advances one control period per command whose sequence
  number follows the last, so a client running ``Controller.update`` on the measurements it
  receives reproduces :func:`stewart.simulate` bit for bit;
* ``mode="realtime"``: the plant advances on the wall clock every control period, sends a
  measurement each period and holds the latest command; a watchdog applies ``safe_action``
  after ``watchdog_periods`` periods without a command.

:class:`Client` speaks the protocol from Python. Its codec is built here with :mod:`struct`
from the layout the Rust core defines (:func:`layout`), and the tests check it against the
Rust codec; ``docs/hil.md`` prints the table. A session ends with a :class:`Session`: the
record as a :class:`~stewart.SimulationResult` and the statistics.
"""

from __future__ import annotations

import json
import math
import os
import select
import socket
import struct
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stewart import _core
from stewart.errors import InputError, StewartError
from stewart.options import RunOptions, run_options
from stewart.results import DRAWINGS, SimulationResult

__all__ = [
    "Client",
    "HilError",
    "MeasurementPacket",
    "Server",
    "Session",
    "decode",
    "encode",
    "layout",
]


class HilError(StewartError, OSError):
    """The HIL server or client cannot work: a port in use, a refused hello, a silent peer."""


# ---------------------------------------------------------------------------------------------
# The codec, derived from the Rust layout

_LAYOUT: dict[str, Any] = _core.hil_layout()
_TYPES: dict[str, int] = dict(_LAYOUT["types"])
_NAMES: dict[int, str] = {v: k for k, v in _TYPES.items()}
_CODES = {"u8": "B", "u16": "H", "u32": "I", "u64": "Q", "f64": "d"}
VERSION: int = int(_LAYOUT["version"])
MAGIC: bytes = bytes(_LAYOUT["magic"])
NO_COMMAND = 2**64 - 1
KINDS = ("force", "current", "voltage")
STATUS_RUNNING, STATUS_STOPPED, STATUS_FINAL = 0, 1, 2
FLAG_WATCHDOG, FLAG_STALE, FLAG_ESTIMATED = 1, 2, 4
REFUSALS = {1: "busy (another client)", 2: "protocol version", 3: "bad start state", 4: "over"}


def layout() -> list[dict[str, Any]]:
    """The protocol's fields as the Rust core defines them (packet, name, offset, type,
    count, unit, meaning)."""
    return [dict(f) for f in _LAYOUT["fields"]]


def _fields(packet: str) -> list[dict[str, Any]]:
    fields = [f for f in _LAYOUT["fields"] if f["packet"] in ("header", packet)]
    return sorted(fields, key=lambda f: (f["packet"] != "header", f["offset"]))


def _format(packet: str) -> struct.Struct:
    fmt, at = "<", 0
    for f in _fields(packet):
        if f["offset"] != at:  # pragma: no cover - the Rust tests keep the layout contiguous
            raise AssertionError(f"{packet}.{f['name']} is not at offset {at}")
        fmt += f"{f['count']}s" if f["type"] == "u8" else f["count"] * _CODES[f["type"]]
        at += struct.calcsize("<" + _CODES[f["type"]]) * f["count"]
    s = struct.Struct(fmt)
    if s.size != _LAYOUT["sizes"][packet]:  # pragma: no cover
        raise AssertionError(f"{packet}: {s.size} bytes by the format")
    return s


_STRUCTS = {name: _format(name) for name in _TYPES}


@dataclass(frozen=True)
class MeasurementPacket:
    """A measurement as it arrived: tick ``seq``, plant ``time`` (s), the command ``applied``
    over the period that ended here (None: none, or the watchdog's), ``status`` (0 running,
    1 stopped by an event, 2 the session's final tick), the event's ``leg`` (1–6), ``flags``,
    and the sensors' ``q`` (m), ``qd`` (m/s), ``current`` (A), and the controller's pose
    (``position`` (3,), ``rotation`` (3, 3))."""

    seq: int
    time: float
    applied: int | None
    status: int
    leg: int | None
    flags: int
    fk_iterations: int
    q: np.ndarray
    qd: np.ndarray
    current: np.ndarray
    position: np.ndarray
    rotation: np.ndarray

    @property
    def stopped(self) -> bool:
        """The plant stopped at an event (these are its last valid values)."""
        return self.status == STATUS_STOPPED

    @property
    def final(self) -> bool:
        """The session's last tick: answer it, then the server says bye."""
        return self.status == STATUS_FINAL

    @property
    def watchdog(self) -> bool:
        """The period that ended here ran under the watchdog's safe action."""
        return bool(self.flags & FLAG_WATCHDOG)

    @property
    def stale(self) -> bool:
        """The period that ended here held an older command than the previous tick's."""
        return bool(self.flags & FLAG_STALE)

    def to_measurement(self, platform: _core.Platform) -> _core.Measurement:
        """The :class:`~stewart.Measurement` a controller takes, with these numbers bit for bit."""
        return _core.hil_measurement(
            platform,
            self.time,
            self.q,
            self.qd,
            self.position,
            self.rotation.reshape(9),
            self.current,
            self.fk_iterations,
        )


def encode(packet: dict[str, Any]) -> bytes:
    """Encodes a packet dict (``type`` and its fields, as :func:`decode` gives them)."""
    kind = packet["type"]
    if kind not in _STRUCTS:
        raise InputError(f"invalid `type`: unknown packet type {kind!r}")
    values: list[Any] = [MAGIC, VERSION, _TYPES[kind], int(packet.get("seq", 0))]
    if kind == "hello":
        pose, twist = packet.get("pose"), packet.get("twist")
        values += [int(pose is not None) | (int(twist is not None) << 1), 0]
        values += _six(pose, "pose") + _six(twist, "twist")
    elif kind == "command":
        values += [_kind_code(packet["kind"]), 0] + _six(packet["values"], "values", True)
    elif kind == "measurement":
        applied = packet.get("applied")
        leg = packet.get("leg")
        values += [float(packet["time"]), NO_COMMAND if applied is None else int(applied)]
        values += [int(packet["status"]), 0 if leg is None else int(leg)]
        values += [int(packet["flags"]), int(packet["fk_iterations"])]
        for name, n in (("q", 6), ("qd", 6), ("current", 6), ("position", 3), ("rotation", 9)):
            v = np.asarray(packet[name], dtype=float).reshape(-1)
            if v.shape != (n,):
                raise InputError(f"invalid `{name}`: {v.size} values, not {n}")
            values += v.tolist()
    elif kind == "welcome":
        values += [float(packet["control_period"]), int(packet["mode"])]
        values += [_kind_code(packet["command"]), int(packet["actuator"])]
        values += [int(packet["safe_action"]), int(packet["watchdog"]), 0]
        values += [float(packet["command_limit"])]
    elif kind == "refuse":
        values += [int(packet["reason"]), 0]
    return _STRUCTS[kind].pack(*values)


def _six(v: Any, name: str, required: bool = False) -> list[float]:
    if v is None and not required:
        return [0.0] * 6
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (6,):
        raise InputError(f"invalid `{name}`: {a.size} values, not 6")
    return [float(x) for x in a]


def _kind_code(kind: str) -> int:
    if kind not in KINDS:
        raise InputError(f"invalid `kind`: {kind!r}; expected one of {KINDS}")
    return KINDS.index(kind)


def decode(data: bytes) -> dict[str, Any]:
    """Decodes a datagram into a dict (``type`` and fields). Raises :class:`InputError` for a
    wrong size, magic, version, type or kind, a non-zero reserved field, or NaN/inf values."""
    if len(data) < 16:
        raise InputError(f"invalid `packet`: {len(data)} bytes where 16 were expected")
    magic, version, code, seq = struct.unpack_from("<4sHHQ", data)
    if magic != MAGIC:
        raise InputError("invalid `packet`: not a stewart HIL packet (bad magic)")
    if version != VERSION:
        raise InputError(f"invalid `packet`: protocol version {version}, not {VERSION}")
    kind = _NAMES.get(code)
    if kind is None:
        raise InputError(f"invalid `packet`: unknown packet type {code}")
    s = _STRUCTS[kind]
    if len(data) != s.size:
        raise InputError(f"invalid `packet`: {len(data)} bytes where {s.size} were expected")
    v = s.unpack(data)[4:]
    out: dict[str, Any] = {"type": kind}
    if kind == "hello":
        flags, reserved = v[0], v[1]
        if flags & ~3 or reserved:
            raise InputError("invalid `packet`: a reserved field is not zero")
        pose, twist = _finite(v[2:8], "pose"), _finite(v[8:14], "twist")
        out["pose"] = pose if flags & 1 else None
        out["twist"] = twist if flags & 2 else None
    elif kind == "command":
        if v[0] >= len(KINDS):
            raise InputError(f"invalid `packet`: unknown kind {v[0]}")
        if v[1]:
            raise InputError("invalid `packet`: a reserved field is not zero")
        out.update(seq=seq, kind=KINDS[v[0]], values=_finite(v[2:8], "values"))
    elif kind == "measurement":
        if v[2] > STATUS_FINAL:
            raise InputError(f"invalid `packet`: unknown kind {v[2]}")
        out.update(
            seq=seq,
            time=_finite(v[0:1], "time")[0],
            applied=None if v[1] == NO_COMMAND else v[1],
            status=v[2],
            leg=v[3] or None,
            flags=v[4],
            fk_iterations=v[5],
            q=_finite(v[6:12], "q"),
            qd=_finite(v[12:18], "qd"),
            current=_finite(v[18:24], "current"),
            position=_finite(v[24:27], "position"),
            rotation=_finite(v[27:36], "rotation"),
        )
    elif kind == "welcome":
        if v[2] >= len(KINDS):
            raise InputError(f"invalid `packet`: unknown kind {v[2]}")
        out.update(
            control_period=v[0],
            mode=v[1],
            command=KINDS[v[2]],
            actuator=v[3],
            safe_action=v[4],
            watchdog=v[5],
            command_limit=v[7],
        )
    elif kind == "refuse":
        out["reason"] = v[0]
    return out


def _finite(values: Sequence[float], name: str) -> list[float]:
    for i, x in enumerate(values):
        if not math.isfinite(x):
            raise InputError(f"invalid `packet`: {name}[{i}] is not finite")
    return list(values)


_M = {f["name"]: f["offset"] for f in _LAYOUT["fields"] if f["packet"] == "measurement"}
_M_HEAD = struct.Struct("<4sHHQdQHHHH")
_M_SIZE = _LAYOUT["sizes"]["measurement"]
_CMD = _STRUCTS["command"]
_COMMAND = _TYPES["command"]


_M_ALL = struct.Struct(_M_HEAD.format + "30d")
_MEASUREMENT = _TYPES["measurement"]
_new = object.__new__


def _fast_measurement(data: bytes) -> MeasurementPacket | None:
    """A measurement datagram straight into arrays (the hot path of a client); None if the
    datagram is not a valid measurement."""
    if len(data) != _M_SIZE:
        return None
    v = _M_ALL.unpack(data)
    magic, version, code, seq, t, applied, st, leg, flags, fk = v[:10]
    if magic != MAGIC or version != VERSION or code != _MEASUREMENT or st > 2:
        return None
    # A NaN or an infinity anywhere makes the sum non-finite (a finite sum that overflows
    # is checked value by value).
    rest = v[10:]
    if not math.isfinite(t) or (not math.isfinite(sum(rest)) and not all(map(math.isfinite, rest))):
        return None
    values = np.frombuffer(data, "<f8", 30, _M["q"])
    legs = values[:18].reshape(3, 6)
    # The frozen dataclass, filled at once (its __init__ sets the twelve fields one by one).
    m: MeasurementPacket = _new(MeasurementPacket)
    m.__dict__.update(
        seq=seq,
        time=t,
        applied=None if applied == NO_COMMAND else applied,
        status=st,
        leg=leg or None,
        flags=flags,
        fk_iterations=fk,
        q=legs[0],
        qd=legs[1],
        current=legs[2],
        position=values[18:21],
        rotation=values[21:30].reshape(3, 3),
    )
    return m


def _measurement(d: dict[str, Any]) -> MeasurementPacket:
    return MeasurementPacket(
        seq=d["seq"],
        time=d["time"],
        applied=d["applied"],
        status=d["status"],
        leg=d["leg"],
        flags=d["flags"],
        fk_iterations=d["fk_iterations"],
        q=np.array(d["q"]),
        qd=np.array(d["qd"]),
        current=np.array(d["current"]),
        position=np.array(d["position"]),
        rotation=np.array(d["rotation"]).reshape(3, 3),
    )


# ---------------------------------------------------------------------------------------------
# Server


@dataclass
class Session:
    """What a session leaves: ``result`` (a :class:`~stewart.SimulationResult`, one row per
    tick; the desired columns NaN without a trajectory, ``lyapunov`` NaN since the plant does
    not know the law) and ``stats`` (a dict: jitter, latency, counters, watchdog)."""

    result: SimulationResult
    stats: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> str:
        """The statistics in a few lines."""
        s = self.stats
        c = s["commands"]

        def pct(name: str) -> str:
            p = s[name]
            return (
                f"p50 {p['p50']:.1f} / p99 {p['p99']:.1f} / p99.9 {p['p999']:.1f} / "
                f"max {p['max']:.1f} µs"
            )

        lines = [
            f"{s['mode']} session: {s['ticks']} ticks, plant {s['plant_time']:.3f} s in "
            f"{s['wall_time']:.3f} s wall; {s['status']} ({s['end_reason']})"
        ]
        if s["mode"] == "realtime":
            lines.append(f"  period error  {pct('period_error_us')}")
            lines.append(f"  lateness      {pct('lateness_us')}; overruns {s['overruns']}")
        lines.append(f"  latency       {pct('latency_us')}")
        lines.append("  commands: " + ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in c.items()))
        m = s["malformed"]
        lines.append(
            f"  malformed {m['total']}, refused {s['refused']}, socket errors "
            f"{s['io_errors']}, watchdog trips {s['watchdog']['trips']} "
            f"({s['watchdog']['periods']} periods)"
        )
        return "\n".join(lines)

    def save(self, out: str | Path, *, plot: bool = True) -> list[Path]:
        """Writes ``result.npz``, ``result.csv``, ``hil_stats.json`` and, with matplotlib and
        ``plot``, ``latency.png`` into ``out``; returns the paths."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        written = [self.result.save(out / "result.npz"), self.result.to_csv(out / "result.csv")]
        path = out / "hil_stats.json"
        path.write_text(json.dumps(self.stats, indent=2) + "\n")
        written.append(path)
        if plot:
            try:
                written.append(self.plot_latency(out / "latency.png"))
            except ImportError:
                pass
        return written

    def plot_latency(self, path: str | Path) -> Path:
        """A histogram of the command latency (measurement sent → command received), log
        scale, with its percentiles marked (needs matplotlib; drawn by
        :func:`stewart.figures.hil.latency_figure`)."""
        figure: Path = DRAWINGS["hil_latency"](self, path)
        return figure


class Server:
    """A HIL server for one session with one client; a context manager.

    ``source`` is a :class:`~stewart.Platform`, or a scenario (a
    :class:`~stewart.scenarios.Scenario`, a built-in name or a TOML path), which also gives
    the trajectory recorded as the reference, the duration, the rates, disturbance, sensors
    and start state. ``bind`` must be a loopback address unless ``allow_remote``; port 0 lets
    the system choose (:attr:`port`). ``duration`` (s) ends the session after as many control
    periods (None: at the client's bye or :meth:`stop`).

    ``command`` is ``"force"``, ``"current"`` or ``"voltage"`` (the last two need DC motors);
    commands beyond ``command_limit`` (default: the actuator's ``V_max``, stall current, or
    stall force; none for ideal actuators) are dropped and counted. In realtime,
    ``watchdog_periods`` periods without a command (0: never) make the plant hold
    ``safe_action``: ``"brake"`` (the default: the gravity hold plus leg-rate damping
    ``M_q q̇ / brake_time_constant``, ramped in over ``brake_ramp`` s from the trip and
    clamped to the command limit, so that a moving platform stops), ``"gravity"`` (the force
    holding the platform at its pose; a moving platform coasts), ``"hold"`` (the last
    command) or ``"zero"``; ``spin`` (s) is the part of each period spent
    spinning rather than sleeping. In lockstep, ``busy_poll`` (s) is how long the plant's
    thread spins on the non-blocking socket for the next command before it blocks (0: block
    at once); it costs up to that much CPU a tick. The default, None, spins
    ``stewart.DEFAULT_HIL_BUSY_POLL`` (0.1 ms) when a core is idle (the 1-minute load average
    at most the cores less one) and blocks at once on a busier machine, where spinning makes
    a tick slower (docs/hil.md). ``idle_timeout`` (s) ends a session whose client went silent.

    The plant reads its run options (rate, substeps, drive, condition check, disturbance,
    sensors, delay, scheme) from ``options`` (a :class:`~stewart.RunOptions`; with a
    scenario, the scenario's) with ``command`` and any run option given by name on top
    (``control_rate=500.0``), checked once; :attr:`options` is the result.
    """

    def __init__(
        self,
        source: Any,
        *,
        bind: str = "127.0.0.1:0",
        mode: str = "lockstep",
        command: str = "force",
        duration: float | None = None,
        trajectory: _core.Trajectory | None = None,
        options: RunOptions | None = None,
        start_pose: Any = None,
        start_twist: Any = None,
        watchdog_periods: int = 20,
        safe_action: str = "brake",
        brake_time_constant: float = _core.DEFAULT_HIL_BRAKE_TIME_CONSTANT,
        brake_ramp: float = _core.DEFAULT_HIL_BRAKE_RAMP,
        command_limit: float | None = None,
        spin: float = 1e-4,
        busy_poll: float | None = None,
        idle_timeout: float | None = None,
        allow_remote: bool = False,
        **changes: Any,
    ) -> None:
        source = load_source(source)
        scenario = source if not isinstance(source, _core.Platform) else None
        if scenario is not None:
            platform = scenario.platform
            trajectory = trajectory if trajectory is not None else scenario.trajectory
            options = options if options is not None else scenario.options
            if start_pose is None and start_twist is None:
                start_pose, start_twist = scenario.initial_pose, scenario.initial_twist
            self.name = scenario.name
        else:
            platform = source
            self.name = "platform"
        # The plant's run options (rate, substeps, command, drive, condition check,
        # disturbance, sensors, delay, scheme): `options` (or the scenario's) with any option
        # given by name on top, checked once.
        opts = run_options(options, command=command, **changes)
        rate = opts.control_rate
        if trajectory is not None and start_pose is None:
            pose0, twist0, _ = trajectory.task(0.0)
            start_pose = pose0
            start_twist = twist0 if start_twist is None else start_twist
        ticks = None
        if duration is not None:
            if not (math.isfinite(duration) and duration > 0):
                raise InputError(f"invalid `duration`: {duration} must be positive (s)")
            ticks = int(round(duration * rate))
        self.platform = platform
        self.trajectory = trajectory
        self.mode = mode
        self.control_rate = rate
        self.options = opts
        self._kwargs: dict[str, Any] = dict(
            bind=bind,
            mode=mode,
            options=opts,
            watchdog_periods=int(watchdog_periods),
            safe_action=safe_action,
            brake_time_constant=float(brake_time_constant),
            brake_ramp=float(brake_ramp),
            command_limit=command_limit,
            spin=float(spin),
            busy_poll=None if busy_poll is None else float(busy_poll),
            ticks=ticks,
            start_pose=start_pose,
            start_twist=start_twist,
            trajectory=trajectory,
            idle_timeout=idle_timeout,
            allow_remote=allow_remote,
        )
        if watchdog_periods < 0:
            raise InputError(f"invalid `watchdog_periods`: {watchdog_periods} must be ≥ 0")
        self._server: Any = None
        self.session: Session | None = None

    def __repr__(self) -> str:
        if self._server is not None:
            host, port = self.address
            state = f"serving on {host}:{port}" + (" (finished)" if self.finished else "")
        elif self.session is not None:
            state = "stopped"
        else:
            state = f"not started (bind {self._kwargs['bind']})"
        return (
            f"hil.Server({self.name!r}, {self.mode}, command={self.options.command!r}, "
            f"{self.control_rate:g} Hz, {state})"
        )

    def start(self) -> Server:
        """Binds the socket and starts the plant's thread; returns self. A port in use
        raises :class:`HilError`."""
        if self._server is not None:
            raise HilError("the server is already running")
        if self.session is not None:
            raise HilError("a server runs one session; make a new one")
        self._server = _core.HilServer(self.platform, **self._kwargs)
        return self

    @property
    def address(self) -> tuple[str, int]:
        """``(host, port)`` bound."""
        host, port = self._running().address.rsplit(":", 1)
        return host.strip("[]"), int(port)

    @property
    def port(self) -> int:
        """The port bound (the system's choice for port 0)."""
        return int(self._running().port)

    @property
    def finished(self) -> bool:
        """Whether the session ended on its own (bye, duration, event, idle timeout)."""
        return self._server is None or bool(self._server.finished)

    def wait(self, timeout: float | None = None, poll: float = 0.02) -> bool:
        """Waits until the session ends on its own, at most ``timeout`` s; returns whether it
        did. Ctrl-C interrupts the wait (then :meth:`stop` saves what was recorded)."""
        end = None if timeout is None else time.monotonic() + timeout
        while not self.finished:
            if end is not None and time.monotonic() >= end:
                return False
            time.sleep(poll)
        return True

    def stop(self) -> Session:
        """Ends the session (if still running) and returns it."""
        if self.session is not None:
            return self.session
        if self._server is None:
            raise HilError("the server was never started")
        arrays, (status, t, event, message), stats = self._server.stop()
        self._server = None
        result = SimulationResult(
            arrays=arrays,
            status=status,
            stop_time=None if status == "completed" else t,
            stop_leg=None if event is None else event.leg,
            stop_reason=event.message if event is not None else message,
            event=event,
            metadata={
                "hil": True,
                "mode": self.mode,
                "source": self.name,
                "control_rate": self.control_rate,
                "actuator": self.platform.actuator_kind,
            },
        )
        self.session = Session(result=result, stats=json.loads(stats))
        return self.session

    def _running(self) -> Any:
        if self._server is None:
            raise HilError("the server is not running: call start() first")
        return self._server

    def __enter__(self) -> Server:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        if self._server is not None:
            self.stop()


def load_source(source: Any) -> Any:
    """A Scenario for a built-in name or a scenario file, a Platform for ``"default"`` or a
    platform parameter file (a TOML file without a ``[scenario]`` table); a file that is not
    valid TOML raises ``ScenarioError`` naming it."""
    if isinstance(source, _core.Platform):
        return source
    if isinstance(source, (str, Path)):
        from stewart.scenarios import load_target

        platform, _, scenario = load_target(source)
        return scenario if scenario is not None else platform
    from stewart.scenarios import Scenario

    if isinstance(source, Scenario):
        return source
    raise InputError(
        "invalid `source`: expected a Platform, a Scenario, a scenario's name, a TOML file or "
        f"'default', got {type(source).__name__}"
    )


# ---------------------------------------------------------------------------------------------
# Client


class Client:
    """A HIL client over UDP; a context manager.

    ``hello()`` starts the session and returns the first measurement; ``send(seq, values)``
    sends a command; ``receive()`` the next packet; ``step(values)`` (lockstep) answers the
    last measurement and returns the next, sending again when a datagram is lost. Every read
    waits at most ``timeout`` seconds: it spins on the non-blocking socket for up to
    ``busy_poll`` seconds, then waits in the kernel (0: at once). The spin saves the wake-up
    of a blocked thread (tens of µs on an idle machine) at the price of up to ``busy_poll`` of
    CPU a read. The default, None, is the server's rule: ``stewart.DEFAULT_HIL_BUSY_POLL``
    (0.1 ms) when a core is idle, else 0.
    """

    def __init__(
        self,
        address: tuple[str, int] | str,
        *,
        timeout: float = 1.0,
        busy_poll: float | None = None,
    ) -> None:
        if isinstance(address, str):
            host, port = address.rsplit(":", 1)
            address = (host, int(port))
        if busy_poll is None:
            busy_poll = _core.hil_auto_busy_poll()
        if not (math.isfinite(busy_poll) and 0.0 <= busy_poll <= 1.0):
            raise InputError(f"invalid `busy_poll`: {busy_poll} must be within [0, 1] s")
        if not (math.isfinite(timeout) and timeout > 0.0):
            raise InputError(f"invalid `timeout`: {timeout} must be positive (s)")
        self.address = (address[0], int(address[1]))
        self.timeout = float(timeout)
        self.busy_poll = float(busy_poll)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect(self.address)
        # Always non-blocking: a read tries at once, spins, then waits in poll().
        self.sock.setblocking(False)
        self._poller = select.poll()
        self._poller.register(self.sock, select.POLLIN)
        self.welcome: dict[str, Any] | None = None
        self.last: MeasurementPacket | None = None
        self.kind = "force"
        self.closed_by_server = False

    def _recv(self, timeout: float) -> bytes | None:
        """One datagram, or None after ``timeout`` s (or when the port is unreachable)."""
        sock = self.sock
        try:
            return sock.recv(2048)
        except BlockingIOError:
            pass
        except ConnectionRefusedError:
            return None
        now = time.perf_counter()
        end = now + max(timeout, 0.0)
        spin_end = now + min(self.busy_poll, max(timeout, 0.0))
        while time.perf_counter() < spin_end:
            # Gives the core to another thread between polls (a loaded machine).
            os.sched_yield()
            try:
                return sock.recv(2048)
            except BlockingIOError:
                pass
            except ConnectionRefusedError:
                return None
        while True:
            left = end - time.perf_counter()
            if left <= 0:
                return None
            if not self._poller.poll(left * 1e3):
                continue
            try:
                return sock.recv(2048)
            except BlockingIOError:
                continue
            except ConnectionRefusedError:
                return None

    def hello(self, pose: Any = None, twist: Any = None, *, attempts: int = 5) -> MeasurementPacket:
        """Starts the session at ``pose``/``twist`` (default: the server's start state) and
        returns measurement 0. A refusal raises :class:`HilError` with the reason."""
        data = encode({"type": "hello", "pose": pose, "twist": twist})
        for _ in range(attempts):
            self.sock.send(data)
            deadline = time.monotonic() + self.timeout
            while time.monotonic() < deadline:
                p = self.receive(max(deadline - time.monotonic(), 1e-3))
                if p is None:
                    break
                if p["type"] == "refuse":
                    why = REFUSALS.get(p["reason"], str(p["reason"]))
                    raise HilError(f"the server at {self.address} refused the hello: {why}")
                if p["type"] == "welcome":
                    self.welcome = p
                    self.kind = p["command"]
                elif p["type"] == "measurement" and self.welcome is not None:
                    self.last = _measurement(p)
                    return self.last
        raise HilError(f"no answer from {self.address} to {attempts} hellos")

    def receive(self, timeout: float | None = None) -> dict[str, Any] | None:
        """The next valid packet as a dict, or None after ``timeout`` (default the client's)
        seconds; invalid datagrams are skipped."""
        end = time.perf_counter() + (self.timeout if timeout is None else timeout)
        while True:
            data = self._recv(end - time.perf_counter())
            if data is None:
                return None
            try:
                p = decode(data)
            except InputError:
                continue
            if p["type"] == "bye":
                self.closed_by_server = True
            return p

    def measurement(self, timeout: float | None = None) -> MeasurementPacket | None:
        """The next measurement (None after ``timeout``, or at the server's bye)."""
        # Fast path: the next datagram is a measurement.
        data = self._recv(self.timeout if timeout is None else timeout)
        if data is None:
            return None
        m = _fast_measurement(data)
        if m is not None:
            self.last = m
            return m
        try:
            if decode(data)["type"] == "bye":
                self.closed_by_server = True
                return None
        except InputError:
            pass
        end = time.monotonic() + (self.timeout if timeout is None else timeout)
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return None
            p = self.receive(left)
            if p is None or p["type"] == "bye":
                return None
            if p["type"] == "measurement":
                self.last = _measurement(p)
                return self.last

    def send(self, seq: int, values: Any, kind: str | None = None) -> None:
        """Sends a command answering measurement ``seq``."""
        v = values.tolist() if type(values) is np.ndarray and values.shape == (6,) else None
        if v is None:
            a = np.asarray(values, dtype=float).reshape(-1)
            if a.shape != (6,):
                raise InputError(f"invalid `values`: {a.size} values, not 6")
            v = a.tolist()
        code = _kind_code(kind or self.kind)
        self.sock.send(_CMD.pack(MAGIC, VERSION, _COMMAND, seq, code, 0, *v))

    def step(self, values: Any, *, attempts: int = 5) -> MeasurementPacket | None:
        """Lockstep: answers the last measurement with ``values`` and returns the next one
        (None when the session ends), sending again if nothing comes within the timeout."""
        if self.last is None:
            raise HilError("no measurement to answer: call hello() first")
        seq = self.last.seq
        for _ in range(attempts):
            self.send(seq, values)
            while True:
                p = self.measurement()
                if p is None:
                    if self.closed_by_server:
                        return None
                    break
                if p.seq > seq:
                    return p
        raise HilError(f"no measurement from {self.address} after {attempts} tries")

    def run(
        self,
        platform: _core.Platform,
        trajectory: _core.Trajectory,
        controller: _core.Controller,
        *,
        ticks: int | None = None,
        pose: Any = None,
        twist: Any = None,
        on_tick: Callable[[MeasurementPacket, np.ndarray], None] | None = None,
    ) -> list[MeasurementPacket]:
        """Runs ``controller`` along ``trajectory`` against the server, answering each
        measurement with ``controller.update``, until the session ends (or ``ticks``
        measurements, then a bye). Starts at the trajectory's start unless given, and the
        controller afresh (``Controller.reset``, as every run does). Returns the measurements
        received."""
        if pose is None:
            p0, t0, _ = trajectory.task(0.0)
            pose = p0
            twist = t0 if twist is None else twist
        m: MeasurementPacket | None = self.hello(pose, twist)
        got: list[MeasurementPacket] = []
        realtime = self.welcome is not None and self.welcome["mode"] == 1
        # A session is a run: a law with state (an adaptive law's estimate) starts afresh,
        # updating at the session's period.
        period = float(self.welcome["control_period"]) if self.welcome is not None else None
        controller.reset(control_period=period)
        while m is not None:
            got.append(m)
            if m.stopped:
                break
            u = controller.update(
                m.to_measurement(platform), trajectory.joint_reference(platform, m.time)
            )
            if on_tick is not None:
                on_tick(m, u)
            if ticks is not None and len(got) > ticks:
                self.bye()
                break
            if realtime:
                self.send(m.seq, u)
                m = self.measurement()
                # Answer the newest: skip measurements that queued up meanwhile.
                while m is not None and not m.final and not m.stopped:
                    newer = self.receive(0)
                    if newer is None or newer["type"] != "measurement":
                        if newer is not None and newer["type"] == "bye":
                            m = None
                        break
                    m = _measurement(newer)
            else:
                m = self.step(u)
        return got

    def bye(self) -> None:
        """Ends the session."""
        try:
            self.sock.send(encode({"type": "bye"}))
        except OSError:
            pass

    def close(self) -> None:
        self.sock.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
