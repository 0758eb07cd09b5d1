//! Controller properties (docs/equations.md §4, §7.8, §7.9): the Lyapunov identities of every law at
//! random states and times, the Coriolis pitfall of PD+, the exact linear closed loop of computed
//! torque, convergence on Case 2, and gain validation.
//!
//! `V̇` is measured by central differences of the law's `V` along the closed-loop flow under
//! continuous control: from a state `(pose, t)` with the law's force `u` at that state, the
//! acceleration `a = forward_dynamics(pose, t, u)` gives the state at `±ε` to second order
//! (twist `t ± εa`, pose advanced by the mid-point twist `t ± ½εa` over `±ε`), with the
//! reference at time `τ ± ε`.

use nalgebra::{Matrix3, Vector3, Vector6};
use stewart_core::*;

// ---------------------------------------------------------------------------------------------
// Deterministic pseudo-random states.

/// SplitMix64: a small, fixed, platform-independent generator.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [-a, a).
    fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.uniform() - 1.0)
    }
    /// A vector of norm at most `max` (uniform direction, norm uniform in [0.1 max, max]).
    fn ball(&mut self, max: f64) -> Vector3<f64> {
        loop {
            let d = Vector3::new(self.sym(1.0), self.sym(1.0), self.sym(1.0));
            let n = d.norm();
            if n > 1e-3 && n <= 1.0 {
                return d * (max * (0.1 + 0.9 * self.uniform()) / n);
            }
        }
    }
}

/// A random state of docs/equations.md §7: within ±2 cm and ±0.15 rad of home, |v| ≤ 0.35 m/s,
/// |w| ≤ 1.7 rad/s, and a random time in [0, 1] s.
struct Sample {
    pose: Pose,
    twist: Vector6<f64>,
    time: f64,
}

