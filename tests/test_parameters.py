"""The parameter file and dict of docs/parameters.md: round trips, defaults and refusals."""

from __future__ import annotations

import copy
import json
import math
import pickle
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import stewart
from _toml import tomllib

Platform = stewart.Platform

# The schema of docs/parameters.md, table by table.
SCHEMA = {
    "gravity": None,
    "geometry": {"base_joints", "platform_joints", "home_pose"},
    "platform": {"mass", "com", "inertia"},
    "legs": {
        "lower_mass",
        "lower_com",
        "lower_inertia",
        "upper_mass",
        "upper_com",
        "upper_inertia",
        "viscous_friction",
        "stroke",
        "coulomb_friction",
        "static_friction",
        "friction_velocity",
        "stribeck_velocity",
    },
    "actuator": {
        "kind",
        "armature_resistance",
        "armature_inductance",
        "torque_constant",
        "back_emf_constant",
        "rotor_inertia",
        "rotor_damping",
        "screw_lead",
        "max_voltage",
    },
}
# Keys written only when the platform has them (no end stops: leaving the stroke is an event).
OPTIONAL = {"legs": {"end_stop_stiffness", "end_stop_damping"}}
SHAPES = {
    ("gravity",): (3,),
    ("geometry", "base_joints"): (6, 3),
    ("geometry", "platform_joints"): (6, 3),
    ("geometry", "home_pose"): (6,),
    ("platform", "com"): (3,),
    ("platform", "inertia"): (3, 3),
    ("legs", "stroke"): (2,),
}

DEFAULT = Platform.default().to_dict()


def _rotated_joints(joints: list[list[float]], degrees: float, scale: float) -> list[list[float]]:
    a = math.radians(degrees)
    c, s = math.cos(a), math.sin(a)
    return [[scale * (c * x - s * y), scale * (s * x + c * y), z] for x, y, z in joints]


# A valid platform in which every value differs from the default.
CUSTOM = {
    "gravity": [0.1, -0.2, -9.7],
    "geometry": {
        "base_joints": _rotated_joints(DEFAULT["geometry"]["base_joints"], 3.0, 1.02),
        "platform_joints": _rotated_joints(DEFAULT["geometry"]["platform_joints"], -2.0, 0.98),
        "home_pose": [0.001, -0.002, 0.215, 0.01, -0.02, 0.03],
    },
    "platform": {
        "mass": 2.0,
        "com": [0.001, -0.002, 0.01],
        "inertia": [[3e-3, 1e-4, -2e-4], [1e-4, 2.5e-3, 5e-5], [-2e-4, 5e-5, 4.5e-3]],
    },
    "legs": {
        "lower_mass": 0.35,
        "lower_com": 0.06,
        "lower_inertia": 1.2e-4,
        "upper_mass": 0.12,
        "upper_com": 0.04,
        "upper_inertia": 3e-5,
        "viscous_friction": 0.5,
        "stroke": [0.17, 0.33],
        "coulomb_friction": 1.5,
        "static_friction": 2.5,
        "friction_velocity": 2e-3,
        "stribeck_velocity": 0.02,
        "end_stop_stiffness": 2e5,
        "end_stop_damping": 150.0,
    },
    "actuator": {
        "kind": "dc_motor_ball_screw",
        "armature_resistance": 1.2,
        "armature_inductance": 2e-3,
        "torque_constant": 0.06,
        "back_emf_constant": 0.055,
        "rotor_inertia": 2e-6,
        "rotor_damping": 3e-6,
        "screw_lead": 0.005,
        "max_voltage": 36.0,
    },
}


def toml_text(params: dict) -> str:
    """A TOML file with these keys (a minimal writer: numbers, strings, lists, one table level)."""

    def value(v: object) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            f = float(v)
            if math.isnan(f):
                return "nan"
            if math.isinf(f):
                return "inf" if f > 0 else "-inf"
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        raise TypeError(type(v))

    lines = [f"{k} = {value(v)}" for k, v in params.items() if not isinstance(v, dict)]
    for k, v in params.items():
        if isinstance(v, dict):
            lines.append(f"\n[{k}]")
            lines.extend(f"{kk} = {value(vv)}" for kk, vv in v.items())
    return "\n".join(lines) + "\n"


