//! Runs Case 2 with PD+ (K_p = 4000 N/m, K_d = 150 N·s/m, ideal actuators) for N ticks through
//! `simulate`, for instruction counting of the whole closed-loop run:
//!
//! ```text
//! cargo build --release -p stewart-core --example simulate_count
//! valgrind --tool=callgrind --callgrind-out-file=cg.1000 target/release/examples/simulate_count 1000 full
//! valgrind --tool=callgrind --callgrind-out-file=cg.2000 target/release/examples/simulate_count 2000 full
//! ```
//!
//! The difference of the two totals divided by 1000 is one tick of `simulate`: the trajectory
//! sample and joint reference, the law, one control period of the plant, the summary
//! metrics and (with `full`, the default) the record's row. The second argument is `full` or
//! `summary`.

use std::process::ExitCode;

use nalgebra::Vector6;
use stewart_core::{simulate, PdPlus, Platform, RecordMode, RunOptions, RunStatus, Trajectory};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: simulate_count [N] [full|summary]";
    let Ok(ticks) = args.get(1).map_or(Ok(1000), |s| s.parse::<usize>()) else {
        eprintln!("{usage}");
        return ExitCode::FAILURE;
    };
    let mode = match args.get(2).map(String::as_str) {
        None | Some("full") => RecordMode::Full,
        Some("summary") => RecordMode::Summary,
        Some(_) => {
            eprintln!("{usage}");
            return ExitCode::FAILURE;
        }
    };
    let platform = Platform::default().with_ideal_actuators();
    let trajectory = Trajectory::case2_printed(&platform.home_pose);
    let mut pd = PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap();
    let options = RunOptions {
        duration: ticks as f64 * 1e-3,
        record: mode,
        ..RunOptions::default()
    };
    let r = simulate(&platform, &trajectory, &mut pd, &options, &mut |_| false, 0).unwrap();
    assert_eq!(r.status, Some(RunStatus::Completed));
    println!("{ticks} ticks of Case 2 with PD+, {} rows", r.time.len());
    ExitCode::SUCCESS
}
