"""Sweeps: many runs built from one base case by a grid over named values, Monte Carlo draws
(of gains, settings, platform parameters through ``Platform.perturbed``, seeds), or both, run
as core batches locally or on any ``concurrent.futures.Executor`` (a process pool, a Dask
cluster through ``distributed.Client(...).get_executor()``), collected as a pandas table of
the summary metrics (docs/batch.md)."""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import math
import pickle
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from stewart import _core
from stewart.batch import Case, simulate_batch
from stewart.errors import InputError, StewartError
from stewart.results import SUMMARY

__all__ = [
    "METRICS",
    "Distribution",
    "build_cases",
    "choice",
    "local_cluster",
    "loguniform",
    "normal",
    "parse_spec",
    "sweep",
    "sweep_stats",
    "uniform",
]

#: The summary metrics of a sweep's table, after the varied values and the status columns.
METRICS: tuple[str, ...] = tuple(SUMMARY)

#: Status columns of a sweep's table.
STATUS = ("status", "stop_time", "stop_leg", "stop_reason")

#: Keys of the case that a sweep can vary directly (besides ``controller.*``, ``sensors.*``,
#: ``disturbance.*``, ``platform.<file key>`` and ``payload.*``).
CASE_KEYS = ("duration", "control_rate", "substeps", "kappa_max", "current_bandwidth")
_SENSOR_KEYS = ("quantization", "length_noise", "rate_noise", "seed", "estimate_pose")
_PAYLOAD_KEYS = ("mass", "com", "inertia")


@dataclass(frozen=True)
class Distribution:
    """A distribution to draw one value per Monte Carlo sample from (see :func:`uniform`,
    :func:`normal`, :func:`loguniform`, :func:`choice`)."""

    kind: str
    args: tuple[Any, ...]

    def draw(self, rng: np.random.Generator) -> Any:
        if self.kind == "uniform":
            return float(rng.uniform(*self.args))
        if self.kind == "normal":
            return float(rng.normal(*self.args))
        if self.kind == "loguniform":
            lo, hi = self.args
            return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        values = self.args[0]
        return values[int(rng.integers(len(values)))]

    def __str__(self) -> str:
        if self.kind == "choice":
            return f"choice({','.join(map(str, self.args[0]))})"
        return f"{self.kind}({','.join(map(str, self.args))})"


def _finite(name: str, *xs: float) -> None:
    for x in xs:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise InputError(f"invalid `{name}`: {x!r} is not a finite number")


def local_cluster(n_workers: int) -> Any:
    """A Dask ``LocalCluster`` of ``n_workers`` single-threaded worker processes bound to
    127.0.0.1 only, without dashboards (needs ``stewart[distributed]``); close it, or use it
    as a context manager."""
    try:
        from distributed import LocalCluster
    except ImportError as exc:
        raise ImportError(
            "a local Dask cluster needs dask.distributed: pip install 'stewart[distributed]'"
        ) from exc
    return LocalCluster(  # type: ignore[no-untyped-call]
        n_workers=n_workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        worker_dashboard_address=None,
    )


def uniform(low: float, high: float) -> Distribution:
    """Uniform on ``[low, high)``."""
    _finite("uniform", low, high)
    if not high > low:
        raise InputError(f"invalid `uniform`: high {high} must exceed low {low}")
    return Distribution("uniform", (float(low), float(high)))


def normal(mean: float, sd: float) -> Distribution:
    """Normal with mean ``mean`` and standard deviation ``sd``."""
    _finite("normal", mean, sd)
    if sd < 0:
        raise InputError(f"invalid `normal`: standard deviation {sd} must not be negative")
    return Distribution("normal", (float(mean), float(sd)))


def loguniform(low: float, high: float) -> Distribution:
    """Log-uniform on ``[low, high)``, both positive (for gains over decades)."""
    _finite("loguniform", low, high)
    if not 0 < low < high:
        raise InputError(f"invalid `loguniform`: need 0 < low < high, got {low}, {high}")
    return Distribution("loguniform", (float(low), float(high)))


