//! One 1 kHz PD+ control tick along Case 2 as a real-time loop runs it (the reference, the
//! law on the plant's model, one control period of the plant), restarted every second: the
//! tick the control-tick bench times and the baseline of the vector's figures.

use std::hint::black_box;

use stewart_core::{Controller, Measurement, PdPlus, Plant, Platform, RunOptions, Trajectory};

use super::{pd_plus, PERIOD};

/// The closed loop along Case 2, restarted at its start every second.
pub struct Loop {
    pub platform: Platform,
    pub trajectory: Trajectory,
    pub plant: Plant,
    pub law: PdPlus,
    pub measurement: Measurement,
    pub tick: usize,
}

impl Loop {
    pub fn new(platform: Platform) -> Self {
        Self::with_options(platform, RunOptions::default())
    }

    pub fn with_options(platform: Platform, options: RunOptions) -> Self {
        let trajectory = Trajectory::case2_printed(&platform.home_pose);
        let plant = Plant::new(platform.clone(), options).unwrap();
        let mut l = Loop {
            measurement: Measurement {
                time: 0.0,
                q: Default::default(),
                qd: Default::default(),
                pose: platform.home(),
                current: Default::default(),
                fk_iterations: 0,
            },
            platform,
            trajectory,
            plant,
            law: pd_plus(),
            tick: 0,
        };
        l.restart();
        l
    }

    pub fn restart(&mut self) {
        let start = self.trajectory.sample(0.0).to_task();
        self.measurement = self.plant.reset(&start.pose, &start.twist).unwrap();
        self.law.reset();
        self.tick = 0;
    }

    pub fn tick(&mut self) {
        let t = self.tick as f64 * PERIOD;
        let reference = self
            .platform
            .joint_reference(&self.trajectory.sample(t))
            .unwrap();
        let (u, _) = self
            .plant
            .control(&mut self.law, &self.measurement, &reference)
            .unwrap();
        self.measurement = self.plant.step(black_box(&u)).unwrap();
        self.tick += 1;
        if self.tick == 1000 {
            self.restart();
        }
    }
}
