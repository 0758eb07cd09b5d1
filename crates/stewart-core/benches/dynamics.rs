//! Dynamics along Case 2 (docs/equations.md §2): the pose terms `M_x, g_x`, the bias `h_x`, forward
//! dynamics, the joint-space model with its Christoffel product and Coriolis vector, and one
//! RK4 step of the plant (a `Plant::step` with one substep: four derivative evaluations plus
//! the per-tick checks), with ideal actuators and with DC motors.

mod common;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use nalgebra::Vector6;
use stewart_core::{Plant, Platform, RunOptions};

use common::{case2_states, Cycle};

fn dynamics(c: &mut Criterion) {
    let p = Platform::default().with_ideal_actuators();
    let states = case2_states(&p);
    let n = states.len();
    let forces: Vec<_> = states
        .iter()
        .map(|s| p.inverse_dynamics(&s.pose, &s.twist, &s.accel).unwrap())
        .collect();
    let pose_dyn: Vec<_> = states
        .iter()
        .map(|s| p.pose_dynamics(&s.pose).unwrap())
        .collect();
    let joint_dyn: Vec<_> = states
        .iter()
        .map(|s| p.joint_dynamics(&s.pose).unwrap())
        .collect();
    let qdot: Vec<_> = states
        .iter()
        .zip(&pose_dyn)
        .map(|(s, d)| d.legs.rates(&s.twist))
        .collect();
    let mut g = c.benchmark_group("dynamics");

    let mut k = Cycle::new(n);
    g.bench_function("pose_dynamics_ik_Mx_gx", |b| {
        b.iter(|| p.pose_dynamics(black_box(&states[k.next()].pose)))
    });
    let mut k = Cycle::new(n);
    g.bench_function("bias_h_x", |b| {
        b.iter(|| {
            let i = k.next();
            black_box(&pose_dyn[i]).bias(&p, black_box(&states[i].twist))
        })
    });
    let mut k = Cycle::new(n);
    g.bench_function("accelerations_given_pose_dynamics", |b| {
        b.iter(|| {
            let i = k.next();
            p.accelerations(
                black_box(&pose_dyn[i]),
                black_box(&states[i].twist),
                black_box(&forces[i]),
                0.0,
                0.0,
            )
        })
    });
    let mut k = Cycle::new(n);
    g.bench_function("forward_dynamics_full", |b| {
        b.iter(|| {
            let i = k.next();
            let s = &states[i];
            p.forward_dynamics(
                black_box(&s.pose),
                black_box(&s.twist),
                black_box(&forces[i]),
            )
        })
    });
    let mut k = Cycle::new(n);
    g.bench_function("joint_dynamics_Mx_gx_two_lu_Gq", |b| {
        b.iter(|| p.joint_dynamics(black_box(&states[k.next()].pose)))
    });
    let mut k = Cycle::new(n);
    g.bench_function("christoffel_product_Cq_qdot_y", |b| {
        b.iter(|| {
            let i = k.next();
            // y = q̇_d stand-in: half the leg rates, shifted.
            let y = qdot[(i + 7) % n];
            black_box(&joint_dyn[i]).christoffel_product(&p, black_box(&qdot[i]), &y)
        })
    });
    let mut k = Cycle::new(n);
    g.bench_function("coriolis_vector_cq", |b| {
        b.iter(|| {
            let i = k.next();
            black_box(&joint_dyn[i]).coriolis(&p, black_box(&qdot[i]))
        })
    });
    let mut k = Cycle::new(n);
    g.bench_function("mass_times_Mq_y", |b| {
        b.iter(|| {
            let i = k.next();
            black_box(&joint_dyn[i]).mass_times(black_box(&qdot[i]))
        })
    });

    // One RK4 step: a plant with one substep, reset to a Case 2 state, holding the force
    // that produces the reference acceleration there. Setup (clone) is not timed.
    for (name, platform) in [("ideal", p.clone()), ("dc_motor", Platform::default())] {
        let opts = RunOptions {
            substeps: Some(1),
            ..RunOptions::default()
        };
        let plants: Vec<Plant> = states
            .iter()
            .step_by(50)
            .map(|s| {
                let mut plant = Plant::new(platform.clone(), opts.clone()).unwrap();
                plant.reset(&s.pose, &s.twist).unwrap();
                plant
            })
            .collect();
        let command: Vec<Vector6<f64>> = states
            .iter()
            .step_by(50)
            .map(|s| p.inverse_dynamics(&s.pose, &s.twist, &s.accel).unwrap())
            .collect();
        let mut k = Cycle::new(plants.len());
        g.bench_function(format!("plant_step_1_rk4_substep_{name}"), |b| {
            b.iter_batched_ref(
                || {
                    let i = k.next();
                    (plants[i].clone(), command[i])
                },
                |(plant, u)| plant.step(u).unwrap(),
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
