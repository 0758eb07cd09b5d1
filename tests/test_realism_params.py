"""A plant that is not the controller's model, on the parameter side: payloads, perturbed
platforms, the design builder, leg dry friction and end stops (docs/realism.md)."""

from __future__ import annotations

import copy
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stewart
from conftest import HOME

Platform = stewart.Platform
DEFAULT = Platform.default()
IDEAL = DEFAULT.with_ideal_actuators()

FRICTION = {"coulomb_friction": 2.0, "static_friction": 3.5, "friction_velocity": 2e-3}
FRICTION["stribeck_velocity"] = 1.5e-2
FRICTIONAL = Platform.from_dict({"legs": FRICTION})
STOPS = Platform.from_dict({"legs": {"end_stop_stiffness": 2e5, "end_stop_damping": 300.0}})


# --- payload -----------------------------------------------------------------------------------


def _point_cloud_inertia(masses: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Inertia of point masses about their own centre of mass: always a valid rigid body."""
    c = (masses[:, None] * points).sum(0) / masses.sum()
    d = points - c
    return sum(m * (r @ r * np.eye(3) - np.outer(r, r)) for m, r in zip(masses, d, strict=True))


def _combined(
    parts: list[tuple[float, np.ndarray, np.ndarray]],
) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre and inertia of rigid bodies (mass, centre, inertia about own centre)."""
    m = sum(p[0] for p in parts)
    c = sum(p[0] * p[1] for p in parts) / m
    inertia = np.zeros((3, 3))
    for mk, ck, ik in parts:
        d = ck - c
        inertia += ik + mk * (d @ d * np.eye(3) - np.outer(d, d))
    return m, c, inertia


payloads = st.tuples(
    st.floats(0.01, 20.0),
    st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=3),
    st.integers(0, 2**32 - 1),
)


def _payload(mass: float, com: list[float], seed: int) -> tuple[float, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    inertia = _point_cloud_inertia(rng.uniform(0.1, 1.0, 5), rng.normal(0, 0.03, (5, 3)))
    return mass, np.array(com), inertia * mass / 5.0


@settings(max_examples=40, deadline=None)
@given(payloads)
def test_a_payload_combines_with_the_platform_by_the_parallel_axis_theorem(payload):
    mass, com, inertia = _payload(*payload)
    base = Platform.from_dict(
        {
            "platform": {
                "mass": 1.8,
                "com": [0.004, -0.003, 0.012],
                "inertia": np.diag([3e-3, 2.6e-3, 4.8e-3]),
            }
        }
    )
    loaded = base.with_payload(mass, com, inertia).to_dict()["platform"]
    d = base.to_dict()["platform"]
    m, c, i = _combined(
        [(d["mass"], np.array(d["com"]), np.array(d["inertia"])), (mass, com, inertia)]
    )
    assert loaded["mass"] == pytest.approx(m, rel=1e-15)
    np.testing.assert_allclose(loaded["com"], c, rtol=0, atol=1e-15)
    np.testing.assert_allclose(loaded["inertia"], i, rtol=1e-12, atol=1e-18)
    assert np.array_equal(np.array(loaded["inertia"]), np.array(loaded["inertia"]).T)


@settings(max_examples=15, deadline=None)
@given(payloads)
def test_the_payload_typed_into_the_file_by_hand_gives_the_same_dynamics(payload):
    mass, com, inertia = _payload(*payload)
    loaded = DEFAULT.with_payload(mass, com, inertia)
    d = DEFAULT.to_dict()
    m, c, i = _combined(
        [
            (
                d["platform"]["mass"],
                np.array(d["platform"]["com"]),
                np.array(d["platform"]["inertia"]),
            ),
            (mass, com, inertia),
        ]
    )
    by_hand = copy.deepcopy(d)
    by_hand["platform"] = {"mass": m, "com": c.tolist(), "inertia": i.tolist()}
    by_hand = Platform.from_dict(by_hand)
    pose = HOME + np.array([0.01, -0.02, 0.03, 0.05, -0.04, 0.1])
    mx = loaded.mass_matrix(pose)
    np.testing.assert_allclose(
        mx, by_hand.mass_matrix(pose), rtol=1e-12, atol=1e-12 * abs(mx).max()
    )
    gx = loaded.gravity_wrench(pose)
    np.testing.assert_allclose(
        gx, by_hand.gravity_wrench(pose), rtol=1e-12, atol=1e-12 * abs(gx).max()
    )


def test_a_zero_payload_changes_nothing_bit_for_bit():
    for platform in (DEFAULT, Platform.from_dict({"platform": {"com": [0.01, 0.0, 0.02]}})):
        same = platform.with_payload(0.0)
        assert same == platform
        assert same.to_dict() == platform.to_dict()
        twist = np.array([0.05, -0.02, 0.03, 0.2, -0.1, 0.3])
        forces = np.full(6, 4.0)
        assert np.array_equal(same.mass_matrix(HOME), platform.mass_matrix(HOME))
        assert np.array_equal(
            same.forward_dynamics(HOME, twist, forces),
            platform.forward_dynamics(HOME, twist, forces),
        )
    assert DEFAULT.with_payload(0.0, [0.1, 0.2, 0.3], np.zeros((3, 3))) == DEFAULT


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"mass": -1.0}, "mass"),
        ({"mass": math.nan}, "mass"),
        ({"mass": 1.0, "com": [0.0, math.inf, 0.0]}, "com"),
        ({"mass": 1.0, "com": [0.0, 0.0]}, "com"),
        ({"mass": 1.0, "inertia": np.diag([1.0, 1.0, 3.0])}, "inertia"),
        ({"mass": 1.0, "inertia": np.diag([-1.0, 1.0, 1.0])}, "inertia"),
        ({"mass": 1.0, "inertia": [[1.0, 0.5, 0], [0, 1.0, 0], [0, 0, 1.0]]}, "inertia"),
        ({"mass": 1.0, "inertia": np.eye(2)}, "inertia"),
    ],
)
def test_a_bad_payload_is_refused_naming_the_argument(kwargs, name):
    with pytest.raises(stewart.InputError, match=f"`{name}`"):
        DEFAULT.with_payload(**kwargs)


