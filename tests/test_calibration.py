"""Kinematic calibration (docs/calibration.md): recovery of the 42 parameters, the analytic
Jacobian, standard errors that mean what they say, gauge freedoms, pose selection and refusals
of bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import stewart
from stewart import calibration as cal
from stewart.errors import CalibrationError, InputError, UnobservableError

pytest.importorskip("scipy")

NOMINAL = stewart.Platform.default()


def _truth(seed: int = 3) -> tuple[stewart.Platform, np.ndarray]:
    """A platform with every joint drawn ±0.5 mm per coordinate and leg offsets ±0.5 mm."""
    true = NOMINAL.perturbed(
        seed,
        {
            "geometry.base_joints": {"absolute": 0.5e-3},
            "geometry.platform_joints": {"absolute": 0.5e-3},
        },
    )
    offsets = np.random.default_rng(seed).uniform(-0.5e-3, 0.5e-3, 6)
    return true, offsets


POSES = cal.random_poses(NOMINAL, 300, seed=1)


@pytest.fixture(scope="module")
def selected() -> np.ndarray:
    """30 poses chosen among POSES[60:] for the best observability."""
    poses: np.ndarray = cal.select_poses(NOMINAL, POSES[60:], 30).poses
    return poses


def _x_true(true: stewart.Platform, offsets: np.ndarray) -> np.ndarray:
    return cal.Geometry.of(true, offsets).vector()


def test_rotations_match_the_core() -> None:
    rng = np.random.default_rng(0)
    angles = rng.uniform(-1.0, 1.0, (20, 3))
    r = cal._rotation(angles)
    for k in range(20):
        np.testing.assert_allclose(r[k], stewart.rotation_matrix(angles[k]), atol=1e-15)
    np.testing.assert_allclose(cal._angles(r), angles, atol=1e-14)
    w = rng.normal(size=(20, 3))
    # exp of a rotation vector: a rotation by |w| about w
    e = cal._exp(w)
    np.testing.assert_allclose(
        e @ np.swapaxes(e, 1, 2), np.broadcast_to(np.eye(3), e.shape), atol=1e-14
    )
    np.testing.assert_allclose(np.einsum("kab,kb->ka", e, w), w, atol=1e-14)
    np.testing.assert_allclose(
        cal._rotation_angle(e), np.linalg.norm(w, axis=1) % (2 * np.pi), atol=1e-12
    )


def test_noise_free_poses_recover_the_42_parameters() -> None:
    true, offsets = _truth()
    m = cal.simulate_measurements(
        true, POSES[:30], leg_offsets=offsets, position_noise=0, angle_noise=0, quantization=0
    )
    c = cal.calibrate(m, NOMINAL)
    err = c.geometry.vector() - _x_true(true, offsets)
    assert np.abs(err).max() < 1e-9
    # the start was 0.5 mm off
    assert np.abs(cal.Geometry.of(NOMINAL).vector() - _x_true(true, offsets)).max() > 1e-4
    assert c.residual_rms < 1e-12 < c.residual_rms_before
    assert c.identifiability.unobservable == () and c.identifiability.gauge == ()


def _aligned_truth(
    true: stewart.Platform, offsets: np.ndarray, target: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The true platform joints and target point moved rigidly to fit the nominal joints best:
    the gauge the forward method reports in."""
    p = np.asarray(true.platform_joints)
    kr, kp = cal._kabsch(p, np.asarray(NOMINAL.platform_joints))
    geometry = cal.Geometry(np.asarray(true.base_joints), p @ kr.T + kp, offsets)
    return geometry.vector(), kr @ target + kp


def test_noise_free_points_recover_the_parameters_in_the_platform_gauge() -> None:
    true, offsets = _truth(5)
    target = np.array([0.01, -0.02, 0.03])
    m = cal.simulate_measurements(
        true,
        POSES[:40],
        "point",
        leg_offsets=offsets,
        target=target,
        position_noise=0,
        quantization=0,
    )
    c = cal.calibrate(m, NOMINAL, target=[0.0, 0.0, 0.02])
    x, t = _aligned_truth(true, offsets, target)
    assert np.abs(c.geometry.vector() - x).max() < 1e-9
    assert c.target is not None and np.abs(c.target - t).max() < 1e-9
    # One point does not measure T: the tool says it fixed that freedom.
    assert len(c.identifiability.gauge) == 1
    assert "platform joints together with the target point" in c.identifiability.gauge[0]