def choice(values: Sequence[Any]) -> Distribution:
    """One of ``values``, each equally likely."""
    values = list(values)
    if not values:
        raise InputError("invalid `choice`: no values")
    return Distribution("choice", (tuple(values),))


# ---------------------------------------------------------------------------------------------
# Building the cases


def _apply(case: Case, values: Mapping[str, Any]) -> Case:
    """``case`` with the varied values set (keys as in :func:`sweep`)."""
    changes: dict[str, Any] = {}
    platform_keys: dict[str, Any] = {}
    gains: dict[str, Any] = {}
    sensors: dict[str, Any] = {}
    payload: dict[str, Any] = {}
    disturbance: dict[str, Any] = {}
    for key, value in values.items():
        head, _, rest = key.partition(".")
        if key in CASE_KEYS:
            changes[key] = value
        elif head == "controller" and rest:
            gains[rest] = value
        elif head == "sensors" and rest in _SENSOR_KEYS:
            sensors[rest] = value
        elif head == "payload" and rest in _PAYLOAD_KEYS:
            payload[rest] = value
        elif head == "disturbance" and rest in ("time", "amplitude"):
            disturbance[rest] = value
        elif head == "platform" and rest:
            platform_keys[rest] = value
        elif key in ("seed", "perturb"):
            continue
        else:
            raise InputError(f"invalid `vary` key {key!r}: {_KEY_HELP}")
    if gains:
        c = case.controller
        kind = c.kind
        # Every parameter of the law as it is (an adaptive law's Γ and bounds too), the
        # varied ones replaced.
        current = c.params
        unknown = set(gains) - set(current)
        if unknown:
            raise InputError(
                f"invalid `vary` key 'controller.{unknown.pop()}': {kind} has parameters "
                + ", ".join(current)
            )
        current.update(gains)
        changes["controller"] = _core.Controller.build(kind, **current)
    if sensors:
        base = case.sensors
        kw = {k: getattr(base, k) for k in _SENSOR_KEYS} if base is not None else {}
        kw.update(sensors)
        if "seed" in kw:
            kw["seed"] = int(kw["seed"])
        changes["sensors"] = _core.Sensors(**kw)
    if disturbance:
        changes["disturbance"] = _core.Disturbance.step(
            float(disturbance.get("time", 0.0)), disturbance.get("amplitude", 1.0)
        )
    platform = case.platform
    if platform_keys:
        d = platform.to_dict()
        for key, value in platform_keys.items():
            node = d
            *path, leaf = key.split(".")
            for part in path:
                if not isinstance(node.get(part), dict):
                    raise InputError(
                        f"invalid `vary` key 'platform.{key}': the parameter file has no "
                        f"table {part!r} here"
                    )
                node = node[part]
            if leaf not in node:
                raise InputError(
                    f"invalid `vary` key 'platform.{key}': the parameter file has no key "
                    f"{leaf!r} in that table"
                )
            node[leaf] = np.asarray(value).tolist()
        platform = _core.Platform.from_dict(d)
    if "perturb" in values:
        seed, spec = values["perturb"]
        platform = platform.perturbed(int(seed), spec)
    if payload:
        if not hasattr(platform, "with_payload"):  # pragma: no cover - older core
            raise InputError("varying `payload.*` needs Platform.with_payload")
        platform = platform.with_payload(
            float(payload.get("mass", 0.0)), payload.get("com"), payload.get("inertia")
        )
    if platform is not case.platform:
        changes["platform"] = platform
    return case.replace(**changes) if changes else case


_KEY_HELP = (
    "expected one of "
    + ", ".join(CASE_KEYS)
    + ", controller.<gain> (kp, kd, lambda, ...)|force_limit, "
    "sensors." + "|".join(_SENSOR_KEYS) + ", disturbance.time|amplitude, "
    "payload.mass|com|inertia, platform.<parameter-file key> (e.g. platform.platform.mass)"
)


def _run_seed(seed: int, run: int) -> int:
    """The seed of Monte Carlo run ``run``: independent of chunking and of the machine."""
    return int(np.random.SeedSequence([seed, run]).generate_state(1, np.uint64)[0] >> 1)