# --- perturbed platforms -----------------------------------------------------------------------

SPEC = {
    "platform.mass": {"relative": 0.1},
    "legs.lower_mass": {"relative": 0.2, "distribution": "normal"},
    "geometry.base_joints": {"absolute": 5e-4},
    "platform.inertia": 0.05,
}


def test_the_same_seed_gives_the_same_platform_and_other_seeds_differ():
    a = DEFAULT.perturbed(11, SPEC)
    assert a == DEFAULT.perturbed(11, dict(reversed(list(SPEC.items()))))
    assert a.to_dict() == DEFAULT.perturbed(11, copy.deepcopy(SPEC)).to_dict()
    others = [DEFAULT.perturbed(s, SPEC).to_dict() for s in range(5)]
    assert all(o != a.to_dict() for o in others)
    assert all(o["platform"]["mass"] != others[0]["platform"]["mass"] for o in others[1:])
    # Unperturbed keys keep their nominal values exactly.
    assert a.to_dict()["legs"]["upper_mass"] == DEFAULT.to_dict()["legs"]["upper_mass"]
    assert (
        a.to_dict()["geometry"]["platform_joints"]
        == DEFAULT.to_dict()["geometry"]["platform_joints"]
    )


def test_spreads_are_respected_over_many_draws():
    nominal = DEFAULT.to_dict()
    spec = {
        "platform.mass": {"relative": 0.1},
        "legs.upper_mass": {"relative": 0.05, "distribution": "normal"},
        "geometry.base_joints": {"absolute": 5e-4},
    }
    draws = [DEFAULT.perturbed(seed, spec).to_dict() for seed in range(400)]
    mass = np.array([d["platform"]["mass"] for d in draws]) / nominal["platform"]["mass"] - 1
    assert np.all(np.abs(mass) <= 0.1) and mass.max() > 0.09 and mass.min() < -0.09
    assert abs(mass.std() - 0.1 / math.sqrt(3)) < 0.01  # uniform on ±0.1
    upper = np.array([d["legs"]["upper_mass"] for d in draws]) / nominal["legs"]["upper_mass"] - 1
    assert abs(upper.mean()) < 0.01 and abs(upper.std() - 0.05) < 0.006
    base = (
        np.array([d["geometry"]["base_joints"] for d in draws]) - nominal["geometry"]["base_joints"]
    )
    assert np.all(np.abs(base) <= 5e-4) and np.abs(base).max() > 4.9e-4
    # Each coordinate has its own draw.
    assert np.corrcoef(base[:, 0, 0], base[:, 0, 1])[0, 1] < 0.2


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**64 - 1))
def test_every_draw_is_a_valid_parameter_file(seed):
    wide = {
        "platform.mass": {"relative": 1.2},
        "platform.inertia": {"relative": 0.8, "distribution": "normal"},
        "legs.stroke": {"absolute": 0.03},
        "geometry.platform_joints": {"absolute": 5e-3, "distribution": "normal"},
        "actuator.screw_lead": 0.5,
    }
    p = DEFAULT.perturbed(seed, wide)
    d = p.to_dict()
    assert d["platform"]["mass"] > 0
    lo, hi = d["legs"]["stroke"]
    assert lo < 0.22 < hi  # the home pose stays inside the stroke
    inertia = np.array(d["platform"]["inertia"])
    assert np.array_equal(inertia, inertia.T)
    e = np.linalg.eigvalsh(inertia)
    assert e.min() > 0 and e.max() <= (e[0] + e[1]) * (1 + 1e-9)
    assert Platform.from_dict(d) == p