@pytest.mark.parametrize("kind", ["pose", "point"])
@pytest.mark.parametrize("frame", ["base", "unknown"])
def test_jacobian_matches_central_differences(kind: str, frame: str) -> None:
    true, offsets = _truth(7)
    m = cal.simulate_measurements(
        true,
        POSES[:16],
        kind,
        leg_offsets=offsets,
        target=[0.01, 0.0, 0.02],
        seed=2,
        device_frame=[0.3, -0.2, 0.1, 0.2, -0.1, 0.4] if frame == "unknown" else None,
    )
    problem = cal.Problem(
        m, NOMINAL, target=[0.0, 0.01, 0.01] if kind == "point" else None, device_frame=frame
    )
    rng = np.random.default_rng(1)
    x = problem.x0 + rng.uniform(-1e-3, 1e-3, len(problem.x0))
    jac = problem.jacobian(x)
    num = np.empty_like(jac)
    h = 1e-6
    for j in range(len(x)):
        e = np.zeros(len(x))
        e[j] = h
        num[:, j] = (problem.residuals(x + e) - problem.residuals(x - e)) / (2 * h)
    assert np.abs(jac - num).max() < 1e-7 * np.abs(jac).max()


def test_standard_errors_cover_the_error_and_held_out_poses_fit_within_twice_the_noise(
    selected: np.ndarray,
) -> None:
    true, offsets = _truth(11)
    x_true = _x_true(true, offsets)
    poses, held = selected, POSES[:30]
    z = []
    for seed in range(100):
        m = cal.simulate_measurements(true, poses, leg_offsets=offsets, seed=seed)
        v = cal.simulate_measurements(true, held, leg_offsets=offsets, seed=1000 + seed)
        c = cal.calibrate(m, NOMINAL, validation=v)
        z.append((c.estimate - x_true) / c.std_errors)
        assert c.validation is not None
        assert c.validation.position_rms <= 2 * 10e-6
    zz = np.abs(np.array(z))
    # Within 3 standard errors for at least 95 % of the seeds, parameter by parameter ...
    assert (np.mean(zz <= 3.0, axis=0) >= 0.95).all()
    # ... and the standard errors are not inflated: normalised errors have an RMS near 1.
    assert 0.8 < float(np.sqrt(np.mean(zz**2))) < 1.25


def test_a_rigid_motion_of_every_joint_is_observable_in_the_base_frame() -> None:
    # Move every joint of the nominal platform rigidly (base by one motion, platform by
    # another): measured in B, the calibration sees both.
    rb, pb = cal._rotation(np.array([1e-3, -2e-3, 3e-3])), np.array([1e-3, -1e-3, 0.5e-3])
    rp, pp = cal._rotation(np.array([-2e-3, 1e-3, 2e-3])), np.array([0.5e-3, 1e-3, -1e-3])
    d = NOMINAL.to_dict()
    d["geometry"]["base_joints"] = (np.asarray(NOMINAL.base_joints) @ rb.T + pb).tolist()
    d["geometry"]["platform_joints"] = (np.asarray(NOMINAL.platform_joints) @ rp.T + pp).tolist()
    moved = stewart.Platform.from_dict(d)
    m = cal.simulate_measurements(
        moved, POSES[:30], position_noise=0, angle_noise=0, quantization=0
    )
    idf = cal.identifiability(m, NOMINAL)
    assert idf.unobservable == () and idf.gauge == () and idf.condition_number < 1e4
    c = cal.calibrate(m, NOMINAL)
    assert np.abs(c.geometry.vector() - cal.Geometry.of(moved).vector()).max() < 1e-9


def test_an_unknown_device_frame_leaves_a_rigid_motion_of_the_base_unobservable() -> None:
    true, offsets = _truth(13)
    device = np.array([0.5, -0.3, 0.2, 0.1, -0.2, 0.7])
    m = cal.simulate_measurements(
        true,
        POSES[:30],
        leg_offsets=offsets,
        device_frame=device,
        position_noise=0,
        angle_noise=0,
        quantization=0,
    )
    raw = cal.identifiability(m, NOMINAL, device_frame="unknown", fix_gauge=False)
    assert len(raw.unobservable) == 1
    assert "rigid motion of all base joints together with the device frame" in raw.unobservable[0]
    s = raw.singular_values
    assert (s[-6:] < 1e-9 * s[0]).all() and s[-7] > 1e-4 * s[0]
    fixed = cal.identifiability(m, NOMINAL, device_frame="unknown")
    assert fixed.unobservable == () and len(fixed.gauge) == 1
    c = cal.calibrate(m, NOMINAL, device_frame="unknown")
    # The estimate is the truth moved rigidly so that its base joints fit the nominal ones.
    b = np.asarray(true.base_joints)
    kr, kp = cal._kabsch(b, np.asarray(NOMINAL.base_joints))
    expect = cal.Geometry(b @ kr.T + kp, np.asarray(true.platform_joints), offsets).vector()
    assert np.abs(c.geometry.vector() - expect).max() < 1e-9
    assert c.device_frame is not None
    np.testing.assert_allclose(c.device_frame[:3], kr @ device[:3] + kp, atol=1e-9)
    assert "device frame" in c.identifiability.gauge[0]


