//! Reference trajectories in pose space and their mapping to joint space (dynamics.md §5).
//!
//! A trajectory gives, at each time, the pose `[P; η]` (η = Z-Y-X Euler angles) and its first
//! and second time derivatives, exactly. [`Platform::joint_reference`] turns that into the
//! desired leg lengths, rates and accelerations.

use std::f64::consts::PI;

use nalgebra::{Vector3, Vector6};

use crate::error::{Error, Result};
use crate::kinematics::Pose;
use crate::platform::Platform;
use crate::rotation::{euler_accel_to_omega_dot, euler_rates_to_omega};

/// A pose-space sample: pose, its rate and its second derivative (Euler angles, not `w`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    /// `[px, py, pz, roll, pitch, yaw]`, m and rad.
    pub pose: Vector6<f64>,
    /// Time derivative of `pose`, m/s and rad/s.
    pub rate: Vector6<f64>,
    /// Second time derivative of `pose`, m/s² and rad/s².
    pub accel: Vector6<f64>,
}

/// The same sample in task space: pose, twist `[v; w]` and `[v̇; ẇ]`, all in B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskReference {
    pub pose: Pose,
    pub twist: Vector6<f64>,
    pub accel: Vector6<f64>,
}

/// Desired leg lengths `q_d` (m), rates `q̇_d` (m/s) and accelerations `q̈_d` (m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointReference {
    pub q: Vector6<f64>,
    pub qd: Vector6<f64>,
    pub qdd: Vector6<f64>,
}

/// Natural cubic spline through samples of the six pose coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledTrajectory {
    times: Vec<f64>,
    values: Vec<Vector6<f64>>,
    /// Second derivatives at the knots.
    curvature: Vec<Vector6<f64>>,
}

impl SampledTrajectory {
    /// The sample times (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The sampled poses.
    pub fn poses(&self) -> &[Vector6<f64>] {
        &self.values
    }

    /// A trajectory through `(times[k], poses[k])`: strictly increasing times, at least 2 samples.
    pub fn new(times: Vec<f64>, poses: Vec<Vector6<f64>>) -> Result<Self> {
        if times.len() < 2 || times.len() != poses.len() {
            return Err(Error::input(
                "times",
                format!(
                    "need at least 2 samples and as many poses as times ({} times, {} poses)",
                    times.len(),
                    poses.len()
                ),
            ));
        }
        crate::error::check_finite("times", &times)?;
        for (k, p) in poses.iter().enumerate() {
            crate::error::check_finite(&format!("poses[{k}]"), p.as_slice())?;
        }
        if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::input(
                "times",
                format!(
                    "must be strictly increasing (times[{}] = {}, times[{}] = {})",
                    k,
                    times[k],
                    k + 1,
                    times[k + 1]
                ),
            ));
        }
        // Tridiagonal solve for the knot curvatures, natural end conditions.
        let n = times.len();
        let mut m = vec![Vector6::zeros(); n];
        if n > 2 {
            let mut c_prime = vec![0.0; n];
            let mut d_prime = vec![Vector6::zeros(); n];
            for i in 1..n - 1 {
                let h0 = times[i] - times[i - 1];
                let h1 = times[i + 1] - times[i];
                let a = h0 / 6.0;
                let b = (h0 + h1) / 3.0;
                let c = h1 / 6.0;
                let rhs = (poses[i + 1] - poses[i]) / h1 - (poses[i] - poses[i - 1]) / h0;
                let denom = b - a * c_prime[i - 1];
                c_prime[i] = c / denom;
                d_prime[i] = (rhs - d_prime[i - 1] * a) / denom;
            }
            for i in (1..n - 1).rev() {
                m[i] = d_prime[i] - m[i + 1] * c_prime[i];
            }
        }
        Ok(SampledTrajectory {
            times,
            values: poses,
            curvature: m,
        })
    }

    fn sample(&self, t: f64) -> PoseSample {
        let n = self.times.len();
        let (t0, tn) = (self.times[0], self.times[n - 1]);
        if t <= t0 || t >= tn {
            let k = if t <= t0 { 0 } else { n - 1 };
            return PoseSample {
                pose: self.values[k],
                rate: Vector6::zeros(),
                accel: Vector6::zeros(),
            };
        }
        let k = match self.times.binary_search_by(|x| x.partial_cmp(&t).unwrap()) {
            Ok(i) => i.min(n - 2),
            Err(i) => i - 1,
        };
        let h = self.times[k + 1] - self.times[k];
        let a = (self.times[k + 1] - t) / h;
        let b = (t - self.times[k]) / h;
        let (y0, y1, m0, m1) = (
            self.values[k],
            self.values[k + 1],
            self.curvature[k],
            self.curvature[k + 1],
        );
        let pose = y0 * a + y1 * b + (m0 * (a * a * a - a) + m1 * (b * b * b - b)) * (h * h / 6.0);
        let rate =
            (y1 - y0) / h + (m1 * (3.0 * b * b - 1.0) - m0 * (3.0 * a * a - 1.0)) * (h / 6.0);
        let accel = m0 * a + m1 * b;
        PoseSample { pose, rate, accel }
    }
}

