//! The classical washout with tilt coordination (Reid and Nahon 1985; Nahon and Reid 1990),
//! sample by sample: scaled and limited vehicle cues in, the motion of the motion reference
//! point (MRP) about neutral out (docs/cueing.md, "The classical washout").

use nalgebra::{Matrix3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use super::filter::{Chain, Section};
use crate::error::{Error, Result};
use crate::rotation::{omega_to_euler_rates, rotation_zyx};

/// Every gain, cut-off and damping ratio of the classical washout. Each field's default and
/// where it comes from is in its doc line and in docs/cueing.md's table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WashoutParams {
    /// Scale of the specific force minus 1 g along z, per axis (x, y, z). Default 0.5 each,
    /// the classical halving of the cues (Reid and Nahon 1985 scale by 0.5 to 1).
    pub force_gain: [f64; 3],
    /// Soft limit of the scaled specific force (minus 1 g along z), m/s² per axis: the cue is
    /// [`soft_limit`]`(f, L)`. Default 5 m/s² (about 0.5 g).
    pub force_limit: [f64; 3],
    /// Scale of the angular velocity per axis. Default 0.5 each (as the force).
    pub rate_gain: [f64; 3],
    /// Soft limit of the scaled angular velocity, rad/s per axis. Default 1 rad/s.
    pub rate_limit: [f64; 3],
    /// Natural frequency of the translational second-order high-pass, rad/s, per axis.
    /// Default 2.5 rad/s (the order of Reid and Nahon's surge and sway tunes).
    pub translation_cutoff: [f64; 3],
    /// Damping ratio of the translational high-pass. Default 1 (critically damped, as there).
    pub translation_damping: [f64; 3],
    /// Cut-off of the first-order washout cascaded with it, rad/s. Default 0.25 rad/s.
    pub translation_washout: [f64; 3],
    /// Natural frequency of the tilt-coordination low-pass on `f_x, f_y`, rad/s. Default
    /// 5 rad/s (Reid and Nahon's order).
    pub tilt_cutoff: f64,
    /// Damping ratio of the tilt low-pass. Default 1.
    pub tilt_damping: f64,
    /// Largest tilt rate, rad/s: below the tilt-rate perception threshold. Default 3 °/s
    /// (0.0524 rad/s), the threshold used by Reid and Nahon 1985 and by Groen and Bles 2004.
    pub tilt_rate_max: f64,
    /// Largest tilt angle, rad. Default 20°.
    pub tilt_max: f64,
    /// Natural frequency of the rotational second-order high-pass on the Euler rates, rad/s,
    /// per axis (roll, pitch, yaw). Default 1 rad/s.
    pub rotation_cutoff: [f64; 3],
    /// Damping ratio of the rotational high-pass. Default 1.
    pub rotation_damping: [f64; 3],
    /// Soft bound of every output angle, rad ([`soft_limit`]): keeps the simulator's pitch far
    /// from ±90°, so the Euler-rate map of the rotational channel is never singular. Default
    /// 30°; at most 80°.
    pub angle_max: f64,
}

impl Default for WashoutParams {
    fn default() -> Self {
        WashoutParams {
            force_gain: [0.5; 3],
            force_limit: [5.0; 3],
            rate_gain: [0.5; 3],
            rate_limit: [1.0; 3],
            translation_cutoff: [2.5; 3],
            translation_damping: [1.0; 3],
            translation_washout: [0.25; 3],
            tilt_cutoff: 5.0,
            tilt_damping: 1.0,
            tilt_rate_max: 3f64.to_radians(),
            tilt_max: 20f64.to_radians(),
            rotation_cutoff: [1.0; 3],
            rotation_damping: [1.0; 3],
            angle_max: 30f64.to_radians(),
        }
    }
}

/// The soft limit of `v` to `±l`: `v` itself up to `l/2`, then a `tanh` knee that reaches
/// `±l` only asymptotically (continuous with its first derivative).
#[inline]
pub fn soft_limit(v: f64, l: f64) -> f64 {
    let knee = 0.5 * l;
    let a = v.abs();
    if a <= knee {
        v
    } else {
        (knee + (l - knee) * ((a - knee) / (l - knee)).tanh()).copysign(v)
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];
const ANGLES: [&str; 3] = ["roll", "pitch", "yaw"];

fn finite_nonneg(key: String, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::parameter(
            key,
            format!("{v} must be finite and >= 0"),
        ))
    }
}

