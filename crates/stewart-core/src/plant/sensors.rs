//! Sensors: what the controller is told of the true state (leg lengths and rates with
//! quantization and seeded noise, the pose true or estimated by forward kinematics).

use nalgebra::Vector6;

use super::events::Event;
use super::PlantState;
use crate::error::{Error, Result};
use crate::kinematics::{FkOptions, FkStatus, Legs, Pose};
use crate::platform::Platform;

/// What the sensors add to the true leg lengths and rates.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorOptions {
    /// Quantization step of the leg-length sensors (m); 0 for none.
    pub quantization: f64,
    /// Standard deviation of Gaussian noise on the leg lengths (m).
    pub length_noise: f64,
    /// Standard deviation of Gaussian noise on the leg rates (m/s).
    pub rate_noise: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Estimate the pose by forward kinematics of the measured lengths (warm-started each
    /// tick) instead of handing the controller the true pose.
    pub estimate_pose: bool,
}

impl Default for SensorOptions {
    fn default() -> Self {
        SensorOptions {
            quantization: 0.0,
            length_noise: 0.0,
            rate_noise: 0.0,
            seed: 0,
            estimate_pose: false,
        }
    }
}

/// What the sensors report at a control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Time (s).
    pub time: f64,
    /// Measured leg lengths (m).
    pub q: Vector6<f64>,
    /// Measured leg rates (m/s).
    pub qdot: Vector6<f64>,
    /// The pose the controller uses: true, or estimated from `q` by forward kinematics.
    pub pose: Pose,
    /// Armature currents (A); zero with ideal actuators.
    pub current: Vector6<f64>,
    /// Forward-kinematics iterations of the estimate (0 without estimation).
    pub fk_iterations: usize,
}

/// A small deterministic Gaussian source (SplitMix64 and Box–Muller), so that seeded noise
/// is reproducible across platforms.
#[derive(Debug, Clone, PartialEq)]
struct Noise {
    state: u64,
    spare: Option<f64>,
}

impl Noise {
    fn new(seed: u64) -> Self {
        Noise {
            state: seed,
            spare: None,
        }
    }
    fn uniform(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gaussian(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// The sensors' own state: the noise source and the last estimate (the warm start of
/// forward kinematics). A plant saves and restores it around a step that fails.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SensorState {
    noise: Noise,
    /// Last estimate of the pose and twist.
    estimate: Option<(Pose, Vector6<f64>)>,
}

impl SensorState {
    /// The state at a reset: noise from its seed, no estimate yet.
    pub(crate) fn new(options: &SensorOptions) -> Self {
        SensorState {
            noise: Noise::new(options.seed),
            estimate: None,
        }
    }

    /// The sensors' reading of the true `state` (with its `legs`) at `time` (advances the
    /// noise when noise is on). `period` is the control period (the warm start advances the
    /// last estimate by it) and `kappa_max` the limit of forward kinematics.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn read(
        &mut self,
        options: &SensorOptions,
        platform: &Platform,
        state: &PlantState,
        legs: &Legs,
        time: f64,
        period: f64,
        kappa_max: f64,
    ) -> Result<Measurement> {
        let pose_true = state.pose();
        let mut q = legs.length;
        let mut qdot = legs.rates(&state.twist);
        let s = options;
        if s.length_noise > 0.0 {
            for x in q.iter_mut() {
                *x += s.length_noise * self.noise.gaussian();
            }
        }
        if s.rate_noise > 0.0 {
            for x in qdot.iter_mut() {
                *x += s.rate_noise * self.noise.gaussian();
            }
        }
        if s.quantization > 0.0 {
            q = q.map(|x| (x / s.quantization).round() * s.quantization);
        }
        let (pose, fk_iterations) = if s.estimate_pose {
            let guess = match &self.estimate {
                Some((p, t)) => p.advanced(t, period),
                None => pose_true,
            };
            let sol = platform.forward_kinematics(
                &q,
                &guess,
                &FkOptions {
                    kappa_max,
                    ..FkOptions::default()
                },
            );
            if let FkStatus::Failed(reason) = sol.status {
                return Err(Error::Simulation {
                    time,
                    event: Event::EstimateFailed {
                        reason,
                        iterations: sol.iterations,
                        residual: sol.residual,
                    },
                });
            }
            let est_legs = platform.inverse_kinematics(&sol.pose)?;
            let twist = crate::lu6::Lu6::new(&est_legs.jacobian)
                .map(|lu| lu.solve(&qdot))
                .unwrap_or_else(Vector6::zeros);
            self.estimate = Some((sol.pose, twist));
            (sol.pose, sol.iterations)
        } else {
            (pose_true, 0)
        };
        Ok(Measurement {
            time,
            q,
            qdot,
            pose,
            current: state.current,
            fk_iterations,
        })
    }
}
