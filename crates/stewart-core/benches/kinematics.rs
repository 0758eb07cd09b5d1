//! Kinematics along Case 2 (docs/equations.md §1): inverse kinematics with the Jacobian, leg rates
//! and `J̇t`, the scaled condition number, and forward kinematics warm-started at 1 kHz (the
//! previous tick's pose advanced by its twist, §1.5) and cold from home.

mod common;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use stewart_core::{FkOptions, FkStatus, Platform};

use common::{case2_states, Cycle, PERIOD};

fn kinematics(c: &mut Criterion) {
    let p = Platform::default();
    let states = case2_states(&p);
    let legs: Vec<_> = states
        .iter()
        .map(|s| p.inverse_kinematics(&s.pose).unwrap())
        .collect();
    let mut g = c.benchmark_group("kinematics");

    let mut k = Cycle::new(states.len());
    g.bench_function("inverse_kinematics_with_jacobian", |b| {
        b.iter(|| p.inverse_kinematics(black_box(&states[k.next()].pose)))
    });
    let mut k = Cycle::new(states.len());
    g.bench_function("leg_rates_J_t", |b| {
        b.iter(|| {
            let i = k.next();
            black_box(&legs[i]).rates(black_box(&states[i].twist))
        })
    });
    let mut k = Cycle::new(states.len());
    g.bench_function("leg_accel_bias_Jdot_t", |b| {
        b.iter(|| {
            let i = k.next();
            black_box(&legs[i]).jdot_t(black_box(&states[i].twist))
        })
    });
    let mut k = Cycle::new(states.len());
    g.bench_function("jacobian_lu_solve", |b| {
        b.iter(|| {
            let i = k.next();
            black_box(&legs[i].jacobian)
                .lu()
                .solve(black_box(&states[i].legs))
        })
    });
    let mut k = Cycle::new(states.len());
    g.bench_function("condition_number_svd", |b| {
        b.iter(|| p.condition_number_of(black_box(&legs[k.next()])))
    });

    // Warm start: the guess for tick k is tick k−1's pose advanced by its twist over 1 ms.
    let opts = FkOptions::default();
    let warm: Vec<_> = states
        .windows(2)
        .map(|w| (w[1].legs, w[0].pose.advanced(&w[0].twist, PERIOD)))
        .collect();
    let cold: Vec<_> = states.iter().map(|s| (s.legs, p.home())).collect();
    for (name, cases) in [("warm", &warm), ("cold", &cold)] {
        let its: Vec<usize> = cases
            .iter()
            .map(|(q, guess)| {
                let sol = p.forward_kinematics(q, guess, &opts);
                assert_eq!(sol.status, FkStatus::Converged);
                sol.iterations
            })
            .collect();
        let mean = its.iter().sum::<usize>() as f64 / its.len() as f64;
        eprintln!(
            "forward kinematics ({name}) along Case 2: {mean:.3} iterations on average, at most {}",
            its.iter().max().unwrap()
        );
    }
    let mut k = Cycle::new(warm.len());
    g.bench_function("forward_kinematics_warm_1khz_case2", |b| {
        b.iter(|| {
            let (q, guess) = &warm[k.next()];
            p.forward_kinematics(black_box(q), black_box(guess), &opts)
        })
    });
    let mut k = Cycle::new(cold.len());
    g.bench_function("forward_kinematics_cold_from_home_case2", |b| {
        b.iter(|| {
            let (q, guess) = &cold[k.next()];
            p.forward_kinematics(black_box(q), black_box(guess), &opts)
        })
    });
    g.finish();
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
