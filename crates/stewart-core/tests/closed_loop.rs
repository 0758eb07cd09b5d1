//! Closed-loop properties: Lyapunov decrease, energy and power balance, substep convergence,
//! set-point offsets under disturbance, and events.

use nalgebra::{Vector3, Vector6};
use stewart_core::*;

mod common;
use common::{max_leg_gap, motor_balance_gap, pdplus};

fn no_interrupt() -> impl FnMut(f64) -> bool {
    |_| false
}

/// A PD+ run (K_p = 4000 N/m, K_d = 150 N·s/m) that must not fail to start.
fn run_pd_plus(p: &Platform, traj: &Trajectory, options: &RunOptions) -> SimResult {
    simulate(p, traj, &mut pdplus(), options, &mut no_interrupt(), 0).unwrap()
}

/// Case 2 started at rest 2 mm above its start pose (docs/equations.md §7.9).
fn case2_options(substeps: Option<usize>) -> RunOptions {
    let p = Platform::default();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let mut pose = traj.sample(0.0).to_task().pose;
    pose.position += Vector3::new(0.0, 0.0, 0.002);
    RunOptions {
        substeps,
        duration: 1.0,
        initial_pose: Some(pose),
        initial_twist: Some(Vector6::zeros()),
        continuous_control: false,
        model: None,
        ..RunOptions::default()
    }
}

#[test]
fn pd_plus_lyapunov_function_does_not_rise_under_zero_order_hold() {
    // From rest 2 mm above the start, with the law held over each 1 ms period. Only the first
    // period may rise: the held damping term −K_d ė(0) keeps acting while ė changes sign, a
    // rise that shrinks with the period (checked below). Every later tick must not rise by
    // more than 1e-8·V(0) (docs/equations.md §7.9 gives 9.4e-10·V(0)).
    let p = Platform::default().with_ideal_actuators();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let r = run_pd_plus(&p, &traj, &case2_options(Some(10)));
    assert_eq!(r.status, Some(RunStatus::Completed));
    let v0 = r.lyapunov[0];
    assert!((v0 - 4.4e-2).abs() < 1e-3, "{v0}");
    let worst = r.lyapunov[1..]
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::MIN, f64::max);
    assert!(worst <= 1e-8 * v0, "largest rise {worst:e} vs V(0) {v0:e}");
    assert!(*r.lyapunov.last().unwrap() < 1e-5 * v0);
    let first_rise = |period: f64| {
        let mut o = case2_options(Some(10));
        o.control_rate = 1.0 / period;
        o.duration = 2.0 * period;
        let r = run_pd_plus(&p, &traj, &o);
        r.lyapunov[1] - r.lyapunov[0]
    };
    let (coarse, fine) = (first_rise(1e-3), first_rise(2.5e-4));
    assert!(fine < coarse / 4.0, "{fine:e} {coarse:e}");
    // Tracking error converges.
    let k = r.time.iter().position(|&t| t >= 0.3).unwrap();
    let late = (k..r.time.len())
        .map(|i| (r.q[i] - r.q_desired[i]).amax())
        .fold(0.0, f64::max);
    assert!(late < 5e-6, "{late}");
}

#[test]
fn zero_order_hold_work_equals_energy_change() {
    // With c_v = 0 and ideal actuators a held u_k does work u_kᵀ (q_{k+1} − q_k) exactly.
    let p = Platform::default().with_ideal_actuators();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let r = run_pd_plus(&p, &traj, &case2_options(Some(10)));
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for k in 0..r.time.len() - 1 {
        let de = r.energy[k + 1] - r.energy[k];
        let work = r.force[k].dot(&(r.q[k + 1] - r.q[k]));
        worst = worst.max((de - work).abs());
        scale = scale.max(work.abs());
    }
    assert!(worst < 1e-9 * scale, "{worst:e} (scale {scale:e})");
}

#[test]
fn free_motion_without_gravity_conserves_energy() {
    let mut p = Platform::default().with_ideal_actuators();
    p.gravity = Vector3::zeros();
    let mut plant = Plant::new(
        p.clone(),
        RunOptions {
            substeps: Some(1),
            ..Default::default()
        },
    )
    .unwrap();
    let twist = Vector6::new(0.01, -0.008, 0.005, 0.1, -0.15, 0.2);
    plant.reset(&p.home(), &twist).unwrap();
    let e0 = plant.energy().unwrap().0;
    for _ in 0..1000 {
        plant.step(&Vector6::zeros()).unwrap();
    }
    let e1 = plant.energy().unwrap().0;
    assert!(((e1 - e0) / e0).abs() < 1e-10, "{e0} {e1}");
}

