//! Motion cueing: a vehicle's specific force and angular velocity rendered as platform poses
//! (docs/cueing.md). The classical washout with tilt coordination ([`washout`]) gives the
//! motion of the motion reference point (MRP) about neutral; [`Cueing`] turns it into the
//! platform's pose about its home pose and passes it through the [`limiter`], so that no pose
//! sent to the plant crosses a workspace or leg limit; [`perception`] has the vestibular models
//! and the cues an occupant of the platform receives from its motion.

pub mod filter;
pub mod limiter;
pub mod perception;
pub mod washout;

use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};

pub use limiter::{Limiter, LimiterParams, LimiterStats};
pub use washout::{CueSample, Washout, WashoutParams};

use crate::error::{Error, Result};
use crate::kinematics::Pose;
use crate::platform::Platform;
use crate::rotation::{euler_zyx, rotation_zyx};

/// Largest distance of the MRP from the platform frame's origin, m: a head further away than
/// this is not on the platform.
pub const MRP_MAX_DISTANCE: f64 = 3.0;

/// Every parameter of a cueing run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CueingParams {
    /// The washout's gains, cut-offs and damping ratios.
    pub washout: WashoutParams,
    /// The limiter's margins and leg limits.
    pub limiter: LimiterParams,
    /// The motion reference point (the occupant's head) in the platform frame T, m. Default
    /// `[0, 0, 0]` (T's origin).
    pub mrp: [f64; 3],
    /// The cue's sample rate, Hz. Default 100 Hz; at least 10 Hz.
    pub rate: f64,
}

impl Default for CueingParams {
    fn default() -> Self {
        CueingParams {
            washout: WashoutParams::default(),
            limiter: LimiterParams::default(),
            mrp: [0.0; 3],
            rate: 100.0,
        }
    }
}

impl CueingParams {
    /// From JSON (every key optional, unknown keys refused, naming the path).
    pub fn from_json(text: &str) -> Result<Self> {
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(de)
            .map_err(|e| Error::parameter(e.path().to_string(), e.inner().to_string()))
    }

    /// As JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("plain numbers serialise")
    }

    /// Checks the MRP and the rate (the washout and limiter check theirs when built).
    pub fn validate(&self) -> Result<()> {
        let r = Vector3::from(self.mrp);
        if !(r.iter().all(|v| v.is_finite()) && r.norm() <= MRP_MAX_DISTANCE) {
            return Err(Error::parameter(
                "mrp",
                format!(
                    "{:?} m must be finite and within {MRP_MAX_DISTANCE} m of the platform frame's origin",
                    self.mrp
                ),
            ));
        }
        if !(self.rate.is_finite() && self.rate >= 10.0 && self.rate <= 100_000.0) {
            return Err(Error::parameter(
                "rate",
                format!("{} Hz must be in [10, 100000]", self.rate),
            ));
        }
        self.washout.validate()
    }
}

/// One sample of a cueing run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CueOutput {
    /// The washout's MRP motion about neutral.
    pub cue: CueSample,
    /// The platform pose the washout asks for.
    pub desired: Vector6<f64>,
    /// The pose sent to the plant (the limiter's output).
    pub pose: Vector6<f64>,
    /// The legs' lengths at `pose`, m.
    pub legs: [f64; 6],
    /// The limiter's actions (`limiter::ACTION_*` bits).
    pub action: u8,
}

/// A cueing run's state: the washout and the limiter for one platform.
#[derive(Debug, Clone)]
pub struct Cueing {
    platform: Platform,
    params: CueingParams,
    washout: Washout,
    limiter: Limiter,
    mrp: Vector3<f64>,
}

impl Cueing {
    /// A cue at rest for `platform`.
    pub fn new(platform: &Platform, params: CueingParams) -> Result<Self> {
        params.validate()?;
        let dt = 1.0 / params.rate;
        Ok(Cueing {
            washout: Washout::new(params.washout, dt, platform.gravity)?,
            limiter: Limiter::new(platform, params.limiter, dt)?,
            platform: platform.clone(),
            params,
            mrp: Vector3::from(params.mrp),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &CueingParams {
        &self.params
    }

    /// The limiter (its counts and leg limits).
    pub fn limiter(&self) -> &Limiter {
        &self.limiter
    }

    /// The platform.
    pub fn platform(&self) -> &Platform {
        &self.platform
    }

    /// Back to rest at neutral, every count zeroed.
    pub fn reset(&mut self) {
        self.washout.reset();
        self.limiter.reset();
    }

    /// The platform pose whose MRP is moved by `cue` from where it is at the home pose.
    pub fn pose_of(&self, cue: &CueSample) -> Vector6<f64> {
        let home = Pose::from_vector(&self.platform.home_pose);
        let r = rotation_zyx(&cue.angles) * home.rotation;
        let p = home.position + home.rotation * self.mrp + cue.position - r * self.mrp;
        let e = euler_zyx(&r);
        Vector6::new(p[0], p[1], p[2], e[0], e[1], e[2])
    }

    /// One sample: the vehicle's specific force and angular velocity at the MRP (vehicle frame).
    pub fn step(&mut self, f: &Vector3<f64>, w: &Vector3<f64>) -> Result<CueOutput> {
        let cue = self.washout.step(f, w)?;
        let desired = self.pose_of(&cue);
        let (pose, action) = self.limiter.step(&self.platform, &desired)?;
        let legs = self.platform.leg_lengths(&Pose::from_vector(&pose))?;
        Ok(CueOutput {
            cue,
            desired,
            pose,
            legs: legs.into(),
            action,
        })
    }

    /// A whole record, sample by sample from the current state.
    pub fn run(&mut self, f: &[Vector3<f64>], w: &[Vector3<f64>]) -> Result<Vec<CueOutput>> {
        washout::check_telemetry(f, w)?;
        f.iter()
            .zip(w)
            .enumerate()
            .map(|(k, (f, w))| {
                self.step(f, w).map_err(|e| match e {
                    Error::InvalidInput { name, reason } => Error::InvalidInput {
                        name,
                        reason: format!("{reason} (sample {k})"),
                    },
                    e => e,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests;