@pytest.mark.parametrize(
    ("spec", "pattern"),
    [
        ({"platform.weight": 0.1}, r'spec\["platform.weight"\].*unknown'),
        ({"actuator.kind": 0.1}, r'spec\["actuator.kind"\]'),
        ({"platform": 0.1}, r'spec\["platform"\]'),
        ({"platform.mass": -0.1}, r'spec\["platform.mass"\]'),
        ({"platform.mass": {"relative": 0.1, "absolute": 0.1}}, r'spec\["platform.mass"\]'),
        ({"platform.mass": {"relative": 0.1, "distribution": "cauchy"}}, "distribution"),
        ({"platform.mass": {"spread": 0.1}}, "spread"),
        ({"platform.mass": "wide"}, r'spec\["platform.mass"\]'),
        ({"legs.end_stop_stiffness": 0.1}, "no such parameter"),
    ],
)
def test_a_bad_spec_is_refused_naming_the_key(spec, pattern):
    with pytest.raises(stewart.InputError, match=pattern):
        DEFAULT.perturbed(0, spec)


def test_ideal_actuators_have_no_actuator_keys_to_perturb_and_seeds_are_checked():
    with pytest.raises(stewart.InputError, match="actuator.screw_lead"):
        IDEAL.perturbed(0, {"actuator.screw_lead": 0.1})
    for seed in (-1, 2**64, 1.5, True, "1"):
        with pytest.raises(stewart.InputError, match="seed"):
            DEFAULT.perturbed(seed, {})
    with pytest.raises(stewart.InputError, match="spec"):
        DEFAULT.perturbed(0, [("platform.mass", 0.1)])


def test_a_spread_no_draw_survives_is_refused_after_bounded_tries():
    # A stroke shifted by ±1 m (uniform): L_min < 0.22 < L_max almost never holds for both ends.
    tight = Platform.from_dict({"legs": {"stroke": [0.219, 0.221]}})
    with pytest.raises(stewart.ParameterError, match="none of 1000 draws"):
        tight.perturbed(0, {"legs.stroke": {"absolute": 1000.0}})


# --- dry friction ------------------------------------------------------------------------------


def _friction_law(qd: np.ndarray, fc: float, fs: float, vs: float, vst: float) -> np.ndarray:
    """The law of docs/realism.md, written again here."""
    return (fc + (fs - fc) * np.exp(-((qd / vst) ** 2))) * np.tanh(qd / vs)


rates = st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6).map(np.array)
levels = st.tuples(
    st.floats(0.0, 50.0), st.floats(0.0, 50.0), st.floats(1e-4, 1e-1), st.floats(1e-4, 1.0)
)


def _frictional(fc: float, extra: float, vs: float, vst: float) -> Platform:
    legs = {"coulomb_friction": fc, "static_friction": fc + extra}
    legs.update({"friction_velocity": vs, "stribeck_velocity": vst})
    return Platform.from_dict({"legs": legs})


