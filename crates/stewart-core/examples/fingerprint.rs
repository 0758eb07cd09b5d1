//! Prints the state of Case 2 runs in full, to see whether a change of the code moved results:
//!
//! ```text
//! cargo run --release -p stewart-core --example fingerprint
//! ```
//!
//! For ideal actuators and DC motors: the true leg lengths and the commanded forces of the last
//! row of `simulate` over 999 ticks (17 significant digits), and the same of a `Plant::step`
//! loop. Then one 64-bit digest of every recorded column of a few other runs (a pose estimate,
//! a model of its own, continuous control, a command delay, the reference motor scheme), so that
//! a change of any bit anywhere in their records shows.

use nalgebra::Vector6;
use stewart_core::{
    Disturbance, MotorScheme, PdPlus, Plant, Platform, RunOptions, SensorOptions, SimResult,
    Trajectory,
};

fn law() -> PdPlus {
    PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap()
}

fn digits(v: &Vector6<f64>) -> String {
    v.iter()
        .map(|x| format!("{x:.16e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn run(platform: &Platform, options: &RunOptions) -> SimResult {
    let trajectory = Trajectory::case2_printed(&platform.home_pose);
    stewart_core::simulate(
        platform,
        &trajectory,
        &mut law(),
        options,
        &mut |_| false,
        0,
    )
    .unwrap()
}

/// FNV-1a over the bits of every column.
fn digest(r: &SimResult) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    };
    for rows in [
        &r.pose,
        &r.twist,
        &r.pose_desired,
        &r.pose_measured,
        &r.q_desired,
        &r.qd_desired,
        &r.qdd_desired,
        &r.q,
        &r.qd,
        &r.q_measured,
        &r.qd_measured,
        &r.force,
        &r.current,
        &r.voltage,
        &r.disturbance,
    ] {
        rows.iter().flat_map(|v| v.iter()).for_each(|x| eat(*x));
    }
    for col in [
        &r.time,
        &r.position_error,
        &r.orientation_error,
        &r.energy,
        &r.actuator_energy,
        &r.lyapunov,
    ] {
        col.iter().for_each(|x| eat(*x));
    }
    let s = &r.summary;
    for x in [
        s.max_joint_error,
        s.rms_joint_error,
        s.max_position_error,
        s.max_orientation_error,
        s.max_force,
        s.max_current,
        s.max_voltage,
        s.time_at_voltage_limit,
    ] {
        eat(x);
    }
    h
}

fn main() {
    let options = RunOptions {
        duration: 0.999,
        ..RunOptions::default()
    };
    for (name, platform) in [
        ("ideal", Platform::default().with_ideal_actuators()),
        ("dc", Platform::default()),
    ] {
        let r = run(&platform, &options);
        let last = r.q.len() - 1;
        println!("{name} simulate q     {}", digits(&r.q[last]));
        println!("{name} simulate force {}", digits(&r.force[last]));
        let trajectory = Trajectory::case2_printed(&platform.home_pose);
        let start = trajectory.sample(0.0).to_task();
        let mut plant = Plant::new(platform.clone(), RunOptions::default()).unwrap();
        let mut law = law();
        let mut m = plant.reset(&start.pose, &start.twist).unwrap();
        for k in 0..999 {
            let reference = platform
                .joint_reference(&trajectory.sample(k as f64 * 1e-3))
                .unwrap();
            let (u, _) = plant.control(&mut law, &m, &reference).unwrap();
            m = plant.step(&u).unwrap();
        }
        println!(
            "{name} step     q     {}",
            digits(&plant.true_joint_state().unwrap().0)
        );
        println!("{name} digest {:016x}", digest(&r));
    }
    let ideal = Platform::default().with_ideal_actuators();
    let mut model = ideal.clone();
    model.mass *= 1.1;
    let sensors = SensorOptions {
        length_noise: 1e-6,
        seed: 7,
        estimate_pose: true,
        ..SensorOptions::default()
    };
    let variants: Vec<(&str, Platform, RunOptions)> = vec![
        (
            "estimate",
            ideal.clone(),
            RunOptions {
                sensors: sensors.clone(),
                disturbance: Disturbance::step(0.2, Vector6::repeat(5.0)).unwrap(),
                ..options.clone()
            },
        ),
        (
            "model",
            ideal.clone(),
            RunOptions {
                model: Some(model),
                ..options.clone()
            },
        ),
        (
            "continuous",
            ideal.clone(),
            RunOptions {
                continuous_control: true,
                ..options.clone()
            },
        ),
        (
            "delay",
            Platform::default(),
            RunOptions {
                command_delay: 2,
                ..options.clone()
            },
        ),
        (
            "dc-reference",
            Platform::default(),
            RunOptions {
                motor_scheme: MotorScheme::Reference,
                sensors,
                ..options.clone()
            },
        ),
    ];
    for (name, platform, options) in variants {
        let r = run(&platform, &options);
        println!("{name} digest {:016x} ({} rows)", digest(&r), r.time.len());
    }
}