def test_pure_translations_name_each_legs_unobservable_joints() -> None:
    rng = np.random.default_rng(4)
    poses = np.zeros((20, 6))
    poses[:, :3] = [0.0, 0.0, 0.21] + rng.uniform(-0.02, 0.02, (20, 3))
    m = cal.simulate_measurements(NOMINAL, poses, position_noise=0, angle_noise=0, quantization=0)
    with pytest.raises(UnobservableError) as info:
        cal.calibrate(m, NOMINAL)
    combos = info.value.combinations
    # Without rotations b_i and p_i enter only through p_i − b_i: 3 combinations per leg.
    assert len(combos) == 18
    for leg in range(1, 7):
        mine = [c for c in combos if c.startswith(f"leg {leg}: its base and platform joints")]
        assert len(mine) == 3
        assert all(f"b{leg}." in c and f"p{leg}." in c for c in mine)


def test_selected_poses_beat_random_ones_and_no_single_exchange_improves_them() -> None:
    cand = POSES[:50]
    s = cal.select_poses(NOMINAL, cand, 10, random_draws=20)
    assert s.observability > s.random_observability
    assert s.condition_number < s.random_condition
    assert len(set(s.indices.tolist())) == 10
    np.testing.assert_array_equal(s.poses, cand[s.indices])

    def o1(idx: list[int]) -> float:
        m = cal.simulate_measurements(
            NOMINAL, cand[idx], position_noise=0, angle_noise=0, quantization=0
        )
        return cal.identifiability(m, NOMINAL).observability

    best = o1(list(s.indices))
    assert best == pytest.approx(s.observability, rel=1e-9)
    others = [c for c in range(len(cand)) if c not in s.indices]
    for k in range(10):
        for c in others[::3]:
            swapped = list(s.indices)
            swapped[k] = c
            assert o1(swapped) <= best * (1 + 1e-9)


def test_random_poses_pass_every_workspace_limit() -> None:
    c = NOMINAL.check_poses(POSES)
    assert np.asarray(c.reachable).all()
    assert (np.asarray(c.relative_margin) >= 0.05).all()
    with pytest.raises(InputError, match="pass every workspace limit"):
        cal.random_poses(NOMINAL, 5, box=[1.0, 1.0, 1.0, 3.0, 3.0, 3.0], margin=0.9, max_draws=5000)


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
@pytest.mark.parametrize("kind", ["pose", "point"])
def test_measurement_sets_round_trip_through_files(tmp_path, suffix: str, kind: str) -> None:
    m = cal.simulate_measurements(NOMINAL, POSES[:9], kind, seed=3)
    back = cal.MeasurementSet.load(m.save(tmp_path / f"m{suffix}"))
    assert back.kind == kind
    np.testing.assert_array_equal(back.lengths, m.lengths)
    np.testing.assert_array_equal(
        back.poses if kind == "pose" else back.points, m.poses if kind == "pose" else m.points
    )
    assert (back.position_noise, back.quantization) == (m.position_noise, m.quantization)


def test_the_calibrated_platform_is_a_parameter_file(tmp_path) -> None:
    true, offsets = _truth()
    m = cal.simulate_measurements(true, POSES[:30], leg_offsets=offsets)
    c = cal.calibrate(m, NOMINAL)
    files = c.save(tmp_path)
    assert stewart.Platform.from_toml(files[0]) == c.platform
    assert c.platform.to_dict()["platform"] == NOMINAL.to_dict()["platform"]
    # As a plant's model: its forward kinematics of the corrected readings is the true pose.
    pose = POSES[45]
    reading = np.asarray(true.inverse_kinematics(pose)) - offsets
    est, *_ = c.platform.forward_kinematics(reading + c.leg_offsets)
    assert np.linalg.norm(np.asarray(est)[:3] - pose[:3]) < 20e-6


