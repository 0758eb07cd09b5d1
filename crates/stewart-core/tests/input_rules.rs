//! The core's input and output rules: durations on the tick grid, non-finite commands and
//! references blamed on their source.

use nalgebra::Vector6;
use stewart_core::simulator::whole_periods;
use stewart_core::{
    control_step, simulate, Error, JointReference, Measurement, PdPlus, Platform, Pose, RunOptions,
    RunStatus, Trajectory,
};

fn reason_of(e: Error) -> (String, String) {
    match e {
        Error::InvalidInput { name, reason } => (name, reason),
        other => panic!("expected InvalidInput, got {other}"),
    }
}

#[test]
fn durations_must_be_whole_numbers_of_periods() {
    assert_eq!(whole_periods(1.0, 1e-3).unwrap(), 1000);
    assert_eq!(whole_periods(0.1 + 0.2, 1e-3).unwrap(), 300);
    assert_eq!(whole_periods(1.0, 1.0 / 300.0).unwrap(), 300);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(
            reason_of(whole_periods(bad, 1e-3).unwrap_err()).0,
            "duration"
        );
    }
    let (name, reason) = reason_of(whole_periods(1.0005, 1e-3).unwrap_err());
    assert_eq!(name, "duration");
    assert!(reason.contains("1 s or 1.001 s"), "{reason}");
    let (_, reason) = reason_of(whole_periods(0.01, 1.0).unwrap_err());
    assert!(reason.contains("are 1 s"), "{reason}");
    let (name, _) = reason_of(whole_periods(1.0, 1e-9).unwrap_err());
    assert!(name.contains("control_rate"), "{name}");
}

#[test]
fn a_non_finite_command_names_the_controller() {
    let p = Platform::default().with_ideal_actuators();
    let home = Pose::from_vector(&p.home_pose);
    let legs = p.inverse_kinematics(&home).unwrap();
    let m = Measurement {
        time: 0.0,
        q: legs.length,
        qd: Vector6::repeat(1e200),
        pose: home,
        current: Vector6::zeros(),
        fk_iterations: 0,
    };
    // The reference rate as large as the measured one: C_q(q, q̇) q̇_d ~ 1e400 overflows (with
    // q̇_d = 0 the law's value, −K_d q̇, would be finite).
    let r = JointReference {
        q: legs.length,
        qd: Vector6::repeat(1e200),
        qdd: Vector6::zeros(),
    };
    let mut law = PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap();
    let (name, reason) = reason_of(control_step(&p, &mut law, &m, &r).unwrap_err());
    assert_eq!(name, "controller");
    assert!(reason.contains("`pd_plus`"), "{reason}");
}

#[test]
fn overflow_inside_a_run_stops_it_naming_the_source() {
    let p = Platform::default().with_ideal_actuators();
    let home = p.home_pose;
    // Accelerations b ω² = 1e308 are finite; the rates 1e154 squared are not.
    let traj = Trajectory::ramp_sine(home, Vector6::zeros(), Vector6::repeat(1.0), 1e154).unwrap();
    let mut law = PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap();
    let opts = RunOptions {
        duration: 0.01,
        initial_twist: Some(Vector6::zeros()),
        ..RunOptions::default()
    };
    let r = simulate(&p, &traj, &mut law, &opts, &mut |_| false, 0).unwrap();
    match r.status {
        Some(RunStatus::Stopped { event, .. }) => {
            assert_eq!(event.kind(), "non_finite_signal");
            let reason = event.to_string();
            assert!(
                reason.contains("the trajectory failed: its joint reference"),
                "{reason}"
            )
        }
        other => panic!("{other:?}"),
    }
}
