//! Pose checks with every limit on 10⁶ poses (full margins and the reachable/binding summary)
//! on one and two threads, and a 100³ constant-orientation map.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use stewart_core::workspace::{
    with_threads, CheckColumns, Grid, GridAxis, CHECK_FLOAT_COLUMNS, SUMMARY_COLUMNS,
};
use stewart_core::{Checker, Platform};

/// The default platform with every optional limit set.
pub fn limited_platform() -> Platform {
    Platform::from_toml_str(
        "[joints]\nbase_max_angle = 0.6\nplatform_max_angle = 0.8\n[legs]\nleg_radius = 0.006\n",
    )
    .expect("valid limits")
}

/// `n` poses about home: ±40 mm, ±0.2 rad, from a fixed sequence.
pub fn poses(p: &Platform, n: usize) -> Vec<f64> {
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut out = Vec::with_capacity(6 * n);
    for _ in 0..n {
        for d in 0..6 {
            let half = if d < 3 { 0.04 } else { 0.2 };
            out.push(p.home_pose[d] + half * next());
        }
    }
    out
}

fn workspace(c: &mut Criterion) {
    let p = limited_platform();
    let checker = Checker::new(&p, 1e3).unwrap();
    let n = 1_000_000;
    let x = poses(&p, n);
    let mut values = vec![0.0; n * CHECK_FLOAT_COLUMNS];
    let (mut pair, mut binding, mut legs) = (vec![0i64; 2 * n], vec![0i64; n], vec![0i64; 2 * n]);
    let mut flags = vec![false; n];
    let mut summary = vec![0.0; n * SUMMARY_COLUMNS];
    let mut g = c.benchmark_group("workspace");
    g.sample_size(10);
    for threads in [1, 2] {
        g.bench_function(
            format!("check_1e6_poses_all_margins_{threads}_threads"),
            |b| {
                b.iter(|| {
                    with_threads(Some(threads), || {
                        let out = CheckColumns {
                            values: &mut values,
                            pair: &mut pair,
                            binding: &mut binding,
                            binding_legs: &mut legs,
                            reachable: &mut flags,
                        };
                        checker.check_columns_into(black_box(&x), out)
                    })
                    .unwrap()
                    .unwrap()
                })
            },
        );
        g.bench_function(format!("check_1e6_poses_summary_{threads}_threads"), |b| {
            b.iter(|| {
                with_threads(Some(threads), || {
                    checker.summary_into(black_box(&x), &mut summary)
                })
                .unwrap()
                .unwrap()
            })
        });
    }
    let axis = |c: f64| GridAxis {
        lo: c - 0.08,
        hi: c + 0.08,
        n: 100,
    };
    let grid = Grid::new(
        [
            axis(0.0),
            axis(0.0),
            GridAxis {
                lo: 0.15,
                hi: 0.31,
                n: 100,
            },
            GridAxis::fixed(0.0),
            GridAxis::fixed(0.0),
            GridAxis::fixed(0.0),
        ],
        1 << 30,
    )
    .unwrap();
    let mut map = vec![0.0; grid.len() * SUMMARY_COLUMNS];
    for threads in [1, 2] {
        g.bench_function(
            format!("constant_orientation_100cubed_{threads}_threads"),
            |b| {
                b.iter(|| {
                    with_threads(Some(threads), || {
                        checker.grid_into(black_box(&grid), &mut map)
                    })
                    .unwrap()
                    .unwrap()
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, workspace);
criterion_main!(benches);