def test_bad_input_is_refused_naming_the_value() -> None:
    m = cal.simulate_measurements(NOMINAL, POSES[:10], seed=0)
    with pytest.raises(InputError, match="mismatched readings: 10 rows of `lengths` but 9"):
        cal.MeasurementSet(m.lengths, poses=m.poses[:9])
    bad = m.poses.copy()
    bad[4, 2] = math.nan
    with pytest.raises(InputError, match="non-finite value nan at pose 4, column 2"):
        cal.MeasurementSet(m.lengths, poses=bad)
    dup = m.lengths.copy()
    dup[7] = dup[2]
    with pytest.raises(InputError, match=r"duplicated poses: poses \[2, 7\]"):
        cal.MeasurementSet(dup, poses=m.poses)
    with pytest.raises(InputError, match="too few poses: 7"):
        cal.calibrate(m.subset(slice(0, 7)), NOMINAL)
    with pytest.raises(InputError, match="too few poses: 12 poses give 36 residuals"):
        cal.calibrate(cal.simulate_measurements(NOMINAL, POSES[:12], "point"), NOMINAL)
    with pytest.raises(InputError, match="kind"):
        cal.simulate_measurements(NOMINAL, POSES[:3], "laser")  # type: ignore[arg-type]


def test_a_fit_that_does_not_converge_or_does_not_match_returns_no_platform() -> None:
    true, offsets = _truth()
    m = cal.simulate_measurements(true, POSES[:30], leg_offsets=offsets)
    with pytest.raises(CalibrationError, match="did not converge") as info:
        cal.calibrate(m, NOMINAL, max_iterations=1)
    assert info.value.iterations >= 1 and info.value.residual > 0
    # Data no geometry can fit (millimetre noise on the poses): refused with the residual.
    noisy = cal.simulate_measurements(true, POSES[:30], leg_offsets=offsets, position_noise=2e-3)
    with pytest.raises(CalibrationError, match="does not match the data") as info:
        cal.calibrate(noisy, NOMINAL)
    assert info.value.residual > 1e-4 and info.value.iterations >= 1
    # A nominal 2 cm from the measured platform: the inverse method still finds the truth ...
    far = stewart.Platform.build(base_radius=0.12, platform_radius=0.07, stroke=(0.15, 0.4))
    c = cal.calibrate(m, far)
    assert np.abs(c.geometry.vector() - _x_true(true, offsets)).max() < 1e-4
    # ... the forward method cannot even assemble the nominal at the readings: refused.
    pts = cal.simulate_measurements(true, POSES[:30], "point", leg_offsets=offsets)
    with pytest.raises(CalibrationError, match="does not fit the readings: forward kinematics"):
        cal.calibrate(pts, far)


def test_calibration_errors_keep_their_numbers_through_pickle() -> None:
    import pickle

    e = pickle.loads(pickle.dumps(CalibrationError("no fit", residual=2e-3, iterations=7)))
    assert (str(e), e.residual, e.iterations) == ("no fit", 2e-3, 7)
    u = pickle.loads(pickle.dumps(UnobservableError("no", combinations=("leg 1: x",))))
    assert (str(u), u.combinations) == ("no", ("leg 1: x",))