def leaf_paths(params: dict) -> list[tuple[str, ...]]:
    paths: list[tuple[str, ...]] = []
    for key, value in params.items():
        if isinstance(value, dict):
            paths.extend((key, inner) for inner in value)
        else:
            paths.append((key,))
    return paths


def get(params: dict, path: tuple[str, ...]) -> object:
    for key in path:
        params = params[key]
    return params


def with_value(params: dict, path: tuple[str, ...], value: object) -> dict:
    out = copy.deepcopy(params)
    target = out
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return out


def without(params: dict, path: tuple[str, ...]) -> dict:
    out = copy.deepcopy(params)
    target = out
    for key in path[:-1]:
        target = target[key]
    del target[path[-1]]
    return out


# --- round trips -----------------------------------------------------------------------------

PLATFORMS = {
    "default": Platform.default(),
    "ideal": Platform.default().with_ideal_actuators(),
    "massless_legs": Platform.default().with_massless_legs(),
    "custom": Platform.from_dict(CUSTOM),
}


@pytest.mark.parametrize("name", PLATFORMS)
def test_toml_file_round_trip_gives_an_equal_platform(name, tmp_path):
    platform = PLATFORMS[name]
    path = tmp_path / f"{name}.toml"
    platform.to_toml(path)
    back = Platform.from_toml(path)
    assert back == platform
    assert back.to_dict() == platform.to_dict()
    assert Platform.from_toml(str(path)) == platform
    assert Platform.from_toml_string(platform.to_toml_string()) == platform


@pytest.mark.parametrize("name", PLATFORMS)
def test_dict_round_trip_gives_an_equal_platform(name):
    platform = PLATFORMS[name]
    params = platform.to_dict()
    assert Platform.from_dict(params) == platform
    assert Platform.from_dict(params).to_dict() == params


def test_the_toml_text_holds_the_same_keys_and_values_as_the_dict():
    for platform in PLATFORMS.values():
        assert tomllib.loads(platform.to_toml_string()) == platform.to_dict()


def test_the_custom_platform_keeps_every_value_it_was_given():
    assert PLATFORMS["custom"].to_dict() == CUSTOM
    for path in leaf_paths(CUSTOM):
        if path != ("actuator", "kind") and path[-1] not in OPTIONAL.get(path[0], ()):
            assert get(CUSTOM, path) != get(DEFAULT, path), path


finite_scale = st.floats(0.5, 2.0)


@given(
    st.floats(0.1, 20.0),
    st.lists(st.floats(-0.01, 0.01), min_size=3, max_size=3),
    st.floats(0.0, 100.0),
    st.lists(st.floats(-20.0, 20.0), min_size=3, max_size=3),
    finite_scale,
    st.floats(1e-6, 1e-2),
)
def test_arbitrary_floats_survive_both_round_trips_bit_for_bit(
    mass, com, friction, gravity, inertia_scale, lead
):
    params = copy.deepcopy(CUSTOM)
    params["platform"]["mass"] = mass
    params["platform"]["com"] = com
    params["platform"]["inertia"] = (
        np.array(CUSTOM["platform"]["inertia"]) * inertia_scale
    ).tolist()
    params["legs"]["viscous_friction"] = friction
    params["gravity"] = gravity
    params["actuator"]["screw_lead"] = lead
    platform = Platform.from_dict(params)
    assert platform.to_dict() == params
    assert Platform.from_toml_string(platform.to_toml_string()) == platform


def test_pickling_a_platform_round_trips():
    for platform in PLATFORMS.values():
        assert pickle.loads(pickle.dumps(platform)) == platform
        assert copy.deepcopy(platform) == platform


def test_platforms_with_different_parameters_are_not_equal():
    assert PLATFORMS["default"] != PLATFORMS["ideal"]
    assert PLATFORMS["default"] != PLATFORMS["custom"]
    assert PLATFORMS["default"] != DEFAULT


# --- the schema ------------------------------------------------------------------------------


