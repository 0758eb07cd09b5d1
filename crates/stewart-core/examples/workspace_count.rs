//! Runs the pose checks of the workspace benchmark on one thread, for instruction counts that
//! do not move with the machine's load:
//!
//! ```sh
//! cargo build --release --example workspace_count -p stewart-core
//! valgrind --tool=callgrind target/release/examples/workspace_count 20000 full
//! valgrind --tool=callgrind target/release/examples/workspace_count 10000 full
//! ```
//!
//! The difference of the two totals over 10 000 is the cost of one pose (`full`: every margin,
//! as `Platform.check_poses` computes them; `summary`: reachable and binding only, as the maps).

use stewart_core::workspace::{with_threads, CheckTable, SUMMARY_COLUMNS};
use stewart_core::Checker;

#[path = "../benches/common/mod.rs"]
mod common;

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(10_000);
    let full = args.next().as_deref() != Some("summary");
    let p = common::limited_platform();
    let checker = Checker::new(&p, 1e3).expect("valid kappa_max");
    let x = common::workspace_poses(&p, n);
    // `full` runs what `Platform.check_poses` runs: every margin into the column outputs.
    let mut table = CheckTable::zeros(if full { n } else { 0 });
    let mut out = vec![0.0; if full { 0 } else { n * SUMMARY_COLUMNS }];
    with_threads(Some(1), || {
        if full {
            checker.check_columns_into(&x, table.columns())
        } else {
            checker.summary_into(&x, &mut out)
        }
    })
    .expect("one thread")
    .expect("finite poses");
    let reachable = if full {
        table.reachable.iter().filter(|r| **r).count()
    } else {
        out.chunks_exact(SUMMARY_COLUMNS)
            .filter(|r| r[0] == 1.0)
            .count()
    };
    println!("{n} poses, {reachable} reachable");
}
