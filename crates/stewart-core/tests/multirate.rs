//! The multirate DC-motor scheme against the reference (full RK4 at every drive substep):
//! the accuracy bounds of the fast scheme (Case 2 leg lengths within 1e-8 m over 1 s), its
//! power balance and its convergence in the mechanical step.

use stewart_core::*;

mod common;
use common::{max_leg_gap as gap, motor_balance_gap, pdplus};

/// Case 2 with DC motors under PD+ for `duration`, with the given scheme and steps.
fn case2(scheme: MotorScheme, substeps: Option<usize>, mech: Option<usize>) -> SimResult {
    let p = Platform::default();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let options = RunOptions {
        substeps,
        motor_scheme: scheme,
        mechanical_substeps: mech,
        duration: 1.0,
        ..RunOptions::default()
    };
    let r = simulate(&p, &traj, &mut pdplus(), &options, &mut |_| false, 0).unwrap();
    assert_eq!(r.status, Some(RunStatus::Completed));
    r
}

#[test]
fn multirate_matches_the_reference_within_1e_8_m_on_case_2() {
    let reference = case2(MotorScheme::Reference, None, None);
    let fast = case2(MotorScheme::Multirate, None, None);
    let worst = gap(&fast, &reference);
    assert!(worst <= 1e-8, "{worst:e}");
}

#[test]
fn multirate_power_balance_closes() {
    // The gap is the trapezoid's O(h²) error: it must fall about fourfold when h halves.
    // One mechanical step per period, two drive periods in it.
    let scheme = || RunOptions {
        substeps: Some(2),
        mechanical_substeps: Some(1),
        motor_scheme: MotorScheme::Multirate,
        ..Default::default()
    };
    let p = Plant::new(Platform::default(), scheme()).unwrap();
    assert_eq!(p.scheme(), (MotorScheme::Multirate, 1));
    let coarse = motor_balance_gap(1e-5, scheme());
    let fine = motor_balance_gap(5e-6, scheme());
    assert!(coarse < 2e-4, "{coarse:e}");
    assert!(fine < coarse / 3.0, "{fine:e} vs {coarse:e}");
}

#[test]
fn multirate_converges_in_its_mechanical_step() {
    // At the default drive rate, more mechanical steps per period approach the run with one
    // per drive period (the electrics are exact either way); the default is within 1e-8 m.
    let finest = case2(MotorScheme::Multirate, None, Some(10));
    let gaps: Vec<f64> = [1, 2, 5]
        .iter()
        .map(|&m| gap(&case2(MotorScheme::Multirate, None, Some(m)), &finest))
        .collect();
    assert!(gaps[0] < 1e-8, "{gaps:?}");
    assert!(gaps[1] < gaps[0] && gaps[2] < gaps[1], "{gaps:?}");
}

#[test]
fn bad_mechanical_substeps_are_refused_by_name() {
    for m in [0, 3, 20] {
        let opts = RunOptions {
            mechanical_substeps: Some(m),
            ..Default::default()
        };
        let e = Plant::new(Platform::default(), opts).unwrap_err();
        assert!(e.to_string().contains("mechanical_substeps"), "{e}");
    }
    assert_eq!(
        MotorScheme::from_name("reference").unwrap(),
        MotorScheme::Reference
    );
    let e = MotorScheme::from_name("fast").unwrap_err();
    assert!(e.to_string().contains("motor_scheme"), "{e}");
}
