//! The integrator: the plant's state derivative and one control period of RK4 substeps
//! (dynamics.md §6). The quaternion is normalised after each full step, not inside the stages.
//!
//! The scheme is one function, [`rk4_period`], from a start state, the drive and the command
//! to the state one period later; another scheme (e.g. multirate with the electrical states
//! at the drive rate) is another such function chosen by the plant.

use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};

use super::disturbance::Disturbance;
use super::events::Event;
use crate::actuator::{ActuatorModel, Drive};
use crate::dynamics::PoseDynamics;
use crate::error::{Error, Result};
use crate::kinematics::Pose;
use crate::platform::Platform;
use crate::rotation::quaternion_to_matrix;

/// A leg-force law `u(t, pose, twist)` evaluated at RK4 stages.
pub type ForceLaw<'a> = dyn FnMut(f64, &Pose, &Vector6<f64>) -> Result<Vector6<f64>> + 'a;

/// The raw state during RK4 stages (quaternion not normalised).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Raw {
    pub(crate) p: Vector3<f64>,
    pub(crate) q: Quaternion<f64>,
    pub(crate) t: Vector6<f64>,
    pub(crate) i: Vector6<f64>,
}

impl Raw {
    fn axpy(&self, h: f64, d: &Raw) -> Raw {
        Raw {
            p: self.p + d.p * h,
            q: self.q + d.q * h,
            t: self.t + d.t * h,
            i: self.i + d.i * h,
        }
    }

    /// The pose of this state (the quaternion normalised).
    pub(crate) fn pose(&self) -> Pose {
        let unit = UnitQuaternion::new_normalize(self.q);
        Pose {
            position: self.p,
            rotation: quaternion_to_matrix(&unit),
        }
    }

    /// Whether every component is finite.
    pub(crate) fn is_finite(&self) -> bool {
        self.p
            .iter()
            .chain(self.q.coords.iter())
            .chain(self.t.iter())
            .chain(self.i.iter())
            .all(|x| x.is_finite())
    }
}

/// The state derivative at `s` under the external axial force `axial` and the held `voltage`,
/// with the pose terms at `s` when already computed (`d`).
fn derivative(
    platform: &Platform,
    s: &Raw,
    d: Option<&PoseDynamics>,
    axial: &Vector6<f64>,
    voltage: &Vector6<f64>,
) -> Result<Raw> {
    let fresh;
    let d = match d {
        Some(d) => d,
        None => {
            fresh = platform.pose_dynamics(&s.pose())?;
            &fresh
        }
    };
    let w = Vector3::new(s.t[3], s.t[4], s.t[5]);
    // w is in B, so q̇ = ½ [0; w] ⊗ q (left product).
    let qdot = Quaternion::from_imag(w) * s.q * 0.5;
    let actuator = &platform.actuator;
    // The joint forces: the actuators' own and the external ones (command, disturbance).
    let f = actuator.applied_force(&s.i, axial);
    let accel = platform.accelerations(
        d,
        &s.t,
        &f,
        actuator.reflected_inertia(),
        actuator.reflected_damping(),
    )?;
    let di = actuator.state_rate(voltage, &s.i, &d.legs, &s.t);
    Ok(Raw {
        p: Vector3::new(s.t[0], s.t[1], s.t[2]),
        q: qdot,
        t: accel,
        i: di,
    })
}

/// One RK4 step of length `h` from time `t`; `forces(t, pose, twist)` gives the axial
/// force added to the legs at each stage (the held command, or a continuous law).
/// `first`, when given, holds the pose terms at `s` for the first stage.
fn rk4(
    platform: &Platform,
    s: &Raw,
    t: f64,
    h: f64,
    forces: &mut ForceLaw<'_>,
    v: &Vector6<f64>,
    first: Option<&PoseDynamics>,
) -> Result<Raw> {
    let mut stage = |tt: f64, x: &Raw, d: Option<&PoseDynamics>| -> Result<Raw> {
        let axial = forces(tt, &x.pose(), &x.t)?;
        derivative(platform, x, d, &axial, v)
    };
    let k1 = stage(t, s, first)?;
    let k2 = stage(t + 0.5 * h, &s.axpy(0.5 * h, &k1), None)?;
    let k3 = stage(t + 0.5 * h, &s.axpy(0.5 * h, &k2), None)?;
    let k4 = stage(t + h, &s.axpy(h, &k3), None)?;
    Ok(Raw {
        p: s.p + (k1.p + k2.p * 2.0 + k3.p * 2.0 + k4.p) * (h / 6.0),
        q: s.q + (k1.q + k2.q * 2.0 + k3.q * 2.0 + k4.q) * (h / 6.0),
        t: s.t + (k1.t + k2.t * 2.0 + k3.t * 2.0 + k4.t) * (h / 6.0),
        i: s.i + (k1.i + k2.i * 2.0 + k3.i * 2.0 + k4.i) * (h / 6.0),
    })
}

/// What acts on the legs over a control period.
pub(crate) enum Input<'a, 'b> {
    /// A command held over the period (ZOH), through the drive; the disturbance is held per
    /// substep.
    Held(&'a Vector6<f64>),
    /// A continuous law evaluated at every stage (ideal actuators; disturbance included).
    Continuous(&'a mut ForceLaw<'b>),
}

/// The state one period later, with the sums over the substeps of the held voltages and
/// disturbances (for their period means).
pub(crate) struct Period {
    pub(crate) state: Raw,
    pub(crate) voltage_sum: Vector6<f64>,
    pub(crate) disturbance_sum: Vector6<f64>,
}

/// Today's scheme: `substeps` full RK4 steps of `h = period / substeps` from `raw` at `t0`,
/// the drive run once per substep. `start` holds the pose terms at `raw`. A failing stage
/// is a [`Event::NonFinite`] at the end of its substep.
#[allow(clippy::too_many_arguments)]
pub(crate) fn rk4_period(
    platform: &Platform,
    drive: &mut Drive,
    disturbance: &Disturbance,
    input: Input<'_, '_>,
    mut raw: Raw,
    t0: f64,
    period: f64,
    substeps: usize,
    start: &PoseDynamics,
) -> Result<Period> {
    let h = period / substeps as f64;
    let slack = crate::defaults::TIME_SLACK * period;
    let mut vsum = Vector6::zeros();
    let mut dsum = Vector6::zeros();
    let mut input = input;
    for j in 0..substeps {
        let ts = t0 + j as f64 * h;
        let first = (j == 0).then_some(start);
        let next = match &mut input {
            Input::Continuous(forces) => rk4(
                platform,
                &raw,
                ts,
                h,
                &mut **forces,
                &Vector6::zeros(),
                first,
            ),
            Input::Held(command) => {
                let command: &Vector6<f64> = command;
                let d = disturbance.at(ts, slack);
                dsum += d;
                let leg_rate = || Ok(platform.inverse_kinematics(&raw.pose())?.rates(&raw.t));
                drive.voltage(command, &raw.i, leg_rate, h).and_then(|v| {
                    vsum += v;
                    let held = drive.held_force(command, &d);
                    let mut held = |_: f64, _: &Pose, _: &Vector6<f64>| Ok(held);
                    rk4(platform, &raw, ts, h, &mut held, &v, first)
                })
            }
        }
        .map_err(|e| Error::Simulation {
            time: ts + h,
            event: Event::NonFinite {
                cause: Some(Box::new(e)),
            },
        })?;
        raw = Raw {
            q: next.q.normalize(),
            ..next
        };
    }
    Ok(Period {
        state: raw,
        voltage_sum: vsum,
        disturbance_sum: dsum,
    })
}