/// A reference trajectory in pose space.
#[derive(Debug, Clone, PartialEq)]
pub enum Trajectory {
    /// A constant pose (a set point).
    Hold(Vector6<f64>),
    /// Kane's transition (seed eq. 5, the cycloidal law) from `start` at `t0` to `end` at `tf`,
    /// per coordinate; the end values are held outside `[t0, tf]`.
    Kane {
        start: Vector6<f64>,
        end: Vector6<f64>,
        t0: f64,
        tf: f64,
    },
    /// `x(t) = base + a t − b sin(ω t)` per coordinate: the seed's Case 2 as printed (ω = π).
    RampSine {
        base: Vector6<f64>,
        a: Vector6<f64>,
        b: Vector6<f64>,
        omega: f64,
    },
    /// Sampled poses, interpolated by a natural cubic spline.
    Sampled(SampledTrajectory),
}

/// Case 2's ramp coefficients `A` (m/s, rad/s) as printed in the seed.
pub const CASE2_A: [f64; 6] = [0.035, 0.03, 0.025, 0.08, 0.13, 0.17];
/// Case 2's sine coefficients `B` (m, rad) as printed in the seed (rounded from `A/π`).
pub const CASE2_B: [f64; 6] = [0.01, 0.01, 0.01, 0.03, 0.04, 0.05];

impl Trajectory {
    /// A Kane transition, refusing `tf <= t0` and non-finite values.
    pub fn kane(start: Vector6<f64>, end: Vector6<f64>, t0: f64, tf: f64) -> Result<Self> {
        crate::error::check_finite("start", start.as_slice())?;
        crate::error::check_finite("end", end.as_slice())?;
        if !t0.is_finite() {
            return Err(Error::input("t0", format!("{t0} is not finite")));
        }
        if !(tf.is_finite() && tf > t0) {
            return Err(Error::input(
                "tf",
                format!("must be finite and later than t0 (t0 = {t0}, tf = {tf})"),
            ));
        }
        Ok(Trajectory::Kane { start, end, t0, tf })
    }

    /// The seed's Case 2 time law as printed, as offsets from `home`.
    pub fn case2_printed(home: &Vector6<f64>) -> Self {
        Trajectory::RampSine {
            base: *home,
            a: Vector6::from_column_slice(&CASE2_A),
            b: Vector6::from_column_slice(&CASE2_B),
            omega: PI,
        }
    }

