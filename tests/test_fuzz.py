"""Fuzzing the plant and the parameter parser.

A hypothesis state machine drives `Plant` through resets, steps with any command kind and
value (finite, huge, NaN, infinite, badly shaped), measurements and events, in any order: the
plant never panics, refuses bad commands with an `InputError` naming `command`, stops on
events with a `SimulationError` that leaves its last valid state, and keeps its clock on the
tick grid. The parameter parser gets generated TOML text and dicts, valid and broken: it
returns a platform or raises a `ParameterError` naming the key, never anything else.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

import stewart

DC = stewart.Platform.default()
IDEAL = DC.with_ideal_actuators()
HOME = DC.home_pose
DEFAULT = DC.to_dict()

# ---- the plant as a state machine ----------------------------------------------------------

magnitudes = st.sampled_from([0.0, 1e-3, 1.0, 5.0, 50.0, 1e3, 1e6, 1e300])
specials = st.sampled_from([math.nan, math.inf, -math.inf])


@st.composite
def commands(draw):
    """A command: mostly physical values, sometimes huge, non-finite or of the wrong shape."""
    kind = draw(st.integers(0, 9))
    if kind == 0:
        v = np.full(6, draw(magnitudes))
        v[draw(st.integers(0, 5))] = draw(specials)
        return v
    if kind == 1:
        return np.zeros(draw(st.sampled_from([0, 5, 7])))
    scale = draw(magnitudes)
    signs = draw(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
    return np.array(signs) * scale


class PlantMachine(RuleBasedStateMachine):
    @initialize(
        kind=st.sampled_from(["force", "current", "voltage"]),
        dc=st.booleans(),
        substeps=st.sampled_from([1, 2, 5]),
        rate=st.sampled_from([250.0, 1000.0]),
    )
    def build(self, kind, dc, substeps, rate):
        platform = DC if dc else IDEAL
        if kind != "force" and not dc:
            with pytest.raises(stewart.InputError, match="`command`"):
                stewart.Plant(platform, command=kind)
            platform, dc = DC, True
        self.dc = dc
        self.kind = kind
        self.period = 1.0 / rate
        self.plant = stewart.Plant(
            platform, command=kind, substeps=substeps, control_rate=rate, kappa_max=1e3
        )
        self.ticks = 0
        self.plant.reset()

    @rule(
        offset=st.lists(st.floats(-0.05, 0.05), min_size=6, max_size=6),
        speed=st.floats(0.0, 1.0),
    )
    def reset(self, offset, speed):
        pose = HOME + np.array(offset) * np.array([1, 1, 1, 4, 4, 4])
        twist = np.full(6, speed)
        try:
            m = self.plant.reset(pose, twist)
        except (stewart.UnreachablePoseError, stewart.SingularityError, stewart.SimulationError):
            return  # an unreachable pose: refused, and the plant keeps its old state
        assert m.time == 0.0
        self.ticks = 0

    @rule(command=commands())
    def step(self, command):
        before = self.plant.state
        try:
            m = self.plant.step(command)
        except stewart.InputError as e:
            assert "`command`" in str(e)
            bad = command.shape != (6,) or not np.isfinite(command).all()
            assert bad, f"a finite command {command} was refused: {e}"
            self.assert_unchanged(before)
            return
        except stewart.SimulationError as e:
            assert e.time is not None and math.isfinite(e.time)
            assert e.leg is None or 1 <= e.leg <= 6
            self.assert_unchanged(before)
            return
        assert command.shape == (6,) and np.isfinite(command).all()
        self.ticks += 1
        assert np.isfinite(m.q).all() and np.isfinite(m.qd).all()

    @rule()
    def measure(self):
        m = self.plant.measure()
        assert m.time == self.plant.time
        assert np.isfinite(m.q).all()

    def assert_unchanged(self, before):
        after = self.plant.state
        assert after.time == before.time
        np.testing.assert_array_equal(after.pose, before.pose)
        np.testing.assert_array_equal(after.twist, before.twist)

    @invariant()
    def on_the_tick_grid(self):
        if not hasattr(self, "plant"):
            return
        assert self.plant.time == pytest.approx(self.ticks * self.period, rel=1e-12, abs=1e-15)
        s = self.plant.state
        for name in ("pose", "twist", "current", "q", "qd"):
            assert np.isfinite(getattr(s, name)).all(), name

    @precondition(lambda self: hasattr(self, "plant"))
    @rule()
    def energy_is_finite(self):
        e = self.plant.energy()
        assert all(math.isfinite(v) for v in e.values())


PlantMachine.TestCase.settings = settings(
    max_examples=int(os.environ.get("STEWART_FUZZ_EXAMPLES", "25")),
    stateful_step_count=15,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
test_plant_state_machine = PlantMachine.TestCase


# ---- the parameter parser ------------------------------------------------------------------

ROOTS = set(DEFAULT)
KEY = re.compile(r"parameter `([^`]+)`")


def leaf_paths(d, prefix=()):
    """Paths to every number or list of numbers in the parameter dict."""
    for k, v in d.items():
        if isinstance(v, dict):
            yield from leaf_paths(v, (*prefix, k))
        elif k != "kind":
            yield (*prefix, k)


PATHS = sorted(leaf_paths(DEFAULT))

bad_values = st.one_of(
    st.sampled_from(["50", "", True, None, [], [1.0], [[1.0, 2.0]], {"x": 1}]),
    st.sampled_from([-1.0, 0.0, 1e300, -1e300, 1e-300]),
    st.floats(allow_nan=False, allow_infinity=False),
)


def set_path(d, path, value):
    for k in path[:-1]:
        d = d[k]
    if value is None:
        d.pop(path[-1], None)
    else:
        d[path[-1]] = value


@st.composite
def mutated_dicts(draw):
    """The default parameter dict with a few keys replaced, removed, or unknown ones added."""
    d = copy.deepcopy(DEFAULT)
    mutated = []
    for _ in range(draw(st.integers(0, 3))):
        action = draw(st.integers(0, 4))
        if action == 0:
            table = draw(st.sampled_from(sorted(k for k, v in d.items() if isinstance(v, dict))))
            name = draw(st.sampled_from(["masss", "Mass", "extra", "stroke_min"]))
            d[table][name] = 1.0
            mutated.append(f"{table}.{name}")
        elif action == 1 and draw(st.booleans()):
            d.pop(draw(st.sampled_from(sorted(d))), None)
        else:
            path = draw(st.sampled_from(PATHS))
            try:
                set_path(d, path, draw(bad_values))
            except (KeyError, TypeError):
                continue
            mutated.append(".".join(path))
    return d, mutated


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if math.isfinite(v) else ("nan" if math.isnan(v) else "inf")
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(d):
    """A small TOML writer for the parameter dict (tables one level deep)."""
    lines = [f"{k} = {toml_value(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f"{kk} = {toml_value(x)}" for kk, x in v.items() if x is not None]
    return "\n".join(lines) + "\n"


def check_refusal(err, given):
    """The refusal is a ParameterError naming a key of the schema, the file as a whole, or the
    unknown key that was given (a path in `given`, or a word of the text given)."""
    assert isinstance(err, stewart.ParameterError)
    m = KEY.search(str(err))
    assert m, f"no key named in: {err}"
    key = m.group(1)
    root = re.split(r"[.\[]", key)[0]
    last = re.split(r"[.\[]", key)[-1]
    known = key in ("(root)", "(file)") or root in ROOTS
    assert known or key in given or last in given, f"unknown key {key!r}: {err}"
    return key


#: Examples per parser fuzz (more with STEWART_FUZZ_EXAMPLES=2000 for a long run).
fuzz = settings(max_examples=int(os.environ.get("STEWART_FUZZ_EXAMPLES", "60")), deadline=None)


@fuzz
@given(mutated_dicts())
def test_parameter_dicts_parse_or_are_refused_naming_the_key(case):
    d, mutated = case
    try:
        p = stewart.Platform.from_dict(d)
    except stewart.StewartError as e:
        key = check_refusal(e, mutated)
        if len(mutated) == 1:
            # One broken key: the refusal names it, or a key it depends on.
            assert key.startswith(mutated[0].split(".")[0]) or key in (
                "geometry.home_pose",
                "legs.stroke",
            ), (key, mutated)
        return
    # Accepted: a valid platform that round trips.
    assert stewart.Platform.from_dict(p.to_dict()) == p


@fuzz
@given(mutated_dicts())
def test_generated_toml_files_parse_or_are_refused_naming_the_key(case):
    d, mutated = case
    try:
        text = to_toml(d)
    except TypeError:
        return
    try:
        p = stewart.Platform.from_toml_string(text)
    except stewart.StewartError as e:
        check_refusal(e, text)
        return
    assert stewart.Platform.from_toml_string(p.to_toml_string()) == p


@fuzz
@given(
    st.one_of(
        st.text(max_size=200),
        st.builds(
            lambda base, cut, junk: base[:cut] + junk + base[cut:],
            st.just(DC.to_toml_string()),
            st.integers(0, 2000),
            st.text(alphabet="[]{}=\"'.,#\n 0123456789abcxyz_-+einf", max_size=20),
        ),
    )
)
def test_arbitrary_text_never_crashes_the_parser(text):
    try:
        stewart.Platform.from_toml_string(text)
    except stewart.StewartError as e:
        check_refusal(e, text)
