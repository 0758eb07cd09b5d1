//! Runs N ticks of Case 2's PD+ forces replayed open loop through `simulate` (the
//! loop the work-precision benchmark times, `record = summary`), for instruction counting:
//!
//! ```text
//! cargo build --release -p stewart-core --example open_loop_count
//! valgrind --tool=callgrind --callgrind-out-file=cg.1000 target/release/examples/open_loop_count 1000 1
//! valgrind --tool=callgrind --callgrind-out-file=cg.2000 target/release/examples/open_loop_count 2000 1
//! ```
//!
//! A third argument, `rk4` (default) or `rk3`, picks the integrator of the open-loop runs.
//!
//! Both first record 2000 ticks of PD+ forces (ideal actuators), so the difference of the two
//! totals divided by 1000 is one open-loop tick of `simulate` at the given RK4 substeps
//! (default 1): the trajectory sample and joint reference, the table's row, the summary
//! metrics, one control period of the plant.

use std::process::ExitCode;

use nalgebra::Vector6;
use stewart_core::{
    simulate, Integrator, OpenLoop, PdPlus, Platform, RecordMode, RunOptions, RunStatus, Trajectory,
};

const RECORDED: usize = 2000;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let parse = |i: usize, default: usize| args.get(i).map_or(Ok(default), |s| s.parse());
    let usage = format!("usage: open_loop_count [N <= {RECORDED}] [substeps] [rk4|rk3]");
    let method = Integrator::from_name(args.get(3).map_or("rk4", String::as_str));
    let (Ok(ticks), Ok(substeps), Ok(method)) = (parse(1, 1000), parse(2, 1), method) else {
        eprintln!("{usage}");
        return ExitCode::FAILURE;
    };
    if ticks == 0 || ticks > RECORDED || substeps == 0 {
        eprintln!("{usage}");
        return ExitCode::FAILURE;
    }
    let platform = Platform::default().with_ideal_actuators();
    let trajectory = Trajectory::case2_printed(&platform.home_pose);
    let run = |duration: f64, substeps: usize, integrator: Integrator| RunOptions {
        duration,
        substeps: Some(substeps),
        integrator,
        ..RunOptions::default()
    };
    let mut pd = PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap();
    let recorded = simulate(
        &platform,
        &trajectory,
        &mut pd,
        run(RECORDED as f64 * 1e-3, 1, Integrator::Rk4),
        &mut |_| false,
        0,
    )
    .unwrap();
    let mut law = OpenLoop::new(recorded.force).unwrap();
    let options = RunOptions {
        record: RecordMode::Summary,
        ..run(ticks as f64 * 1e-3, substeps, method)
    };
    let r = simulate(
        &platform,
        &trajectory,
        &mut law,
        &options,
        &mut |_| false,
        0,
    )
    .unwrap();
    assert_eq!(r.status, Some(RunStatus::Completed));
    println!(
        "{ticks} open-loop ticks, {substeps} substep(s) of {}",
        method.name()
    );
    ExitCode::SUCCESS
}