def build_cases(
    base: Case,
    vary: Mapping[str, Any] | None = None,
    *,
    samples: int | None = None,
    seed: int = 0,
    perturb: Mapping[str, Any] | None = None,
    model: str = "plant",
) -> tuple[list[Case], list[dict[str, Any]]]:
    """The cases of :func:`sweep` and, for each, the varied values (its table columns)."""
    vary = dict(vary or {})
    grid: dict[str, list[Any]] = {}
    draws: dict[str, Distribution] = {}
    for key, spec in vary.items():
        if not isinstance(key, str):
            raise InputError(f"invalid `vary` key {key!r}: keys are strings")
        if isinstance(spec, Distribution):
            draws[key] = spec
        elif isinstance(spec, (str, bytes)) or not isinstance(spec, Iterable):
            raise InputError(
                f"invalid `vary[{key!r}]`: {spec!r}; give a list of values (a grid) or a "
                "distribution (uniform, normal, loguniform, choice)"
            )
        else:
            choices = list(spec)
            if not choices:
                raise InputError(f"invalid `vary[{key!r}]`: no values")
            grid[key] = choices
    if samples is not None and (
        isinstance(samples, bool) or not isinstance(samples, int) or samples < 1
    ):
        raise InputError(f"invalid `samples`: {samples!r}; give a positive integer")
    if (draws or perturb) and samples is None:
        first = next(iter(draws), "perturb")
        raise InputError(f"invalid `samples`: {first!r} is drawn, so give samples=N")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"invalid `seed`: {seed!r}; give a non-negative integer")
    if model not in ("plant", "nominal"):
        raise InputError(f"invalid `model`: {model!r}; expected 'plant' or 'nominal'")
    # Check every key once, on the base case, before building thousands of cases.
    probe = {k: v[0] for k, v in grid.items()}
    probe.update({k: d.draw(np.random.default_rng(0)) for k, d in draws.items()})
    _apply(base, probe)
    monte_carlo = samples is not None
    cases: list[Case] = []
    rows: list[dict[str, Any]] = []
    run = 0
    for point in itertools.product(*grid.values()):
        for _ in range(samples or 1):
            values: dict[str, Any] = dict(zip(grid, point, strict=True))
            row: dict[str, Any] = {"run": run}
            if monte_carlo:
                s = _run_seed(seed, run)
                rng = np.random.default_rng(s)
                row["seed"] = s
                for key in sorted(draws):
                    values[key] = draws[key].draw(rng)
                if base.sensors is not None and "sensors.seed" not in values:
                    values["sensors.seed"] = s
                if perturb:
                    values["perturb"] = (s, dict(perturb))
            row.update({k: v for k, v in values.items() if k != "perturb"})
            try:
                case = _apply(base, values)
            except StewartError as exc:
                shown = {k: v for k, v in values.items() if k != "perturb"}
                raise type(exc)(f"sweep run {run} {shown}: {exc}") from exc
            if model == "nominal":
                case = case.replace(model=base.platform)
            case = case.replace(record="summary", params={**base.params, **row})
            cases.append(case)
            rows.append(row)
            run += 1
    return cases, rows


# ---------------------------------------------------------------------------------------------
# Running


def _rows(results: Sequence[Any]) -> list[dict[str, Any]]:
    out = []
    for r in results:
        row = {
            "status": r.status,
            "stop_time": r.stop_time if r.stop_time is not None else math.nan,
            "stop_leg": r.stop_leg,
            "stop_reason": r.stop_reason,
        }
        row.update(r.summary)
        out.append(row)
    return out


def _run_chunk(blob: bytes, threads: int | None) -> list[dict[str, Any]]:
    """Runs a pickled list of cases as one core batch (in a worker); the summary rows."""
    cases = pickle.loads(blob)
    return _rows(simulate_batch(cases, threads=threads, progress=False))


