"""Command-line entry point: ``stewart``.

``stewart list`` names the built-in scenarios; ``stewart run SCENARIO|FILE`` runs one and writes
its result; ``stewart serve SCENARIO|PLATFORM`` serves the plant to a HIL client over UDP;
``stewart report`` runs the paper's scenarios and writes ``report.md``;
``stewart linearize SCENARIO`` writes the linear models (npz), modes, stiffness and Bode plots.
``stewart sweep SCENARIO --vary KEY=SPEC ...`` runs a grid or Monte Carlo sweep and writes its
table and figures. ``stewart calibrate MEASUREMENTS`` calibrates the geometry from measured poses;
``stewart calibrate --plan N PLATFORM`` chooses the poses to measure.
``stewart identify RESULT.npz|SCENARIO|excitation`` identifies the inertial, drive and
friction parameters from a recorded run and writes the identified parameter file and a fit report.
``stewart cue MANOEUVRE|FILE`` renders a vehicle's motion on the platform (motion cueing), runs it
through the plant and writes the perceived-cue scores and figures.

Exit codes: 0 success; 1 a scenario's ``[expect]`` not met, or another failure; 2 a usage error,
a missing scenario or a bad key in a scenario file; 3 an unreachable (or singular) pose; 4 a run
stopped by an event (a leg leaving its stroke, a singularity, forward kinematics failing).
Errors are one line on stderr.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from stewart._core import __version__
from stewart.errors import (
    ParameterError,
    SimulationError,
    SingularityError,
    StewartError,
    UnreachablePoseError,
)

if TYPE_CHECKING:
    from stewart._progress import Progress
    from stewart.results import SimulationResult
    from stewart.scenarios import Scenario

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_UNREACHABLE = 3
EXIT_STOPPED = 4


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stewart",
        description="Simulate and control Gough-Stewart platforms.",
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    sub.add_parser("list", help="list the built-in scenarios")

    run = sub.add_parser("run", help="run a scenario and write its result")
    run.add_argument("scenario", metavar="SCENARIO|FILE", help="a built-in name or a .toml file")
    run.add_argument(
        "--out", type=Path, default=None, help="output directory (default: out/<scenario name>)"
    )
    run.add_argument("--plot", action="store_true", help="also write the figures (matplotlib)")
    run.add_argument("--animate", action="store_true", help="also write an animation (GIF or MP4)")
    run.add_argument(
        "--rerun",
        type=Path,
        default=None,
        metavar="FILE.rrd",
        help="also write a rerun recording of the run: the 3-D view (rerun-sdk)",
    )
    run.add_argument("--no-progress", action="store_true", help="draw no progress bar")

    report = sub.add_parser("report", help="run the paper's scenarios and write report.md")
    report.add_argument(
        "--out", type=Path, default=Path("report"), help="output directory (default: report)"
    )
    report.add_argument("--no-figures", action="store_true", help="write no figures")
    report.add_argument("--no-animation", action="store_true", help="write no animation")
    report.add_argument("--no-progress", action="store_true", help="draw no progress bar")

    # Workspace maps and travel ranges.
    work = sub.add_parser(
        "workspace", help="map a platform's workspace: slices, orientations, boundary, travel"
    )
    work.add_argument(
        "target",
        metavar="PLATFORM|SCENARIO",
        help="'default', a parameter file (.toml), or a scenario name or file",
    )
    work.add_argument(
        "--out", type=Path, default=None, help="output directory (default: out/workspace_<name>)"
    )
    work.add_argument("--resolution", type=int, default=121, help="grid points per slice axis")
    work.add_argument("--kappa-max", type=float, default=None, help="conditioning limit")
    work.add_argument("--no-figures", action="store_true", help="write the travel table only")
    # Hardware-in-the-loop serving (stewart.hil).
    from stewart.cli.serve import add_serve_parser

    add_serve_parser(sub)
    # Linearization (stewart.report.linearize).
    lin = sub.add_parser(
        "linearize", help="linearize a scenario's platform and controller at a pose"
    )
    lin.add_argument("scenario", metavar="SCENARIO|FILE", help="a built-in name or a .toml file")
    lin.add_argument(
        "--pose", type=float, nargs=6, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        default=None, help="the pose (m, rad; default: the scenario's start)",
    )  # fmt: skip
    lin.add_argument("--command-delay", type=int, default=0, help="control ticks of delay")
    lin.add_argument(
        "--out", type=Path, default=None, help="output directory (default: out/<name>_linear)"
    )
    lin.add_argument("--no-figures", action="store_true", help="write no figures")
    _sweep_parser(sub)
    # Kinematic calibration (stewart.report.calibration).
    from stewart.cli.calibrate import add_calibrate_parser

    add_calibrate_parser(sub)
    # Motion cueing (stewart.report.cueing).
    from stewart.cli.cue import add_cue_parser

    add_cue_parser(sub)
    ident = sub.add_parser(
        "identify",
        help="identify inertial, drive and friction parameters from a recorded run",
    )
    ident.add_argument(
        "target",
        metavar="RESULT.npz|SCENARIO|excitation",
        help="a saved result, a scenario (run first), or 'excitation' (the reference experiment)",
    )
    ident.add_argument(
        "--prior", type=Path, default=None,
        help="the nominal model (.toml; default: the record's platform, or the scenario's model)",
    )  # fmt: skip
    ident.add_argument("--out", type=Path, default=None, help="output directory")
    ident.add_argument("--lengths", choices=["measured", "true"], default="measured")
    ident.add_argument("--cutoff", type=float, default=25.0, help="low-pass cutoff (Hz)")
    ident.add_argument("--force-noise", type=float, default=None, help="relative force noise")
    ident.add_argument("--consistent", action="store_true", help="physically consistent fit")
    ident.add_argument("--actuator", choices=["dc_motor_ball_screw", "ideal"], default=None)
    ident.add_argument("--duration", type=float, default=10.0, help="excitation length (s)")
    ident.add_argument("--seed", type=int, default=0)
    ident.add_argument("--no-figures", action="store_true", help="write no figures")
    return parser


def _error(message: str) -> None:
    one_line = " ".join(str(message).split())
    print(f"stewart: error: {one_line}", file=sys.stderr)


def _notice(message: str) -> None:
    print(f"stewart: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); return the exit code."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:
        # argparse exits on --help (0) and on a usage error (2); report it as a return code
        # so callers such as the tests need no subprocess.
        return exit_.code if isinstance(exit_.code, int) else 1
    if args.version:
        print(f"stewart {__version__}")
        return EXIT_OK
    if args.command is None:
        parser.print_usage(sys.stderr)
        return EXIT_USAGE
    try:
        if args.command == "list":
            return _list()
        if args.command == "run":
            return _run(args)
        if args.command == "report":
            return _report(args)
        if args.command == "workspace":
            return _workspace(args)
        if args.command == "serve":
            from stewart.cli.serve import serve_command

            return serve_command(args)
        if args.command == "linearize":
            return _linearize(args)
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "calibrate":
            from stewart.cli.calibrate import calibrate_command

            return calibrate_command(args)
        if args.command == "identify":
            from stewart.cli.identify import identify_command

            return identify_command(args)
        if args.command == "cue":
            from stewart.cli.cue import cue_command

            return cue_command(args)
    except SimulationError as exc:
        _error(_stopped(exc))
        return EXIT_STOPPED
    except (UnreachablePoseError, SingularityError) as exc:
        _error(f"unreachable pose: {exc}")
        return EXIT_UNREACHABLE
    except ParameterError as exc:  # includes ScenarioError and ScenarioNotFoundError
        _error(str(exc))
        return EXIT_USAGE
    except (StewartError, ImportError, OSError) as exc:
        _error(str(exc))
        return EXIT_FAILED
    parser.print_usage(sys.stderr)  # pragma: no cover - argparse refuses unknown commands
    return EXIT_USAGE


def _stopped(exc: SimulationError) -> str:
    when = f"t = {exc.time:.3f} s" if exc.time is not None else "an unknown time"
    leg = f", leg {exc.leg}" if exc.leg is not None else ""
    return f"run stopped at {when}{leg}: {exc.reason or exc}"


def _list() -> int:
    from stewart.scenarios import list_builtin, load_scenario

    names = list_builtin()
    width = max(len(n) for n in names)
    for name in names:
        print(f"{name:<{width}}  {load_scenario(name).description}")
    return EXIT_OK


def _run(args: argparse.Namespace) -> int:
    from stewart._progress import Progress
    from stewart.scenarios import load_scenario

    scenario = load_scenario(args.scenario)
    out: Path = args.out if args.out is not None else Path("out") / scenario.name
    steps = 2 + (6 if args.plot else 0) + (1 if args.animate else 0)
    t0 = time.perf_counter()
    with Progress(steps, enabled=False if args.no_progress else None) as bar:
        bar.start(f"run {scenario.name}")
        try:
            result = scenario.run()
        except SimulationError as exc:
            partial = getattr(exc, "result", None)
            if partial is not None:
                out.mkdir(parents=True, exist_ok=True)
                partial.save(out / "result.npz")
                partial.to_csv(out / "result.csv")
                exc.reason = f"{exc.reason}; partial result in {out}"
            raise
        elapsed = time.perf_counter() - t0
        bar.advance()
        bar.start("write result")
        out.mkdir(parents=True, exist_ok=True)
        written = [result.save(out / "result.npz"), result.to_csv(out / "result.csv")]
        bar.advance()
        if args.plot or args.animate:
            written += _plots(scenario, result, out, bar, args.plot, args.animate)
        if args.rerun is not None:
            from stewart.figures.viewer import log_result

            args.rerun.parent.mkdir(parents=True, exist_ok=True)
            log_result(result, scenario.platform, path=args.rerun).disconnect()
            written.append(args.rerun)
    checks = scenario.check(result)
    failed = [c for c in checks if not c.passed]
    f = result.arrays["force"]
    print(
        f"{scenario.name}: {result.status} {result.arrays['time'][-1]:.3f} s "
        f"({len(result)} ticks) in {elapsed:.2f} s; max |e| {result.max_abs_error():.3g} m; "
        f"forces {f.min():.2f} to {f.max():.2f} N; "
        f"checks {len(checks) - len(failed)}/{len(checks)} met; "
        f"wrote {len(written)} files to {out}"
    )
    for check in failed:
        _error(f"{scenario.name}: expectation not met: {check}")
    return EXIT_FAILED if failed else EXIT_OK


def _plots(
    scenario: Scenario,
    result: SimulationResult,
    out: Path,
    bar: Progress,
    plot: bool,
    animate: bool,
) -> list[Path]:
    from stewart.figures import plotting as pl

    written: list[Path] = []
    if plot:
        jobs: list[tuple[str, Callable[[Path], object]]] = [
            ("leg_lengths.png", lambda p: pl.leg_lengths(result, p)),
            ("leg_speeds.png", lambda p: pl.leg_speeds(result, p)),
            ("tracking_errors.png", lambda p: pl.tracking_errors(result, p)),
            ("actuator_forces.png", lambda p: pl.actuator_forces(result, p)),
            ("lyapunov_energy.png", lambda p: pl.lyapunov_energy(result, p)),
            ("platform.png", lambda p: pl.platform_drawing(result, scenario.platform, p)),
        ]
        for name, job in jobs:
            bar.start(name)
            job(out / name)  # each returns its Figure and writes the file
            written.append(out / name)
            bar.advance()
    if animate:
        if pl.animation_writer() is None:
            _notice("animation skipped: neither pillow (GIF) nor ffmpeg (MP4) is available")
        else:
            bar.start("animation")
            written.append(pl.animation(result, scenario.platform, out / "animation.gif"))
            bar.advance()
    return written


def _report(args: argparse.Namespace) -> int:
    from stewart.report.document import write_report

    t0 = time.perf_counter()
    report = write_report(
        args.out,
        figures=not args.no_figures,
        animation=not args.no_animation,
        progress=False if args.no_progress else None,
        say=_notice,
    )
    failed = [(name, c) for name, run in report.runs.items() for c in run.checks if not c.passed]
    print(
        f"wrote {report.path} ({len(report.figures)} figures) in "
        f"{time.perf_counter() - t0:.1f} s; scenario checks: "
        + ("all met" if not failed else f"{len(failed)} not met")
    )
    for name, check in failed:
        _error(f"{name}: expectation not met: {check}")
    return EXIT_FAILED if failed else EXIT_OK


def _workspace(args: argparse.Namespace) -> int:
    from stewart.report.workspace import write_workspace
    from stewart.scenarios import load_target

    platform, name, scenario = load_target(args.target)
    kappa_max = args.kappa_max
    if kappa_max is None:
        kappa_max = scenario.kappa_max if scenario is not None else 1e3
    if args.resolution < 5:
        _error(f"--resolution {args.resolution} must be at least 5")
        return EXIT_USAGE
    out: Path = args.out if args.out is not None else Path("out") / f"workspace_{name}"
    t0 = time.perf_counter()
    summary = write_workspace(
        platform,
        out,
        kappa_max=kappa_max,
        resolution=args.resolution,
        figures=not args.no_figures,
    )
    tr = summary["travel"]
    vol = summary["volume"]
    print(
        f"{name}: travel x {tr.negative[0] * 1e3:.1f}/+{tr.positive[0] * 1e3:.1f} mm, "
        f"z {tr.negative[2] * 1e3:.1f}/+{tr.positive[2] * 1e3:.1f} mm; volume "
        f"{vol.volume * 1e6:.1f} ± {vol.std_error * 1e6:.1f} cm³; wrote "
        f"{len(summary['files'])} files to {out} in {time.perf_counter() - t0:.1f} s"
    )
    if scenario is not None:
        check = platform.check_trajectory(
            scenario.trajectory, scenario.duration, rate=scenario.control_rate, kappa_max=kappa_max
        )
        print(f"{name}: reference: {check.describe(platform)}")
    return EXIT_OK


def _linearize(args: argparse.Namespace) -> int:
    import numpy as np

    from stewart.report import linearize as lr
    from stewart.scenarios import load_scenario

    scenario = load_scenario(args.scenario)
    analysis = lr.for_scenario(scenario, args.pose, command_delay=args.command_delay)
    pose = analysis.pose
    out: Path = args.out if args.out is not None else Path("out") / f"{scenario.name}_linear"
    written = lr.write(analysis, scenario.platform, out, figures=not args.no_figures)
    low = analysis.modes[0]
    print(
        f"{scenario.name}: {len(analysis.closed_loop.states)} states at pose "
        f"{np.array2string(pose, precision=4)}; lowest mode {low.frequency:.3g} Hz "
        f"(damping {low.damping:.3f}); largest discrete pole "
        f"{np.abs(analysis.discrete.poles()).max():.6f}; wrote {len(written)} files to {out}"
    )
    return EXIT_OK


# ---------------------------------------------------------------------------------------------
# stewart sweep (docs/batch.md)


def _sweep_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    sweep = sub.add_parser(
        "sweep",
        help="run a sweep of a scenario (grid or Monte Carlo) and write its table and figures",
        description="Runs SCENARIO many times, varying KEY by SPEC: a,b,c or lo:hi:n (a grid) "
        "or uniform(lo,hi), normal(mean,sd), loguniform(lo,hi), choice(a,b) (drawn per "
        "sample; needs --samples). --perturb KEY=SPREAD draws platform parameters through "
        "Platform.perturbed (SPREAD: 0.1 is +-10 %, abs:0.5e-3 an absolute spread, "
        "add :normal for a normal draw). Writes sweep.csv (and sweep.parquet with pyarrow), "
        "stats.csv and figures.",
    )
    sweep.add_argument("scenario", metavar="SCENARIO|FILE", help="a built-in name or a .toml file")
    sweep.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY=SPEC",
        help="a varied key, e.g. controller.kp=1000:8000:8 (repeatable)",
    )
    sweep.add_argument(
        "--perturb",
        action="append",
        default=[],
        metavar="KEY=SPREAD",
        help="a platform parameter drawn by Platform.perturbed (repeatable)",
    )
    sweep.add_argument("--samples", type=int, default=None, help="Monte Carlo samples per point")
    sweep.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    sweep.add_argument(
        "--out", type=Path, default=None, help="output directory (default: out/<scenario>_sweep)"
    )
    sweep.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes (a local process pool); default: one process, all cores",
    )
    sweep.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a Dask scheduler address (needs stewart[distributed])",
    )
    sweep.add_argument(
        "--local-cluster",
        type=int,
        default=None,
        metavar="N",
        help="start a Dask LocalCluster of N worker processes on 127.0.0.1 "
        "(needs stewart[distributed])",
    )
    sweep.add_argument(
        "--model",
        choices=("plant", "nominal"),
        default="plant",
        help="the controller's model: the drawn plant (default) or the nominal",
    )
    sweep.add_argument("--no-figures", action="store_true", help="write no figures")
    sweep.add_argument(
        "--parquet",
        action="store_true",
        help="say so when sweep.parquet cannot be written (it is, whenever pyarrow is there)",
    )
    sweep.add_argument("--no-progress", action="store_true", help="draw no progress bar")


def _perturb_spec(items: list[str]) -> dict[str, object]:
    from stewart.errors import InputError

    spec: dict[str, object] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise InputError(f"invalid `--perturb {item}`: expected KEY=SPREAD")
        parts = text.split(":")
        dist = "uniform"
        if parts[-1] in ("uniform", "normal"):
            dist = parts.pop()
        kind = "relative"
        if parts and parts[0] in ("abs", "absolute", "rel", "relative"):
            kind = "absolute" if parts.pop(0).startswith("abs") else "relative"
        try:
            (size,) = (float(x) for x in parts)
        except ValueError:
            raise InputError(f"invalid `--perturb {item}`: {text!r} is not a spread") from None
        spec[key] = {kind: size, "distribution": dist}
    return spec


def _sweep(args: argparse.Namespace) -> int:
    from stewart.errors import InputError

    try:
        return _sweep_run(args)
    except InputError as exc:  # a bad --vary, --perturb or key: a usage error
        _error(str(exc))
        return EXIT_USAGE


def _has_pyarrow() -> bool:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def _sweep_run(args: argparse.Namespace) -> int:
    from stewart.errors import InputError
    from stewart.figures.sweep import write_figures
    from stewart.scenarios import load_scenario
    from stewart.sweep import parse_spec, sweep, sweep_stats

    scenario = load_scenario(args.scenario)
    vary: dict[str, object] = {}
    for item in args.vary:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise InputError(f"invalid `--vary {item}`: expected KEY=SPEC")
        vary[key] = parse_spec(key, text)
    perturb = _perturb_spec(args.perturb) or None
    if args.workers is not None and args.workers < 1:
        raise InputError(f"invalid `--workers`: {args.workers}; give at least 1")
    out: Path = args.out if args.out is not None else Path("out") / f"{scenario.name}_sweep"
    t0 = time.perf_counter()
    kwargs = dict(
        vary=vary,
        samples=args.samples,
        seed=args.seed,
        perturb=perturb,
        model=args.model,
        progress=False if args.no_progress else None,
    )
    if args.scheduler is not None and args.local_cluster is not None:
        raise InputError("give either `--scheduler` or `--local-cluster`, not both")
    if args.local_cluster is not None and args.local_cluster < 1:
        raise InputError(f"invalid `--local-cluster`: {args.local_cluster}; give at least 1")
    if args.scheduler is not None or args.local_cluster is not None:
        try:
            from distributed import Client
        except ImportError as exc:
            raise ImportError(
                "--scheduler and --local-cluster need dask.distributed: "
                "pip install 'stewart[distributed]'"
            ) from exc
        if args.local_cluster is not None:
            from stewart.sweep import local_cluster

            cluster = local_cluster(args.local_cluster)
            address = cluster
        else:
            cluster, address = None, args.scheduler
        try:
            with Client(address, timeout="30s") as client:  # type: ignore[no-untyped-call]
                table = sweep(scenario, executor=client.get_executor(), **kwargs)
        finally:
            if cluster is not None:
                cluster.close()
    elif args.workers is not None:
        import concurrent.futures as cf
        import multiprocessing as mp

        # spawn: never fork a process that has run thread pools
        context = mp.get_context("spawn")
        with cf.ProcessPoolExecutor(max_workers=args.workers, mp_context=context) as pool:
            table = sweep(scenario, executor=pool, **kwargs)
    else:
        table = sweep(scenario, **kwargs)
    elapsed = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "sweep.csv", out / "stats.csv"]
    table.to_csv(written[0])
    sweep_stats(table).to_csv(written[1])
    if _has_pyarrow():
        table.to_parquet(out / "sweep.parquet")
        written.append(out / "sweep.parquet")
    elif args.parquet:  # asked for: say why it is missing (otherwise the CSV is the table)
        _notice("sweep.parquet skipped: pyarrow is not installed (pip install pyarrow)")
    if not args.no_figures:
        try:
            written += write_figures(table, [k for k in table.columns if k in vary], out)
        except ImportError:
            _notice("figures skipped: matplotlib is not installed")
    counts = table["status"].value_counts().to_dict()
    summary = ", ".join(f"{n} {s}" for s, n in counts.items())
    worst = table["max_joint_error"].max()
    print(
        f"{scenario.name} sweep: {len(table)} runs in {elapsed:.2f} s ({summary}); "
        f"max |e| over runs {worst:.3g} m; wrote {len(written)} files to {out}"
    )
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
