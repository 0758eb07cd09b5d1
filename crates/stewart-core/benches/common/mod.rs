//! Fixtures shared by the benches: states along Case 2 at 1 kHz.

#![allow(dead_code)]

pub mod closed_loop;
pub mod task;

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

/// The default platform with every optional limit set.
pub fn limited_platform() -> Platform {
    Platform::from_toml_str(
        "[joints]\nbase_max_angle = 0.6\nplatform_max_angle = 0.8\n[legs]\nleg_radius = 0.006\n",
    )
    .expect("valid limits")
}

/// `n` poses about home: ±40 mm, ±0.2 rad, from a fixed sequence.
pub fn workspace_poses(p: &Platform, n: usize) -> Vec<f64> {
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
