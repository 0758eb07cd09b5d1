//! The learning task over N plants as the vector bench and `examples/vector_count` run it:
//! PD+ per plant with a zero residual on Case 2 (horizon 1 s, autoreset), its buffers
//! preallocated, reset from seeds `0..N`.

use std::hint::black_box;

use nalgebra::Vector6;
use stewart_core::learning::{Randomization, Reference, Reward, TaskOutputs, OBSERVATION_SIZE};
use stewart_core::vector::Buffers;
use stewart_core::{Platform, RunOptions, Task, TaskVector};

use super::pd_plus;

/// The task and its caller-owned buffers.
pub struct TaskRun {
    pub task: TaskVector,
    pub plant: Buffers,
    pub obs: Vec<f64>,
    pub reward: Vec<f64>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    pub actions: Vec<f64>,
}

impl TaskRun {
    /// `n` plants on `platform`, stepped on a pool of `threads`.
    pub fn new(platform: &Platform, n: usize, threads: usize) -> Self {
        let laws = (0..n)
            .map(|_| Some(Box::new(pd_plus()) as stewart_core::vector::Law))
            .collect();
        let task = Task {
            reference: Reference::Case2,
            randomization: Randomization::default(),
            reward: Reward::default(),
            action_scale: Vector6::repeat(50.0),
            horizon: 1000,
        };
        let task = TaskVector::new(
            vec![platform.clone(); n],
            RunOptions::default(),
            laws,
            task,
            threads,
        )
        .unwrap();
        let mut run = TaskRun {
            task,
            plant: Buffers::new(n),
            obs: vec![0.0; OBSERVATION_SIZE * n],
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            actions: vec![0.0; 6 * n],
        };
        let seeds: Vec<u64> = (0..n as u64).collect();
        let indices: Vec<usize> = (0..n).collect();
        let mut out = TaskOutputs {
            plant: run.plant.outputs(),
            observation: &mut run.obs,
            reward: &mut run.reward,
            terminated: &mut run.terminated,
            truncated: &mut run.truncated,
        };
        run.task.reset(&indices, &seeds, &mut out).unwrap();
        run
    }

    /// One vector step with a zero residual.
    pub fn step(&mut self) {
        let mut out = TaskOutputs {
            plant: self.plant.outputs(),
            observation: &mut self.obs,
            reward: &mut self.reward,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
        };
        self.task.step(&self.actions, &mut out).unwrap();
        black_box(&self.reward);
    }
}