@pytest.mark.parametrize("name", PLATFORMS)
def test_to_dict_has_exactly_the_schema_of_model_md(name):
    params = PLATFORMS[name].to_dict()
    ideal = PLATFORMS[name].actuator_kind == "ideal"
    expected_tables = set(SCHEMA) - ({"actuator"} if ideal else set())
    assert set(params) == expected_tables
    for table, keys in SCHEMA.items():
        if keys is not None and table in params:
            assert set(params[table]) - OPTIONAL.get(table, set()) == keys, table
    for path, shape in SHAPES.items():
        assert np.shape(get(params, path)) == shape, path
    for path in leaf_paths(params):
        if path not in SHAPES and path != ("actuator", "kind"):
            assert isinstance(get(params, path), float), path


def test_ideal_actuators_write_no_actuator_table():
    ideal = PLATFORMS["ideal"]
    assert "actuator" not in ideal.to_dict()
    assert "[actuator]" not in ideal.to_toml_string()
    assert "[actuator]" in PLATFORMS["default"].to_toml_string()


def test_getters_report_the_parameters():
    custom = PLATFORMS["custom"]
    assert custom.stroke == tuple(CUSTOM["legs"]["stroke"])
    np.testing.assert_array_equal(custom.home_pose, CUSTOM["geometry"]["home_pose"])
    np.testing.assert_array_equal(custom.base_joints, CUSTOM["geometry"]["base_joints"])
    np.testing.assert_array_equal(custom.platform_joints, CUSTOM["geometry"]["platform_joints"])
    radius = np.linalg.norm(CUSTOM["geometry"]["platform_joints"], axis=1).mean()
    assert custom.platform_radius == pytest.approx(radius, rel=1e-14)
    assert custom.actuator_kind == "dc_motor_ball_screw"
    motor = CUSTOM["actuator"]
    ratio = 2 * math.pi / motor["screw_lead"]
    assert custom.reflected_inertia == pytest.approx(motor["rotor_inertia"] * ratio**2, rel=1e-14)
    # docs/equations.md §3.3: J_r = 2.467 kg per leg for the example numbers of docs/parameters.md.
    assert PLATFORMS["default"].reflected_inertia == pytest.approx(2.467, abs=5e-4)
    assert PLATFORMS["ideal"].actuator_kind == "ideal"
    assert PLATFORMS["ideal"].reflected_inertia == 0.0


def test_with_ideal_actuators_and_with_massless_legs_change_only_what_they_say():
    custom = PLATFORMS["custom"]
    assert custom.with_ideal_actuators().to_dict() == without(CUSTOM, ("actuator",))
    legs = {"lower_mass": 0.0, "upper_mass": 0.0, "lower_inertia": 0.0, "upper_inertia": 0.0}
    expected = copy.deepcopy(CUSTOM)
    expected["legs"].update(legs)
    assert custom.with_massless_legs().to_dict() == expected


# --- defaults --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "path", leaf_paths(CUSTOM) + [(table,) for table in SCHEMA if table != "gravity"], ids=str
)
def test_a_missing_key_takes_its_default_and_the_others_are_kept(path):
    if path == ("legs", "end_stop_stiffness"):
        # A damping without a stiffness is refused: the stiffness is what turns end stops on.
        with pytest.raises(stewart.ParameterError, match=_message_names("legs.end_stop_damping")):
            Platform.from_dict(without(CUSTOM, path))
        return
    if path in (("platform", "inertia"), ("legs", "lower_inertia"), ("legs", "upper_inertia")):
        # A changed mass without its inertia is allowed, with a warning.
        with pytest.warns(stewart.ParameterWarning, match=re.escape(".".join(path))):
            platform = Platform.from_dict(without(CUSTOM, path))
        with pytest.warns(stewart.ParameterWarning, match=re.escape(".".join(path))):
            from_toml = Platform.from_toml_string(toml_text(without(CUSTOM, path)))
        assert from_toml == platform
        assert platform.to_dict() == with_value(CUSTOM, path, get(DEFAULT, path))
        return
    platform = Platform.from_dict(without(CUSTOM, path))
    if path == ("legs", "static_friction"):
        # Without its key the static level is the Coulomb level (no Stribeck term).
        expected = with_value(CUSTOM, path, CUSTOM["legs"]["coulomb_friction"])
    elif path == ("legs", "end_stop_damping"):
        expected = with_value(CUSTOM, path, 0.0)
    elif path == ("actuator",):
        expected = without(CUSTOM, path)  # no actuator table: ideal force actuators
    elif path == ("actuator", "kind"):
        expected = CUSTOM  # the kind defaults to the DC motor and ball screw
    else:
        expected = with_value(CUSTOM, path, get(DEFAULT, path))
    assert platform.to_dict() == expected
    assert Platform.from_toml_string(toml_text(without(CUSTOM, path))) == platform


