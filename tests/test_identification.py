"""Parameters, the joint-space regressor and identification (docs/identification.md): Y θ equal
to the model terms, columns equal to derivatives, base parameters that leave W θ unchanged,
exact recovery from noise-free data, standard errors that mean what they say, excitation
trajectories within every limit, and refusals of bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import stewart
from stewart import identification as idn
from stewart.errors import InputError, ParameterError, UnobservableError
from stewart.figures.identification import estimate_figure

pytest.importorskip("scipy")


def _truth(dc: bool = True) -> stewart.Platform:
    """A payload of 0.5 kg 2 cm off-axis, viscous and Coulomb friction."""
    p = stewart.Platform.default()
    if not dc:
        p = p.with_ideal_actuators()
    p = p.with_payload(0.5, [0.02, -0.01, 0.03], np.diag([1e-3, 2e-3, 1.5e-3]))
    d = p.to_dict()
    d["legs"]["viscous_friction"] = 2.0
    d["legs"]["coulomb_friction"] = 0.5
    d["legs"]["static_friction"] = 0.5
    d["legs"]["friction_velocity"] = 0.01
    return stewart.Platform.from_dict(d)


def _prior(truth: stewart.Platform) -> stewart.Platform:
    """The nominal platform with the truth's friction speed (v_s is known)."""
    d = stewart.Platform.default().to_dict()
    if truth.actuator_kind == "ideal":
        d = stewart.Platform.default().with_ideal_actuators().to_dict()
    d["legs"]["friction_velocity"] = truth.to_dict()["legs"]["friction_velocity"]
    return stewart.Platform.from_dict(d)


