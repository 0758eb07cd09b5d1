//! One 1 kHz adaptive Slotine–Li tick (docs/adaptive.md) against fixed Slotine–Li in the same
//! run: the default platform with its DC motors (10 substeps) carrying an unknown 0.5 kg
//! payload 2 cm off-axis, the nominal platform as the controller's model, the reference
//! `per_axis_sine` of the adaptive law's target. A tick is the reference, the law
//! (`Plant::control` on the model: regressor, forces, adaptation step) and one control
//! period of the plant; also the law alone (`control_step` at recorded states).
//!
//! Target: an adaptive tick ≤ 10 µs.

mod common;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix3, Vector3, Vector6};
use stewart_core::adaptive::{Theta, ThetaMatrix};
use stewart_core::{
    control_step, AdaptiveSlotineLi, Controller, Measurement, Plant, Platform, RunOptions,
    SlotineLi, Trajectory,
};

use common::{Cycle, PERIOD};

fn slotine_li() -> SlotineLi {
    SlotineLi::new(
        Vector6::repeat(4000.0 / 150.0),
        Vector6::repeat(150.0),
        None,
    )
    .unwrap()
}

/// The law with the robustness study's Γ (the platform's ten parameters).
pub fn adaptive() -> AdaptiveSlotineLi {
    let mut d = [0.0; 17];
    d[0] = 500.0;
    d[1..4].fill(5.0);
    d[4..10].fill(0.05);
    AdaptiveSlotineLi::new(
        slotine_li(),
        ThetaMatrix::from_diagonal(&Theta::from_column_slice(&d)),
        Theta::repeat(f64::NEG_INFINITY),
        Theta::repeat(f64::INFINITY),
    )
    .unwrap()
}

fn sine(home: &Vector6<f64>) -> Trajectory {
    Trajectory::per_axis_sine(
        *home,
        Vector6::new(0.02, 0.02, 0.015, 0.05, 0.05, 0.08),
        Vector6::new(0.5, 0.7, 0.9, 0.6, 0.8, 0.4),
        Vector6::zeros(),
    )
    .unwrap()
}

struct Loop {
    model: Platform,
    trajectory: Trajectory,
    plant: Plant,
    law: Box<dyn Controller>,
    measurement: Measurement,
    tick: usize,
}

impl Loop {
    fn new(law: Box<dyn Controller>) -> Self {
        let model = Platform::default();
        let plant_platform = model
            .with_payload(0.5, &Vector3::new(0.02, 0.0, 0.0), &Matrix3::zeros())
            .unwrap();
        let mut plant = Plant::new(plant_platform.clone(), RunOptions::default()).unwrap();
        plant.set_model(Some(model.clone())).unwrap();
        let trajectory = sine(&model.home_pose);
        let start = trajectory.sample(0.0).to_task();
        let measurement = plant.reset(&start.pose, &start.twist).unwrap();
        let mut l = Loop {
            model,
            trajectory,
            plant,
            law,
            measurement,
            tick: 0,
        };
        l.restart();
        l
    }

    fn restart(&mut self) {
        let start = self.trajectory.sample(0.0).to_task();
        self.measurement = self.plant.reset(&start.pose, &start.twist).unwrap();
        let truth = self.plant.platform().clone();
        self.law.begin_run(Some(&truth), PERIOD);
        self.law.reset();
        self.tick = 0;
    }

    fn tick(&mut self) {
        let t = self.tick as f64 * PERIOD;
        let reference = self
            .model
            .joint_reference(&self.trajectory.sample(t))
            .unwrap();
        let (u, _) = self
            .plant
            .control(self.law.as_mut(), &self.measurement, &reference)
            .unwrap();
        self.measurement = self.plant.step(black_box(&u)).unwrap();
        self.tick += 1;
        if self.tick == 5000 {
            self.restart();
        }
    }
}

fn tick(c: &mut Criterion) {
    let mut g = c.benchmark_group("adaptive_tick");
    type Make = fn() -> Box<dyn Controller>;
    let laws: [(&str, Make); 2] = [
        ("slotine_li", || Box::new(slotine_li())),
        ("adaptive_slotine_li", || Box::new(adaptive())),
    ];
    for (name, make) in laws {
        let mut l = Loop::new(make());
        g.bench_function(format!("{name}_tick_dc_motor_payload"), |b| {
            b.iter(|| l.tick())
        });
        // The law alone at the states of a recorded loop.
        let mut l = Loop::new(make());
        let mut recorded = Vec::new();
        for _ in 0..999 {
            let t = l.tick as f64 * PERIOD;
            let r = l.model.joint_reference(&l.trajectory.sample(t)).unwrap();
            recorded.push((l.measurement, r));
            l.tick();
        }
        let mut k = Cycle::new(recorded.len());
        let mut law = make();
        let model = Platform::default();
        g.bench_function(format!("{name}_control_step_dc_motor"), |b| {
            b.iter(|| {
                let (m, r) = &recorded[k.next()];
                control_step(&model, law.as_mut(), black_box(m), black_box(r)).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, tick);
criterion_main!(benches);