@settings(max_examples=60, deadline=None)
@given(rates, levels)
def test_dry_friction_dissipates_is_odd_and_follows_the_law(qd, law):
    fc, extra, vs, vst = law
    p = _frictional(fc, extra, vs, vst)
    f = p.friction_forces(qd)
    assert qd @ f >= 0.0
    assert np.all(qd * f >= 0.0)
    np.testing.assert_array_equal(p.friction_forces(-qd), -f)
    np.testing.assert_allclose(
        f, _friction_law(qd, fc, fc + extra, vs, vst), rtol=1e-13, atol=1e-13
    )
    assert np.all(np.abs(f) <= fc + extra + 1e-12)


@settings(max_examples=40, deadline=None)
@given(rates.map(lambda v: v * 0.02), levels)
def test_the_friction_slopes_are_the_derivative_of_the_forces(qd, law):
    p = _frictional(*law)
    slopes = p.friction_slopes(qd)
    h = 1e-4 * min(law[2], law[3])
    fd = (p.friction_forces(qd + h) - p.friction_forces(qd - h)) / (2 * h)
    scale = (law[0] + law[1]) / min(law[2], law[3])
    np.testing.assert_allclose(slopes, fd, rtol=0, atol=1e-6 * scale + 1e-12)
    # The Jacobian is diagonal: moving one leg's rate moves only its own force.
    moved = qd.copy()
    moved[2] += 0.01
    changed = p.friction_forces(moved) != p.friction_forces(qd)
    assert not changed[[0, 1, 3, 4, 5]].any()
    # The largest slope is F_s / v_s, at rest.
    assert p.friction_slopes(np.zeros(6)) == pytest.approx(np.full(6, (law[0] + law[1]) / law[2]))


def test_friction_is_batched_and_zero_without_dry_friction():
    qd = np.random.default_rng(1).normal(0, 0.01, (7, 6))
    batch = FRICTIONAL.friction_forces(qd)
    assert batch.shape == (7, 6)
    np.testing.assert_array_equal(batch[3], FRICTIONAL.friction_forces(qd[3]))
    assert np.array_equal(DEFAULT.friction_forces(qd), np.zeros((7, 6)))
    assert DEFAULT.friction_substep_limit() is None
    with pytest.raises(stewart.InputError, match="qd"):
        FRICTIONAL.friction_forces(np.zeros(5))


def test_the_friction_substep_limit_is_two_m_eff_v_s_over_f_s():
    for platform in (FRICTIONAL, Platform.from_dict({**DEFAULT.to_dict(), "legs": FRICTION})):
        m_q = platform.joint_mass_matrix(platform.home_pose)
        m_eff = np.linalg.eigvalsh(m_q).min() + platform.reflected_inertia
        assert platform.effective_leg_mass() == pytest.approx(m_eff, rel=1e-12)
        expected = 2 * m_eff * FRICTION["friction_velocity"] / FRICTION["static_friction"]
        assert platform.friction_substep_limit() == pytest.approx(expected, rel=1e-12)


def test_a_substep_beyond_the_bounds_is_refused_naming_the_keys():
    limit = FRICTIONAL.friction_substep_limit()
    FRICTIONAL.check_substep(0.99 * limit)
    with pytest.raises(stewart.ParameterError, match="legs.friction_velocity") as info:
        FRICTIONAL.check_substep(1.01 * limit)
    assert "legs.static_friction" in str(info.value)
    stop_limit = STOPS.end_stop_substep_limit()
    STOPS.check_substep(0.99 * stop_limit)
    with pytest.raises(stewart.ParameterError, match="legs.end_stop_stiffness"):
        STOPS.check_substep(1.01 * stop_limit)
    DEFAULT.check_substep(1.0)
    with pytest.raises(stewart.InputError, match="substep"):
        DEFAULT.check_substep(-1e-3)


# --- end stops ---------------------------------------------------------------------------------

lengths = st.lists(st.floats(0.1, 0.4), min_size=6, max_size=6).map(np.array)


