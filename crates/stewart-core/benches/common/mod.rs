//! Fixtures shared by the benches: states along Case 2 at 1 kHz.

#![allow(dead_code)]

use nalgebra::Vector6;
use stewart_core::{PdPlus, Platform, Pose, Trajectory};

/// Control period of the benches (s).
pub const PERIOD: f64 = 1e-3;

/// One state of Case 2's reference: pose, twist `[v; w]`, acceleration and leg lengths.
#[derive(Debug, Clone, Copy)]
pub struct State {
    pub time: f64,
    pub pose: Pose,
    pub twist: Vector6<f64>,
    pub accel: Vector6<f64>,
    pub legs: Vector6<f64>,
}

/// Case 2 (printed law) sampled at 1 kHz over [0, 1] s: 1001 states.
pub fn case2_states(p: &Platform) -> Vec<State> {
    let traj = Trajectory::case2_printed(&p.home_pose);
    (0..=1000)
        .map(|k| {
            let time = k as f64 * PERIOD;
            let task = traj.sample(time).to_task();
            State {
                time,
                pose: task.pose,
                twist: task.twist,
                accel: task.accel,
                legs: p.leg_lengths(&task.pose).unwrap(),
            }
        })
        .collect()
}

/// The project's PD+ gains (docs/equations.md §6, §7.9): `K_p` = 4000 N/m, `K_d` = 150 N·s/m.
pub fn pd_plus() -> PdPlus {
    PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap()
}

/// Cycles through `0..n`, one index per call.
pub struct Cycle {
    k: usize,
    n: usize,
}

impl Cycle {
    pub fn new(n: usize) -> Self {
        Cycle { k: 0, n }
    }
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> usize {
        let k = self.k;
        self.k = (k + 1) % self.n;
        k
    }
}
