"""``stewart serve``: the plant of a scenario or a platform served to a HIL client over UDP
(docs/hil.md), on :class:`stewart.hil.Server`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from stewart import _core
from stewart.hil import KINDS, Server, load_source


def add_serve_parser(sub: Any) -> None:
    """Adds ``serve`` to the ``stewart`` command line's subparsers."""
    serve = sub.add_parser(
        "serve",
        help="serve a plant to a HIL client over UDP",
        description="Runs the plant of a scenario (or a platform file) in a Rust thread and "
        "serves one HIL client over UDP until the session's duration, the client's bye or "
        "Ctrl-C; then prints the statistics and writes the record.",
    )
    serve.add_argument(
        "source",
        metavar="SCENARIO|PLATFORM",
        help="a built-in scenario, a scenario or platform .toml",
    )
    serve.add_argument(
        "--bind", default="127.0.0.1:0", help="HOST:PORT (default 127.0.0.1:0, any free port)"
    )
    serve.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    serve.add_argument(
        "--command", dest="command_kind", choices=KINDS, default="force", help="what commands mean"
    )
    serve.add_argument(
        "--duration",
        type=float,
        default=None,
        help="session length (s); default the scenario's, unlimited for a platform; 0 unlimited",
    )
    serve.add_argument("--rate", type=float, default=None, help="control rate (Hz)")
    serve.add_argument(
        "--watchdog",
        type=int,
        default=20,
        help="realtime: periods without a command before the safe action (0 never)",
    )
    serve.add_argument(
        "--safe-action",
        choices=("brake", "gravity", "hold", "zero"),
        default="brake",
        help="realtime: the watchdog's action (default brake: gravity hold and damping)",
    )
    serve.add_argument(
        "--busy-poll",
        type=float,
        default=None,
        help="lockstep: s to spin on the socket for a command before blocking (0 blocks; "
        "default 1e-4 when a core is idle, else 0)",
    )
    serve.add_argument(
        "--out", type=Path, default=None, help="output directory (default out/hil-NAME)"
    )
    serve.add_argument("--no-plot", action="store_true", help="write no latency histogram")
    serve.add_argument(
        "--allow-remote", action="store_true", help="allow a non-loopback --bind address"
    )


def serve_command(args: Any) -> int:
    """``stewart serve``: returns the exit code (4 if an event stopped the plant)."""
    import sys

    source = load_source(args.source)
    duration = args.duration
    if duration is None and not isinstance(source, _core.Platform):
        duration = source.duration
    if duration == 0:
        duration = None
    server = Server(
        source,
        bind=args.bind,
        mode=args.mode,
        command=args.command_kind,
        control_rate=args.rate,
        duration=duration,
        watchdog_periods=args.watchdog,
        safe_action=args.safe_action,
        busy_poll=args.busy_poll,
        allow_remote=args.allow_remote,
    )
    server.start()
    host, port = server.address
    length = "until the client's bye or Ctrl-C" if duration is None else f"for {duration:g} s"
    print(f"listening on {host}:{port} ({server.name}, {args.mode}, {length})", flush=True)
    try:
        server.wait()
    except KeyboardInterrupt:
        print("interrupted: ending the session", file=sys.stderr, flush=True)
    session = server.stop()
    print(session.summary(), flush=True)
    out = args.out if args.out is not None else Path("out") / f"hil-{server.name}"
    written = session.save(out, plot=not args.no_plot)
    print(f"wrote {len(written)} files to {out}", flush=True)
    return 4 if session.result.status == "stopped" else 0