def test_an_empty_file_or_dict_is_the_default_platform_with_ideal_actuators():
    ideal = PLATFORMS["ideal"]
    assert Platform.from_dict({}) == ideal
    assert Platform.from_toml_string("") == ideal
    assert Platform.from_dict({"actuator": {"kind": "ideal"}}) == ideal
    assert Platform.from_toml_string('[actuator]\nkind = "ideal"\n') == ideal
    assert Platform.from_dict({"actuator": {"kind": "dc_motor_ball_screw"}}) == PLATFORMS["default"]


def test_integers_are_accepted_where_numbers_are_expected():
    params = {"platform": {"mass": 2, "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}
    params["gravity"] = [0, 0, -10]
    platform = Platform.from_dict(params)
    assert platform.to_dict()["platform"]["mass"] == 2.0
    assert platform.to_dict()["gravity"] == [0.0, 0.0, -10.0]
    assert Platform.from_toml_string(toml_text(params)) == platform


def test_numpy_arrays_and_scalars_are_accepted_in_from_dict():
    def as_numpy(value: object) -> object:
        if isinstance(value, dict):
            return {k: as_numpy(v) for k, v in value.items()}
        if isinstance(value, list):
            return np.array(value)
        if isinstance(value, float):
            return np.float64(value)
        return value

    params = as_numpy(CUSTOM)
    assert isinstance(params["geometry"]["base_joints"], np.ndarray)
    assert Platform.from_dict(params) == PLATFORMS["custom"]
    mixed = {
        "platform": {
            "mass": np.float32(2.5),
            "com": np.zeros(3, dtype=np.float32),
            "inertia": np.eye(3, dtype=np.float32),
        }
    }
    assert Platform.from_dict(mixed).to_dict()["platform"]["mass"] == 2.5
    assert Platform.from_dict({"legs": {"stroke": np.array([0.1, 1])}}).stroke == (0.1, 1.0)


# --- refusals --------------------------------------------------------------------------------

_B = DEFAULT["geometry"]["base_joints"]
_PJ = DEFAULT["geometry"]["platform_joints"]

# (id, path of the value changed, the bad value, the key the error must name)
REFUSALS = [
    # unknown keys, at the top level and in each table
    ("unknown top-level key", ("bogus",), 1.0, "bogus"),
    ("unknown geometry key", ("geometry", "bogus"), 1.0, "geometry.bogus"),
    ("unknown platform key", ("platform", "bogus"), 1.0, "platform.bogus"),
    ("unknown legs key", ("legs", "bogus"), 1.0, "legs.bogus"),
    ("unknown actuator key", ("actuator", "bogus"), 1.0, "actuator.bogus"),
    # wrong shapes
    ("gravity of two", ("gravity",), [0.0, -9.81], "gravity"),
    ("gravity of four", ("gravity",), [0.0, 0.0, -9.81, 0.0], "gravity"),
    ("gravity a number", ("gravity",), -9.81, "gravity"),
    ("five base joints", ("geometry", "base_joints"), _B[:5], "geometry.base_joints"),
    (
        "seven platform joints",
        ("geometry", "platform_joints"),
        _PJ + [[0, 0, 0]],
        "geometry.platform_joints",
    ),
    ("base joint of two", ("geometry", "base_joints"), [r[:2] for r in _B], "geometry.base_joints"),
    (
        "home pose of five",
        ("geometry", "home_pose"),
        [0.0, 0.0, 0.21, 0.0, 0.0],
        "geometry.home_pose",
    ),
    ("com of two", ("platform", "com"), [0.0, 0.0], "platform.com"),
    ("inertia 2x2", ("platform", "inertia"), [[1e-3, 0.0], [0.0, 1e-3]], "platform.inertia"),
    (
        "inertia a row short",
        ("platform", "inertia"),
        [[1e-3, 0, 0], [0, 1e-3], [0, 0, 1e-3]],
        "platform.inertia",
    ),
    ("mass a list", ("platform", "mass"), [1.5], "platform.mass"),
    ("stroke of one", ("legs", "stroke"), [0.18], "legs.stroke"),
    ("stroke of three", ("legs", "stroke"), [0.18, 0.25, 0.32], "legs.stroke"),
    ("legs a number", ("legs",), 3.0, "legs"),
    ("geometry a list", ("geometry",), [1.0, 2.0], "geometry"),
    ("mass a string", ("platform", "mass"), "heavy", "platform.mass"),
    ("mass a boolean", ("platform", "mass"), True, "platform.mass"),
    # impossible masses and inertias
    ("negative mass", ("platform", "mass"), -1.5, "platform.mass"),
    ("zero platform mass", ("platform", "mass"), 0.0, "platform.mass"),
    ("negative lower mass", ("legs", "lower_mass"), -0.1, "legs.lower_mass"),
    ("negative upper mass", ("legs", "upper_mass"), -0.1, "legs.upper_mass"),
    ("negative lower inertia", ("legs", "lower_inertia"), -1e-5, "legs.lower_inertia"),
    ("negative upper inertia", ("legs", "upper_inertia"), -1e-5, "legs.upper_inertia"),
    ("negative friction", ("legs", "viscous_friction"), -1.0, "legs.viscous_friction"),
    (
        "indefinite inertia",
        ("platform", "inertia"),
        [[1e-3, 0, 0], [0, -1e-3, 0], [0, 0, 1e-3]],
        "platform.inertia",
    ),
    ("zero inertia", ("platform", "inertia"), [[0.0] * 3] * 3, "platform.inertia"),
    (
        "asymmetric inertia",
        ("platform", "inertia"),
        [[1e-3, 5e-4, 0], [0, 1e-3, 0], [0, 0, 1e-3]],
        "platform.inertia",
    ),
    (
        "inertia against the triangle inequality",
        ("platform", "inertia"),
        [[1e-3, 0, 0], [0, 1e-3, 0], [0, 0, 3e-3]],
        "platform.inertia",
    ),
    # coincident joints
    (
        "all base joints at one point",
        ("geometry", "base_joints"),
        [_B[0]] * 6,
        "geometry.base_joints",
    ),
    (
        "two base joints coincide",
        ("geometry", "base_joints"),
        _B[:4] + [_B[1]] + _B[5:],
        "geometry.base_joints",
    ),
    (
        "two platform joints coincide",
        ("geometry", "platform_joints"),
        [_PJ[2]] + _PJ[1:],
        "geometry.platform_joints",
    ),
    # stroke
    ("L_min above L_max", ("legs", "stroke"), [0.32, 0.18], "legs.stroke"),
    ("L_min equal to L_max", ("legs", "stroke"), [0.25, 0.25], "legs.stroke"),
    ("negative L_min", ("legs", "stroke"), [-0.1, 0.32], "legs.stroke"),
    ("home outside the stroke", ("legs", "stroke"), [0.23, 0.32], "geometry.home_pose"),
    # actuator
    ("zero resistance", ("actuator", "armature_resistance"), 0.0, "actuator.armature_resistance"),
    (
        "negative inductance",
        ("actuator", "armature_inductance"),
        -1e-3,
        "actuator.armature_inductance",
    ),
    ("zero torque constant", ("actuator", "torque_constant"), 0.0, "actuator.torque_constant"),
    (
        "negative back-EMF constant",
        ("actuator", "back_emf_constant"),
        -0.05,
        "actuator.back_emf_constant",
    ),
    ("negative rotor inertia", ("actuator", "rotor_inertia"), -1e-6, "actuator.rotor_inertia"),
    ("negative rotor damping", ("actuator", "rotor_damping"), -1e-6, "actuator.rotor_damping"),
    ("zero screw lead", ("actuator", "screw_lead"), 0.0, "actuator.screw_lead"),
    ("negative max voltage", ("actuator", "max_voltage"), -24.0, "actuator.max_voltage"),
    ("unknown kind", ("actuator", "kind"), "hydraulic", "actuator.kind"),
    ("kind not a string", ("actuator", "kind"), 3.0, "actuator.kind"),
    ("ideal kind with motor values", ("actuator", "kind"), "ideal", "actuator"),
    # non-finite values
    ("NaN mass", ("platform", "mass"), math.nan, "platform.mass"),
    ("infinite mass", ("platform", "mass"), math.inf, "platform.mass"),
    ("NaN gravity", ("gravity",), [0.0, 0.0, math.nan], "gravity"),
    (
        "infinite base joint",
        ("geometry", "base_joints"),
        [_B[0]] * 2 + [[0.1, -math.inf, 0.0]] + _B[3:],
        "geometry.base_joints",
    ),
    (
        "NaN home pose",
        ("geometry", "home_pose"),
        [0.0, 0.0, math.nan, 0.0, 0.0, 0.0],
        "geometry.home_pose",
    ),
    ("NaN com", ("platform", "com"), [math.nan, 0.0, 0.0], "platform.com"),
    (
        "infinite inertia",
        ("platform", "inertia"),
        [[math.inf, 0, 0], [0, 1e-3, 0], [0, 0, 1e-3]],
        "platform.inertia",
    ),
    ("infinite L_max", ("legs", "stroke"), [0.18, math.inf], "legs.stroke"),
    ("NaN friction", ("legs", "viscous_friction"), math.nan, "legs.viscous_friction"),
    ("infinite max voltage", ("actuator", "max_voltage"), math.inf, "actuator.max_voltage"),
    ("NaN screw lead", ("actuator", "screw_lead"), math.nan, "actuator.screw_lead"),
    # dry friction and end stops
    ("negative Coulomb level", ("legs", "coulomb_friction"), -1.0, "legs.coulomb_friction"),
    ("negative static level", ("legs", "static_friction"), -1.0, "legs.static_friction"),
    ("zero friction velocity", ("legs", "friction_velocity"), 0.0, "legs.friction_velocity"),
    ("NaN friction velocity", ("legs", "friction_velocity"), math.nan, "legs.friction_velocity"),
    ("negative Stribeck velocity", ("legs", "stribeck_velocity"), -1e-2, "legs.stribeck_velocity"),
    ("zero end-stop stiffness", ("legs", "end_stop_stiffness"), 0.0, "legs.end_stop_stiffness"),
    (
        "infinite end-stop stiffness",
        ("legs", "end_stop_stiffness"),
        math.inf,
        "legs.end_stop_stiffness",
    ),
    ("end-stop damping alone", ("legs", "end_stop_damping"), 10.0, "legs.end_stop_damping"),
]


def _message_names(key: str) -> str:
    return r"parameter `" + re.escape(key) + r"(`|\[)"


@pytest.mark.parametrize(("case", "path", "value", "key"), REFUSALS, ids=[r[0] for r in REFUSALS])
def test_a_bad_value_is_refused_by_from_dict_naming_its_key(case, path, value, key):
    with pytest.raises(stewart.ParameterError, match=_message_names(key)) as info:
        Platform.from_dict(with_value(DEFAULT, path, value))
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(("case", "path", "value", "key"), REFUSALS, ids=[r[0] for r in REFUSALS])
def test_a_bad_value_is_refused_by_from_toml_naming_its_key(case, path, value, key, tmp_path):
    text = toml_text(with_value(DEFAULT, path, value))
    with pytest.raises(stewart.ParameterError, match=_message_names(key)):
        Platform.from_toml_string(text)
    file = tmp_path / "bad.toml"
    file.write_text(text, encoding="utf-8")
    with pytest.raises(stewart.ParameterError, match=_message_names(key)) as info:
        Platform.from_toml(file)
    assert str(file) in str(info.value)


def test_a_malformed_file_is_refused():
    with pytest.raises(stewart.ParameterError, match="not valid TOML"):
        Platform.from_toml_string("[platform]\nmass = \n")


def test_a_missing_file_is_refused_naming_it(tmp_path):
    missing = tmp_path / "missing.toml"
    with pytest.raises(stewart.ParameterError, match=re.escape(str(missing))):
        Platform.from_toml(missing)


def test_from_dict_refuses_what_is_not_a_dict():
    for value in ([1.0], "gravity = [0, 0, -9.81]", None):
        with pytest.raises(stewart.ParameterError, match=r"\(root\)"):
            Platform.from_dict(value)


def test_writing_to_a_directory_that_does_not_exist_raises_a_stewart_error(tmp_path):
    with pytest.raises(stewart.StewartError, match="cannot write"):
        Platform.default().to_toml(tmp_path / "no" / "such" / "dir" / "p.toml")
