"""The installed package imports, reports one version and exposes its exception tree."""

import pickle
from importlib.metadata import version
from pathlib import Path

import pytest

import stewart
import stewart._core
import stewart.cli
from _toml import tomllib

REPO = Path(__file__).resolve().parent.parent

BUILTIN_BASE = {
    stewart.ParameterError: ValueError,
    stewart.UnreachablePoseError: ValueError,
    stewart.SingularityError: ValueError,
    stewart.InputError: ValueError,
    stewart.ConvergenceError: RuntimeError,
    stewart.SimulationError: RuntimeError,
    stewart.RecordTooLargeError: MemoryError,
    stewart.CalibrationError: RuntimeError,
    stewart.UnobservableError: ValueError,
}


def test_the_extension_module_is_loaded_and_answers():
    assert stewart._core._ping() == "pong"


def test_the_version_is_the_cargo_workspace_version_everywhere():
    with open(REPO / "Cargo.toml", "rb") as f:
        cargo_version = tomllib.load(f)["workspace"]["package"]["version"]
    assert stewart.__version__ == cargo_version
    assert version("stewart") == cargo_version


@pytest.mark.parametrize("cls", sorted(BUILTIN_BASE, key=lambda c: c.__name__))
def test_each_error_is_a_stewart_error_and_its_builtin(cls):
    assert issubclass(cls, stewart.StewartError)
    assert issubclass(cls, BUILTIN_BASE[cls])
    assert cls.__doc__
    with pytest.raises(BUILTIN_BASE[cls], match="boom"):
        raise cls("boom")


def test_every_public_error_is_covered_above():
    public = {getattr(stewart.errors, name) for name in stewart.errors.__all__}
    warnings = {cls for cls in public if issubclass(cls, Warning)}
    assert public - warnings == set(BUILTIN_BASE) | {stewart.StewartError}
    assert warnings == {stewart.StewartWarning, stewart.ParameterWarning}
    assert all(issubclass(cls, stewart.StewartWarning) for cls in warnings)


def test_simulation_error_keeps_where_and_why_it_stopped_through_pickle():
    event = stewart.Event(
        kind="stroke_exceeded",
        time=1.25,
        message="leg 3 left its stroke [0.18, 0.32] m: length 0.330000 m",
        leg=3,
        length=0.33,
        limits=(0.18, 0.32),
    )
    err = stewart.SimulationError(
        "leg 3 hit its stroke limit", time=1.25, leg=3, reason="stroke", event=event
    )
    copy = pickle.loads(pickle.dumps(err))
    assert (str(copy), copy.time, copy.leg, copy.reason, copy.event) == (
        "leg 3 hit its stroke limit",
        1.25,
        3,
        "stroke",
        event,
    )
    assert stewart.Event.from_dict(event.to_dict()) == event


def test_the_named_defaults_are_the_defaults_of_the_signatures():
    # simulate, Case, Plant and the HIL server read their defaults from stewart.RunOptions.
    assert stewart.DEFAULT_KAPPA_MAX == 1e3
    assert stewart.DEFAULT_CONTROL_PERIOD == 1.0 / stewart.DEFAULT_CONTROL_RATE
    defaults = stewart.RunOptions()
    assert defaults.kappa_max == stewart.DEFAULT_KAPPA_MAX
    assert defaults.control_rate == stewart.DEFAULT_CONTROL_RATE
    ideal = stewart.Platform.default().with_ideal_actuators()
    assert stewart.Plant(ideal).substeps == stewart.DEFAULT_SUBSTEPS_IDEAL
    assert stewart.Plant(stewart.Platform.default()).substeps == stewart.DEFAULT_SUBSTEPS_DC_MOTOR
    assert stewart.Plant(ideal).control_rate == stewart.DEFAULT_CONTROL_RATE


def test_cli_prints_the_version(capsys):
    assert stewart.cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"stewart {stewart.__version__}"


def test_cli_rejects_an_unknown_option_with_exit_code_2(capsys):
    assert stewart.cli.main(["--no-such-option"]) == 2
    assert "usage: stewart" in capsys.readouterr().err


def test_the_documented_spellings_work_after_import_stewart_alone():
    import subprocess
    import sys

    code = (
        "import stewart\n"
        "d = stewart.sweep.uniform(1.0, 2.0)\n"
        "assert d == stewart.sweep.uniform(1.0, 2.0) and d.kind == 'uniform'\n"
        "assert stewart.sweep.normal and stewart.sweep.choice and stewart.sweep.loguniform\n"
        "assert stewart.sweep.sweep_stats is stewart.sweep_stats\n"
        "assert callable(stewart.sweep) and stewart.sweep.__name__ == 'sweep'\n"
        "assert stewart.scenarios.load_scenario('case1').name == 'case1'\n"
        "from stewart.sweep import uniform\n"
        "assert uniform is stewart.sweep.uniform\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
