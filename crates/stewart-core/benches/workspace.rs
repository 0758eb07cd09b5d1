//! Pose checks with every limit on 10⁶ poses (full margins and the reachable/binding summary)
//! on one and two threads, and a 100³ constant-orientation map.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use stewart_core::workspace::{with_threads, CheckTable, Grid, GridAxis, SUMMARY_COLUMNS};
use stewart_core::Checker;

mod common;
use common::{limited_platform, workspace_poses as poses};

fn workspace(c: &mut Criterion) {
    let p = limited_platform();
    let checker = Checker::new(&p, 1e3).unwrap();
    let n = 1_000_000;
    let x = poses(&p, n);
    let mut table = CheckTable::zeros(n);
    let mut summary = vec![0.0; n * SUMMARY_COLUMNS];
    let mut g = c.benchmark_group("workspace");
    g.sample_size(10);
    for threads in [1, 2] {
        g.bench_function(
            format!("check_1e6_poses_all_margins_{threads}_threads"),
            |b| {
                b.iter(|| {
                    with_threads(Some(threads), || {
                        checker.check_columns_into(black_box(&x), table.columns())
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