def _failed_rows(n: int, reason: str) -> list[dict[str, Any]]:
    row: dict[str, Any] = {
        "status": "failed",
        "stop_time": math.nan,
        "stop_leg": None,
        "stop_reason": reason,
    }
    row.update(
        {
            k: (0 if k in ("ticks", "window_ticks", "end_stop_contacts") else math.nan)
            for k in METRICS
        }
    )
    return [dict(row) for _ in range(n)]


def _pickled_chunks(cases: Sequence[Case], size: int) -> list[tuple[int, int, bytes]]:
    chunks = []
    for start in range(0, len(cases), size):
        part = list(cases[start : start + size])
        try:
            blob = pickle.dumps(part, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:  # find the case that does not pickle
            for i, c in enumerate(part, start):
                try:
                    pickle.dumps(c, protocol=pickle.HIGHEST_PROTOCOL)
                except Exception as inner:
                    raise InputError(
                        f"invalid `cases[{i}]`: it cannot be pickled to send to the executor: "
                        f"{type(inner).__name__}: {inner}"
                    ) from inner
            raise InputError(f"the cases cannot be pickled: {exc}") from exc
        chunks.append((start, len(part), blob))
    return chunks


def sweep(
    base: Case | Any,
    vary: Mapping[str, Any] | None = None,
    *,
    samples: int | None = None,
    seed: int = 0,
    perturb: Mapping[str, Any] | None = None,
    model: str = "plant",
    executor: cf.Executor | None = None,
    chunk_size: int | None = None,
    threads: int | None = None,
    summary_window: tuple[float, float] | None = None,
    progress: bool | None = None,
    timeout: float | None = None,
) -> Any:
    """Runs a sweep of ``base`` (a :class:`~stewart.Case`, a scenario, or a scenario's name
    or file) and returns a pandas DataFrame: one row per run, in run order, with the run
    number, the varied values, the status columns and the summary metrics.

    ``vary`` maps keys to a list of values (a grid axis: the runs are the product of the
    axes, in order) or to a :class:`Distribution` drawn once per Monte Carlo sample. Keys:
    ``controller.kp`` (``kd``, ``lambda``, ``force_limit``), ``sensors.<key>``,
    ``disturbance.time`` and ``disturbance.amplitude`` (a step), ``payload.mass`` (``com``,
    ``inertia``, through ``Platform.with_payload``), ``platform.<parameter-file key>``
    (e.g. ``platform.platform.mass``), and the case's ``duration``, ``control_rate``,
    ``substeps``, ``kappa_max``, ``current_bandwidth``.

    With ``samples=N`` every grid point runs N Monte Carlo samples; each has its own seed
    (the ``seed`` column, derived from ``seed`` and the run number alone) for its draws, for
    ``Platform.perturbed(seed, perturb)`` when ``perturb`` (a spec of parameter-file keys)
    is given, and for the sensors' noise when the base case has sensors. The same arguments
    give the same table on any machine, executor or chunking. Platform changes apply in the
    order: ``platform.*`` keys, ``perturb``, payload. ``model="nominal"`` gives every run
    the base platform as the controller's model; ``"plant"`` (default) lets the controller
    know the drawn plant.

    Without ``executor`` all runs form one core batch on ``threads`` threads (default: all
    cores). With one, the cases are pickled in chunks of ``chunk_size`` (default: about 32
    chunks) — an unpicklable case is refused, naming it, before anything is sent — and each
    chunk runs as one core batch of ``threads`` threads (default 1) in a worker. A chunk
    whose worker fails gives its runs status ``"failed"`` with the error as ``stop_reason``,
    as do the chunks still unfinished ``timeout`` seconds after the first was sent.
    """
    import pandas as pd  # the table needs pandas (in the test and distributed extras)

    if not isinstance(base, Case):
        from stewart.scenarios import Scenario, load_scenario

        scenario = base if isinstance(base, Scenario) else load_scenario(base)
        base = Case.from_scenario(scenario)
    if summary_window is not None:
        base = base.replace(summary_window=summary_window)
    cases, params = build_cases(
        base, vary, samples=samples, seed=seed, perturb=perturb, model=model
    )
    if executor is None:
        rows = _rows(simulate_batch(cases, threads=threads, progress=progress))
    else:
        rows = _run_on(
            executor, cases, chunk_size, 1 if threads is None else threads, progress, timeout
        )
    table = pd.DataFrame([{**p, **r} for p, r in zip(params, rows, strict=True)])
    return table.set_index("run") if len(table) else table


def _run_on(
    executor: cf.Executor,
    cases: Sequence[Case],
    chunk_size: int | None,
    threads: int,
    progress: bool | None,
    timeout: float | None = None,
) -> list[dict[str, Any]]:
    if timeout is not None and not (isinstance(timeout, (int, float)) and timeout > 0):
        raise InputError(f"invalid `timeout`: {timeout!r}; give seconds > 0 or None")
    if chunk_size is None:
        chunk_size = max(1, math.ceil(len(cases) / 32))
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise InputError(f"invalid `chunk_size`: {chunk_size!r}; give a positive integer")
    chunks = _pickled_chunks(cases, chunk_size)  # everything pickles before anything is sent
    from stewart._progress import Progress

    rows: list[list[dict[str, Any]] | None] = [None] * len(chunks)
    with Progress(len(cases), enabled=progress) as bar:
        bar.start("runs")
        futures = {}
        for k, (start, n, blob) in enumerate(chunks):
            try:
                futures[executor.submit(_run_chunk, blob, threads)] = k
            except Exception as exc:
                rows[k] = _failed_rows(
                    n,
                    f"executor refused the chunk of runs {start}-"
                    f"{start + n - 1}: {type(exc).__name__}: {exc}",
                )
        try:
            for fut in cf.as_completed(futures, timeout=timeout):
                k = futures[fut]
                start, n, _ = chunks[k]
                try:
                    got = fut.result()
                    if len(got) != n:
                        raise RuntimeError(f"{len(got)} results for {n} runs")
                    rows[k] = got
                except Exception as exc:
                    rows[k] = _failed_rows(
                        n,
                        f"executor failed on the chunk of runs {start}-{start + n - 1}: "
                        f"{type(exc).__name__}: {exc}",
                    )
                bar.advance(n)
        except cf.TimeoutError:
            for fut, k in futures.items():
                if rows[k] is None:
                    fut.cancel()
                    start, n, _ = chunks[k]
                    rows[k] = _failed_rows(
                        n,
                        f"executor gave no result for the chunk of runs {start}-{start + n - 1} "
                        f"within {timeout} s",
                    )
    return [r for chunk in rows for r in (chunk or [])]


# ---------------------------------------------------------------------------------------------
# Summaries of a table


def sweep_stats(
    table: Any,
    metrics: Sequence[str] | None = None,
    *,
    quantiles: Sequence[float] = (0.05, 0.5, 0.95),
    by: str | Sequence[str] | None = None,
) -> Any:
    """Quantiles and failure counts of a sweep's table: one row per metric (per group of
    ``by`` columns, e.g. the grid's keys), with ``runs``, ``completed``, ``stopped`` (an
    event), ``failed`` (could not run, or interrupted), the quantiles ``q0.05`` ... of the
    metric over the runs that have it, and its ``max``."""
    import pandas as pd

    default = (
        "max_joint_error",
        "rms_joint_error",
        "max_position_error",
        "max_orientation_error",
        "max_force",
        "max_current",
        "max_voltage",
        "time_at_voltage_limit",
    )
    metrics = list(metrics or [m for m in default if m in table.columns])
    for m in metrics:
        if m not in table.columns:
            raise InputError(f"invalid `metrics`: {m!r} is not a column of the table")
    for q in quantiles:
        if not 0 <= q <= 1:
            raise InputError(f"invalid `quantiles`: {q} is not in [0, 1]")
    groups = [by] if isinstance(by, str) else list(by or [])

    def one(part: Any) -> list[dict[str, Any]]:
        status = part["status"]
        counts = {
            "runs": len(part),
            "completed": int((status == "completed").sum()),
            "stopped": int((status == "stopped").sum()),
            "failed": int((~status.isin(["completed", "stopped"])).sum()),
        }
        out = []
        for m in metrics:
            x = pd.to_numeric(part[m], errors="coerce").dropna()
            row: dict[str, Any] = {"metric": m, **counts}
            for q in quantiles:
                row[f"q{q:g}"] = float(x.quantile(q)) if len(x) else math.nan
            row["max"] = float(x.max()) if len(x) else math.nan
            out.append(row)
        return out

    if not groups:
        return pd.DataFrame(one(table)).set_index("metric")
    rows = []
    for key, part in table.groupby(groups, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        for r in one(part):
            rows.append({**dict(zip(groups, key, strict=True)), **r})
    return pd.DataFrame(rows).set_index([*groups, "metric"])


# ---------------------------------------------------------------------------------------------
# The command line's spec strings


def parse_spec(key: str, text: str) -> list[Any] | Distribution:
    """A ``--vary KEY=SPEC`` value: ``a,b,c`` (grid values), ``lo:hi:n`` (n grid values from lo
    to hi), ``uniform(lo,hi)``, ``normal(mean,sd)``, ``loguniform(lo,hi)`` or
    ``choice(a,b,...)`` (Monte Carlo draws)."""
    t = text.strip()

    def nums(s: str) -> list[float]:
        try:
            return [float(x) for x in s.split(",") if x.strip()]
        except ValueError:
            raise InputError(
                f"invalid `--vary {key}={text}`: {s!r} is not a list of numbers"
            ) from None

    for name, build in (("uniform", uniform), ("normal", normal), ("loguniform", loguniform)):
        if t.startswith(name + "(") and t.endswith(")"):
            args = nums(t[len(name) + 1 : -1])
            if len(args) != 2:
                raise InputError(f"invalid `--vary {key}={text}`: {name} takes two numbers")
            return build(*args)
    if t.startswith("choice(") and t.endswith(")"):
        return choice(nums(t[7:-1]))
    if t.count(":") == 2:
        lo, hi, n = t.split(":")
        try:
            count = int(n)
        except ValueError:
            raise InputError(f"invalid `--vary {key}={text}`: {n!r} is not a count") from None
        if count < 1:
            raise InputError(f"invalid `--vary {key}={text}`: the count must be at least 1")
        (a,), (b,) = nums(lo), nums(hi)
        return [float(x) for x in np.linspace(a, b, count)]
    values = nums(t)
    if not values:
        raise InputError(f"invalid `--vary {key}={text}`: no values")
    integer_keys = ("substeps", "sensors.seed")
    return [int(v) if key in integer_keys else v for v in values]


#: The unit of each varied key a scatter's axis names (a key not here is drawn without one).
KEY_UNITS: dict[str, str] = {
    "duration": "s",
    "control_rate": "Hz",
    "substeps": "per period",
    "kappa_max": "1",
    "current_bandwidth": "rad/s",
    "controller.kp": "N/m",
    "controller.kd": "N·s/m",
    "controller.lambda": "1/s",
    "controller.force_limit": "N",
    "sensors.quantization": "m",
    "sensors.length_noise": "m",
    "sensors.rate_noise": "m/s",
    "disturbance.time": "s",
    "disturbance.amplitude": "N",
    "payload.mass": "kg",
    "payload.com": "m",
    "payload.inertia": "kg·m²",
}


def key_label(key: str) -> str:
    """``key`` with its unit for an axis: ``controller.kp [N/m]``; a ``platform.*`` key takes
    the unit its name implies (``mass`` kg, ``inertia`` kg·m², lengths and radii m)."""
    unit = KEY_UNITS.get(key)
    if unit is None and key.startswith("platform."):
        leaf = key.rsplit(".", 1)[-1]
        if leaf.endswith("mass"):
            unit = "kg"
        elif "inertia" in leaf:
            unit = "kg·m²"
        elif leaf.endswith(("radius", "length", "height", "stroke")):
            unit = "m"
    return f"{key} [{unit}]" if unit else key
