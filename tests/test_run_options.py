"""stewart.RunOptions: one definition of the run options, read by every entry point.

Round trips (dict, TOML, pickle), the defaults from the core, bad values refused by name,
the stub's field list checked against the class, and every entry point (simulate, Case and
the batch, Plant, the HIL server, check_reference, scenarios) running a non-default option
bit for bit alike whether it is given by keyword or in a RunOptions.
"""

from __future__ import annotations

import ast
import math
import pickle
from pathlib import Path

import numpy as np
import pytest

import stewart
from stewart import hil
from stewart.workspace import check_reference

ROOT = Path(__file__).resolve().parent.parent
IDEAL = stewart.Platform.default().with_ideal_actuators()
KP, KD = 4000.0, 150.0

#: Options away from their defaults that change a run of Case 2 (rate, delay, sensors).
CHANGED = dict(
    control_rate=500.0,
    command_delay=1,
    kappa_max=800.0,
    sensors=stewart.Sensors(length_noise=1e-6, rate_noise=1e-4, seed=7),
)


def pdplus() -> stewart.Controller:
    return stewart.Controller.pd_plus(KP, KD)


def case2() -> stewart.Trajectory:
    return stewart.Trajectory.case2_printed(IDEAL.home_pose)


def same_arrays(a: stewart.SimulationResult, b: stewart.SimulationResult) -> bool:
    return a.arrays.keys() == b.arrays.keys() and all(
        np.array_equal(a.arrays[k], b.arrays[k], equal_nan=True) for k in a.arrays
    )


# ---------------------------------------------------------------------------------------------
# The one definition


def test_defaults_are_the_cores() -> None:
    o = stewart.RunOptions()
    assert o.kappa_max == stewart.DEFAULT_KAPPA_MAX
    assert o.control_rate == stewart.DEFAULT_CONTROL_RATE
    assert o.kappa_check_every == stewart.DEFAULT_KAPPA_CHECK_EVERY
    assert o.current_bandwidth == stewart.DEFAULT_CURRENT_BANDWIDTH
    assert o.substeps is None and o.model is None and o.record == "full"
    assert o == stewart.RunOptions.from_dict({})


def stub_fields() -> dict[str, ast.AnnAssign]:
    """The stub's `RunOptions` attributes, by name."""
    tree = ast.parse((ROOT / "python/stewart/_core.pyi").read_text())
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "RunOptions")
    return {
        n.target.id: n
        for n in cls.body
        if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
    }


def admits(annotation: ast.expr, v: object) -> bool:
    """Whether a value is of the stub's type, read by name (`float`, `int | None`,
    `tuple[float, ...]`, `Sensors`, ...)."""
    if isinstance(annotation, ast.BinOp) and isinstance(annotation.op, ast.BitOr):
        return admits(annotation.left, v) or admits(annotation.right, v)
    if isinstance(annotation, ast.Constant) and annotation.value is None:
        return v is None
    if isinstance(annotation, ast.Subscript):
        assert isinstance(annotation.value, ast.Name) and annotation.value.id == "tuple"
        args = annotation.slice.elts if isinstance(annotation.slice, ast.Tuple) else []
        if not isinstance(v, tuple):
            return False
        if len(args) == 2 and isinstance(args[1], ast.Constant) and args[1].value is ...:
            return all(admits(args[0], x) for x in v)
        return len(args) == len(v) and all(admits(a, x) for a, x in zip(args, v, strict=True))
    assert isinstance(annotation, ast.Name), ast.dump(annotation)
    name = annotation.id
    if name in ("float", "int", "str", "bool"):
        kind = {"float": float, "int": int, "str": str, "bool": bool}[name]
        return isinstance(v, kind) and (name == "bool" or not isinstance(v, bool))
    return isinstance(v, getattr(stewart, name))


def test_the_stub_is_the_cores_run_options() -> None:
    """The stub's hand-written `RunOptions` is a checked copy of the core's serde type: the
    same fields as its serde form (`RunOptions().to_dict()`), no default of its own (the
    defaults are the core's), and each type, read by name, that of the attribute's value at
    the defaults and away from them. scripts/architecture.py counts the stub's class as a
    checked copy, not a definition, because this test is here."""
    fields = stub_fields()
    serde = stewart.RunOptions().to_dict()
    assert sorted(fields) == sorted(stewart.RunOptions.fields()) == sorted(serde)
    assert all(n.value is None for n in fields.values()), "the stub writes no default"
    away = non_default().replace(mechanical_substeps=2)
    for name, node in fields.items():
        for o in (stewart.RunOptions(), away):
            v = getattr(o, name)
            assert admits(node.annotation, v), (name, ast.unparse(node.annotation), v)
    # The defaults the attributes show are the serde form's, read back.
    assert stewart.RunOptions.from_dict(serde) == stewart.RunOptions()


