//! The Runge–Kutta methods of the mechanics: each converges at its order on a forced motion,
//! and the cheaper one is refused where RK4's step bounds are the ones checked.

use nalgebra::Vector6;
use stewart_core::*;

mod common;
use common::pdplus;

/// Case 2's PD+ forces over `duration`, replayed open loop with `substeps` of `integrator`:
/// the platform positions at every tick.
fn forced_path(
    forces: &[Vector6<f64>],
    duration: f64,
    substeps: usize,
    integrator: Integrator,
) -> Vec<Vector6<f64>> {
    let p = Platform::default().with_ideal_actuators();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let options = RunOptions {
        duration,
        substeps: Some(substeps),
        integrator,
        ..RunOptions::default()
    };
    let mut law = OpenLoop::new(forces.to_vec()).unwrap();
    let r = simulate(&p, &traj, &mut law, &options, &mut |_| false, 0).unwrap();
    assert_eq!(r.status, Some(RunStatus::Completed));
    r.pose
}

fn case2_forces(duration: f64) -> Vec<Vector6<f64>> {
    let p = Platform::default().with_ideal_actuators();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let options = RunOptions {
        duration,
        ..RunOptions::default()
    };
    simulate(&p, &traj, &mut pdplus(), &options, &mut |_| false, 0)
        .unwrap()
        .force
}

/// Largest position gap (m) between two paths.
fn gap(a: &[Vector6<f64>], b: &[Vector6<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x.fixed_rows::<3>(0) - y.fixed_rows::<3>(0)).norm())
        .fold(0.0, f64::max)
}

#[test]
fn each_method_converges_at_its_order() {
    let duration = 0.5;
    let forces = case2_forces(duration);
    let reference = forced_path(&forces, duration, 32, Integrator::Rk4);
    let errors = |m: Integrator, levels: &[usize]| -> Vec<f64> {
        levels
            .iter()
            .map(|&s| gap(&forced_path(&forces, duration, s, m), &reference))
            .collect()
    };
    // Halving the step divides the error by about 2^order.
    let rk3 = errors(Integrator::Rk3, &[1, 2, 4]);
    for w in rk3.windows(2) {
        let ratio = w[0] / w[1];
        assert!((6.0..10.0).contains(&ratio), "RK3 errors {rk3:?}");
    }
    let rk4 = errors(Integrator::Rk4, &[1, 2]);
    let ratio = rk4[0] / rk4[1];
    assert!((12.0..20.0).contains(&ratio), "RK4 errors {rk4:?}");
    // At the same step RK4 is the more accurate by orders of magnitude, and RK3 is still far
    // below the micrometre at 1 kHz.
    assert!(rk4[0] < 1e-2 * rk3[0], "RK4 {rk4:?}, RK3 {rk3:?}");
    assert!(rk3[0] < 1e-7, "RK3 at 1 ms: {} m", rk3[0]);
}

#[test]
fn a_closed_loop_run_with_rk3_follows_the_rk4_run() {
    let p = Platform::default().with_ideal_actuators();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let run = |integrator: Integrator| {
        let options = RunOptions {
            duration: 1.0,
            integrator,
            ..RunOptions::default()
        };
        simulate(&p, &traj, &mut pdplus(), &options, &mut |_| false, 0).unwrap()
    };
    let (a, b) = (run(Integrator::Rk4), run(Integrator::Rk3));
    let legs = common::max_leg_gap(&a, &b);
    assert!(legs > 0.0 && legs < 1e-7, "legs differ by {legs} m");
}

#[test]
fn rk3_is_refused_where_the_checked_step_bounds_are_rk4s() {
    let options = RunOptions {
        integrator: Integrator::Rk3,
        ..RunOptions::default()
    };
    let mut stops = Platform::default().with_ideal_actuators();
    stops.legs.end_stop = Some(EndStop {
        stiffness: 1e5,
        damping: 50.0,
    });
    let mut friction = Platform::default().with_ideal_actuators();
    friction.legs.coulomb_friction = 1.0;
    friction.legs.static_friction = 1.2;
    friction.legs.friction_velocity = 0.05;
    for (p, why) in [
        (Platform::default(), "DC motors"),
        (stops, "end stops"),
        (friction, "dry friction"),
    ] {
        let text = Plant::new(p, options.clone()).unwrap_err().to_string();
        assert!(text.contains("integrator") && text.contains(why), "{text}");
    }
    assert!(Plant::new(Platform::default().with_ideal_actuators(), options).is_ok());
    let text = Integrator::from_name("euler").unwrap_err().to_string();
    assert!(
        text.contains("integrator") && text.contains("euler"),
        "{text}"
    );
    for m in [Integrator::Rk4, Integrator::Rk3] {
        assert_eq!(Integrator::from_name(m.name()).unwrap(), m);
    }
}
