//! One 1 kHz PD+ control tick along Case 2, as a real-time loop runs it: the reference
//! (`joint_reference` of the trajectory sample), the law (`Plant::control`: joint-space model
//! sharing the plant's pose terms, Lyapunov function, force with the Christoffel product) and
//! one control period of the plant (`Plant::step`: RK4 substeps and the per-tick stroke and
//! condition-number checks). With ideal
//! actuators (default 1 substep) and with DC motors (default 10 substeps, current loop per
//! substep). Also its parts, and 1 s of Case 2 through `simulate`.
//!
//! Targets (project benchmark issue): ideal tick ≤ 3 µs, DC-motor tick ≤ 20 µs, Case 2 (1 s at
//! 1 kHz) through `simulate` ≤ 5 ms.

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use stewart_core::{
    control_step, simulate, Controller, Integrator, Platform, RunOptions, Trajectory,
};

use common::closed_loop::Loop;
use common::{case2_states, pd_plus, Cycle, PERIOD};

fn tick(c: &mut Criterion) {
    let mut g = c.benchmark_group("control_tick");
    for (name, platform) in [
        (
            "ideal_1_substep",
            Platform::default().with_ideal_actuators(),
        ),
        ("dc_motor_10_substeps", Platform::default()),
    ] {
        let mut l = Loop::new(platform.clone());
        g.bench_function(format!("pd_plus_tick_{name}"), |b| b.iter(|| l.tick()));

        // The parts of a tick, at states of a recorded loop.
        let mut l = Loop::new(platform.clone());
        let mut recorded = Vec::new();
        for _ in 0..999 {
            let t = l.tick as f64 * PERIOD;
            let r = platform.joint_reference(&l.trajectory.sample(t)).unwrap();
            let (u, _) = control_step(&platform, &mut l.law, &l.measurement, &r).unwrap();
            recorded.push((l.plant.clone(), l.measurement, r, u));
            l.tick();
        }
        let mut k = Cycle::new(recorded.len());
        let mut law = pd_plus();
        g.bench_function(format!("pd_plus_control_step_{name}"), |b| {
            b.iter(|| {
                let (_, m, r, _) = &recorded[k.next()];
                control_step(&platform, &mut law, black_box(m), black_box(r)).unwrap()
            })
        });
        let mut k = Cycle::new(recorded.len());
        g.bench_function(format!("plant_step_{name}"), |b| {
            b.iter_batched_ref(
                || {
                    let (plant, _, _, u) = &recorded[k.next()];
                    (plant.clone(), *u)
                },
                |(plant, u)| plant.step(u).unwrap(),
                criterion::BatchSize::SmallInput,
            )
        });
        if name.starts_with("ideal") {
            let states = case2_states(&platform);
            let traj = Trajectory::case2_printed(&platform.home_pose);
            let mut k = Cycle::new(states.len());
            g.bench_function("case2_joint_reference", |b| {
                b.iter(|| {
                    platform
                        .joint_reference(&traj.sample(black_box(states[k.next()].time)))
                        .unwrap()
                })
            });
        }
    }
    g.finish();

    // The same tick with other plant settings, to price the parts that settings control: the
    // per-tick condition-number check (an SVD of J D) and the number of RK4 substeps.
    let mut g = c.benchmark_group("control_tick_settings");
    let rare_kappa = RunOptions {
        kappa_check_every: 1000,
        ..RunOptions::default()
    };
    for (name, platform, substeps) in [
        (
            "ideal_2_substeps",
            Platform::default().with_ideal_actuators(),
            2,
        ),
        (
            "ideal_1_substep",
            Platform::default().with_ideal_actuators(),
            1,
        ),
        ("dc_motor_10_substeps", Platform::default(), 10),
    ] {
        let options = RunOptions {
            substeps: Some(substeps),
            ..rare_kappa.clone()
        };
        let mut l = Loop::with_options(platform, options);
        g.bench_function(format!("pd_plus_tick_{name}_kappa_check_every_1000"), |b| {
            b.iter(|| l.tick())
        });
    }
    // Ralston's third-order method instead of RK4 (ideal actuators only).
    let rk3 = RunOptions {
        integrator: Integrator::Rk3,
        ..RunOptions::default()
    };
    let mut l = Loop::with_options(Platform::default().with_ideal_actuators(), rk3);
    g.bench_function("pd_plus_tick_ideal_1_substep_rk3", |b| b.iter(|| l.tick()));
    g.finish();

    let mut g = c.benchmark_group("simulate");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    for (name, platform) in [
        ("ideal", Platform::default().with_ideal_actuators()),
        ("dc_motor", Platform::default()),
    ] {
        let traj = Trajectory::case2_printed(&platform.home_pose);
        let opts = RunOptions::default();
        g.bench_function(format!("case2_1s_1khz_pd_plus_{name}"), |b| {
            b.iter(|| {
                let mut law = pd_plus();
                let r = simulate(
                    &platform,
                    &traj,
                    &mut law as &mut dyn Controller,
                    black_box(&opts),
                    &mut |_| false,
                    0,
                )
                .unwrap();
                assert_eq!(r.time.len(), 1001);
                r
            })
        });
    }
    g.finish();
}

criterion_group!(benches, tick);
criterion_main!(benches);