fn finite_pos(key: String, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::parameter(key, format!("{v} must be finite and > 0")))
    }
}

impl WashoutParams {
    /// Checks the gains and limits; the filters check their own parameters when built.
    pub fn validate(&self) -> Result<()> {
        for i in 0..3 {
            finite_nonneg(format!("force_gain.{}", AXES[i]), self.force_gain[i])?;
            finite_pos(format!("force_limit.{}", AXES[i]), self.force_limit[i])?;
            finite_nonneg(format!("rate_gain.{}", ANGLES[i]), self.rate_gain[i])?;
            finite_pos(format!("rate_limit.{}", ANGLES[i]), self.rate_limit[i])?;
        }
        finite_pos("tilt_rate_max".into(), self.tilt_rate_max)?;
        if !(self.tilt_max.is_finite() && self.tilt_max > 0.0 && self.tilt_max < 1.4) {
            return Err(Error::parameter(
                "tilt_max",
                format!("{} rad must be in (0, 1.4)", self.tilt_max),
            ));
        }
        if !(self.angle_max.is_finite()
            && self.angle_max > 0.0
            && self.angle_max <= 80f64.to_radians())
        {
            return Err(Error::parameter(
                "angle_max",
                format!("{} rad must be in (0, 80°]", self.angle_max),
            ));
        }
        Ok(())
    }
}

/// One sample of the washout's output: the MRP's motion about neutral.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CueSample {
    /// Displacement of the MRP from neutral, in B, m.
    pub position: Vector3<f64>,
    /// The cue's Z-Y-X angles `[roll, pitch, yaw]`, rad (tilt included).
    pub angles: Vector3<f64>,
    /// The tilt-coordination part of roll and pitch, rad.
    pub tilt: [f64; 2],
}

impl CueSample {
    /// As one vector `[x, y, z, roll, pitch, yaw]`.
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.position[0],
            self.position[1],
            self.position[2],
            self.angles[0],
            self.angles[1],
            self.angles[2],
        )
    }
}

/// The classical washout's state: its filters, the tilt and the simulator's attitude.
#[derive(Debug, Clone)]
pub struct Washout {
    params: WashoutParams,
    dt: f64,
    gravity: Vector3<f64>,
    g: f64,
    translation: [Chain; 3],
    tilt_filter: [Section; 2],
    rotation: [Section; 3],
    tilt: [f64; 2],
    angles: Vector3<f64>,
}