#[test]
fn conservative_springs_conserve_their_energy_under_continuous_control() {
    // u = G_q(home) − K (q − q_home) evaluated at every stage is conservative: the energy
    // E − G_q(home)ᵀ(q − q_home) + ½K|q − q_home|² is constant up to RK4's error.
    let p = Platform::default().with_ideal_actuators();
    let home = p.home();
    let g_home = p.joint_dynamics(&home).unwrap().gravity;
    let q_home = p.leg_lengths(&home).unwrap();
    let k_spring = 2000.0;
    let twist = Vector6::new(0.02, 0.0, -0.01, 0.1, 0.05, -0.2);
    let kinetic0 = p.energy(&home, &twist).unwrap().kinetic;
    let drift = |period: f64| {
        let opts = RunOptions {
            control_rate: 1.0 / period,
            substeps: Some(1),
            ..Default::default()
        };
        let mut plant = Plant::new(p.clone(), opts).unwrap();
        let m = plant.reset(&home, &twist).unwrap();
        let stored = |q: &Vector6<f64>, e: f64| {
            let dq = q - q_home;
            e - g_home.dot(&dq) + 0.5 * k_spring * dq.norm_squared()
        };
        let h0 = stored(&m.q, plant.energy().unwrap().0);
        let mut worst: f64 = 0.0;
        let mut law = |_: f64, pose: &Pose, _: &Vector6<f64>| {
            Ok(g_home - (p.leg_lengths(pose)? - q_home) * k_spring)
        };
        for _ in 0..(1.0 / period).round() as usize {
            let m = plant.step_continuous(&mut law).unwrap();
            worst = worst.max((stored(&m.q, plant.energy().unwrap().0) - h0).abs());
        }
        worst / kinetic0
    };
    let coarse = drift(1e-3);
    assert!(coarse < 1e-6, "{coarse:e}");
    assert!(drift(1e-4) < 1e-10);
}

#[test]
fn pd_plus_lyapunov_function_is_non_increasing_under_continuous_control() {
    let p = Platform::default().with_ideal_actuators();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let mut opts = case2_options(Some(10));
    opts.continuous_control = true;
    let r = run_pd_plus(&p, &traj, &opts);
    let v0 = r.lyapunov[0];
    let worst = r
        .lyapunov
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::MIN, f64::max);
    assert!(worst <= 1e-12 * v0, "largest rise {worst:e}");
    assert!(*r.lyapunov.last().unwrap() < 1e-9 * v0);
}

#[test]
fn dc_motor_energy_balance_holds() {
    // With k_T = k_b the motor adds no energy of its own (docs/equations.md §3.2); the gap is the
    // quadrature's O(h²) error, so it must fall fourfold when h halves.
    let scheme = || RunOptions {
        substeps: Some(1),
        ..Default::default()
    };
    let coarse = motor_balance_gap(1e-5, scheme());
    let fine = motor_balance_gap(5e-6, scheme());
    assert!(coarse < 2e-4, "{coarse:e}");
    assert!(fine < coarse / 3.0, "{fine:e} vs {coarse:e}");
}

/// Largest leg-length difference (m) over Case 2 between the default substeps and `more`.
fn substep_gap(p: &Platform, more: usize) -> f64 {
    let traj = Trajectory::case2_printed(&p.home_pose);
    let a = run_pd_plus(p, &traj, &case2_options(None));
    let b = run_pd_plus(p, &traj, &case2_options(Some(more)));
    assert_eq!(a.status, Some(RunStatus::Completed));
    max_leg_gap(&a, &b)
}