def test_the_command_line_plans_poses_and_calibrates_from_their_measurements(
    tmp_path, capsys
) -> None:
    from stewart.cli import main

    plan = tmp_path / "plan"
    argv = ["calibrate", "--plan", "12", "default", "--candidates", "200", "--out", str(plan)]
    assert main([*argv, "--no-figures"]) == 0
    rows = np.loadtxt(plan / "plan.csv", delimiter=",", comments="#", skiprows=3)
    poses = rows[:, 1:7]
    assert poses.shape == (12, 6) and np.asarray(NOMINAL.check_poses(poses).reachable).all()
    np.testing.assert_allclose(rows[:, 7:], NOMINAL.inverse_kinematics(poses), atol=1e-15)
    # The operator measures the plan's poses and two more; the last two are held out.
    true, offsets = _truth()
    measured = cal.simulate_measurements(
        true, np.vstack([poses, POSES[:2]]), leg_offsets=offsets, seed=4
    )
    path = measured.save(tmp_path / "measured.csv")
    out = tmp_path / "cal"
    capsys.readouterr()
    assert main(["calibrate", str(path), "--holdout", "2", "--out", str(out), "--no-figures"]) == 0
    line = capsys.readouterr().out
    assert "12 pose measurements" in line and "held out 2 poses" in line
    p = stewart.Platform.from_toml(out / "platform.toml")
    assert np.abs(np.asarray(p.base_joints) - np.asarray(true.base_joints)).max() < 1e-4
    # Bad input: one line on stderr, exit code 2.
    bad = tmp_path / "bad.csv"
    bad.write_text("L1,L2,L3,L4,L5,L6,x,y,z,roll,pitch,yow\n")
    assert main(["calibrate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown columns ['yow']" in err
    # Too few poses for a fit: exit code 2, naming the count.
    few = measured.subset(slice(0, 6)).save(tmp_path / "few.npz")
    assert main(["calibrate", str(few), "--out", str(out)]) == 2
    assert "too few poses: 6" in capsys.readouterr().err


def test_points_in_an_unknown_device_frame_fix_both_gauges() -> None:
    true, offsets = _truth(5)
    target = np.array([0.01, -0.02, 0.03])
    # A tracker 2.6 m away, turned 2.5 rad: the first guess comes from the data.
    device = np.array([2.0, -1.5, 0.8, 0.3, -0.4, 2.5])
    m = cal.simulate_measurements(
        true, POSES[:40], "point", leg_offsets=offsets, target=target, device_frame=device,
        position_noise=0, quantization=0,
    )  # fmt: skip
    c = cal.calibrate(m, NOMINAL, target=[0, 0, 0.02], device_frame="unknown")
    b, p = np.asarray(true.base_joints), np.asarray(true.platform_joints)
    kb, tb = cal._kabsch(b, np.asarray(NOMINAL.base_joints))
    kp, tp = cal._kabsch(p, np.asarray(NOMINAL.platform_joints))
    expect = cal.Geometry(b @ kb.T + tb, p @ kp.T + tp, offsets).vector()
    assert np.abs(c.geometry.vector() - expect).max() < 1e-9
    assert c.target is not None and np.abs(c.target - (kp @ target + tp)).max() < 1e-9
    assert len(c.identifiability.gauge) == 2


def test_the_study_scores_selected_poses_and_writes_its_section(tmp_path) -> None:
    from stewart.report import calibration as cr

    s = cr.study(NOMINAL, candidates=150, heldout=20, rerun_case=False)
    lines = "\n".join(cr.section(s))
    assert "## Kinematic calibration" in lines
    for name in ("selected", "selected, unweighted", "random", "small box"):
        assert f"| {name} |" in lines
    # The small box is the worst conditioned; every calibration is scored against the truth.
    conds = {k: c.identifiability.condition_number for k, c in s.results.items()}
    assert conds["small box"] > conds["random"] > conds["selected"]
    assert s.joint_rms["small box"] > s.joint_rms["selected"]
    files = cr.write(s.results["selected"], tmp_path, figures=False)
    assert {f.name for f in files} == {
        "platform.toml",
        "calibration.json",
        "parameters.csv",
        "residuals.csv",
    }
    summary = json.loads((tmp_path / "calibration.json").read_text())
    assert summary["poses"] == 30 and len(summary["parameters"]) == 42


def test_poses_along_one_leg_name_its_offset_moving_with_its_joints() -> None:
    home = np.asarray(NOMINAL.home_pose)
    n1 = np.asarray(NOMINAL.leg_unit_vectors(home))[0]
    poses = np.tile(home, (12, 1))
    poses[:, :3] += np.linspace(-0.03, 0.03, 12)[:, None] * n1
    m = cal.simulate_measurements(NOMINAL, poses, position_noise=0, angle_noise=0,
                                  quantization=0)  # fmt: skip
    with pytest.raises(UnobservableError) as info:
        cal.calibrate(m, NOMINAL)
    combos = info.value.combinations
    # Leg 1 keeps its direction, so its offset trades against its joints along the leg. Every
    # other leg sweeps a plane: its joints moving together (3) and apart normal to the plane (1)
    # stay hidden, its offset does not.
    assert any(c.startswith("leg 1: its zero offset dL1 with its joints") for c in combos)
    assert not any("dL" in c and not c.startswith("leg 1:") for c in combos)
    for leg in range(2, 7):
        assert sum(c.startswith(f"leg {leg}: its base and platform joints") for c in combos) == 4


@given(
    st.integers(1, 12).flatmap(
        lambda n: st.tuples(
            arrays(np.float64, (n, 6), elements=st.floats(1e-3, 10.0), unique=True),
            arrays(np.float64, (n, 6), elements=st.floats(-1e3, 1e3)),
        )
    )
)
def test_any_measurement_set_reads_back_the_same_doubles_from_csv(data) -> None:
    import tempfile
    from pathlib import Path

    lengths, poses = data
    assume(len(np.unique(np.round(lengths / 1e-9), axis=0)) == len(lengths))
    m = cal.MeasurementSet(lengths, poses=poses, position_noise=1e-5)
    with tempfile.TemporaryDirectory() as d:
        back = cal.MeasurementSet.load(m.save(Path(d) / "m.csv"))
    np.testing.assert_array_equal(back.lengths, lengths)
    np.testing.assert_array_equal(back.poses, poses)
    assert back.position_noise == 1e-5 and back.angle_noise is None
