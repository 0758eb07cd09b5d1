//! Runs N control ticks of adaptive (or fixed) Slotine–Li for instruction counting, the set-up
//! of `benches/adaptive_tick.rs`: DC motors (10 substeps), an unknown 0.5 kg payload 2 cm
//! off-axis, the nominal model, the adaptive target's `per_axis_sine` reference:
//!
//! ```text
//! cargo build --release -p stewart-core --example adaptive_tick_count
//! valgrind --tool=callgrind --callgrind-out-file=cg.1000 target/release/examples/adaptive_tick_count 1000 adaptive
//! valgrind --tool=callgrind --callgrind-out-file=cg.2000 target/release/examples/adaptive_tick_count 2000 adaptive
//! ```
//!
//! The difference of the two totals divided by 1000 is one tick without the set-up. The second
//! argument is `adaptive` (default) or `fixed` (Slotine–Li, the baseline).

use std::hint::black_box;
use std::process::ExitCode;

use nalgebra::{Matrix3, Vector3, Vector6};
use stewart_core::adaptive::{Theta, ThetaMatrix};
use stewart_core::{
    AdaptiveSlotineLi, Controller, Plant, Platform, RunOptions, SlotineLi, Trajectory,
};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: adaptive_tick_count [N] [adaptive|fixed]";
    let Ok(ticks) = args.get(1).map_or(Ok(1000), |s| s.parse::<usize>()) else {
        eprintln!("{usage}");
        return ExitCode::FAILURE;
    };
    let base = SlotineLi::new(
        Vector6::repeat(4000.0 / 150.0),
        Vector6::repeat(150.0),
        None,
    )
    .unwrap();
    let mut law: Box<dyn Controller> = match args.get(2).map(String::as_str) {
        None | Some("adaptive") => {
            let mut d = [0.0; 17];
            d[0] = 500.0;
            d[1..4].fill(5.0);
            d[4..10].fill(0.05);
            Box::new(
                AdaptiveSlotineLi::new(
                    base,
                    ThetaMatrix::from_diagonal(&Theta::from_column_slice(&d)),
                    Theta::repeat(f64::NEG_INFINITY),
                    Theta::repeat(f64::INFINITY),
                )
                .unwrap(),
            )
        }
        Some("fixed") => Box::new(base),
        Some(other) => {
            eprintln!("unknown law `{other}`; {usage}");
            return ExitCode::FAILURE;
        }
    };
    let period = 1e-3;
    let model = Platform::default();
    let truth = model
        .with_payload(0.5, &Vector3::new(0.02, 0.0, 0.0), &Matrix3::zeros())
        .unwrap();
    let trajectory = Trajectory::per_axis_sine(
        model.home_pose,
        Vector6::new(0.02, 0.02, 0.015, 0.05, 0.05, 0.08),
        Vector6::new(0.5, 0.7, 0.9, 0.6, 0.8, 0.4),
        Vector6::zeros(),
    )
    .unwrap();
    let start = trajectory.sample(0.0).to_task();
    let mut plant = Plant::new(truth.clone(), RunOptions::default()).unwrap();
    plant.set_model(Some(model.clone())).unwrap();
    let mut measurement = plant.reset(&start.pose, &start.twist).unwrap();
    law.begin_run(Some(&truth), period);
    law.reset();
    let mut worst: f64 = 0.0;
    for k in 0..ticks {
        let reference = model
            .joint_reference(&trajectory.sample(k as f64 * period))
            .unwrap();
        worst = worst.max((measurement.q - reference.q).amax());
        let (u, _) = plant
            .control(law.as_mut(), &measurement, &reference)
            .unwrap();
        measurement = plant.step(black_box(&u)).unwrap();
    }
    println!(
        "{ticks} {} ticks: max |e| {worst:.3e} m, estimate {:?}",
        law.name(),
        &law.estimate()[..4.min(law.estimate().len())]
    );
    ExitCode::SUCCESS
}
