//! Runs N PD+ control ticks along Case 2 for instruction counting:
//!
//! ```text
//! cargo build --release -p stewart-core --example tick_count
//! valgrind --tool=callgrind --callgrind-out-file=cg.1000 target/release/examples/tick_count 1000 ideal
//! valgrind --tool=callgrind --callgrind-out-file=cg.2000 target/release/examples/tick_count 2000 ideal
//! ```
//!
//! The difference of the two totals divided by 1000 is the cost of one tick without the setup.
//! A tick is what a real-time loop does at 1 kHz: the reference (`joint_reference` of the
//! trajectory sample), the law (`Plant::control`, which shares the plant's pose terms) and one control period of the plant
//! (`Plant::step`, default substeps: 1 with ideal actuators, 10 with DC motors). The loop
//! restarts at Case 2's start after every 1000 ticks.
//!
//! Arguments: `N` (default 1000), `ideal`, `dc` (DC motors, multirate scheme) or
//! `dc-reference` (DC motors, full RK4 at every drive substep) (default `ideal`), then optionally the RK4
//! substeps per period (default: the plant's) and the ticks between condition-number checks
//! (default 1), to price those settings.

use std::hint::black_box;
use std::process::ExitCode;

use nalgebra::Vector6;
use stewart_core::{
    ActuatorModel, Controller, MotorScheme, PdPlus, Plant, Platform, RunOptions, Trajectory,
};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: tick_count [N] [ideal|dc|dc-reference] [substeps] [kappa_check_every]";
    let ticks: usize = match args.get(1).map(|s| s.parse()) {
        None => 1000,
        Some(Ok(n)) => n,
        Some(Err(_)) => {
            eprintln!("{usage}");
            return ExitCode::FAILURE;
        }
    };
    let mut motor_scheme = MotorScheme::Multirate;
    let platform = match args.get(2).map(String::as_str) {
        None | Some("ideal") => Platform::default().with_ideal_actuators(),
        Some("dc") => Platform::default(),
        Some("dc-reference") => {
            motor_scheme = MotorScheme::Reference;
            Platform::default()
        }
        Some(other) => {
            eprintln!("unknown actuator `{other}`; {usage}");
            return ExitCode::FAILURE;
        }
    };
    let number = |i: usize| -> Result<Option<usize>, ExitCode> {
        match args.get(i).map(|s| s.parse::<usize>()) {
            None => Ok(None),
            Some(Ok(n)) => Ok(Some(n)),
            Some(Err(_)) => {
                eprintln!("{usage}");
                Err(ExitCode::FAILURE)
            }
        }
    };
    let (substeps, kappa_check_every) = match (number(3), number(4)) {
        (Ok(s), Ok(k)) => (s, k.unwrap_or(1)),
        (Err(e), _) | (_, Err(e)) => return e,
    };
    let options = RunOptions {
        substeps,
        kappa_check_every,
        motor_scheme,
        ..RunOptions::default()
    };
    let period = 1e-3;
    let trajectory = Trajectory::case2_printed(&platform.home_pose);
    let start = trajectory.sample(0.0).to_task();
    let mut plant = Plant::new(platform.clone(), options).unwrap();
    let mut law = PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap();
    let mut measurement = plant.reset(&start.pose, &start.twist).unwrap();
    let mut k = 0usize;
    let mut worst: f64 = 0.0;
    for _ in 0..ticks {
        let reference = platform
            .joint_reference(&trajectory.sample(k as f64 * period))
            .unwrap();
        worst = worst.max((measurement.q - reference.q).amax());
        let (u, _) = plant.control(&mut law, &measurement, &reference).unwrap();
        measurement = plant.step(black_box(&u)).unwrap();
        k += 1;
        if k == 1000 {
            measurement = plant.reset(&start.pose, &start.twist).unwrap();
            law.reset();
            k = 0;
        }
    }
    println!(
        "{ticks} PD+ ticks ({}, {} substeps, scheme {:?}, condition number every \
         {kappa_check_every} ticks): max |e| {worst:.3e} m",
        platform.actuator.name(),
        plant.substeps(),
        plant.scheme()
    );
    // The last state in full, to see whether a change of the code moved the results (and by
    // how much: round-off, or more).
    println!(
        "final legs {:?}",
        plant.true_joint_state().unwrap().0.as_slice()
    );
    ExitCode::SUCCESS
}
