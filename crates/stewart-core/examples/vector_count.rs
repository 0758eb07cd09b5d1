//! The learning task over N plants (`TaskVector::step`: PD+ per plant with a zero residual,
//! one control period, observation and reward; Case 2, horizon 1 s, autoreset) for
//! instruction counts and CPU time per environment step:
//!
//! ```text
//! cargo build --release -p stewart-core --example vector_count
//! valgrind --tool=callgrind --callgrind-out-file=cg.a target/release/examples/vector_count count 4096 20 ideal
//! valgrind --tool=callgrind --callgrind-out-file=cg.b target/release/examples/vector_count count 4096 40 ideal
//! target/release/examples/vector_count time 4096 ideal
//! ```
//!
//! `count N STEPS ACTUATOR [THREADS]` builds the task (N plants, `ideal` or `dc` actuators),
//! resets it and runs STEPS vector steps (1 thread unless told): the difference of two totals
//! divided by `N ΔSTEPS` is the cost of one environment step without the setup (the resets
//! of the autoreset included, one a plant every 1000 steps).
//!
//! `time N ACTUATOR [REPEATS]` times, round-robin in one process, the task's step on 2 threads
//! and on 1, the baseline: one lone plant's PD+ tick on Case 2 (reference, law, step; what
//! `tick_count` counts) on the calling thread, and the same tick of N lone plants in turn (its
//! state streamed from memory as the task's is). It prints medians of wall-clock and CPU time
//! (all the process's threads, from `/proc/self/task/*/schedstat`) per environment step, and
//! the ratios of the task's CPU time to the baseline's.

#[path = "../benches/common/mod.rs"]
mod common;

use std::process::ExitCode;
use std::time::Instant;

use stewart_core::{ActuatorModel, Plant, Platform, Trajectory};

use common::closed_loop::Loop;
use common::task::TaskRun;

/// CPU time of all the process's threads (s).
fn cpu_seconds() -> f64 {
    let mut ns = 0u64;
    if let Ok(dir) = std::fs::read_dir("/proc/self/task") {
        for e in dir.flatten() {
            if let Ok(s) = std::fs::read_to_string(e.path().join("schedstat")) {
                ns += s
                    .split_whitespace()
                    .next()
                    .and_then(|x| x.parse::<u64>().ok())
                    .unwrap_or(0);
            }
        }
    }
    ns as f64 * 1e-9
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

fn actuator(name: &str) -> Option<Platform> {
    match name {
        "ideal" => Some(Platform::default().with_ideal_actuators()),
        "dc" => Some(Platform::default()),
        _ => None,
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let usage =
        "usage: vector_count count N STEPS ideal|dc [THREADS] | time N ideal|dc [REPEATS] | sizes";
    let arg = |i: usize| args.get(i).map(String::as_str);
    let number = |i: usize, default: usize| -> Option<usize> {
        match arg(i) {
            None => Some(default),
            Some(s) => s.parse().ok(),
        }
    };
    match arg(1) {
        Some("count") => {
            let (Some(n), Some(steps), Some(platform), Some(threads)) = (
                number(2, 4096),
                number(3, 20),
                actuator(arg(4).unwrap_or("ideal")),
                number(5, 1),
            ) else {
                eprintln!("{usage}");
                return ExitCode::FAILURE;
            };
            let mut run = TaskRun::new(&platform, n, threads);
            for _ in 0..steps {
                run.step();
            }
            let sum: f64 = run.reward.iter().sum();
            println!("{n} plants, {steps} steps: sum of the last rewards {sum:.6e}");
            println!("first row q {:?}", &run.plant.q[..6]);
        }
        Some("time") => {
            let (Some(n), Some(platform), Some(repeats)) = (
                number(2, 4096),
                actuator(arg(3).unwrap_or("ideal")),
                number(4, 11),
            ) else {
                eprintln!("{usage}");
                return ExitCode::FAILURE;
            };
            let load0 = load();
            let mut two = TaskRun::new(&platform, n, 2);
            let mut one = TaskRun::new(&platform, n, 1);
            let mut lone = Loop::new(platform.clone());
            let mut lones: Vec<Loop> = (0..n).map(|_| Loop::new(platform.clone())).collect();
            // About 0.3 s a case and repeat.
            let steps = (300_000 / n).max(1);
            let ticks = steps * n / 4;
            // [wall, cpu] per environment step for each case.
            let mut t: [[Vec<f64>; 2]; 4] = Default::default();
            for _ in 0..2 {
                two.step();
                one.step();
                lone.tick();
                lones.iter_mut().for_each(Loop::tick);
            }
            for _ in 0..repeats {
                for (case, t) in t.iter_mut().enumerate() {
                    let (w0, c0) = (Instant::now(), cpu_seconds());
                    let per = match case {
                        0 => {
                            (0..steps).for_each(|_| two.step());
                            steps * n
                        }
                        1 => {
                            (0..steps).for_each(|_| one.step());
                            steps * n
                        }
                        2 => {
                            (0..ticks).for_each(|_| lone.tick());
                            ticks
                        }
                        _ => {
                            (0..steps).for_each(|_| lones.iter_mut().for_each(Loop::tick));
                            steps * n
                        }
                    } as f64;
                    t[0].push(w0.elapsed().as_secs_f64() / per * 1e6);
                    t[1].push((cpu_seconds() - c0) / per * 1e6);
                }
            }
            let m: Vec<[f64; 2]> = t.iter_mut().map(|[w, c]| [median(w), median(c)]).collect();
            println!(
                "N = {n}, {}, {repeats} round-robin repeats; load average {load0} -> {}",
                platform.actuator.name(),
                load()
            );
            let names = [
                "task, 2 threads",
                "task, 1 thread",
                "lone PD+ tick",
                "N lone plants",
            ];
            for (name, [w, c]) in names.iter().zip(&m) {
                println!(
                    "  {name:15} wall {w:6.3} us/env step ({:9.0}/s)  CPU {c:6.3} us/env step \
                     ({:.2}x the lone tick; {:9.0}/s on 2 cores)",
                    1e6 / w,
                    c / m[2][1],
                    2e6 / c
                );
            }
        }
        Some("sizes") => {
            use std::mem::size_of;
            println!(
                "bytes: Member {} (Plant {}, inline), Platform {}, JointDynamics {}, \
                 PoseDynamics {}, Legs {}, Measurement {}, JointReference {}, Trajectory {}",
                size_of::<stewart_core::Member>(),
                size_of::<Plant>(),
                size_of::<Platform>(),
                size_of::<stewart_core::JointDynamics>(),
                size_of::<stewart_core::PoseDynamics>(),
                size_of::<stewart_core::Legs>(),
                size_of::<stewart_core::Measurement>(),
                size_of::<stewart_core::JointReference>(),
                size_of::<Trajectory>(),
            );
        }
        _ => {
            eprintln!("{usage}");
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}