    /// The exact Kane law that the printed Case 2 rounds: a transition to `home + 2A` over 2 s.
    pub fn case2_kane(home: &Vector6<f64>) -> Self {
        let a = Vector6::from_column_slice(&CASE2_A);
        Trajectory::Kane {
            start: *home,
            end: home + a * 2.0,
            t0: 0.0,
            tf: 2.0,
        }
    }

    /// Pose, rate and acceleration at time `t` (s).
    pub fn sample(&self, t: f64) -> PoseSample {
        match self {
            Trajectory::Hold(p) => PoseSample {
                pose: *p,
                rate: Vector6::zeros(),
                accel: Vector6::zeros(),
            },
            Trajectory::Kane { start, end, t0, tf } => {
                let period = tf - t0;
                let delta = end - start;
                let tau = ((t - t0) / period).clamp(0.0, 1.0);
                if tau <= 0.0 || tau >= 1.0 {
                    return PoseSample {
                        pose: if tau <= 0.0 { *start } else { *end },
                        rate: Vector6::zeros(),
                        accel: Vector6::zeros(),
                    };
                }
                let (s, c) = (2.0 * PI * tau).sin_cos();
                PoseSample {
                    pose: start + delta * (tau - s / (2.0 * PI)),
                    rate: delta * ((1.0 - c) / period),
                    accel: delta * (2.0 * PI * s / (period * period)),
                }
            }
            Trajectory::RampSine { base, a, b, omega } => {
                let (s, c) = (omega * t).sin_cos();
                PoseSample {
                    pose: base + a * t - b * s,
                    rate: a - b * (omega * c),
                    accel: b * (omega * omega * s),
                }
            }
            Trajectory::Sampled(s) => s.sample(t),
        }
    }
}

impl PoseSample {
    /// The task-space form: twist and acceleration with `w = E(η) η̇`, `ẇ = E η̈ + Ė η̇`.
    pub fn to_task(&self) -> TaskReference {
        let eta = Vector3::new(self.pose[3], self.pose[4], self.pose[5]);
        let eta_d = Vector3::new(self.rate[3], self.rate[4], self.rate[5]);
        let eta_dd = Vector3::new(self.accel[3], self.accel[4], self.accel[5]);
        let w = euler_rates_to_omega(&eta, &eta_d);
        let wd = euler_accel_to_omega_dot(&eta, &eta_d, &eta_dd);
        TaskReference {
            pose: Pose::from_vector(&self.pose),
            twist: Vector6::new(self.rate[0], self.rate[1], self.rate[2], w[0], w[1], w[2]),
            accel: Vector6::new(
                self.accel[0],
                self.accel[1],
                self.accel[2],
                wd[0],
                wd[1],
                wd[2],
            ),
        }
    }
}