#[test]
fn doubling_the_default_substeps_of_ideal_actuators_changes_no_leg_by_a_micron() {
    let worst = substep_gap(&Platform::default().with_ideal_actuators(), 2);
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn doubling_substeps_changes_no_leg_length_by_more_than_a_micron() {
    let worst = substep_gap(&Platform::default(), 20);
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn pd_gravity_regulation_offset_matches_kp_inverse_d() {
    let p = Platform::default().with_ideal_actuators();
    let target = p.home_pose + Vector6::new(0.01, -0.01, 0.01, 0.0, 0.0, 0.0);
    let traj = Trajectory::Hold(target);
    let kp = Vector6::new(3000.0, 3500.0, 4000.0, 3000.0, 3500.0, 4000.0);
    let d0 = Vector6::new(1.0, -2.0, 1.5, 0.5, -1.0, 2.0);
    let mut ctrl = PdGravity::new(kp, Vector6::repeat(200.0), None).unwrap();
    let options = RunOptions {
        disturbance: Disturbance::step(0.0, d0).unwrap(),
        duration: 3.0,
        initial_pose: Some(p.home()),
        ..Default::default()
    };
    let r = simulate(&p, &traj, &mut ctrl, &options, &mut no_interrupt(), 0).unwrap();
    assert_eq!(r.status, Some(RunStatus::Completed));
    let last = r.time.len() - 1;
    let e = r.q[last] - r.q_desired[last];
    let expect = d0.component_div(&kp);
    assert!((e - expect).amax() < 1e-7, "{e} vs {expect}");
}

#[test]
fn a_leg_leaving_its_stroke_stops_the_run_with_time_and_leg() {
    let p = Platform::default().with_ideal_actuators();
    // A target beyond L_max on some legs: z = +0.12 m above home.
    let target = p.home_pose + Vector6::new(0.0, 0.0, 0.12, 0.0, 0.0, 0.0);
    let traj = Trajectory::kane(p.home_pose, target, 0.0, 1.0).unwrap();
    let options = RunOptions {
        ..Default::default()
    };
    let r = run_pd_plus(&p, &traj, &options);
    match r.status {
        Some(RunStatus::Stopped {
            time,
            event:
                ref event @ Event::StrokeExceeded {
                    leg,
                    length,
                    min,
                    max,
                },
        }) => {
            assert!(time > 0.0 && time < 1.0);
            assert!((1..=6).contains(&leg));
            assert_eq!(event.leg(), Some(leg));
            assert!(event.to_string().contains("stroke"), "{event}");
            assert_eq!((min, max), (p.legs.stroke_min, p.legs.stroke_max));
            assert!(length > max, "{length}");
            // Stopped at the first tick whose state is outside.
            let q = p
                .leg_lengths(&Pose::from_vector(r.pose.last().unwrap()))
                .unwrap();
            assert!(q.iter().all(|&x| x <= p.legs.stroke_max));
            // The stroke does not enter the dynamics: with a longer one the run goes on
            // through the same states, and at the stop time the reported leg is the first
            // one past L_max, at the reported length.
            let mut wide = p.clone();
            wide.legs.stroke_max = 0.5;
            let w = run_pd_plus(&wide, &traj, &options);
            let k = w.time.iter().position(|&t| t == time).unwrap();
            let q = wide.leg_lengths(&Pose::from_vector(&w.pose[k])).unwrap();
            let first = q.iter().position(|&x| x > max).unwrap() + 1;
            assert_eq!(first, leg);
            assert!(
                (q[leg - 1] - length).abs() < 1e-12,
                "{} {length}",
                q[leg - 1]
            );
        }
        other => panic!("expected a stroke stop, got {other:?}"),
    }
}

#[test]
fn divergence_and_bad_commands_are_reported_not_returned_as_nan() {
    let p = Platform::default().with_ideal_actuators();
    let mut plant = Plant::new(p.clone(), RunOptions::default()).unwrap();
    assert!(matches!(
        plant.step(&Vector6::repeat(f64::NAN)),
        Err(Error::InvalidInput { .. })
    ));
    // A huge force throws the platform out of its stroke at once.
    match plant.step(&Vector6::repeat(1e7)) {
        Err(Error::Simulation { event, .. }) => assert!(event.leg().is_some(), "{event}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn pose_estimation_by_forward_kinematics_tracks_like_the_true_pose() {
    let p = Platform::default().with_ideal_actuators();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let mut opts = case2_options(Some(2));
    let truth = run_pd_plus(&p, &traj, &opts);
    opts.sensors.estimate_pose = true;
    let est = run_pd_plus(&p, &traj, &opts);
    assert_eq!(est.status, Some(RunStatus::Completed));
    let worst = truth
        .q
        .iter()
        .zip(&est.q)
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst:e}");
}
