//! Helpers shared by the closed-loop integration tests.

#![allow(dead_code)] // each test file uses its own subset

use nalgebra::Vector6;
use stewart_core::*;

/// The PD+ law of the paper's Case 2 (K_p = 4000 N/m, K_d = 150 N·s/m).
pub fn pdplus() -> PdPlus {
    PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap()
}

/// Largest leg-length difference (m) between two runs of the same length.
pub fn max_leg_gap(a: &SimResult, b: &SimResult) -> f64 {
    assert_eq!(a.q.len(), b.q.len());
    a.q.iter()
        .zip(&b.q)
        .map(|(x, y)| (x - y).amax())
        .fold(0.0, f64::max)
}

/// Largest per-step gap, relative to the per-step supply, between the change of
/// `E + ½J_r|q̇|² + ½L_a|i|²` and the trapezoidal integral of
/// `Vᵀi − R_a|i|² − (c_v + b_r)|q̇|²` under constant voltages, at control period `h`, over
/// 20 ms of the default platform with DC motors (and 2 N·s/m of viscous friction), integrated
/// as `scheme` says (its substeps and motor scheme; command and period are set here).
pub fn motor_balance_gap(h: f64, scheme: RunOptions) -> f64 {
    let mut p = Platform::default();
    p.legs.viscous_friction = 2.0;
    let motor = *p
        .actuator
        .dc_motor()
        .expect("the default platform has DC motors");
    let opts = RunOptions {
        command: CommandKind::Voltage,
        control_rate: 1.0 / h,
        ..scheme
    };
    let mut plant = Plant::new(p.clone(), opts).unwrap();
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