def _states(p: stewart.Platform, n: int, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    home = p.home_pose
    poses = home + rng.uniform(-1, 1, (n, 6)) * [0.02, 0.02, 0.02, 0.12, 0.12, 0.12]
    qd = rng.uniform(-0.2, 0.2, (n, 6))
    v = rng.uniform(-0.2, 0.2, (n, 6))
    a = rng.uniform(-5, 5, (n, 6))
    return poses, qd, v, a


def _exact_record(p: stewart.Platform, duration: float = 4.0, rate: float = 250.0) -> idn.Record:
    """Exact lengths, rates and accelerations along a multi-sine, forces from the model."""
    tr = stewart.Trajectory.per_axis_sine(
        [0.02, 0.02, 0.015, 0.08, 0.08, 0.1], [0.5, 0.7, 0.9, 0.6, 0.8, 0.4], offset=p.home_pose
    ) + stewart.Trajectory.per_axis_sine(
        [0.006, 0.005, 0.004, 0.02, 0.02, 0.03], [2.3, 1.9, 2.9, 2.1, 3.1, 1.7], offset=np.zeros(6)
    )
    t = np.arange(0.0, duration, 1.0 / rate)
    pose, _, _ = tr.sample(t)
    assert p.check_trajectory(tr, duration, rate=rate).ok
    q, qd, qdd = tr.joint_references(p, t)
    force = p.model_terms(pose, qd, qd, qdd)
    return idn.record_from_arrays(t, q, forces=force, qd=qd, qdd=qdd, pose_guess=pose[0])


@pytest.mark.parametrize("dc", [False, True])
@pytest.mark.parametrize("sharing", ["shared", "per_leg"])
def test_y_theta_equals_the_model_terms(dc: bool, sharing: str) -> None:
    p = _truth(dc)
    th = p.parameters(sharing)
    assert len(th) == len(stewart.Platform.parameter_names(sharing))
    poses, qd, v, a = _states(p, 50, 1)
    y = p.regressor(poses, qd, v, a, sharing=sharing)
    assert y.shape == (50, 6, len(th))
    rhs = p.model_terms(poses, qd, v, a)
    err = np.max(np.abs(y @ th - rhs), axis=1)
    assert np.all(err <= 1e-12 * np.max(np.abs(rhs), axis=1)), err.max()
    # Y(q, q̇, q̇, q̈) θ is the inverse dynamics: with ideal actuators and no dry friction it
    # is the binding's own inverse_dynamics (a separate code path) at the same state.
    if not dc:
        d = p.to_dict()
        d["legs"]["coulomb_friction"] = 0.0
        d["legs"]["static_friction"] = 0.0
        q0 = stewart.Platform.from_dict(d)
        for k in range(5):
            tw = np.array([0.1, -0.05, 0.08, 0.5, -0.3, 0.2]) * (k + 1) / 5
            acc = np.array([1.0, -2.0, 0.5, 3.0, 1.0, -2.0])
            qdk = q0.leg_rates(poses[k], tw)
            qddk = q0.leg_accelerations(poses[k], tw, acc)
            u = q0.inverse_dynamics(poses[k], tw, acc)
            yk = q0.regressor(poses[k], qdk, qdk, qddk)
            assert np.allclose(yk @ q0.parameters(), u, rtol=0, atol=1e-11 * np.abs(u).max())


def test_columns_are_derivatives_of_the_model_terms() -> None:
    p = _truth(True)
    th = p.parameters()
    poses, qd, v, a = _states(p, 3, 2)
    y = p.regressor(poses[0], qd[0], v[0], a[0])
    for j in range(len(th)):
        h = 1e-4 * (1 + abs(th[j]))
        plus, minus = th.copy(), th.copy()
        plus[j] += h
        minus[j] -= h
        fp = p.with_parameters(plus).model_terms(poses[0], qd[0], v[0], a[0])
        fm = p.with_parameters(minus).model_terms(poses[0], qd[0], v[0], a[0])
        d = (fp - fm) / (2 * h)
        assert np.allclose(d, y[:, j], rtol=1e-6, atol=1e-6 * (1 + np.abs(y[:, j]).max())), j


def test_base_parameters_leave_w_theta_unchanged() -> None:
    for sharing in ["shared", "per_leg"]:
        p = _truth(True)
        b = p.base_parameters(sharing, samples=40, seed=5)
        th = p.parameters(sharing)
        tb = th[b["independent"]] + b["combination"] @ th[b["dependent"]]
        poses, qd, v, a = _states(p, 30, 3)
        y = p.regressor(poses, qd, v, a, sharing=sharing)
        full = y @ th
        reduced = y[:, :, b["independent"]] @ tb
        assert np.max(np.abs(full - reduced)) <= 1e-10 * np.max(np.abs(full))
        # The merged columns are not independent: dropping them loses no rank.
        w = y.reshape(-1, len(th))
        ranks = np.linalg.matrix_rank(w / np.linalg.norm(w, axis=0), tol=1e-9)
        assert ranks == len(b["independent"]), (ranks, b["description"])
        assert all("legs" in s and "m2" in s for s in b["description"])


def test_parameters_round_trip_and_refusals_name_the_parameter() -> None:
    p = _truth(True)
    th = p.parameters()
    assert np.allclose(p.with_parameters(th).parameters(), th, rtol=1e-12, atol=1e-15)
    names = [n for n, _ in stewart.Platform.parameter_names()]
    for name, value in [("platform.m", -1.0), ("legs.m2", -0.2), ("legs.F_c", -1.0)]:
        bad = th.copy()
        bad[names.index(name)] = value
        with pytest.raises(ParameterError, match=name.replace(".", r"\.")):
            p.with_parameters(bad)
    with pytest.raises(InputError, match="theta"):
        p.with_parameters(th[:5])
    with pytest.raises(InputError, match="sharing"):
        p.parameters("every_leg")
    bad = th.copy()
    bad[3] = np.nan
    with pytest.raises(InputError, match="theta"):
        p.with_parameters(bad)


@pytest.mark.parametrize("dc", [False, True])
def test_noise_free_identification_recovers_the_base_parameters(dc: bool) -> None:
    truth = _truth(dc)
    prior = _prior(truth)
    rec = _exact_record(truth)
    fit = idn.identify(rec, prior)
    ref = fit.base_of(truth)
    rel = np.abs(fit.theta - ref) / np.maximum(np.abs(ref), 1e-3 * np.abs(ref).max())
    assert rel.max() <= 1e-8, dict(zip(fit.names, rel, strict=True))
    assert fit.platform is not None
    # The identified platform predicts the forces of a different motion.
    other = _exact_record(truth, duration=2.0, rate=200.0)
    pred = idn.predict_forces(fit.platform, other)
    assert np.max(np.abs(pred - other.force)) <= 1e-7 * np.max(np.abs(other.force))


@pytest.mark.parametrize("dc", [False, True])
def test_noise_free_optimised_excitation_recovers_the_base_parameters(dc: bool) -> None:
    """Exact states along an optimised excitation (designed on the nominal platform, the truth
    carrying a payload and friction): θ_b to 1e-8 relative."""
    truth = _truth(dc)
    prior = _prior(truth)
    ex = idn.excitation(prior, periods=1, harmonics=3, samples=40, max_iterations=6)
    t = np.arange(0.0, ex.duration, 1.0 / 250.0)
    pose, _, _ = ex.trajectory.sample(t)
    q, qd, qdd = ex.trajectory.joint_references(truth, t)
    force = truth.model_terms(pose, qd, qd, qdd)
    rec = idn.record_from_arrays(t, q, forces=force, qd=qd, qdd=qdd, pose_guess=pose[0])
    fit = idn.identify(rec, prior)
    ref = fit.base_of(truth)
    rel = np.abs(fit.theta - ref) / np.maximum(np.abs(ref), 1e-3 * np.abs(ref).max())
    assert rel.max() <= 1e-8, dict(zip(fit.names, rel, strict=True))


def test_standard_errors_cover_the_errors() -> None:
    """With noise only in the forces, each base parameter's error is within 3 standard errors
    in at least 95 of 100 seeds."""
    truth = _truth(True)
    prior = _prior(truth)
    rec = _exact_record(truth, duration=2.0, rate=150.0)
    ref = None
    inside = np.zeros(0)
    rng = np.random.default_rng(11)
    sig = np.array([0.02, 0.03, 0.05, 0.02, 0.04, 0.03])
    for _ in range(100):
        noisy = idn.Record(
            rec.time,
            rec.q,
            rec.qd,
            rec.qdd,
            rec.force + rng.standard_normal(rec.force.shape) * sig,
            rec.method,
            rec.pose_guess,
        )
        fit = idn.identify(noisy, prior)
        if ref is None:
            ref = fit.base_of(truth)
            inside = np.zeros(len(ref))
        inside += np.abs(fit.theta - ref) <= 3 * fit.std_errors
    assert np.all(inside >= 95), inside


def test_bad_records_are_refused_naming_the_problem() -> None:
    p = _prior(_truth(True))
    t = np.arange(0, 1, 1e-3)
    q = np.tile(p.inverse_kinematics(p.home_pose), (len(t), 1))
    f = np.ones((len(t), 6))
    with pytest.raises(InputError, match="`q`"):
        idn.record_from_arrays(t, q[:-1], forces=f)
    bad = q.copy()
    bad[10, 2] = np.inf
    with pytest.raises(InputError, match=r"`q`.*\(10, 2\)"):
        idn.record_from_arrays(t, bad, forces=f)
    with pytest.raises(InputError, match="currents"):
        idn.record_from_arrays(t, q, currents=f)
    with pytest.raises(InputError, match="evenly"):
        idn.record_from_arrays(t * t, q, forces=f)
    # At rest nothing but gravity acts: the rate and acceleration columns are zero.
    rest = idn.record_from_arrays(t, q, forces=f)
    with pytest.raises(UnobservableError, match=r"drive\.J_r.*drive\.viscous"):
        idn.identify(rest, p)
    # Too short.
    with pytest.raises(UnobservableError, match="too short"):
        idn.identify(idn.Record(t[:2], q[:2], q[:2] * 0, q[:2] * 0, f[:2], "given"), p)


def test_not_exciting_motion_names_the_free_combinations() -> None:
    """A pure heave along z at home leaves most inertia combinations free."""
    truth = _truth(True)
    tr = stewart.Trajectory.per_axis_sine(
        [0, 0, 0.01, 0, 0, 0], [0, 0, 1.0, 0, 0, 0], offset=truth.home_pose
    )
    t = np.arange(0, 2, 5e-3)
    q, qd, qdd = tr.joint_references(truth, t)
    pose, _, _ = tr.sample(t)
    force = truth.model_terms(pose, qd, qd, qdd)
    rec = idn.record_from_arrays(t, q, forces=force, qd=qd, qdd=qdd)
    with pytest.raises(UnobservableError, match="not exciting enough") as e:
        idn.identify(rec, _prior(truth))
    assert e.value.combinations
    assert any("platform." in c for c in e.value.combinations)


def test_non_physical_sets_need_the_consistent_option() -> None:
    truth = _truth(True)
    prior = _prior(truth)
    rec = _exact_record(truth, duration=3.0, rate=200.0)
    # Forces as if the Coulomb level were −0.3 N: not physical.
    vs = truth.to_dict()["legs"]["friction_velocity"]
    forced = idn.Record(
        rec.time,
        rec.q,
        rec.qd,
        rec.qdd,
        rec.force - 0.8 * np.tanh(rec.qd / vs),
        rec.method,
        rec.pose_guess,
    )
    fit = idn.identify(forced, prior)
    assert fit.platform is None
    assert "legs.F_c" in fit.problem
    with pytest.raises(ParameterError, match=r"legs\.F_c"):
        fit.require_platform()
    ok = idn.identify(forced, prior, consistent=True)
    assert ok.platform is not None
    th = ok.platform.parameters()
    assert th[0] > 0 and th[16] >= 0
    # A consistent fit of consistent data keeps the linear estimate.
    exact = idn.identify(rec, prior, consistent=True)
    ref = exact.base_of(truth)
    assert np.max(np.abs(exact.theta - ref) / np.maximum(np.abs(ref), 1e-6)) < 1e-4


def _weighted_cost(fit: idn.Identification, prior: stewart.Platform, rec: idn.Record, theta):
    """The fit's own weighted least-squares cost at base parameters ``theta``."""
    trial = idn.Identification(**{**fit.__dict__, "theta": np.asarray(theta, dtype=float)})
    r = (rec.force - trial.predict(prior, rec)) / fit.sigma
    return float(np.sum(r**2))


def _noisy(rec: idn.Record, force: np.ndarray, seed: int) -> idn.Record:
    rng = np.random.default_rng(seed)
    noisy = force + 0.01 * rng.standard_normal(force.shape)
    return idn.Record(rec.time, rec.q, rec.qd, rec.qdd, noisy, rec.method, rec.pose_guess)


def test_consistent_fit_is_the_best_physical_fit_with_friction_at_its_bound() -> None:
    """Data that want F_c < 0: the consistent fit (bounded least squares) puts F_c at 0 and no
    physical set fits better, neither the truth nor the fit with F_c fixed at 0."""
    truth = _truth(True)
    prior = _prior(truth)
    rec = _exact_record(truth, duration=3.0, rate=200.0)
    vs = truth.to_dict()["legs"]["friction_velocity"]
    forced = _noisy(rec, rec.force - 0.8 * np.tanh(rec.qd / vs), 4)
    linear = idn.identify(forced, prior)
    ok = idn.identify(forced, prior, consistent=True)
    assert linear.platform is None and "legs.F_c" in linear.problem
    assert ok.platform is not None and ok.platform.parameters()[16] == 0.0
    assert any(c.startswith("legs.F_c at its bound 0") for c in ok.constraints)
    cost = _weighted_cost(ok, prior, forced, ok.theta)
    assert _weighted_cost(ok, prior, forced, linear.theta) <= cost
    assert cost <= _weighted_cost(ok, prior, forced, ok.base_of(truth))
    pinned = idn.identify(forced, prior, known={"legs.F_c": 0.0})
    assert pinned.platform is not None
    at = [pinned.names.index(n) if n in pinned.names else None for n in ok.names]
    candidate = np.array([0.0 if k is None else pinned.theta[k] for k in at])
    candidate += ok.base_of(prior) * np.array([k is None for k in at])
    assert cost <= _weighted_cost(ok, prior, forced, candidate) * (1 + 1e-12)


def test_consistent_fit_of_an_inertia_that_no_body_has() -> None:
    """Forces of a platform whose inertia breaks the triangle inequality: the linear set is
    refused naming the inertia, the consistent one (log-Cholesky) is a platform, with a
    positive semidefinite pseudo-inertia, that fits at least as well as the (physical) truth."""
    truth = _truth(True)
    prior = _prior(truth)
    rec = _exact_record(truth, duration=3.0, rate=200.0)
    th = truth.parameters()
    ic = np.asarray(truth.to_dict()["platform"]["inertia"], dtype=float)
    bad = th.copy()
    bad[9] += ic[0, 0] + ic[1, 1] - ic[2, 2] + 0.3 * ic[2, 2]  # I_zz > I_xx + I_yy about c
    with pytest.raises(ParameterError, match=r"platform\.I"):
        truth.with_parameters(bad)
    y, _ = truth.regressor_at_lengths(rec.q, rec.qd, rec.qd, rec.qdd, guess=rec.pose_guess)
    forced = _noisy(rec, y @ bad, 5)
    linear = idn.identify(forced, prior)
    assert linear.platform is None and "platform.I" in linear.problem
    with pytest.raises(ParameterError, match=r"platform\.I"):
        linear.require_platform()
    ok = idn.identify(forced, prior, consistent=True)
    assert ok.platform is not None
    ev = np.linalg.eigvalsh(idn._pseudo_inertia(ok.platform.parameters()[:10]))
    # On the boundary of the physical set (the unconstrained optimum is outside), to rounding.
    assert ev[0] >= -1e-12 * ev[-1]
    assert any("pseudo-inertia" in c for c in ok.constraints), ok.constraints
    cost = _weighted_cost(ok, prior, forced, ok.theta)
    assert _weighted_cost(ok, prior, forced, linear.theta) <= cost
    assert cost <= _weighted_cost(ok, prior, forced, ok.base_of(truth))


def test_excitation_starts_and_ends_at_rest_within_every_limit() -> None:
    p = stewart.Platform.default()
    ex = idn.excitation(p, period=2.0, periods=2, harmonics=3, samples=40, max_iterations=8)
    x, xd, xdd = ex.sample(np.array([0.0, ex.period, ex.duration]))
    assert np.allclose(x, p.home_pose, atol=1e-12)
    assert np.allclose(xd, 0, atol=1e-12) and np.allclose(xdd, 0, atol=1e-9)
    assert ex.condition_number <= ex.initial_condition_number
    check = p.check_trajectory(ex.trajectory, ex.duration, rate=1000.0)
    assert check.ok
    t = np.linspace(0, ex.duration, 801)
    q, qd, qdd = ex.trajectory.joint_references(p, t)
    assert np.abs(qd).max() <= ex.max_leg_speed * 1.02


def test_excitation_leg_motion_and_gradient_are_exact() -> None:
    """The optimiser's leg rates and accelerations equal a Trajectory's joint references, and
    its gradient (chain rule through the states) equals central differences."""
    p = stewart.Platform.default()
    rng = np.random.default_rng(3)
    x = p.home_pose + rng.uniform(-1, 1, (40, 6)) * [0.02, 0.02, 0.02, 0.2, 0.2, 0.2]
    xd, xdd = rng.uniform(-0.3, 0.3, (40, 6)), rng.uniform(-3, 3, (40, 6))
    knots = np.arange(40, dtype=float)
    q0, qd0, qdd0 = stewart.Trajectory.hermite(knots, x, xd, xdd).joint_references(p, knots)
    q, qd, qdd = idn._leg_motion(p.base_joints, p.platform_joints, x, xd, xdd)
    assert np.allclose(q, q0, rtol=0, atol=1e-14)
    assert np.allclose(qd, qd0, rtol=0, atol=1e-14)
    assert np.allclose(qdd, qdd0, rtol=0, atol=1e-12)
    cols = list(p.base_parameters()["independent"])
    design = idn._Design(
        platform=p,
        harmonics=3,
        scale=np.array([0.05, 0.05, 0.05, 0.4, 0.4, 0.4]),
        home=np.asarray(p.home_pose),
        period=2.0,
        t=np.linspace(0.0, 2.0, 40, endpoint=False),
        cols=cols,
        theta=p.parameters(),
        kappa_max=1e3,
        min_margin=0.05,
        max_leg_speed=0.15,
        max_leg_force=60.0,
    )
    start, _ = design.feasible(rng.uniform(-1, 1, 24))
    for coefficients in (start, 1.8 * start):  # feasible, then beyond the limits (penalised)
        value, grad = design.objective(coefficients, 100.0)
        log_cond, _ = design.evaluate(coefficients[None, :])
        num = np.zeros(len(grad))
        for j in range(len(grad)):
            e = np.zeros(len(grad))
            e[j] = 1e-5
            num[j] = (
                design.objective(coefficients + e, 100.0)[0]
                - design.objective(coefficients - e, 100.0)[0]
            ) / 2e-5
        assert np.linalg.norm(grad - num) <= 1e-4 * np.linalg.norm(num)
    assert value > float(log_cond[0])  # the penalty acts beyond the limits


def test_excitation_design_is_kept_and_rebuilt_identically(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("STEWART_CACHE_DIR", str(tmp_path))
    p = stewart.Platform.default()
    kw = {"period": 2.0, "periods": 1, "harmonics": 3, "samples": 40, "max_iterations": 4}
    first = idn.excitation(p, **kw)
    files = list(tmp_path.glob("excitation-*.json"))
    assert len(files) == 1
    assert idn.excitation(p, **kw) is first  # the same process: the same object
    idn._EXCITATIONS.clear()
    again = idn.excitation(p, **kw)  # another process would read the file
    assert again is not first
    assert np.array_equal(again.a, first.a) and np.array_equal(again.b, first.b)
    assert again.condition_number == first.condition_number
    # A file that is not a design is ignored and the design recomputed, identically.
    files[0].write_text("{not json")
    idn._EXCITATIONS.clear()
    fresh = idn.excitation(p, **kw)
    assert np.array_equal(fresh.a, first.a)
    # Another platform is another design, in a file of its own.
    idn.excitation(p.with_payload(0.3, [0.0, 0.0, 0.01]), **kw)
    assert len(list(tmp_path.glob("excitation-*.json"))) == 2


def test_cli_identify_writes_the_parameter_file_and_the_fit(tmp_path: Path) -> None:
    from stewart.cli import main

    truth = _truth(False)
    prior = _prior(truth)
    tr = stewart.Trajectory.per_axis_sine(
        [0.015, 0.015, 0.01, 0.06, 0.06, 0.08],
        [0.5, 0.7, 0.9, 0.6, 0.8, 0.4],
        offset=prior.home_pose,
    ) + stewart.Trajectory.per_axis_sine(
        [0.004, 0.004, 0.003, 0.02, 0.02, 0.03], [2.3, 1.9, 2.9, 2.1, 3.1, 1.7], offset=np.zeros(6)
    )
    ctrl = stewart.Controller.pd_plus([4000.0] * 6, [150.0] * 6)
    result = stewart.simulate(truth, tr, ctrl, 4.0, model=prior)
    path = result.save(tmp_path / "run.npz")
    prior_file = tmp_path / "prior.toml"
    prior.to_toml(prior_file)
    out = tmp_path / "fit"
    code = main(
        ["identify", str(path), "--prior", str(prior_file), "--out", str(out), "--no-figures"]
    )
    assert code == 0
    ident = stewart.Platform.from_toml(out / "identified.toml")
    fit = json.loads((out / "fit.json").read_text())
    assert fit["samples"] > 3000
    # The payload's mass from the identified file, to 1 %.
    assert abs(ident.parameters()[0] - truth.parameters()[0]) < 0.01 * 0.5
    assert "platform.m" in (out / "fit.md").read_text()
    # A missing file is a usage error naming it.
    assert main(["identify", str(tmp_path / "missing.npz"), "--out", str(out)]) != 0


def test_cli_identify_of_an_adaptive_run_draws_its_estimates(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from stewart.cli import main

    truth = _truth(False)
    prior = _prior(truth)
    tr = stewart.Trajectory.per_axis_sine(
        [0.015, 0.015, 0.01, 0.06, 0.06, 0.08],
        [0.5, 0.7, 0.9, 0.6, 0.8, 0.4],
        offset=prior.home_pose,
    ) + stewart.Trajectory.per_axis_sine(
        [0.004, 0.004, 0.003, 0.02, 0.02, 0.03], [2.3, 1.9, 2.9, 2.1, 3.1, 1.7], offset=np.zeros(6)
    )
    gamma = np.zeros(17)
    gamma[0], gamma[1:4], gamma[4:10] = 200.0, 2.0, 0.02
    law = stewart.Controller.adaptive_slotine_li(4000.0 / 150.0, 150.0, gamma)
    result = stewart.simulate(truth, tr, law, 3.0, model=prior)
    path = result.save(tmp_path / "adaptive.npz")
    prior_file = tmp_path / "prior.toml"
    prior.to_toml(prior_file)
    out = tmp_path / "fit"
    assert main(["identify", str(path), "--prior", str(prior_file), "--out", str(out)]) == 0
    assert (out / "estimates.png").stat().st_size > 0
    assert "estimates.png" in (out / "fit.md").read_text()
    # A run without an adaptive law has no estimates to draw.
    fixed = stewart.simulate(truth, tr, stewart.Controller.slotine_li(26.7, 150.0), 0.2)
    assert estimate_figure(fixed, tmp_path / "none.png") is None