impl Platform {
    /// Desired leg lengths, rates and accelerations for a pose-space sample (dynamics.md §5).
    pub fn joint_reference(&self, sample: &PoseSample) -> Result<JointReference> {
        let task = sample.to_task();
        let legs = self.inverse_kinematics(&task.pose)?;
        Ok(JointReference {
            q: legs.length,
            qd: legs.rates(&task.twist),
            qdd: legs.accelerations(&task.twist, &task.accel),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(traj: &Trajectory, times: &[f64]) {
        let eps = 1e-6;
        for &t in times {
            let s = traj.sample(t);
            let p = traj.sample(t + eps);
            let m = traj.sample(t - eps);
            let rate = (p.pose - m.pose) / (2.0 * eps);
            let accel = (p.rate - m.rate) / (2.0 * eps);
            assert!(
                (rate - s.rate).amax() < 1e-7,
                "t = {t}: {rate} vs {}",
                s.rate
            );
            assert!(
                (accel - s.accel).amax() < 1e-6,
                "t = {t}: {accel} vs {}",
                s.accel
            );
        }
    }

    #[test]
    fn kane_transition_endpoints_and_derivatives() {
        let y0 = Vector6::new(0.0, 0.0, 0.21, 0.0, 0.0, 0.0);
        let yf = Vector6::new(0.07, 0.06, 0.26, 0.1, -0.2, 0.3);
        let traj = Trajectory::kane(y0, yf, 0.2, 1.2).unwrap();
        let a = traj.sample(0.2);
        let b = traj.sample(1.2);
        assert_eq!(a.pose, y0);
        assert!((b.pose - yf).amax() < 1e-15);
        for s in [a, b, traj.sample(0.0), traj.sample(5.0)] {
            assert_eq!(s.rate, Vector6::zeros());
            assert_eq!(s.accel, Vector6::zeros());
        }
        // Peak speed 2Δ/T at the midpoint.
        let mid = traj.sample(0.7);
        assert!((mid.rate - (yf - y0) * 2.0).amax() < 1e-12);
        check_derivatives(&traj, &[0.25, 0.45, 0.7, 0.95, 1.15]);
    }

    #[test]
    fn case2_printed_rounds_the_exact_kane_law() {
        let home = Platform::default().home_pose;
        let printed = Trajectory::case2_printed(&home);
        let exact = Trajectory::case2_kane(&home);
        check_derivatives(&printed, &[0.1, 0.5, 0.9]);
        check_derivatives(&exact, &[0.1, 0.5, 0.9]);
        for k in 0..=10 {
            let t = k as f64 * 0.1;
            let d = printed.sample(t).pose - exact.sample(t).pose;
            assert!(d.amax() < 5e-3);
        }
        // The printed start rate is A - πB, not zero; the exact law starts at rest.
        let r0 = printed.sample(0.0).rate;
        assert!((r0[2] - (0.025 - PI * 0.01)).abs() < 1e-15);
        assert_eq!(exact.sample(0.0).rate, Vector6::zeros());
    }

    #[test]
    fn sampled_trajectory_interpolates_and_is_smooth() {
        let traj = Trajectory::case2_printed(&Platform::default().home_pose);
        let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
        let poses: Vec<_> = times.iter().map(|&t| traj.sample(t).pose).collect();
        let sampled =
            Trajectory::Sampled(SampledTrajectory::new(times.clone(), poses.clone()).unwrap());
        for (t, p) in times.iter().zip(&poses) {
            assert!((sampled.sample(*t).pose - p).amax() < 1e-15);
        }
        for t in [0.105, 0.333, 0.5, 0.871] {
            let d = sampled.sample(t).pose - traj.sample(t).pose;
            assert!(d.amax() < 1e-7, "{d}");
        }
        check_derivatives(&sampled, &[0.105, 0.333, 0.871]);
        assert!(SampledTrajectory::new(vec![0.0, 0.0], poses[..2].to_vec()).is_err());
    }

    #[test]
    fn case2_leg_speeds_match_the_reference_values() {
        let p = Platform::default();
        let traj = Trajectory::case2_printed(&p.home_pose);
        let end = p.joint_reference(&traj.sample(1.0)).unwrap();
        let expect = [0.030, 0.071, 0.076, 0.076, 0.089, 0.084];
        for (qd, e) in end.qd.iter().zip(expect) {
            assert!((qd.abs() - e).abs() < 1.5e-3, "{qd} vs {e}");
        }
    }

    #[test]
    fn joint_reference_derivatives_match_finite_differences() {
        let p = Platform::default();
        let traj = Trajectory::case2_printed(&p.home_pose);
        let eps = 1e-6;
        for t in [0.05, 0.4, 0.77] {
            let r = p.joint_reference(&traj.sample(t)).unwrap();
            let rp = p.joint_reference(&traj.sample(t + eps)).unwrap();
            let rm = p.joint_reference(&traj.sample(t - eps)).unwrap();
            assert!(((rp.q - rm.q) / (2.0 * eps) - r.qd).amax() < 1e-8);
            assert!(((rp.qd - rm.qd) / (2.0 * eps) - r.qdd).amax() < 1e-6);
        }
    }
}