def non_default() -> stewart.RunOptions:
    model = stewart.Platform.default().to_dict()
    model["platform"]["mass"] = 1.1 * model["platform"]["mass"]
    return stewart.RunOptions(
        duration=0.25,
        control_rate=500,
        substeps=4,
        command="current",
        kappa_max=400.0,
        disturbance=stewart.Disturbance.step(0.1, 2.0),
        sensors=stewart.Sensors(length_noise=1e-6, seed=3),
        command_delay=2,
        motor_scheme="reference",
        initial_pose=IDEAL.home_pose + np.array([0.001, 0.0, 0.002, 0.01, 0.0, 0.0]),
        initial_twist=np.full(6, 0.01),
        model=stewart.Platform.from_dict(model),
        record="summary",
        record_every=5,
        summary_window=(0.1, 0.2),
    )


def test_round_trip_through_dict_toml_and_pickle() -> None:
    o = non_default()
    assert o != stewart.RunOptions()
    assert stewart.RunOptions.from_dict(o.to_dict()) == o
    assert stewart.RunOptions(**o.to_dict()) == o
    assert stewart.RunOptions.from_toml(o.to_toml()) == o
    assert pickle.loads(pickle.dumps(o)) == o
    # Reading an option gives what was set.
    assert o.control_rate == 500.0 and o.command == "current" and o.summary_window == (0.1, 0.2)
    assert isinstance(o.sensors, stewart.Sensors) and o.sensors.seed == 3
    assert isinstance(o.model, stewart.Platform) and o.model != IDEAL
    # A replace changes one option and keeps the rest; None is back to the default.
    r = o.replace(kappa_max=900.0)
    assert r.kappa_max == 900.0 and r.replace(kappa_max=o.kappa_max) == o
    assert o.replace(substeps=None).substeps is None
    # inf survives TOML (JSON has no infinity).
    inf = stewart.RunOptions(kappa_max=math.inf)
    assert stewart.RunOptions.from_toml(inf.to_toml()).kappa_max == math.inf


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("kappa_max", 0.5),
        ("kappa_max", "large"),
        ("control_rate", -1.0),
        ("control_rate", True),
        ("substeps", 0),
        ("substeps", 2.5),
        ("record", "some"),
        ("record_every", 0),
        ("motor_scheme", "euler"),
        ("integrator", "rk5"),
        ("command", "torque"),
        ("initial_pose", [0.0, 1.0]),
        ("initial_twist", [0.0, 1.0, 2.0, 3.0, 4.0, math.nan]),
        ("summary_window", (2.0, 1.0)),
        ("command_delay", -1),
        ("duration", 0.0005),
        ("model", "nominal"),
        ("kapa_max", 1e3),
        ("sensors", {"noise": 1.0}),
    ],
)
def test_a_bad_value_is_refused_naming_the_option(name: str, value: object) -> None:
    with pytest.raises(stewart.InputError, match=name):
        stewart.RunOptions(**{name: value})
    with pytest.raises(stewart.InputError, match=name):
        stewart.RunOptions().replace(**{name: value})
    args = (IDEAL, case2(), pdplus()) + (() if name == "duration" else (0.01,))
    with pytest.raises(stewart.InputError, match=name):
        stewart.simulate(*args, **{name: value})


def test_resolved_substeps_are_the_plants() -> None:
    for platform in (IDEAL, stewart.Platform.default()):
        for o in (stewart.RunOptions(), stewart.RunOptions(substeps=6)):
            assert o.resolved_substeps(platform) == stewart.Plant(platform, options=o).substeps


# ---------------------------------------------------------------------------------------------
# Every entry point reads the one definition


def test_simulate_runs_keywords_and_options_bit_for_bit() -> None:
    by_name = stewart.simulate(IDEAL, case2(), pdplus(), 0.2, **CHANGED)
    by_options = stewart.simulate(
        IDEAL, case2(), pdplus(), options=stewart.RunOptions(duration=0.2, **CHANGED)
    )
    on_top = stewart.simulate(IDEAL, case2(), pdplus(), 0.2, options=stewart.RunOptions(**CHANGED))
    assert same_arrays(by_name, by_options) and same_arrays(by_name, on_top)
    assert by_name.metadata == by_options.metadata
    assert by_name.metadata["control_rate"] == 500.0 and len(by_name) == 101
    default = stewart.simulate(IDEAL, case2(), pdplus(), 0.2)
    assert len(default) == 201  # the option was honoured