fn samples(seed: u64, count: usize, home: &Vector6<f64>) -> Vec<Sample> {
    let mut rng = Rng(seed);
    (0..count)
        .map(|_| {
            let x = home
                + Vector6::new(
                    rng.sym(0.02),
                    rng.sym(0.02),
                    rng.sym(0.02),
                    rng.sym(0.15),
                    rng.sym(0.15),
                    rng.sym(0.15),
                );
            let v = rng.ball(0.35);
            let w = rng.ball(1.7);
            Sample {
                pose: Pose::from_vector(&x),
                twist: Vector6::new(v[0], v[1], v[2], w[0], w[1], w[2]),
                time: rng.uniform(),
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Platforms, gains and laws.

/// The default platform with ideal actuators.
fn ideal() -> Platform {
    Platform::default().with_ideal_actuators()
}

/// Ideal actuators, viscous friction, an offset centre of mass and a full inertia tensor.
fn general() -> Platform {
    let mut p = ideal();
    p.com = Vector3::new(0.004, -0.003, 0.01);
    p.inertia = Matrix3::new(3e-3, 2e-4, -1e-4, 2e-4, 2.5e-3, 3e-4, -1e-4, 3e-4, 5e-3);
    p.legs.viscous_friction = 3.0;
    p.validate().unwrap();
    p
}

fn kp() -> Vector6<f64> {
    Vector6::new(3000.0, 3500.0, 4000.0, 4500.0, 5000.0, 5500.0)
}

fn kd() -> Vector6<f64> {
    Vector6::new(100.0, 120.0, 140.0, 160.0, 180.0, 200.0)
}

fn lambda() -> Vector6<f64> {
    Vector6::new(20.0, 25.0, 30.0, 35.0, 40.0, 45.0)
}

/// The reference of a trajectory at time `t`.
fn reference(p: &Platform, traj: &Trajectory, t: f64) -> JointReference {
    p.joint_reference(&traj.sample(t)).unwrap()
}

/// Calls `f` with the controller input at a state and time.
fn with_input<R>(
    p: &Platform,
    traj: &Trajectory,
    pose: &Pose,
    twist: &Vector6<f64>,
    t: f64,
    f: impl FnOnce(&ControlInput) -> R,
) -> R {
    let model = p.joint_dynamics(pose).unwrap();
    let legs = &model.task.legs;
    let input = ControlInput {
        platform: p,
        q: legs.length,
        qd: legs.rates(twist),
        model: &model,
        reference: reference(p, traj, t),
    };
    f(&input)
}

/// `V̇` by central differences of `V` along the closed-loop flow under continuous control,
/// Richardson-extrapolated: `(4 D(ε) − D(2ε)) / 3` with `D(h) = (V(h) − V(−h)) / 2h`.
///
/// The closed loops are stiff (`K_p/m` up to ~2e4 s⁻²), so a plain central difference carries
/// an `O(ε²)` error of ~7e4·ε² relative, which swamps the identities below ε ~ 1e-6, where
/// rounding starts to grow. One extrapolation step removes the `ε²` term; at ε = 3e-5 the
/// remaining gap is 1e-11 to 2e-9 relative (plain central differences reach 3e-8 to 1e-7 at
/// best, at ε ≈ 3e-7).
fn vdot_by_differences(
    p: &Platform,
    law: &mut dyn Controller,
    traj: &Trajectory,
    s: &Sample,
    eps: f64,
) -> f64 {
    let u = with_input(p, traj, &s.pose, &s.twist, s.time, |i| law.force(i));
    let a = p.forward_dynamics(&s.pose, &s.twist, &u).unwrap();
    let v_at = |h: f64| {
        // Second-order accurate state at time h along the flow.
        let twist = s.twist + a * h;
        let mid = s.twist + a * (0.5 * h);
        let pose = s.pose.advanced(&mid, h);
        with_input(p, traj, &pose, &twist, s.time + h, |i| law.lyapunov(i))
    };
    let central = |h: f64| (v_at(h) - v_at(-h)) / (2.0 * h);
    (4.0 * central(eps) - central(2.0 * eps)) / 3.0
}

/// The tracking errors `e = q − q_d`, `ė = q̇ − q̇_d` and the rates `q̇` at a sample.
fn errors(
    p: &Platform,
    traj: &Trajectory,
    s: &Sample,
) -> (Vector6<f64>, Vector6<f64>, Vector6<f64>) {
    with_input(p, traj, &s.pose, &s.twist, s.time, |i| {
        let (e, ed) = i.errors();
        (e, ed, i.qd)
    })
}

/// The quadratic form `xᵀ diag(d) x`.
fn quad(d: &Vector6<f64>, x: &Vector6<f64>) -> f64 {
    x.dot(&d.component_mul(x))
}

/// Step of the differences (s).
const EPS: f64 = 3e-5;
/// Relative tolerance of the identities (the prototype reached 2e-10 to 2e-9).
const IDENTITY_TOL: f64 = 1e-6;

/// The relative gaps `|V̇_fd − V̇| / |V̇|` over 200 random samples, sorted, with the theory's `V̇`.
fn identity_errors(
    p: &Platform,
    law: &mut dyn Controller,
    traj: &Trajectory,
    theory: &dyn Fn(&Platform, &Sample) -> f64,
    seed: u64,
) -> Vec<f64> {
    let mut gaps: Vec<f64> = samples(seed, 200, &p.home_pose)
        .iter()
        .map(|s| {
            let fd = vdot_by_differences(p, law, traj, s, EPS);
            let th = theory(p, s);
            assert!(th < 0.0, "V̇ = {th} must be negative at a moving state");
            (fd - th).abs() / th.abs()
        })
        .collect();
    gaps.sort_by(f64::total_cmp);
    gaps
}

/// The largest relative gap of [`identity_errors`].
fn worst_identity_error(
    p: &Platform,
    law: &mut dyn Controller,
    traj: &Trajectory,
    theory: &dyn Fn(&Platform, &Sample) -> f64,
    seed: u64,
) -> f64 {
    *identity_errors(p, law, traj, theory, seed).last().unwrap()
}

fn case2(p: &Platform) -> Trajectory {
    Trajectory::case2_printed(&p.home_pose)
}

fn platforms() -> [(&'static str, Platform); 2] {
    [("ideal", ideal()), ("general", general())]
}

// ---------------------------------------------------------------------------------------------
// §7.8: Lyapunov identities.

#[test]
fn pd_plus_lyapunov_identity() {
    for (name, p) in platforms() {
        let traj = case2(&p);
        let mut law = PdPlus::new(kp(), kd(), None).unwrap();
        let theory = |p: &Platform, s: &Sample| {
            let (_, ed, _) = errors(p, &case2(p), s);
            -quad(&kd(), &ed)
        };
        let worst = worst_identity_error(&p, &mut law, &traj, &theory, 1);
        println!("PD+ ({name}): worst relative V̇ error {worst:.2e}");
        assert!(worst < IDENTITY_TOL, "PD+ ({name}): {worst:e}");
    }
}

#[test]
fn slotine_li_lyapunov_identity() {
    for (name, p) in platforms() {
        let traj = case2(&p);
        let mut law = SlotineLi::new(lambda(), kd(), None).unwrap();
        let theory = |p: &Platform, s: &Sample| {
            let (e, ed, _) = errors(p, &case2(p), s);
            let le = lambda().component_mul(&e);
            -quad(&kd(), &ed) - quad(&kd(), &le)
        };
        let worst = worst_identity_error(&p, &mut law, &traj, &theory, 2);
        println!("Slotine-Li ({name}): worst relative V̇ error {worst:.2e}");
        assert!(worst < IDENTITY_TOL, "Slotine-Li ({name}): {worst:e}");
    }
}

#[test]
fn computed_torque_lyapunov_identity() {
    for (name, p) in platforms() {
        let traj = case2(&p);
        let mut law = ComputedTorque::new(kp(), kd(), None).unwrap();
        let theory = |p: &Platform, s: &Sample| {
            let (_, ed, _) = errors(p, &case2(p), s);
            -quad(&kd(), &ed)
        };
        let worst = worst_identity_error(&p, &mut law, &traj, &theory, 3);
        println!("computed torque ({name}): worst relative V̇ error {worst:.2e}");
        assert!(worst < IDENTITY_TOL, "computed torque ({name}): {worst:e}");
    }
}

#[test]
fn pd_gravity_lyapunov_identity() {
    for (name, p) in platforms() {
        let target = p.home_pose + Vector6::new(0.01, -0.005, 0.008, 0.05, -0.03, 0.04);
        let traj = Trajectory::Hold(target);
        let mut law = PdGravity::new(kp(), kd(), None).unwrap();
        let theory = |p: &Platform, s: &Sample| {
            let (_, _, qd) = errors(p, &Trajectory::Hold(target), s);
            -quad(&kd(), &qd) - p.legs.viscous_friction * qd.norm_squared()
        };
        let worst = worst_identity_error(&p, &mut law, &traj, &theory, 4);
        println!("PD+gravity ({name}): worst relative V̇ error {worst:.2e}");
        assert!(worst < IDENTITY_TOL, "PD+gravity ({name}): {worst:e}");
    }
}

/// PD+ with the pitfall of docs/equations.md §2.4: `c_q(q, q̇_d)` in place of `C_q(q, q̇) q̇_d`.
#[derive(Debug, Clone)]
struct PdPlusWithCoriolisVector(PdPlus);

impl Controller for PdPlusWithCoriolisVector {
    fn name(&self) -> &'static str {
        "pd_plus_with_coriolis_vector"
    }
    fn force(&mut self, input: &ControlInput) -> Vector6<f64> {
        let (e, ed) = input.errors();
        let r = &input.reference;
        input.mass_times(&r.qdd)
            + input.model.coriolis(input.platform, &r.qd)
            + input.model.gravity
            + input.friction()
            - self.0.kp.component_mul(&e)
            - self.0.kd.component_mul(&ed)
    }
    fn lyapunov(&self, input: &ControlInput) -> f64 {
        self.0.lyapunov(input)
    }
    fn force_limit(&self) -> Option<f64> {
        None
    }
}

#[test]
fn pd_plus_with_the_coriolis_vector_breaks_the_identity() {
    for (name, p) in platforms() {
        let traj = case2(&p);
        let mut law = PdPlusWithCoriolisVector(PdPlus::new(kp(), kd(), None).unwrap());
        let theory = |p: &Platform, s: &Sample| {
            let (_, ed, _) = errors(p, &case2(p), s);
            -quad(&kd(), &ed)
        };
        // The same samples as the PD+ identity test (seed 1).
        let gaps = identity_errors(&p, &mut law, &traj, &theory, 1);
        let (median, worst) = (gaps[gaps.len() / 2], *gaps.last().unwrap());
        let failing = gaps.iter().filter(|&&g| g > IDENTITY_TOL).count();
        println!(
            "PD+ with c_q(q, q̇_d) ({name}): relative V̇ error median {median:.2e}, worst \
             {worst:.2e}; {failing}/{} samples beyond {IDENTITY_TOL:e}",
            gaps.len()
        );
        // The identity must fail visibly (prototype: 9e-3), far beyond the tolerance that the
        // correct law meets. Single samples can fall close to it, where ėᵀ C_q(q, ė) q̇_d
        // happens to vanish, so the test asserts on the worst and the median.
        assert!(worst > 1e-3, "PD+ pitfall ({name}) not caught: {worst:e}");
        assert!(median > 1e-4, "PD+ pitfall ({name}): median {median:e}");
        assert!(
            failing * 10 >= gaps.len() * 9,
            "PD+ pitfall ({name}): {failing}"
        );
    }
}

#[test]
fn the_pitfall_term_is_the_christoffel_product_of_the_rate_error() {
    // c_q(q, q̇_d) − C_q(q, q̇) q̇_d = −C_q(q, ė) q̇_d: the identity error of the pitfall is
    // ėᵀ C_q(q, ė) q̇_d, which the differences above see.
    let p = general();
    let traj = case2(&p);
    for s in samples(7, 50, &p.home_pose) {
        with_input(&p, &traj, &s.pose, &s.twist, s.time, |i| {
            let (_, ed) = i.errors();
            let qd_d = i.reference.qd;
            let pitfall = i.model.coriolis(&p, &qd_d) - i.christoffel(&qd_d);
            let expect = -i.model.christoffel_product(&p, &ed, &qd_d);
            assert!(
                (pitfall - expect).amax() < 1e-10 * (1.0 + expect.amax()),
                "{pitfall} {expect}"
            );
        });
    }
}

// ---------------------------------------------------------------------------------------------
// §7.9: simulations.

fn no_interrupt() -> impl FnMut(f64) -> bool {
    |_| false
}

/// Case 2 from a start off the trajectory: 2 mm up, 1.5 mm sideways, 0.01 rad of roll, at rest.
fn perturbed_case2(p: &Platform, substeps: Option<usize>, continuous: bool) -> RunOptions {
    let start = case2(p).sample(0.0).pose;
    let pose = Pose::from_vector(&(start + Vector6::new(0.0015, 0.0, 0.002, 0.01, 0.0, 0.0)));
    RunOptions {
        substeps,
        duration: 1.0,
        initial_pose: Some(pose),
        initial_twist: Some(Vector6::zeros()),
        continuous_control: continuous,
        model: None,
        ..RunOptions::default()
    }
}

/// The solution of `ë + k_d ė + k_p e = 0` with `e(0) = e0`, `ė(0) = ed0` (not critical).
fn second_order(kp: f64, kd: f64, e0: f64, ed0: f64, t: f64) -> f64 {
    let disc = kd * kd - 4.0 * kp;
    if disc > 0.0 {
        let root = disc.sqrt();
        let (r1, r2) = (0.5 * (-kd + root), 0.5 * (-kd - root));
        let c1 = (ed0 - r2 * e0) / (r1 - r2);
        let c2 = e0 - c1;
        c1 * (r1 * t).exp() + c2 * (r2 * t).exp()
    } else {
        assert!(disc < 0.0, "critical damping is not handled");
        let (sigma, omega) = (-0.5 * kd, 0.5 * (-disc).sqrt());
        (sigma * t).exp()
            * (e0 * (omega * t).cos() + (ed0 - sigma * e0) / omega * (omega * t).sin())
    }
}

#[test]
fn computed_torque_error_follows_the_linear_closed_loop() {
    // Legs 1–3: real distinct roots (−10 and −50, −15 and −40, −20 and −30);
    // legs 4–6: complex roots (−20 ± 24.5i, −15 ± 33.9i, −25 ± 37.1i).
    let kp = Vector6::new(500.0, 600.0, 600.0, 1000.0, 1375.0, 2000.0);
    let kd = Vector6::new(60.0, 55.0, 50.0, 40.0, 30.0, 50.0);
    for (name, p) in platforms() {
        let traj = case2(&p);
        let opts = perturbed_case2(&p, None, true);
        let mut law = ComputedTorque::new(kp, kd, None).unwrap();
        let r = simulate(&p, &traj, &mut law, &opts, &mut no_interrupt(), 0).unwrap();
        assert_eq!(r.status, Some(RunStatus::Completed));
        let e0 = r.q[0] - r.q_desired[0];
        let ed0 = r.qd[0] - r.qd_desired[0];
        assert!(
            e0.amax() > 1e-3,
            "the start must be off the trajectory: {e0}"
        );
        let mut worst: f64 = 0.0;
        for (k, &t) in r.time.iter().enumerate() {
            let e = r.q[k] - r.q_desired[k];
            for i in 0..6 {
                let exact = second_order(kp[i], kd[i], e0[i], ed0[i], t);
                worst = worst.max((e[i] - exact).abs());
            }
        }
        println!("computed torque ({name}): max |e − e_analytic| = {worst:.2e} m");
        assert!(worst < 1e-9, "computed torque ({name}): {worst:e} m");
    }
}

/// Largest `|q − q_d|` after `t0`, and at the start.
fn tracking(r: &SimResult, t0: f64) -> (f64, f64) {
    let k = r.time.iter().position(|&t| t >= t0).unwrap();
    let late = (k..r.time.len())
        .map(|i| (r.q[i] - r.q_desired[i]).amax())
        .fold(0.0, f64::max);
    ((r.q[0] - r.q_desired[0]).amax(), late)
}

#[test]
fn slotine_li_and_pd_plus_converge_on_case2_from_perturbed_starts() {
    // From rest, 3 mm and 0.01 rad off the start of Case 2, with ideal actuators and 10 substeps.
    // Under ZOH at 1 kHz the error falls to a floor of ~2e-6 m set by the hold; under
    // continuous control it keeps falling exponentially.
    let p = ideal();
    let traj = case2(&p);
    struct Case {
        name: &'static str,
        law: Box<dyn Controller>,
        /// Bounds on max |e| after 0.3 s and |e| at 1 s, ZOH then continuous (m).
        late: [f64; 2],
        end: [f64; 2],
    }
    let cases = vec![
        Case {
            name: "PD+",
            law: Box::new(
                PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap(),
            ),
            // Measured: 2.5e-5, 2.4e-5 after 0.3 s; 1.9e-6, 6.3e-8 at 1 s.
            late: [5e-5, 5e-5],
            end: [5e-6, 2e-7],
        },
        Case {
            name: "Slotine-Li",
            law: Box::new(
                SlotineLi::new(Vector6::repeat(30.0), Vector6::repeat(150.0), None).unwrap(),
            ),
            // Measured: 4.2e-6, 4.2e-6 after 0.3 s; 1.5e-6, 2e-11 at 1 s.
            late: [1e-5, 1e-5],
            end: [5e-6, 1e-9],
        },
    ];
    for mut case in cases {
        let name = case.name;
        for (j, continuous) in [false, true].into_iter().enumerate() {
            let opts = perturbed_case2(&p, Some(10), continuous);
            let r = simulate(&p, &traj, case.law.as_mut(), &opts, &mut no_interrupt(), 0).unwrap();
            assert_eq!(r.status, Some(RunStatus::Completed));
            let (start, late) = tracking(&r, 0.3);
            let end = (r.q.last().unwrap() - r.q_desired.last().unwrap()).amax();
            let (v0, v1) = (r.lyapunov[0], *r.lyapunov.last().unwrap());
            println!(
                "{name} (continuous {continuous}): |e| {start:.2e} at 0, {late:.2e} after 0.3 s, \
                 {end:.2e} at 1 s; V {v0:.2e} -> {v1:.2e}"
            );
            assert!(start > 2e-3, "{name}: the start must be off the trajectory");
            assert!(late < case.late[j], "{name} ({continuous}): {late:e}");
            assert!(end < case.end[j], "{name} ({continuous}): {end:e}");
            if continuous {
                // V is non-increasing and falls by more than eight orders of magnitude.
                let rise = r
                    .lyapunov
                    .windows(2)
                    .map(|w| w[1] - w[0])
                    .fold(f64::MIN, f64::max);
                assert!(rise <= 1e-12 * v0, "{name}: V rose by {rise:e}");
                assert!(v1 < 1e-8 * v0, "{name}: {v1:e}");
            } else {
                assert!(v1 < 1e-5 * v0, "{name}: {v1:e}");
            }
        }
    }
}

#[test]
fn pd_plus_with_dc_motors_converges_on_case2() {
    // docs/equations.md §3.4: PD+ at 1 kHz through the current loop at 10 kHz, from rest at the
    // trajectory's start pose: max |e| 9.9e-5 m, 5.7e-6 m after 0.3 s in the prototype
    // (measured here: 1.09e-4 m and 5.75e-6 m).
    let p = Platform::default();
    let traj = case2(&p);
    let mut law = PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap();
    let opts = RunOptions {
        initial_twist: Some(Vector6::zeros()),
        ..RunOptions::default()
    };
    let r = simulate(&p, &traj, &mut law, &opts, &mut no_interrupt(), 0).unwrap();
    assert_eq!(r.status, Some(RunStatus::Completed));
    let (_, late) = tracking(&r, 0.3);
    let (_, all) = tracking(&r, 0.0);
    println!("PD+ with DC motors: max |e| {all:.2e}, after 0.3 s {late:.2e}");
    assert!(all < 2e-4, "{all:e}");
    assert!(late < 1e-5, "{late:e}");
}

// ---------------------------------------------------------------------------------------------
// Gain validation.

fn refused_name<T: std::fmt::Debug>(r: Result<T>) -> String {
    match r {
        Err(Error::InvalidInput { name, reason }) => {
            assert!(reason.contains("gain") || name == "force_limit", "{reason}");
            name
        }
        other => panic!("expected an invalid-input error, got {other:?}"),
    }
}

#[test]
fn gains_must_be_finite_and_positive() {
    let good = Vector6::repeat(100.0);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, -0.0] {
        let mut g = good;
        g[3] = bad;
        assert_eq!(refused_name(PdPlus::new(g, good, None)), "kp");
        assert_eq!(refused_name(PdPlus::new(good, g, None)), "kd");
        assert_eq!(refused_name(PdGravity::new(g, good, None)), "kp");
        assert_eq!(refused_name(PdGravity::new(good, g, None)), "kd");
        assert_eq!(refused_name(ComputedTorque::new(g, good, None)), "kp");
        assert_eq!(refused_name(ComputedTorque::new(good, g, None)), "kd");
        assert_eq!(refused_name(SlotineLi::new(g, good, None)), "lambda");
        assert_eq!(refused_name(SlotineLi::new(good, g, None)), "kd");
        assert_eq!(
            refused_name(PdPlus::new(good, good, Some(bad))),
            "force_limit"
        );
    }
    // The message names the entry and its value.
    let mut g = good;
    g[2] = -5.0;
    let msg = PdPlus::new(good, g, None).unwrap_err().to_string();
    assert!(
        msg.contains("kd") && msg.contains("entry 2") && msg.contains("-5"),
        "{msg}"
    );
    assert!(PdPlus::new(good, good, Some(50.0)).is_ok());
}