@settings(max_examples=60, deadline=None)
@given(lengths, rates)
def test_end_stops_act_only_outside_the_stroke_and_only_push_back(q, qd):
    lo, hi = STOPS.stroke
    e = STOPS.end_stop_forces(q, qd)
    inside = (q >= lo) & (q <= hi)
    assert np.all(e[inside] == 0.0)
    assert np.all(e[q > hi] <= 0.0) and np.all(e[q < lo] >= 0.0)
    # Where the stop presses, it is the spring and damper of the law.
    spring = np.where(q > hi, -2e5 * (q - hi), np.where(q < lo, -2e5 * (q - lo), 0.0)) - 300.0 * qd
    pressing = ~inside & (np.sign(spring) == np.where(q > hi, -1.0, 1.0))
    np.testing.assert_allclose(e[pressing], spring[pressing], rtol=1e-13)
    assert np.all(e[~inside & ~pressing] == 0.0)
    assert np.array_equal(DEFAULT.end_stop_forces(q, qd), np.zeros(6))


def test_end_stop_substep_limit_and_absence():
    assert DEFAULT.end_stop_substep_limit() is None
    m_eff = STOPS.effective_leg_mass()
    rate = math.sqrt(2e5 / m_eff)  # underdamped: 300² < 4 m k
    assert STOPS.end_stop_substep_limit() == pytest.approx(2 / rate, rel=1e-12)


# --- the parameter file ------------------------------------------------------------------------


def test_the_new_keys_round_trip_through_dict_and_toml(tmp_path):
    both = Platform.from_dict(
        {"legs": {**FRICTION, "end_stop_stiffness": 1e5, "end_stop_damping": 50.0}}
    )
    d = both.to_dict()
    assert {k: d["legs"][k] for k in FRICTION} == FRICTION
    assert (d["legs"]["end_stop_stiffness"], d["legs"]["end_stop_damping"]) == (1e5, 50.0)
    assert Platform.from_dict(d) == both
    both.to_toml(tmp_path / "p.toml")
    assert Platform.from_toml(tmp_path / "p.toml") == both
    assert Platform.from_toml_string(both.to_toml_string()).to_dict() == d
    # Without the keys: no dry friction and no end stops, today's behaviour.
    assert "end_stop_stiffness" not in DEFAULT.to_dict()["legs"]
    explicit = DEFAULT.to_dict()
    explicit["legs"].update(coulomb_friction=0.0, static_friction=0.0)
    assert Platform.from_dict(explicit) == DEFAULT


def test_static_below_coulomb_is_refused_naming_both_keys():
    with pytest.raises(stewart.ParameterError) as info:
        Platform.from_dict({"legs": {"coulomb_friction": 3.0, "static_friction": 2.0}})
    assert "legs.static_friction" in str(info.value) and "legs.coulomb_friction" in str(info.value)