def test_case_and_batch_run_keywords_and_options_bit_for_bit() -> None:
    by_name = stewart.Case(IDEAL, case2(), pdplus(), 0.2, record="full", **CHANGED)
    by_options = stewart.Case(
        IDEAL, case2(), pdplus(), 0.2, options=stewart.RunOptions(record="full", **CHANGED)
    )
    assert by_name.options == by_options.options
    assert by_name.kappa_max == by_options.kappa_max == 800.0
    alone = stewart.simulate(IDEAL, case2(), pdplus(), 0.2, **CHANGED)
    for r in (by_name.run(), by_options.run()):
        assert same_arrays(r, alone)
    batch = stewart.simulate_batch([by_name, by_options], threads=2, progress=False)
    for r in batch:
        assert same_arrays(r, alone) and r.summary == alone.summary
    # A bad change is refused when the batch checks it, naming the case.
    with pytest.raises(stewart.InputError, match=r"cases\[1\]\.kappa_max"):
        stewart.simulate_batch([by_name, by_name.replace(kappa_max="x")], progress=False)
    assert pickle.loads(pickle.dumps(by_name)).options == by_name.options


def test_plant_reads_keywords_and_options_alike() -> None:
    kw = dict(CHANGED, substeps=3)
    a = stewart.Plant(IDEAL, **kw)
    b = stewart.Plant(IDEAL, options=stewart.RunOptions(**kw))
    assert a.options == b.options and a.control_rate == b.control_rate == 500.0
    assert a.substeps == b.substeps == 3
    u = IDEAL.gravity_forces(IDEAL.home_pose) if hasattr(IDEAL, "gravity_forces") else None
    ma, mb = a.reset(), b.reset()
    for k in range(20):
        cmd = np.full(6, 5.0 + k) if u is None else u + k
        ma, mb = a.step(cmd), b.step(cmd)
        assert np.array_equal(ma.q, mb.q) and np.array_equal(ma.qd, mb.qd)
    assert np.array_equal(a.state.pose, b.state.pose)
    assert a.time == pytest.approx(20 / 500.0)


def test_hil_server_reads_keywords_and_options_alike() -> None:
    p = stewart.Platform.default()
    traj = stewart.Trajectory.case2_printed()
    kw = dict(control_rate=500.0, kappa_max=800.0)
    ref = stewart.simulate(p, traj, pdplus(), 0.1, **kw)
    for server_kw in (kw, {"options": stewart.RunOptions(**kw)}):
        with hil.Server(p, trajectory=traj, duration=0.1, idle_timeout=5.0, **server_kw) as s:
            assert s.options.control_rate == 500.0 and s.options.kappa_max == 800.0
            with hil.Client(s.address, timeout=2.0) as client:
                client.run(p, traj, pdplus())
            assert s.wait(5.0)
        r = s.stop().result
        assert len(r) == len(ref) == 51
        for name in ("q", "qd", "force", "pose"):
            assert np.array_equal(r.arrays[name], ref.arrays[name]), name


def test_check_reference_reads_keywords_and_options_alike() -> None:
    a = check_reference(IDEAL, case2(), 0.2, control_rate=500.0)
    b = check_reference(IDEAL, case2(), options=stewart.RunOptions(duration=0.2, control_rate=500))
    assert (a.ok, a.ticks, a.rate, a.duration) == (b.ok, b.ticks, b.rate, b.duration)
    assert a.rate == 500.0 and a.min_relative_margin == b.min_relative_margin
    # A κ limit below the reference's κ: refused by name either way.
    for call in (
        lambda: check_reference(IDEAL, case2(), 0.2, kappa_max=1.5),
        lambda: check_reference(IDEAL, case2(), options=stewart.RunOptions(kappa_max=1.5)),
    ):
        with pytest.raises(stewart.SingularityError, match="kappa_max"):
            call()


def test_a_scenario_holds_its_run_options() -> None:
    s = stewart.scenarios.load_scenario("case2")
    assert isinstance(s.options, stewart.RunOptions)
    assert s.control_rate == s.options.control_rate and s.duration == s.options.duration
    case = stewart.Case.from_scenario(s)
    assert case.options == s.options.replace(record="summary")
