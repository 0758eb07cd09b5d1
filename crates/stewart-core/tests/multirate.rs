//! The multirate DC-motor scheme against the reference (full RK4 at every drive substep):
//! the accuracy bounds of the fast scheme (Case 2 leg lengths within 1e-8 m over 1 s), its
//! power balance and its convergence in the mechanical step.

use nalgebra::Vector6;
use stewart_core::*;

fn pdplus() -> PdPlus {
    PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap()
}

/// Case 2 with DC motors under PD+ for `duration`, with the given scheme and steps.
fn case2(scheme: MotorScheme, substeps: Option<usize>, mech: Option<usize>) -> SimResult {
    let p = Platform::default();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let options = SimOptions {
        plant: PlantOptions {
            substeps,
            motor_scheme: scheme,
            mechanical_substeps: mech,
            ..PlantOptions::default()
        },
        duration: 1.0,
        ..SimOptions::default()
    };
    let r = simulate(&p, &traj, &mut pdplus(), &options, &mut |_| false, 0).unwrap();
    assert_eq!(r.status, Some(RunStatus::Completed));
    r
}

/// Largest leg-length difference (m) between two runs.
fn gap(a: &SimResult, b: &SimResult) -> f64 {
    assert_eq!(a.q.len(), b.q.len());
    a.q.iter()
        .zip(&b.q)
        .map(|(x, y)| (x - y).amax())
        .fold(0.0, f64::max)
}

#[test]
fn multirate_matches_the_reference_within_1e_8_m_on_case_2() {
    let reference = case2(MotorScheme::Reference, None, None);
    let fast = case2(MotorScheme::Multirate, None, None);
    let worst = gap(&fast, &reference);
    assert!(worst <= 1e-8, "{worst:e}");
}

/// Largest per-step gap, relative to the per-step supply, between the change of
/// `E + ½J_r|q̇|² + ½L_a|i|²` and the trapezoidal integral of
/// `Vᵀi − R_a|i|² − (c_v + b_r)|q̇|²` under constant voltages, at control period `h`, with
/// the multirate scheme (one mechanical step per period, two drive periods in it).
fn multirate_balance_gap(h: f64) -> f64 {
    let mut p = Platform::default();
    p.legs.viscous_friction = 2.0;
    let Actuator::DcMotor(motor) = p.actuator else {
        unreachable!()
    };
    let opts = PlantOptions {
        command: CommandKind::Voltage,
        control_period: h,
        substeps: Some(2),
        mechanical_substeps: Some(1),
        motor_scheme: MotorScheme::Multirate,
        ..Default::default()
    };
    let mut plant = Plant::new(p.clone(), opts).unwrap();
    assert_eq!(plant.scheme(), (MotorScheme::Multirate, 1));
    plant.reset(&p.home(), &Vector6::zeros()).unwrap();
    let volts = Vector6::new(0.3, 0.2, 0.25, 0.1, 0.35, 0.28);
    let total = |plant: &Plant| {
        let (e, s) = plant.energy().unwrap();
        e + s
    };
    let rate = |plant: &Plant| {
        let i = plant.state().current;
        let (_, qd) = plant.true_joint_state().unwrap();
        volts.dot(&i)
            - motor.armature_resistance * i.norm_squared()
            - (p.legs.viscous_friction + motor.reflected_damping()) * qd.norm_squared()
    };
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for _ in 0..(0.02 / h).round() as usize {
        let (e0, r0) = (total(&plant), rate(&plant));
        plant.step(&volts).unwrap();
        let supplied = 0.5 * h * (r0 + rate(&plant));
        worst = worst.max((total(&plant) - e0 - supplied).abs());
        scale = scale.max(supplied.abs());
    }
    worst / scale
}

#[test]
fn multirate_power_balance_closes() {
    // The gap is the trapezoid's O(h²) error: it must fall about fourfold when h halves.
    let coarse = multirate_balance_gap(1e-5);
    let fine = multirate_balance_gap(5e-6);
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
        let opts = PlantOptions {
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