def test_a_mass_without_its_inertia_warns_and_a_full_body_does_not(tmp_path):
    with pytest.warns(stewart.ParameterWarning, match="platform.inertia") as record:
        heavy = Platform.from_dict({"platform": {"mass": 50.0}})
    assert issubclass(record[0].category, stewart.StewartWarning)
    assert record[0].filename == __file__  # attributed to the caller
    assert heavy.to_dict()["platform"]["inertia"] == DEFAULT.to_dict()["platform"]["inertia"]
    (tmp_path / "p.toml").write_text("[legs]\nupper_mass = 0.5\n", encoding="utf-8")
    with pytest.warns(stewart.ParameterWarning, match="legs.upper_inertia") as record:
        Platform.from_toml(tmp_path / "p.toml")
    assert str(tmp_path / "p.toml") in str(record[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Platform.from_dict({"platform": {"mass": 50.0, "inertia": np.diag([0.1, 0.1, 0.2])}})
        Platform.from_dict({"platform": {"mass": 1.5}})  # the default mass: nothing changes
        Platform.from_dict(heavy.to_dict())
        Platform.build(platform_mass=50.0)


# --- the design builder ------------------------------------------------------------------------


def test_the_default_design_is_the_default_platform():
    built = Platform.build()
    d, b = DEFAULT.to_dict(), built.to_dict()
    np.testing.assert_allclose(
        b["geometry"]["base_joints"], d["geometry"]["base_joints"], atol=1e-15
    )
    np.testing.assert_allclose(
        b["geometry"]["platform_joints"], d["geometry"]["platform_joints"], atol=1e-15
    )
    for table in ("platform", "legs", "actuator"):
        assert b[table] == d[table], table
    assert Platform.build(actuator="ideal").actuator_kind == "ideal"


@settings(max_examples=30, deadline=None)
@given(
    st.floats(0.1, 0.5),
    st.floats(0.5, 1.0),
    st.floats(math.radians(3), math.radians(25)),
    st.floats(0.6, 1.4),
    st.floats(0.5, 50.0),
)
def test_a_built_platform_has_the_legs_and_bodies_it_was_asked_for(rb, ratio, ab, height, mass):
    rp = rb * ratio
    z = height * rb
    # A platform pair angle of 20°: the leg length follows; then ask for that length back.
    ap = math.radians(20)
    pa = Platform.build(
        base_radius=rb,
        platform_radius=rp,
        base_pair_angle=ab,
        platform_pair_angle=ap,
        home_height=z,
        platform_mass=mass,
        stroke=(0.5 * z, 3 * z + rb),
    )
    legs = pa.inverse_kinematics(pa.home_pose)
    assert np.ptp(legs) < 1e-12 * legs[0]
    base = pa.base_joints
    np.testing.assert_allclose(np.linalg.norm(base, axis=1), rb, rtol=1e-14)
    angles = np.degrees(np.arctan2(base[:, 1], base[:, 0])) % 360
    expected = np.array(
        [
            -ab,
            ab,
            2 * math.pi / 3 - ab,
            2 * math.pi / 3 + ab,
            4 * math.pi / 3 - ab,
            4 * math.pi / 3 + ab,
        ]
    )
    np.testing.assert_allclose(angles, np.degrees(expected) % 360, atol=1e-9)
    by_length = Platform.build(
        base_radius=rb,
        platform_radius=rp,
        base_pair_angle=ab,
        leg_length=legs[0],
        home_height=z,
        platform_mass=mass,
        stroke=(0.5 * z, 3 * z + rb),
    )
    np.testing.assert_allclose(by_length.platform_joints, pa.platform_joints, atol=1e-12 * rb)
    inertia = np.array(pa.to_dict()["platform"]["inertia"])
    np.testing.assert_allclose(
        np.diag(inertia), mass * rp**2 * np.array([0.25, 0.25, 0.5]), rtol=1e-14
    )


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"base_radius": 0.0}, "base_radius"),
        ({"platform_radius": -0.1}, "platform_radius"),
        ({"home_height": math.nan}, "home_height"),
        ({"base_pair_angle": math.radians(60)}, "base_pair_angle"),
        ({"platform_pair_angle": 0.0}, "platform_pair_angle"),
        ({"platform_pair_angle": 0.1, "leg_length": 0.22}, "leg_length"),
        ({"leg_length": 0.1}, "leg_length"),
        ({"platform_mass": 0.0}, "platform_mass"),
        ({"lower_mass": -1.0}, "lower_mass"),
        ({"upper_inertia": -1.0}, "upper_inertia"),
        ({"actuator": "hydraulic"}, "actuator"),
    ],
)
def test_a_bad_design_is_refused_naming_the_argument(kwargs, name):
    with pytest.raises(stewart.InputError, match=f"`{name}`"):
        Platform.build(**kwargs)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda p: p.with_payload("0.5"), "mass"),
        (lambda p: p.with_payload(True), "mass"),
        (lambda p: p.with_payload(float("nan")), "mass"),
        (lambda p: p.check_substep("1e-3"), "h"),
        (lambda p: stewart.Platform.build(platform_mass="50"), "platform_mass"),
        (lambda p: stewart.Platform.build(home_height=float("nan")), "home_height"),
        (lambda p: stewart.Platform.build(stroke=(0.18, "0.32")), "stroke"),
        (lambda p: stewart.Platform.build(stroke=(0.18,)), "stroke"),
    ],
)
def test_the_realism_calls_follow_the_input_rules(call, name):
    with pytest.raises(stewart.InputError, match=rf"`{name}`"):
        call(stewart.Platform.default())
