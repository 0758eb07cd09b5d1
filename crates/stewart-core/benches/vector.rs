//! The learning task over 4,096 plants (`TaskVector::step`: the PD+ law per plant with the
//! residual added, one control period, observation and reward), on a pool of 2 threads and of
//! 1, with ideal actuators and with DC motors. Throughput is reported in plants (environment
//! steps) per second.
//!
//! Targets (docs/learning.md): ≥ 1,000,000 environment steps a second on 2 cores with ideal
//! actuators, ≥ 300,000 with DC motors.

mod common;

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use stewart_core::Platform;

use common::task::TaskRun;

const N: usize = 4096;

fn task_vector(c: &mut Criterion) {
    let mut g = c.benchmark_group("task_vector_4096");
    g.throughput(Throughput::Elements(N as u64));
    g.sample_size(20).measurement_time(Duration::from_secs(8));
    for threads in [2, 1] {
        let mut ideal = TaskRun::new(&Platform::default().with_ideal_actuators(), N, threads);
        g.bench_function(format!("ideal_{threads}_threads"), |b| {
            b.iter(|| ideal.step())
        });
        let mut motors = TaskRun::new(&Platform::default(), N, threads);
        g.bench_function(format!("dc_motor_{threads}_threads"), |b| {
            b.iter(|| motors.step())
        });
    }
    g.finish();
}

criterion_group!(benches, task_vector);
criterion_main!(benches);
