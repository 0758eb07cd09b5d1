//! The open-loop law replays a closed-loop run's recorded forces exactly, and refuses runs
//! longer than its table.

use nalgebra::Vector6;
use stewart_core::*;

mod common;
use common::{max_leg_gap, pdplus};

fn options(duration: f64) -> RunOptions {
    RunOptions {
        duration,
        ..RunOptions::default()
    }
}

#[test]
fn replaying_recorded_pd_plus_forces_gives_the_same_motion() {
    for p in [
        Platform::default().with_ideal_actuators(),
        Platform::default(),
    ] {
        let traj = Trajectory::case2_printed(&p.home_pose);
        let o = options(0.2);
        let closed = simulate(&p, &traj, &mut pdplus(), &o, &mut |_| false, 0).unwrap();
        let mut law = OpenLoop::new(closed.force.clone()).unwrap();
        let open = simulate(&p, &traj, &mut law, &o, &mut |_| false, 0).unwrap();
        assert_eq!(open.status, Some(RunStatus::Completed));
        assert_eq!(open.force, closed.force);
        let gap = max_leg_gap(&closed, &open);
        assert!(gap <= 1e-15, "legs differ by {gap} m");
        assert!(open.lyapunov.iter().all(|v| v.is_nan()));
    }
}

#[test]
fn a_table_shorter_than_the_run_is_refused_before_it_starts() {
    let p = Platform::default().with_ideal_actuators();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let mut law = OpenLoop::new(vec![Vector6::zeros(); 99]).unwrap();
    let e = simulate(&p, &traj, &mut law, options(0.1), &mut |_| false, 0).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("99 rows") && text.contains("100 control ticks"),
        "{text}"
    );
    // 100 rows serve 100 ticks.
    let mut law = OpenLoop::new(vec![Vector6::zeros(); 100]).unwrap();
    assert!(simulate(&p, &traj, &mut law, options(0.1), &mut |_| false, 0).is_ok());
}