impl Washout {
    /// A washout at rest, sampled every `dt` s, with the gravity vector of B (`[0, 0, −g]`).
    pub fn new(params: WashoutParams, dt: f64, gravity: Vector3<f64>) -> Result<Self> {
        params.validate()?;
        if !(dt.is_finite() && dt > 0.0 && dt <= 0.1) {
            return Err(Error::input("dt", format!("{dt} s must be in (0, 0.1]")));
        }
        let g = gravity.norm();
        if !(g.is_finite() && g > 0.0) {
            return Err(Error::input(
                "gravity",
                format!("{gravity:?} must be non-zero"),
            ));
        }
        let mk_t = |i: usize| -> Result<Chain> {
            Ok(Chain::new(vec![
                Section::high_pass1(
                    &format!("translation_washout.{}", AXES[i]),
                    params.translation_washout[i],
                    dt,
                )?,
                Section::high_pass2_integrated_twice(
                    &format!(
                        "translation_cutoff.{} / translation_damping.{}",
                        AXES[i], AXES[i]
                    ),
                    params.translation_cutoff[i],
                    params.translation_damping[i],
                    dt,
                )?,
            ]))
        };
        let translation = [mk_t(0)?, mk_t(1)?, mk_t(2)?];
        let lp = Section::low_pass2(
            "tilt_cutoff / tilt_damping",
            params.tilt_cutoff,
            params.tilt_damping,
            dt,
        )?;
        let mk_r = |i: usize| {
            Section::high_pass2_integrated(
                &format!(
                    "rotation_cutoff.{} / rotation_damping.{}",
                    ANGLES[i], ANGLES[i]
                ),
                params.rotation_cutoff[i],
                params.rotation_damping[i],
                dt,
            )
        };
        let rotation = [mk_r(0)?, mk_r(1)?, mk_r(2)?];
        Ok(Washout {
            params,
            dt,
            gravity,
            g,
            translation,
            tilt_filter: [lp, lp],
            rotation,
            tilt: [0.0; 2],
            angles: Vector3::zeros(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &WashoutParams {
        &self.params
    }

    /// The sample period, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Back to rest: every filter's state, the tilt and the attitude zero.
    pub fn reset(&mut self) {
        self.translation.iter_mut().for_each(Chain::reset);
        self.tilt_filter.iter_mut().for_each(Section::reset);
        self.rotation.iter_mut().for_each(Section::reset);
        self.tilt = [0.0; 2];
        self.angles = Vector3::zeros();
    }

    /// The scaled and soft-limited cues: the specific force (1 g along z kept unscaled) and
    /// the angular velocity, in the vehicle frame.
    #[inline]
    pub fn scaled(&self, f: &Vector3<f64>, w: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let p = &self.params;
        let f0 = Vector3::new(0.0, 0.0, self.g);
        let d = f - f0;
        let fs =
            Vector3::from_fn(|i, _| f0[i] + soft_limit(p.force_gain[i] * d[i], p.force_limit[i]));
        let ws = Vector3::from_fn(|i, _| soft_limit(p.rate_gain[i] * w[i], p.rate_limit[i]));
        (fs, ws)
    }

    /// One sample: the vehicle's specific force `f = a − g` (m/s²) and angular velocity `ω`
    /// (rad/s) at the MRP, both in the vehicle frame; returns the MRP's motion about neutral.
    /// Non-finite cues are refused (the state is left as it was).
    pub fn step(&mut self, f: &Vector3<f64>, w: &Vector3<f64>) -> Result<CueSample> {
        if !(f.iter().all(|v| v.is_finite()) && w.iter().all(|v| v.is_finite())) {
            return Err(Error::input(
                "telemetry",
                format!("non-finite cue: f = {f:?}, ω = {w:?}"),
            ));
        }
        Ok(self.step_finite(f, w))
    }

    /// [`Washout::step`] without the finiteness check (the caller checked).
    #[inline]
    pub fn step_finite(&mut self, f: &Vector3<f64>, w: &Vector3<f64>) -> CueSample {
        let (fs, ws) = self.scaled(f, w);
        let p = &self.params;
        let r: Matrix3<f64> = rotation_zyx(&self.angles);
        // Translational channel: inertial acceleration, high-passed and integrated twice.
        let a = r * fs + self.gravity;
        let position = Vector3::from_fn(|i, _| self.translation[i].step(a[i]));
        // Tilt coordination: the low-frequency specific force as roll and pitch.
        let s_max = p.tilt_max.sin();
        let lx = self.tilt_filter[0].step(fs[0]) / self.g;
        let ly = self.tilt_filter[1].step(fs[1]) / self.g;
        let target = [
            ly.clamp(-s_max, s_max).asin(),
            -lx.clamp(-s_max, s_max).asin(),
        ];
        let step = p.tilt_rate_max * self.dt;
        for (tilt, target) in self.tilt.iter_mut().zip(target) {
            *tilt += (target - *tilt).clamp(-step, step);
        }
        // Rotational channel: Euler rates at the simulator's own (bounded) attitude.
        let w_b = r * ws;
        let rates = omega_to_euler_rates(&self.angles, &w_b).unwrap_or(w_b);
        let hp = Vector3::from_fn(|i, _| self.rotation[i].step(rates[i]));
        let m = p.angle_max;
        let raw = hp + Vector3::new(self.tilt[0], self.tilt[1], 0.0);
        self.angles = raw.map(|v| soft_limit(v, m));
        CueSample {
            position,
            angles: self.angles,
            tilt: self.tilt,
        }
    }

    /// A whole record: `f` and `w` as rows of three; returns one cue per row. The state carries
    /// on from where it was (call [`Washout::reset`] first for a fresh run).
    pub fn run(&mut self, f: &[Vector3<f64>], w: &[Vector3<f64>]) -> Result<Vec<CueSample>> {
        check_telemetry(f, w)?;
        f.iter().zip(w).map(|(f, w)| self.step(f, w)).collect()
    }
}

/// Refuses telemetry whose specific forces and angular velocities are not one per sample.
pub(crate) fn check_telemetry(f: &[Vector3<f64>], w: &[Vector3<f64>]) -> Result<()> {
    if f.len() != w.len() {
        return Err(Error::input(
            "telemetry",
            format!(
                "{} specific forces but {} angular velocities",
                f.len(),
                w.len()
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

    fn rest() -> Vector3<f64> {
        Vector3::new(0.0, 0.0, 9.81)
    }

    #[test]
    fn constant_specific_force_becomes_a_sustained_pitch_no_faster_than_the_tilt_rate() {
        let p = WashoutParams {
            force_gain: [1.0; 3],
            ..WashoutParams::default()
        };
        let dt = 0.01;
        let mut w = Washout::new(p, dt, G).unwrap();
        let fx = 0.8;
        let f = Vector3::new(fx, 0.0, 9.81);
        let want = -(fx / 9.81f64).asin();
        let mut prev = 0.0;
        let mut reached = None;
        for k in 0..(120.0 / dt) as usize {
            let c = w.step(&f, &Vector3::zeros()).unwrap();
            let pitch = c.angles[1];
            assert!((pitch - prev).abs() <= p.tilt_rate_max * dt * (1.0 + 1e-12) + 1e-15);
            prev = pitch;
            if reached.is_none() && (pitch - want).abs() < 1e-6 {
                reached = Some(k as f64 * dt);
            }
        }
        let t = reached.expect("the pitch reaches asin(f/g)");
        // No faster than the rate limit: the angle over the rate.
        assert!(t >= want.abs() / p.tilt_rate_max - 2.0 * dt, "{t}");
        // Sustained, and the translation washed out.
        let c = w.step(&f, &Vector3::zeros()).unwrap();
        assert!(
            (c.angles[1] - want).abs() < 1e-6,
            "{} vs {want}",
            c.angles[1]
        );
        assert!(c.angles[0].abs() < 1e-12 && c.angles[2].abs() < 1e-12);
        assert!(c.position.norm() < 1e-4, "{}", c.position);
    }

    #[test]
    fn constant_yaw_rate_washes_out() {
        let mut w = Washout::new(WashoutParams::default(), 0.01, G).unwrap();
        let rate = Vector3::new(0.0, 0.0, 0.5);
        let mut peak: f64 = 0.0;
        let mut last = Vector3::zeros();
        for _ in 0..6000 {
            last = w.step(&rest(), &rate).unwrap().angles;
            peak = peak.max(last[2].abs());
        }
        assert!(peak > 0.05, "the onset is cued: {peak}");
        assert!(last.norm() < 1e-6 * peak, "washed out: {last}");
    }

    #[test]
    fn rest_stays_at_neutral_and_reset_restarts() {
        let mut w = Washout::new(WashoutParams::default(), 0.01, G).unwrap();
        for _ in 0..100 {
            let c = w.step(&rest(), &Vector3::zeros()).unwrap();
            assert_eq!(c.to_vector(), Vector6::zeros());
        }
        let f = Vector3::new(2.0, -1.0, 11.0);
        let ws = Vector3::new(0.1, 0.2, -0.3);
        let first: Vec<_> = (0..50).map(|_| w.step(&f, &ws).unwrap()).collect();
        w.reset();
        let again: Vec<_> = (0..50).map(|_| w.step(&f, &ws).unwrap()).collect();
        assert_eq!(first, again);
    }

    #[test]
    fn bad_parameters_and_cues_are_refused() {
        let bad = WashoutParams {
            tilt_damping: -1.0,
            ..WashoutParams::default()
        };
        let e = Washout::new(bad, 0.01, G).unwrap_err().to_string();
        assert!(e.contains("tilt_cutoff / tilt_damping"), "{e}");
        let bad = WashoutParams {
            translation_washout: [0.25, 0.0, 0.25],
            ..WashoutParams::default()
        };
        let e = Washout::new(bad, 0.01, G).unwrap_err().to_string();
        assert!(e.contains("translation_washout.y"), "{e}");
        let mut w = Washout::new(WashoutParams::default(), 0.01, G).unwrap();
        assert!(w
            .step(&Vector3::new(f64::NAN, 0.0, 9.81), &Vector3::zeros())
            .is_err());
    }
}
