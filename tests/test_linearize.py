"""Linearization: exact Jacobians against central differences of the nonlinear model, the
PD eigenvalue identity, small-signal agreement with the nonlinear simulation (open loop,
continuous closed loop, the 1 kHz loop with and without command delay, DC motors), the
python-control round trip and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st_

import stewart as st
from stewart.errors import InputError, SingularityError, UnreachablePoseError

TILTED = np.array([0.012, -0.008, 0.225, 0.06, -0.05, 0.12])


def _skew(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def _exp(phi):
    th = np.linalg.norm(phi)
    k = _skew(phi)
    if th < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + np.sin(th) / th * k + (1 - np.cos(th)) / th**2 * k @ k


def _jl_inv(phi):
    th = np.linalg.norm(phi)
    k = _skew(phi)
    if th < 1e-8:
        return np.eye(3) - 0.5 * k
    c = 1 / th**2 - (1 + np.cos(th)) / (2 * th * np.sin(th))
    return np.eye(3) - 0.5 * k + c * k @ k


def _motor(platform):
    a = platform.to_dict()["actuator"]
    n = 2 * np.pi / a["screw_lead"]
    return {
        "nkt": n * a["torque_constant"],
        "emf": n * a["back_emf_constant"],
        "jr": a["rotor_inertia"] * n * n,
        "br": a["rotor_damping"] * n * n,
        "R": a["armature_resistance"],
        "L": a["armature_inductance"],
    }


def _derivative(platform, pose0, twist0, x, u, motors):
    """The nonlinear state derivative in the linear model's coordinates, composed from the
    public task-space terms and the motor equations (spec formulas, not the linearizer)."""
    r0 = st.rotation_matrix(pose0[3:])
    pos = pose0[:3] + x[:3]
    rot = _exp(x[3:6]) @ r0
    pose = np.concatenate([pos, st.euler_angles(rot)])
    t = twist0 + x[6:12]
    j = platform.jacobian(pose)
    cv = platform.to_dict()["legs"]["viscous_friction"]
    mx = platform.mass_matrix(pose)
    h = platform.bias_wrench(pose, t)
    g = platform.gravity_wrench(pose)
    jdot_t = platform.leg_accelerations(pose, t, np.zeros(6))
    out = np.zeros_like(x)
    if motors is None:
        rhs = j.T @ (u - cv * (j @ t)) - h - g
        acc = np.linalg.solve(mx, rhs)
    else:
        m = motors
        i = x[12:18]
        mt = mx + m["jr"] * j.T @ j
        leg = m["nkt"] * i - (cv + m["br"]) * (j @ t) - m["jr"] * jdot_t
        acc = np.linalg.solve(mt, j.T @ leg - h - g)
        out[12:18] = (u - m["R"] * i - m["emf"] * (j @ t)) / m["L"]
    w0, w = twist0[3:], t[3:]
    out[:3] = t[:3]
    out[3:6] = _jl_inv(x[3:6]) @ (w - _exp(x[3:6]) @ w0)
    out[6:12] = acc
    return out


poses = st_.tuples(
    *[st_.floats(-0.015, 0.015)] * 2,
    st_.floats(0.20, 0.23),
    *[st_.floats(-0.12, 0.12)] * 3,
).map(np.array)
twists = st_.tuples(*[st_.floats(-0.2, 0.2)] * 3, *[st_.floats(-1.0, 1.0)] * 3).map(np.array)


@settings(max_examples=6, deadline=None)
@given(pose=poses, twist=twists, motors=st_.booleans())
def test_jacobians_match_central_differences(pose, twist, motors):
    base = st.Platform.default()
    platform = base if motors else base.with_ideal_actuators()
    inputs = ("voltage",) if motors else ("force",)
    model = st.linearize(platform, pose, twist=twist, inputs=inputs, outputs=("q", "qd"))
    op = model.operating_point
    m = _motor(platform) if motors else None
    n = model.A.shape[0]
    x0 = np.zeros(n)
    if motors:
        x0[12:18] = op["current"]
        u0 = op["voltage"]
    else:
        u0 = op["forces"]
    steps = np.r_[np.full(6, 1e-5), np.full(6, 1e-4), np.full(n - 12, 1e-4)]

    def f(x, u):
        return _derivative(platform, pose, twist, x, u, m)

    dirs = np.eye(n) * steps
    a_fd = np.column_stack(
        [(f(x0 + e, u0) - f(x0 - e, u0)) / (2 * s) for e, s in zip(dirs, steps, strict=True)]
    )
    hu = 1e-3
    b_fd = np.column_stack([(f(x0, u0 + e) - f(x0, u0 - e)) / (2 * hu) for e in np.eye(6) * hu])
    for lo, hi in [(0, 6), (6, 12), (12, n)]:
        if hi > lo:
            scale = np.abs(model.A[lo:hi]).max()
            assert np.abs(model.A[lo:hi] - a_fd[lo:hi]).max() < 1e-6 * scale
            bscale = max(np.abs(model.B[lo:hi]).max(), 1e-300)
            assert np.abs(model.B[lo:hi] - b_fd[lo:hi]).max() <= 1e-6 * bscale

    # Outputs: q and qd against differences of inverse kinematics and leg rates.
    def y(x):
        r = _exp(x[3:6]) @ st.rotation_matrix(pose[3:])
        p6 = np.concatenate([pose[:3] + x[:3], st.euler_angles(r)])
        rates = platform.leg_rates(p6, twist + x[6:12])
        return np.concatenate([platform.inverse_kinematics(p6), rates])

    c_fd = np.column_stack(
        [(y(x0 + e) - y(x0 - e)) / (2 * s) for e, s in zip(np.diag(steps), steps, strict=True)]
    )
    assert np.abs(model.C - c_fd).max() < 1e-6 * np.abs(model.C).max()


def _companion(mx, k, d):
    return np.block(
        [[np.zeros((6, 6)), np.eye(6)], [-np.linalg.solve(mx, k), -np.linalg.solve(mx, d)]]
    )


def _same_spectrum(got, expect, tol):
    for lam in expect:
        nearest = got[np.argmin(np.abs(got - lam))]
        assert abs(nearest - lam) < tol * abs(lam), (lam, nearest)


@pytest.mark.parametrize("at", ["home", "tilted"])
def test_pd_gravity_eigenvalues_equal_the_mass_damper_spring_identity(at):
    platform = st.Platform.default().with_ideal_actuators()
    pose = platform.home_pose if at == "home" else TILTED
    kp, kd = np.array([4000, 3500, 4200, 3900, 4100, 3800.0]), np.full(6, 150.0)
    ctrl = st.Controller.pd_gravity(kp, kd)
    model = st.linearize(platform, pose, controller=ctrl)
    j = platform.jacobian(pose)
    mx = platform.mass_matrix(pose)
    k, d = j.T @ np.diag(kp) @ j, j.T @ np.diag(kd) @ j
    _same_spectrum(model.poles(), np.linalg.eigvals(_companion(mx, k, d)), 1e-8)


def test_frozen_holding_forces_add_the_stiffness_of_gravity():
    # u = u0 − K_p δq − K_d δq̇ on the open-loop plant: the stiffness of Jᵀ(x) u0 − g_x(x),
    # here by central differences along the rotation-vector coordinates, joins Jᵀ K_p J.
    platform = st.Platform.default().with_ideal_actuators()
    kp, kd = 3000.0, 120.0
    plant = st.linearize(platform, TILTED, inputs=("force",), outputs=("q", "qd"))
    u0 = plant.operating_point["forces"]
    a = plant.A + plant.B @ (-kp * plant.C[:6] - kd * plant.C[6:])
    r0 = st.rotation_matrix(TILTED[3:])

    def net(x):
        p6 = np.concatenate([TILTED[:3] + x[:3], st.euler_angles(_exp(x[3:]) @ r0)])
        return platform.jacobian(p6).T @ u0 - platform.gravity_wrench(p6)

    h = 1e-6
    kg = -np.column_stack([(net(e) - net(-e)) / (2 * h) for e in np.eye(6) * h])
    j = platform.jacobian(TILTED)
    mx = platform.mass_matrix(TILTED)
    expect = np.linalg.eigvals(_companion(mx, kp * j.T @ j + kg, kd * j.T @ j))
    _same_spectrum(np.linalg.eigvals(a), expect, 1e-6)


def test_static_stiffness_of_exact_gravity_compensation():
    platform = st.Platform.default().with_ideal_actuators()
    kp = np.array([4000, 3500, 4200, 3900, 4100, 3800.0])
    ctrl = st.Controller.pd_gravity(kp, 150.0)
    k = st.static_stiffness(platform, TILTED, controller=ctrl)
    j = platform.jacobian(TILTED)
    expect = j.T @ np.diag(kp) @ j
    assert np.abs(k - expect).max() < 1e-8 * np.abs(expect).max()
    modes = st.linearize(platform, TILTED, controller=ctrl).modes()
    # One mode per conjugate pair or real eigenvalue; all twelve eigenvalues, all damped.
    assert sum(1 if md.eigenvalue.imag == 0 else 2 for md in modes) == 12
    assert all(md.damping > 0 for md in modes)
    assert all(md.shape.shape == (6,) and np.isclose(np.abs(md.shape).max(), 1) for md in modes)


def _series(amplitude, period, ticks, seed=1):
    rng = np.random.default_rng(seed)
    values = amplitude * rng.standard_normal((ticks, 6))
    times = np.arange(ticks) * period
    return times, values


def _agree(y_lin, y_nl):
    err = np.abs(y_lin - y_nl).max()
    assert err < 1e-3 * np.abs(y_nl).max(), (err, np.abs(y_nl).max())


def test_open_loop_small_signal_against_the_plant():
    platform = st.Platform.default().with_ideal_actuators()
    model = st.linearize(platform, TILTED, inputs=("force",), control_rate=1000.0)
    u0 = model.operating_point["forces"]
    ticks = 500
    _, du = _series(1e-6 * np.abs(u0).max(), 1e-3, ticks)
    plant = st.Plant(platform)
    plant.reset(TILTED)
    q = [plant.measure().q]
    for k in range(ticks):
        q.append(plant.step(u0 + du[k]).q)
    dq = np.array(q) - model.operating_point["q"]
    y, _ = model.response(np.arange(ticks + 1) * 1e-3, np.vstack([du, du[-1:]]).T)
    _agree(y.T, dq)


def _closed_loop_run(platform, ctrl, model, continuous, seed=2, substeps=None):
    ticks = 500
    amp = 1e-6 * np.abs(model.operating_point["forces"]).max()
    times, d = _series(amp, 1e-3, ticks, seed)
    if continuous:
        # A step from t = 0: continuous control samples the disturbance at every RK4 stage,
        # so a series would switch inside the last stage of each period.
        d = np.tile(d[0], (ticks, 1))
        disturbance = st.Disturbance.step(0.0, d[0])
    else:
        disturbance = st.Disturbance.series(times, d)
    res = st.simulate(
        platform, st.Trajectory.hold(TILTED), ctrl, ticks * 1e-3,
        disturbance=disturbance, initial_pose=TILTED,
        continuous_control=continuous, substeps=substeps,
    )  # fmt: skip
    dq = res.q[: ticks + 1] - model.operating_point["q"]
    return d, dq, ticks


def test_continuous_closed_loop_small_signal_against_simulate():
    platform = st.Platform.default().with_ideal_actuators()
    ctrl = st.Controller.pd_plus(4000.0, 150.0)
    model = st.linearize(platform, TILTED, controller=ctrl, inputs=("disturbance",))
    d, dq, ticks = _closed_loop_run(platform, ctrl, model, continuous=True, substeps=4)
    sampled = model.sample(1e-3)
    y, _ = sampled.response(np.arange(ticks + 1) * 1e-3, np.vstack([d, d[-1:]]).T)
    _agree(y.T, dq)


@pytest.mark.parametrize("motors", [False, True])
def test_discrete_closed_loop_against_the_1khz_simulate(motors):
    base = st.Platform.default()
    platform = base if motors else base.with_ideal_actuators()
    ctrl = st.Controller.slotine_li(20.0, 150.0) if motors else st.Controller.pd_plus(4000.0, 150.0)
    model = st.linearize(
        platform, TILTED, controller=ctrl, inputs=("disturbance",), control_rate=1000.0
    )
    d, dq, ticks = _closed_loop_run(platform, ctrl, model, continuous=False)
    y, _ = model.response(np.arange(ticks + 1) * 1e-3, np.vstack([d, d[-1:]]).T)
    _agree(y.T, dq)


def test_command_delay_against_a_delayed_loop():
    platform = st.Platform.default().with_ideal_actuators()
    ctrl = st.Controller.pd_plus(4000.0, 150.0)
    delay, ticks = 2, 400
    model = st.linearize(
        platform, TILTED, controller=ctrl, inputs=("disturbance",), control_rate=1000.0,
        command_delay=delay,
    )  # fmt: skip
    q0 = model.operating_point["q"]
    times, d = _series(1e-6 * np.abs(model.operating_point["forces"]).max(), 1e-3, ticks, 3)
    plant = st.Plant(platform, disturbance=st.Disturbance.series(times, d))
    meas = plant.reset(TILTED)
    ref = st.JointReference(q0, np.zeros(6), np.zeros(6))
    line = [model.operating_point["forces"]] * delay
    q = [meas.q]
    for _ in range(ticks):
        line.append(ctrl.update(meas, ref))
        meas = plant.step(line.pop(0))
        q.append(meas.q)
    y, _ = model.response(np.arange(ticks + 1) * 1e-3, np.vstack([d, d[-1:]]).T)
    _agree(y.T, np.array(q) - q0)
    # The delay costs phase: the delayed loop is less damped than the undelayed one.
    fast = st.linearize(platform, TILTED, controller=ctrl, control_rate=1000.0)
    assert np.abs(model.poles()).max() > np.abs(fast.poles()).max()


def test_to_control_round_trip():
    control = pytest.importorskip("control")
    platform = st.Platform.default()
    ctrl = st.Controller.pd_plus(4000.0, 150.0)
    for kwargs in ({}, {"control_rate": 1000.0}):
        model = st.linearize(
            platform, TILTED, controller=ctrl, inputs=("reference", "wrench"),
            outputs=("q", "position", "rotation"), **kwargs,
        )  # fmt: skip
        sys = model.to_control()
        assert list(sys.state_labels) == list(model.states)
        assert list(sys.input_labels) == list(model.inputs)
        assert list(sys.output_labels) == list(model.outputs)
        assert (sys.nstates, sys.ninputs, sys.noutputs) == (24, 12, 12)
        t = np.arange(200) * 1e-3
        u = np.zeros((12, t.size))
        u[0] = 1e-4 * np.sin(40 * t)
        u[8] = 0.2 * (t > 0.05)
        resp = control.forced_response(sys, t, u)
        y, _ = model.response(t, u)
        assert np.abs(resp.outputs - y).max() < 1e-9 * np.abs(y).max()


def test_bad_input_is_refused_with_names():
    platform = st.Platform.default()
    with pytest.raises(InputError, match="residual acceleration"):
        st.linearize(platform, TILTED, forces=np.full(6, 5.0))
    model = st.linearize(platform, TILTED, forces=np.full(6, 5.0), motion=True)
    assert np.abs(model.operating_point["accel"]).max() > 1e-3
    with pytest.raises(InputError, match="bogus"):
        st.linearize(platform, TILTED, inputs=("force", "bogus"))
    with pytest.raises(InputError, match="angle"):
        st.linearize(platform, TILTED, outputs=("angle",))
    with pytest.raises(UnreachablePoseError):
        st.linearize(platform, [0, 0, 0.40, 0, 0, 0])
    with pytest.raises(SingularityError):
        st.linearize(platform, TILTED, kappa_max=2.0)
    with pytest.raises(InputError, match="DC-motor"):
        st.linearize(platform.with_ideal_actuators(), TILTED, inputs=("voltage",))
    with pytest.raises(InputError, match="reference"):
        st.linearize(platform, TILTED, inputs=("reference",))
    with pytest.raises(InputError, match="command_delay"):
        st.linearize(platform, TILTED, command_delay=1)


def test_cli_writes_the_models(tmp_path):
    # The Bode figures are drawn by the report's figure test (tests/test_cli.py).
    from stewart.cli import main

    out = tmp_path / "lin"
    pose = ["0.01", "-0.005", "0.22", "0.03", "0.0", "0.05"]
    assert main(["linearize", "case2", "--pose", *pose, "--out", str(out), "--no-figures"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"open_loop.npz", "closed_loop.npz", "closed_loop_discrete.npz"} <= names
    assert {"modes.csv", "stiffness.csv"} <= names
    data = np.load(out / "closed_loop_discrete.npz")
    assert data["A"].shape == (24, 24) and float(data["dt"]) == pytest.approx(1e-3)
    assert list(data["inputs"][:6]) == [f"Lr{i}" for i in range(1, 7)]
    np.testing.assert_allclose(data["op_pose"], np.array(pose, dtype=float))
    # Unreachable pose: exit code 3.
    assert main(["linearize", "case2", "--pose", "0", "0", "0.5", "0", "0", "0"]) == 3


def test_report_section_lists_the_modes_and_stiffness():
    from stewart.report import linearize as lr
    from stewart.scenarios import load_scenario

    analysis = lr.for_scenario(load_scenario("case2"))
    text = "\n".join(lr.markdown(analysis, [("caption", "figures/bode_open_loop.png")]))
    assert text.startswith("## Linearization")
    assert "| 1 | " in text and "Static stiffness" in text
    assert "![caption](figures/bode_open_loop.png)" in text
    # The stiffness is the inverse of the closed loop's static compliance.
    compliance = analysis.closed_loop.select(
        inputs=list(analysis.closed_loop.inputs[6:]), outputs=list(analysis.closed_loop.outputs[6:])
    ).static_gain()
    np.testing.assert_allclose(analysis.stiffness @ compliance, np.eye(6), atol=1e-9)


def test_drive_current_reference_against_the_plant():
    # DC motors behind the drive's current loop, open loop, at the 1 kHz rate with 10 substeps.
    platform = st.Platform.default()
    model = st.linearize(platform, TILTED, inputs=("current",), outputs=("q", "current"),
                         control_rate=1000.0)  # fmt: skip
    assert len(model.states) == 24
    i0 = model.operating_point["current"]
    ticks = 300
    _, di = _series(1e-6 * np.abs(i0).max(), 1e-3, ticks, 4)
    plant = st.Plant(platform, command="current")
    plant.reset(TILTED)
    q = [plant.measure().q]
    for k in range(ticks):
        q.append(plant.step(i0 + di[k]).q)
    y, _ = model.response(np.arange(ticks + 1) * 1e-3, np.vstack([di, di[-1:]]).T)
    _agree(y[:6].T, np.array(q) - model.operating_point["q"])


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"control_rate": True}, "control_rate"),
        ({"control_rate": "1000"}, "control_rate"),
        ({"control_rate": 1000.0, "command_delay": 1.0}, "command_delay"),
        ({"control_rate": 1000.0, "command_delay": -1}, "command_delay"),
        ({"control_rate": 1000.0, "substeps": 0}, "substeps"),
        ({"twist": [0, 0, 0, 0, 0, 1j]}, "twist"),
        ({"forces": [1.0] * 5}, "forces"),
        ({"motion": 1}, "motion"),
        ({"kappa_max": True}, "kappa_max"),
        ({"current_bandwidth": "fast"}, "current_bandwidth"),
    ],
)
def test_bad_arguments_are_named(kwargs, name):
    with pytest.raises(InputError, match=name):
        st.linearize(st.Platform.default(), TILTED, **kwargs)
    with pytest.raises(InputError, match="pose"):
        st.linearize(st.Platform.default(), ["0.0"] * 6)


def test_a_platform_too_heavy_for_finite_dynamics_is_refused_not_nan():
    big = st.Platform.from_dict(
        {**st.Platform.default().to_dict(), "platform": {
            **st.Platform.default().to_dict()["platform"], "mass": 1e308,
            "inertia": (np.eye(3) * 1e300).tolist()}}
    )  # fmt: skip
    home = big.home_pose
    with pytest.raises(InputError, match=r"`platform`.*overflowed.*1e\+?308 kg"):
        st.linearize(big, home)
    with pytest.raises(InputError, match="overflowed"):
        st.linearize(big, home, controller=st.Controller.pd_plus(4000.0, 150.0))
    # Gains that overflow the law, on a platform within reason, name the controller.
    huge = st.Controller.pd_plus(1e308, 1e308)
    with pytest.raises(InputError, match=r"`controller`.*overflowed"):
        st.linearize(st.Platform.default(), st.Platform.default().home_pose, controller=huge)


# --- the controller's own model (a payload the controller does not know) ---------------------

PAYLOAD = (0.8, [0.0, 0.0, 0.05])  # kg, centre of mass in T (m)


def _payload_case():
    nominal = st.Platform.default().with_ideal_actuators()
    plant = nominal.with_payload(PAYLOAD[0], PAYLOAD[1])
    return plant, nominal, st.Controller.pd_plus(4000.0, 150.0)


def test_the_models_set_point_holds_the_plant_offset_by_the_gravity_difference():
    plant, nominal, ctrl = _payload_case()
    lm = st.linearize(plant, TILTED, controller=ctrl, model=nominal)
    q0 = lm.operating_point["q"]
    # PD+ at rest: K_p (q_d - q) + G_model = G_plant, so the offset is ΔG / K_p.
    dg = plant.gravity_forces(TILTED) - nominal.gravity_forces(TILTED)
    offset = lm.operating_point["reference"] - q0
    assert np.abs(offset - dg / 4000.0).max() < 1e-9 * np.abs(dg / 4000.0).max()
    # The model the controller believes in changes the closed-loop modes.
    own = st.linearize(plant, TILTED, controller=ctrl)
    f_model = sorted(md.frequency for md in lm.modes())
    f_own = sorted(md.frequency for md in own.modes())
    assert np.max(np.abs(np.subtract(f_model, f_own)) / np.array(f_own)) > 1e-3
    # A model equal to the plant is the plant's own closed loop.
    same = st.linearize(plant, TILTED, controller=ctrl, model=plant)
    assert np.abs(same.A - own.A).max() < 1e-6 * np.abs(own.A).max()


@pytest.mark.parametrize("law", ["pd_plus", "computed_torque"])
def test_the_models_closed_loop_against_simulate_on_the_model(law):
    plant, nominal, _ = _payload_case()
    ctrl = (
        st.Controller.pd_plus(4000.0, 150.0)
        if law == "pd_plus"
        else st.Controller.computed_torque(900.0, 60.0)
    )
    lm = st.linearize(
        plant, TILTED, controller=ctrl, model=nominal, inputs=("disturbance",),
        control_rate=1000.0,
    )  # fmt: skip
    ticks = 500
    times, d = _series(1e-6 * np.abs(lm.operating_point["forces"]).max(), 1e-3, ticks, 4)
    # The held set point as the model's task pose (the loop maps it back through the model).
    held, *_ = nominal.forward_kinematics(lm.operating_point["reference"], guess=TILTED)
    res = st.simulate(
        plant, st.Trajectory.hold(held), ctrl, ticks * 1e-3, model=nominal,
        disturbance=st.Disturbance.series(times, d), initial_pose=TILTED,
    )  # fmt: skip
    dq = res.q[: ticks + 1] - lm.operating_point["q"]
    y, _ = lm.response(np.arange(ticks + 1) * 1e-3, np.vstack([d, d[-1:]]).T)
    _agree(y.T, dq)
    # The plant's own closed loop (the model ignored) does not describe this run.
    own = st.linearize(plant, TILTED, controller=ctrl, inputs=("disturbance",), control_rate=1000.0)
    y_own, _ = own.response(np.arange(ticks + 1) * 1e-3, np.vstack([d, d[-1:]]).T)
    assert np.abs(y_own.T - dq).max() > 10 * np.abs(y.T - dq).max()


def test_stewart_linearize_scenario_uses_its_model(tmp_path):
    from stewart.report import linearize as lr
    from stewart.scenarios import load_scenario

    path = tmp_path / "payload.toml"
    path.write_text(
        '[scenario]\nname = "payload"\nduration = 0.2\n\n[platform]\nideal_actuators = true\n\n'
        "[platform.platform]\nmass = 2.3\ninertia = [[0.02, 0, 0], [0, 0.02, 0], [0, 0, 0.04]]\n\n"
        "[model]\nplatform = { mass = 1.5, inertia = [[0.02, 0, 0], [0, 0.02, 0], [0, 0, 0.04]] }\n"
        '\n[trajectory]\nkind = "case2_printed"\n\n'
        '[controller]\nkind = "pd_plus"\nkp = 4000.0\nkd = 150.0\n'
    )
    scenario = load_scenario(path)
    pose = scenario.trajectory.sample(0.0)[0]
    analysis = lr.for_scenario(scenario)
    with_model = st.linearize(
        scenario.platform, pose, controller=scenario.controller(), model=scenario.model,
        inputs=("reference", "wrench"), outputs=("q", "position", "rotation"),
    )  # fmt: skip
    without = st.linearize(
        scenario.platform, pose, controller=scenario.controller(),
        inputs=("reference", "wrench"), outputs=("q", "position", "rotation"),
    )  # fmt: skip
    assert np.array_equal(analysis.closed_loop.A, with_model.A)
    assert not np.allclose(analysis.closed_loop.A, without.A, rtol=1e-6, atol=0)
    assert [m.frequency for m in analysis.modes] == [m.frequency for m in with_model.modes()]
