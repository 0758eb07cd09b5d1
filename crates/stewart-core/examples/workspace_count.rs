//! Runs the pose checks of the workspace benchmark on one thread, for instruction counts that
//! do not move with the machine's load:
//!
//! ```sh
//! cargo build --release --example workspace_count -p stewart-core
//! valgrind --tool=callgrind target/release/examples/workspace_count 20000 full
//! valgrind --tool=callgrind target/release/examples/workspace_count 10000 full
//! ```
//!
//! The difference of the two totals over 10 000 is the cost of one pose (`full`: every margin;
//! `summary`: reachable and binding only).

use stewart_core::workspace::{with_threads, CHECK_COLUMNS, SUMMARY_COLUMNS};
use stewart_core::{Checker, Platform};

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(10_000);
    let full = args.next().as_deref() != Some("summary");
    let p = Platform::from_toml_str(
        "[joints]\nbase_max_angle = 0.6\nplatform_max_angle = 0.8\n[legs]\nleg_radius = 0.006\n",
    )
    .expect("valid limits");
    let checker = Checker::new(&p, 1e3).expect("valid kappa_max");
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut x = Vec::with_capacity(6 * n);
    for _ in 0..n {
        for d in 0..6 {
            let half = if d < 3 { 0.04 } else { 0.2 };
            x.push(p.home_pose[d] + half * next());
        }
    }
    let width = if full { CHECK_COLUMNS } else { SUMMARY_COLUMNS };
    let mut out = vec![0.0; n * width];
    with_threads(Some(1), || {
        if full {
            checker.check_into(&x, &mut out)
        } else {
            checker.summary_into(&x, &mut out)
        }
    })
    .expect("one thread")
    .expect("finite poses");
    // The reachable flag: the last column of a full row, the first of a summary.
    let col = if full { CHECK_COLUMNS - 1 } else { 0 };
    let reachable = out.chunks_exact(width).filter(|r| r[col] == 1.0).count();
    println!("{n} poses, {reachable} reachable");
}
