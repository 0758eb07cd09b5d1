"""Workspace: every margin against the NumPy reference, boundaries, travel ranges,
monotonicity, trajectory checks, the CLI, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

import stewart
from stewart import workspace as ws
from stewart.cli import main
from stewart.report import workspace as report_ws
from workspace_reference import LIMITS, Reference, segment_distance

LIMITED = {
    "joints": {"base_max_angle": 0.5, "platform_max_angle": 0.7},
    "legs": {"leg_radius": 0.006},
}


def limited(**over: dict) -> stewart.Platform:
    d = {k: dict(v) for k, v in LIMITED.items()}
    for k, v in over.items():
        d.setdefault(k, {}).update(v)
    return stewart.Platform.from_dict(d)


def random_poses(p: stewart.Platform, n: int, seed: int, scale: float = 1.0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    half = scale * np.array([0.05, 0.05, 0.05, 0.4, 0.4, 0.4])
    return p.home_pose + rng.uniform(-1, 1, (n, 6)) * half


def tilted_axes(seed: int) -> list[list[float]]:
    rng = np.random.default_rng(seed)
    a = np.array([0.0, 0.0, 1.0]) + 0.2 * rng.normal(size=(6, 3))
    return (a / np.linalg.norm(a, axis=1)[:, None]).tolist()


@pytest.mark.parametrize("axes", [False, True])
def test_every_margin_matches_the_numpy_reference(axes):
    over = {}
    if axes:
        # Explicit neutral axes, close enough to the legs that home stays inside the limits.
        over = {
            "joints": {
                "base_max_angle": 0.75,
                "platform_max_angle": 0.8,
                "base_axes": tilted_axes(1),
                "platform_axes": tilted_axes(2),
            }
        }
    p = limited(**over)
    ref = Reference(p.to_dict(), kappa_max=8.0)
    x = random_poses(p, 300, seed=3)
    c = p.check_poses(x, kappa_max=8.0)
    assert len(c) == 300
    kinds = set()
    for k in range(len(x)):
        r = ref.check(x[k])
        for name in (
            "lengths",
            "stroke_margin",
            "base_angle",
            "base_margin",
            "platform_angle",
            "platform_margin",
        ):
            np.testing.assert_allclose(
                getattr(c, name)[k], r[name], rtol=0, atol=1e-12, err_msg=name
            )
        assert abs(c.clearance[k] - r["clearance"]) < 1e-12
        # Symmetric geometry ties pairs: the reported pair must have the smallest clearance.
        assert abs(r["pairs"][tuple(int(v) for v in c.pair[k])] - r["clearance"]) < 1e-12
        assert abs(c.kappa[k] - r["kappa"]) < 1e-12 * r["kappa"]
        assert abs(c.kappa_margin[k] - r["kappa_margin"]) < 1e-12 * r["kappa"]
        assert c.reachable[k] == r["reachable"]
        rel, code, leg = r["relative"][0]
        if r["relative"][1][0] - rel > 1e-9:  # no near tie
            assert c.binding[k] == code
            assert code == 3 or c.binding_leg[k] == leg  # (pairs can tie, see above)
            assert abs(c.relative_margin[k] - rel) < 1e-12
        kinds.add(LIMITS[c.binding[k]])
    assert c.reachable.any() and not c.reachable.all()
    assert kinds == set(LIMITS), kinds


def test_one_pose_gives_unbatched_fields_and_defaults_have_no_limits():
    p = stewart.Platform.default()
    c = p.check_poses(p.home_pose)
    assert c.lengths.shape == (6,) and c.reachable.shape == ()
    assert bool(c.reachable) and np.isinf(c.clearance) and np.isinf(c.base_margin).all()
    assert p.limits == {
        "base_max_angle": None,
        "platform_max_angle": None,
        "base_axes": None,
        "platform_axes": None,
        "leg_radius": None,
    }
    q = limited()
    assert stewart.Platform.from_dict(q.to_dict()) == q
    assert q.limits["leg_radius"] == 0.006


def test_reference_segment_distance_cases():
    # The core's own cases are in its unit tests; the reference must agree on them too.
    assert segment_distance([-1, 0, 0], [1, 0, 0], [0, -1, 0.3], [0, 1, 0.3]) == pytest.approx(0.3)
    assert segment_distance([0, 0, 0], [1, 0, 0], [3, 0, 0], [2, 0, 0]) == pytest.approx(1.0)
    assert segment_distance([0, 0, 0], [2, 0, 0], [1, 1, 0], [1, 0, 0]) == 0.0
    assert segment_distance([0.3, 0.4, 0], [0.3, 0.4, 0], [0, 0, 0], [0, 0, 0]) == pytest.approx(
        0.5
    )


def test_ray_boundary_poses_sit_on_one_limit_with_the_rest_inside():
    p = limited()
    rng = np.random.default_rng(5)
    dirs = rng.normal(size=(60, 6)) * [1, 1, 1, 4, 4, 4]
    b = ws.boundary(p, dirs, t_max=2.0, step=2e-3, tol=1e-10)
    assert np.isfinite(b.t_out).all() and (b.t_out - b.t <= 1e-10).all()
    c = p.check_poses(b.poses)
    assert c.reachable.all()
    out = p.check_poses(b.centre + b.directions * b.t_out[:, None])
    assert not out.reachable.any()
    np.testing.assert_array_equal(out.binding, b.binding)
    # On the boundary the binding limit's margin is ~0 (relative 1e-7 per 1e-10 of t).
    assert (np.abs(c.relative_margin) < 1e-6).all()
    assert (c.binding == b.binding).all()
    # Position-only rays keep the orientation.
    b3 = ws.boundary(p, ws.sphere_directions(20), tol=1e-9)
    np.testing.assert_array_equal(b3.poses[:, 3:], 0.0)


def test_travel_extremes_are_reachable_and_a_step_beyond_is_not():
    p = limited()
    tr = ws.travel_ranges(p, tol=1e-9)
    for i in range(6):
        for sign, t, pose in (
            (-1, -tr.negative[i], tr.negative_pose[i]),
            (1, tr.positive[i], tr.positive_pose[i]),
        ):
            assert not tr.negative_open[i] and not tr.positive_open[i]
            e = np.zeros(6)
            e[i] = sign
            np.testing.assert_allclose(pose, p.home_pose + t * e, atol=1e-15)
            assert p.check_poses(pose).reachable
            assert not p.check_poses(p.home_pose + (t + 2e-9) * e).reachable, (i, sign)
    assert 0 < tr.combined < 1
    assert "| z |" in tr.to_markdown()
    # The combined box's corners at the reported scale are reachable.
    lam = tr.combined
    corners = np.array(np.meshgrid(*[[-1, 1]] * 6)).reshape(6, -1).T
    offs = np.where(corners < 0, -tr.negative * lam * corners, tr.positive * lam * corners)
    assert p.check_poses(p.home_pose + offs).reachable.all()


def test_inscribed_ball_has_reachable_positions_inside():
    p = limited()
    ball = ws.inscribed_ball(p, rays=400, tol=1e-9)
    rng = np.random.default_rng(0)
    d = rng.normal(size=(2000, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    pts = d * rng.uniform(0, 0.99 * ball.radius, (2000, 1)) ** 1
    poses = np.hstack([pts, np.zeros((2000, 3))]) + p.home_pose
    assert p.check_poses(poses).reachable.all()
    assert not p.check_poses(
        p.home_pose + np.r_[ball.direction * (ball.radius + 1e-8), 0, 0, 0]
    ).reachable


GRID = dict(x=(-0.1, 0.1, 25), y=(-0.1, 0.1, 25), z=(0.14, 0.34, 25))


@pytest.mark.parametrize(
    "shrink",
    [
        {"legs": {"stroke": [0.19, 0.31]}},
        {"joints": {"base_max_angle": 0.4}},
        {"joints": {"platform_max_angle": 0.5}},
        {"legs": {"leg_radius": 0.012}},
        "kappa",
    ],
)
def test_shrinking_a_limit_never_grows_the_workspace(shrink):
    p = limited()
    wide = ws.constant_orientation(p, **GRID, orientation=(0.1, 0.0, 0.2), kappa_max=30.0)
    if shrink == "kappa":
        narrow = ws.constant_orientation(p, **GRID, orientation=(0.1, 0.0, 0.2), kappa_max=8.0)
    else:
        narrow = ws.constant_orientation(
            limited(**shrink), **GRID, orientation=(0.1, 0.0, 0.2), kappa_max=30.0
        )
    assert not (narrow.reachable & ~wide.reachable).any()
    o_wide = ws.orientation_workspace(
        p, p.home_pose[:3], (-0.6, 0.6, 15), (-0.6, 0.6, 15), (-1.2, 1.2, 9), kappa_max=30.0
    )
    q = limited(**shrink) if shrink != "kappa" else p
    o_narrow = ws.orientation_workspace(
        q,
        p.home_pose[:3],
        (-0.6, 0.6, 15),
        (-0.6, 0.6, 15),
        (-1.2, 1.2, 9),
        kappa_max=30.0 if shrink != "kappa" else 8.0,
    )
    assert not (o_narrow.reachable & ~o_wide.reachable).any()
    # The shrunk limit does bind somewhere in these maps.
    shrunk = narrow.reachable.sum() < wide.reachable.sum()
    assert shrunk or o_narrow.reachable.sum() < o_wide.reachable.sum()


def test_maps_agree_with_pointwise_checks_and_volumes_agree():
    p = limited()
    m = ws.constant_orientation(p, **GRID)
    assert m.axes == ("x", "y", "z") and m.reachable.shape == (25, 25, 25)
    X, Y, Z = np.meshgrid(*m.values, indexing="ij")
    poses = np.stack([X.ravel(), Y.ravel(), Z.ravel()] + [np.zeros(X.size)] * 3, axis=1)
    c = p.check_poses(poses)
    np.testing.assert_array_equal(m.reachable.ravel(), c.reachable)
    np.testing.assert_array_equal(m.binding.ravel(), c.binding)
    np.testing.assert_allclose(m.relative_margin.ravel(), c.relative_margin, atol=1e-12)
    # Grid and Monte-Carlo volumes of the same box agree within their stated errors.
    fine = ws.constant_orientation(p, (-0.2, 0.2, 81), (-0.2, 0.2, 81), (0.0, 0.4, 81))
    mc = ws.volume(p, "constant_orientation", [-0.2, -0.2, 0.0], [0.2, 0.2, 0.4], samples=40_000)
    assert abs(fine.volume - mc.volume) < 4 * mc.std_error + fine.volume_error
    assert mc.hits > 0 and mc.std_error > 0


def test_dexterous_workspace_is_inside_every_orientation_of_its_box():
    p = limited()
    box = np.radians([5.0, 5.0, 5.0])
    dex = ws.dexterous(p, **GRID, box=box)
    zero = ws.dexterous(p, **GRID, box=[0.0, 0.0, 0.0], per_axis=1)
    plain = ws.constant_orientation(p, **GRID)
    np.testing.assert_array_equal(zero.reachable, plain.reachable)
    assert (
        not (dex.reachable & ~plain.reachable).any() and dex.reachable.sum() < plain.reachable.sum()
    )
    for o in ws.orientation_box(box, 3):
        tilted = ws.constant_orientation(p, **GRID, orientation=o)
        assert not (dex.reachable & ~tilted.reachable).any()
    v = ws.volume(p, "dexterous", [-0.1, -0.1, 0.14], [0.1, 0.1, 0.34], box=box, samples=5000)
    assert (
        v.volume
        <= ws.volume(
            p, "constant_orientation", [-0.1, -0.1, 0.14], [0.1, 0.1, 0.34], samples=5000
        ).volume
    )


def test_trajectory_check_finds_the_first_crossing_and_simulate_agrees():
    p = limited()
    ok = stewart.Trajectory.kane(p.home_pose, p.home_pose + [0.07, 0.06, 0.05, 0, 0, 0], 0.0, 1.0)
    r = p.check_trajectory(ok, 1.5)
    assert r.ok and r.ticks == 1501 and r.min_relative_margin > 0
    bad = stewart.Trajectory.kane(p.home_pose, p.home_pose + [0.0, 0.0, -0.07, 0, 0, 0], 0.0, 1.0)
    r = p.check_trajectory(bad, 1.0, rate=500.0)
    assert not r.ok and r.limit == "stroke" and r.time <= r.tick_time < r.time + 2e-3
    before = p.check_poses(bad.sample(r.time - 2e-9)[0])
    after = p.check_poses(bad.sample(r.time)[0])
    assert before.reachable and not after.reachable
    ctl = stewart.Controller.pd_plus(kp=4000.0, kd=150.0)
    with pytest.raises(
        stewart.UnreachablePoseError, match=rf"leg {r.leg} = .* at t = {r.time:.6f} s"
    ):
        stewart.simulate(p, bad, ctl, 1.0, check_reference=True)
    # A joint-angle crossing is named with its key.
    yawing = stewart.Trajectory.kane(p.home_pose, p.home_pose + [0, 0, 0, 0, 0, 1.8], 0.0, 1.0)
    r = p.check_trajectory(yawing, 1.0)
    assert not r.ok and r.limit == "base_angle"
    with pytest.raises(stewart.UnreachablePoseError, match="joints.base_max_angle"):
        stewart.simulate(p, yawing, ctl, 1.0, check_reference=True)
    with pytest.raises(stewart.SingularityError, match="kappa_max"):
        stewart.simulate(p, yawing, ctl, 1.0, check_reference=True, kappa_max=4.6)
    with pytest.raises(stewart.UnreachablePoseError, match="initial pose"):
        stewart.simulate(p, ok, ctl, 0.1, check_reference=True, initial_pose=[0, 0, 0.1, 0, 0, 0])


def test_bad_input_is_refused_by_name():
    p = limited()
    with pytest.raises(stewart.InputError, match="poses"):
        p.check_poses(np.zeros((3, 5)))
    with pytest.raises(stewart.InputError, match="poses.*NaN"):
        p.check_poses(np.array([[0, 0, 0.2, 0, 0, np.nan]]))
    with pytest.raises(stewart.InputError, match="kappa_max"):
        p.check_poses(p.home_pose, kappa_max=1.0)
    with pytest.raises(stewart.InputError, match="threads"):
        p.check_poses(p.home_pose, threads=0)
    with pytest.raises(stewart.InputError, match="GB"):
        p.check_poses(np.zeros((1000, 6)) + p.home_pose, max_memory=1000)
    with pytest.raises(stewart.InputError, match="`y`.*negative extent"):
        ws.constant_orientation(p, (-0.1, 0.1, 5), (0.1, -0.1, 5), 0.2)
    with pytest.raises(stewart.InputError, match=r"grid \(4000×4000×4000.*GB"):
        ws.constant_orientation(p, (-0.1, 0.1, 4000), (-0.1, 0.1, 4000), (0.1, 0.3, 4000))
    with pytest.raises(stewart.InputError, match="negative extent"):
        ws.volume(p, "constant_orientation", [0, 0, 0.2], [0.1, -0.1, 0.3])
    with pytest.raises(stewart.InputError, match="box"):
        ws.orientation_box([-0.1, 0.1, 0.1])
    with pytest.raises(stewart.InputError, match="centre"):
        ws.boundary(p, [[1.0, 0, 0]], centre=[0, 0, 0.05, 0, 0, 0])
    with pytest.raises(stewart.InputError, match="direction"):
        ws.boundary(p, [[0.0, 0, 0]])
    with pytest.raises(stewart.InputError, match="duration"):
        p.check_trajectory(stewart.Trajectory.case2_printed(), -1.0)


@pytest.mark.parametrize(
    ("table", "key"),
    [
        (
            {"joints": {"base_max_angle": 0.05, "base_axes": [[0, 0, 1.0]] * 6}},
            "joints.base_max_angle",
        ),
        (
            {"joints": {"platform_max_angle": 0.05, "platform_axes": [[0, 0, 1.0]] * 6}},
            "joints.platform_max_angle",
        ),
        ({"legs": {"leg_radius": 0.04}}, "legs.leg_radius"),
        ({"legs": {"leg_radius": -1.0}}, "legs.leg_radius"),
        ({"joints": {"base_axes": [[0, 0, 2.0]] * 6}}, r"joints.base_axes\[0\]"),
        ({"joints": {"platform_axes": [[0, 0, 1.0]] * 5}}, "joints.platform_axes"),
        ({"joints": {"base_max_angle": float("nan")}}, "joints.base_max_angle"),
        ({"joints": {"elbow": 1.0}}, "joints"),
    ],
)
def test_bad_limits_and_limits_that_exclude_home_are_refused(table, key):
    with pytest.raises(stewart.ParameterError, match=key):
        stewart.Platform.from_dict(table)


def test_cli_workspace_writes_figures_and_the_travel_table(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    path = tmp_path / "p.toml"
    limited().to_toml(path)
    out = tmp_path / "ws"
    assert main(["workspace", str(path), "--out", str(out), "--resolution", "31"]) == 0
    for name in ("travel.md", "slices.png", "orientation.png", "boundary_3d.png"):
        assert (out / name).stat().st_size > 0, name
    assert "| yaw |" in (out / "travel.md").read_text()
    assert "travel" in capsys.readouterr().out
    # A scenario: its platform, and whether its reference stays inside.
    assert main(["workspace", "case1", "--out", str(tmp_path / "c1"), "--no-figures"]) == 0
    assert "reference" in capsys.readouterr().out
    assert main(["workspace", "no_such_thing", "--out", str(tmp_path / "x")]) == 2


def test_report_section_places_case1_inside_and_a_far_target_outside():
    from stewart.scenarios import load_scenario

    sc = load_scenario("case1")
    target = sc.trajectory.sample(sc.duration)[0]
    lines, files = report_ws.report_section(sc.platform, target, "Case 1")
    text = "\n".join(lines)
    assert "lies **inside**" in text and "leg 6 at 0.3025 m" in text and files == []
    far = sc.platform.home_pose + 1.5 * (target - sc.platform.home_pose)
    text = "\n".join(report_ws.report_section(sc.platform, far, "far")[0])
    assert "lies **outside**" in text and "mm short" in text


def test_check_poses_reads_any_memory_layout_alike():
    # C order is read in place, other layouts are converted: the numbers are the same.
    p = limited()
    rng = np.random.default_rng(3)
    x = p.home_pose + rng.uniform(-1, 1, (50, 6)) * np.array([0.04] * 3 + [0.2] * 3)
    c = p.check_poses(x)
    for other in (np.asfortranarray(x), np.repeat(x, 2, axis=0)[::2], x.tolist()):
        o = p.check_poses(other)
        for name in ("lengths", "base_angle", "clearance", "kappa", "pair", "binding_pair"):
            np.testing.assert_array_equal(getattr(o, name), getattr(c, name), err_msg=name)
        np.testing.assert_array_equal(o.reachable, c.reachable)
    assert c.pair.dtype == np.int64 and c.binding.dtype == np.int64
    assert c.reachable.dtype == bool and c.binding_leg.shape == (50,)


def big_platform() -> stewart.Platform:
    """The default platform ten times over: radii, home height, legs and stroke."""
    return stewart.Platform.build(
        base_radius=1.0, platform_radius=0.8, home_height=2.1, leg_length=2.2, stroke=(1.8, 3.2)
    )


@pytest.mark.parametrize("scale", [1, 10])
def test_workspace_extents_come_from_the_platform_at_any_size(scale):
    p = stewart.Platform.default() if scale == 1 else big_platform()
    home = p.home_pose
    tr = ws.travel_ranges(p)
    assert not tr.negative_open.any() and not tr.positive_open.any()
    box = ws.extent(p)
    # The box holds every single-axis travel end, and its faces lie outside the workspace.
    for i in range(3):
        assert box.lo[i] < home[i] + tr.negative[i] and home[i] + tr.positive[i] < box.hi[i]
    maps = ws.slice_maps(p, n=41, box=box)
    for title, m in maps:
        r = m.reachable
        assert r.any(), title
        # Every slice holds its whole reachable region: its border is unreachable.
        assert not (r[0].any() or r[-1].any() or r[:, 0].any() or r[:, -1].any()), title
    # The xy slice through home spans the x and y travel.
    home_slice = maps[1][1]
    x = home_slice.values[0]
    assert x[0] < tr.negative[0] and tr.positive[0] < x[-1]
    # The legend lists the limits that bind somewhere in the figure, and only those.
    codes = ws.legend_limits([m for _, m in maps])
    seen = set().union(*(set(np.unique(m.binding).tolist()) for _, m in maps))
    assert codes == sorted(seen) and "base_angle" not in [ws.LIMITS[c] for c in codes]
    # The Monte-Carlo volume's box is not entirely reachable, and the volume lies between
    # the inscribed ball's and the box's.
    v = ws.volume(p, "constant_orientation", box.lo, box.hi, samples=20_000)
    assert not v.saturated and 0 < v.hits < v.samples
    ball = ws.inscribed_ball(p, rays=200, t_max=ws.position_reach(p), tol=1e-6)
    assert 4 / 3 * np.pi * ball.radius**3 < v.volume < np.prod(box.hi - box.lo)


def test_a_volume_whose_box_is_entirely_reachable_is_flagged_and_write_workspace_refuses_it(
    tmp_path, monkeypatch
):
    p = big_platform()
    home = p.home_pose[:3]
    v = ws.volume(p, "constant_orientation", home - 0.1, home + 0.1, samples=2000)
    assert v.saturated
    tight = ws.Extent(home - 0.1, home + 0.1, home - 0.1, home + 0.1)
    monkeypatch.setattr(report_ws, "extent", lambda *a, **k: tight)
    with pytest.raises(stewart.StewartError, match="entirely reachable"):
        report_ws.write_workspace(p, tmp_path, figures=False)


def test_cli_workspace_on_a_platform_ten_times_the_default(tmp_path, capsys):
    path = tmp_path / "big.toml"
    big_platform().to_toml(path)
    out = tmp_path / "ws"
    assert main(["workspace", str(path), "--out", str(out), "--no-figures"]) == 0
    text = (out / "travel.md").read_text()
    # Not the sampling box itself (the old ±0.15 m box gave 27000.0 ± 0.0 cm³ here).
    assert "27000.0" not in text and "100.0% reachable" not in text
    assert "≥" not in text  # no travel range ran to the end of its search
