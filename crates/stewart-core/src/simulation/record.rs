//! What a closed-loop run keeps: recording options, the summary metrics accumulated while
//! the run goes (constant memory), and the memory bound of a full record.
//!
//! The summary metrics of a run (docs/batch.md):
//!
//! - joint error `e = q − q_d` (true leg lengths minus desired): max `|e|` and RMS over all
//!   legs and the ticks of the error window;
//! - task-space errors of the true pose against the desired pose: position `|P − P_d|` (m) and
//!   orientation, the rotation angle of `R_dᵀ R` (rad), their maxima over the window;
//! - peaks over the whole run of the commanded force `|u|`, the armature current `|i|` and the
//!   period-mean armature voltage `|v|`;
//! - the time spent at the voltage limit (a period whose mean voltage is `±V_max` on some leg)
//!   and at a current limit.

use nalgebra::{Matrix3, Vector6};

use crate::control::step::Measurement;
use crate::control::trajectory::JointReference;
use crate::defaults;
use crate::error::{Error, Event, Result};
use crate::model::actuator::ActuatorModel;
use crate::model::kinematics::Pose;
use crate::model::platform::Platform;
use crate::simulation::plant::{Contact, Plant, PlantState, RunOptions};

pub use super::plant::options::RecordMode;

/// The plant's side of a tick, read once: the true state, its pose and joint state, the
/// last period's mean voltage. The summary and the record's row are made from it.
#[derive(Debug, Clone, Copy)]
pub struct Actual {
    /// Time (s) of the tick.
    pub time: f64,
    pub state: PlantState,
    pub pose: Pose,
    /// True leg lengths (m) and rates (m/s).
    pub q: Vector6<f64>,
    pub qd: Vector6<f64>,
    /// Mean armature voltage over the last period (V).
    pub voltage: Vector6<f64>,
}

impl Actual {
    /// The plant's state now.
    pub fn of(plant: &Plant) -> Result<Self> {
        let state = *plant.state();
        let (q, qd) = plant.true_joint_state()?;
        Ok(Actual {
            time: plant.time(),
            state,
            pose: state.pose(),
            q,
            qd,
            voltage: plant.last_voltage(),
        })
    }

    /// The tick as the summary sees it, against the reference's `q_desired`, the task-space
    /// `errors` (position, orientation) and the command `force`.
    pub fn sample<'a>(
        &'a self,
        q_desired: &'a Vector6<f64>,
        errors: (f64, f64),
        force: &'a Vector6<f64>,
    ) -> TickSample<'a> {
        TickSample {
            time: self.time,
            q: &self.q,
            q_desired,
            position_error: errors.0,
            orientation_error: errors.1,
            force,
            current: &self.state.current,
            voltage: &self.voltage,
        }
    }
}

/// The task-space errors of `actual` against `desired`: `|P − P_d|` (m) and the rotation
/// angle of `R_dᵀ R` (rad).
pub fn task_errors(desired: &Pose, actual: &Pose) -> (f64, f64) {
    (
        (actual.position - desired.position).norm(),
        orientation_error(&desired.rotation, &actual.rotation),
    )
}

/// One row of the record: the state at tick `t_k` before `u_k` acts, the trajectory's
/// sample and joint reference, the measurement and the command (the columns of
/// [`SimResult`]). The one definition of a row, for `simulate`, the HIL server and Python's
/// `Recorder`: what a row lacks (no trajectory, no law, a command that is not a force) is NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    pub time: f64,
    pub pose: Vector6<f64>,
    pub twist: Vector6<f64>,
    pub pose_desired: Vector6<f64>,
    pub pose_measured: Vector6<f64>,
    pub position_error: f64,
    pub orientation_error: f64,
    pub q_desired: Vector6<f64>,
    pub qd_desired: Vector6<f64>,
    pub qdd_desired: Vector6<f64>,
    pub q: Vector6<f64>,
    pub qd: Vector6<f64>,
    pub q_measured: Vector6<f64>,
    pub qd_measured: Vector6<f64>,
    pub force: Vector6<f64>,
    pub current: Vector6<f64>,
    pub voltage: Vector6<f64>,
    pub disturbance: Vector6<f64>,
    pub energy: f64,
    pub actuator_energy: f64,
    pub lyapunov: f64,
}

impl Row {
    /// The row of `actual` as `measurement` reported it, with the trajectory's sampled pose
    /// vector and the task-space errors against it (`desired`), the joint `reference` and the
    /// commanded `force` (each NaN when absent). Energies and the Lyapunov function are NaN
    /// and the disturbance zero until [`Row::with`] sets them.
    pub fn new(
        actual: &Actual,
        measurement: &Measurement,
        desired: Option<(&Vector6<f64>, (f64, f64))>,
        reference: Option<&JointReference>,
        force: Option<&Vector6<f64>>,
    ) -> Row {
        let nan = Vector6::repeat(f64::NAN);
        let pose = actual.pose.to_vector();
        let (pose_desired, (position_error, orientation_error)) = match desired {
            Some((p, e)) => (*p, e),
            None => (nan, (f64::NAN, f64::NAN)),
        };
        Row {
            time: actual.time,
            pose,
            twist: actual.state.twist,
            pose_desired,
            // The measured pose is the true one unless it is estimated.
            pose_measured: if measurement.pose == actual.pose {
                pose
            } else {
                measurement.pose.to_vector()
            },
            position_error,
            orientation_error,
            q_desired: reference.map_or(nan, |r| r.q),
            qd_desired: reference.map_or(nan, |r| r.qd),
            qdd_desired: reference.map_or(nan, |r| r.qdd),
            q: actual.q,
            qd: actual.qd,
            q_measured: measurement.q,
            qd_measured: measurement.qd,
            force: force.copied().unwrap_or(nan),
            current: actual.state.current,
            voltage: actual.voltage,
            disturbance: Vector6::zeros(),
            energy: f64::NAN,
            actuator_energy: f64::NAN,
            lyapunov: f64::NAN,
        }
    }

    /// The row with the mechanical and actuator `energy` (J), the law's `lyapunov` function
    /// (J) and the plant's `disturbance` over the coming period (N).
    pub fn with(self, energy: (f64, f64), lyapunov: f64, disturbance: Vector6<f64>) -> Row {
        Row {
            energy: energy.0,
            actuator_energy: energy.1,
            lyapunov,
            disturbance,
            ..self
        }
    }

    /// The plant's disturbance over the period from `time`, as a row records it: a step or
    /// sample on a tick counts from that tick on.
    pub fn disturbance_at(plant: &Plant, time: f64) -> Vector6<f64> {
        plant
            .options()
            .disturbance
            .at(time, defaults::TIME_SLACK * plant.control_period())
    }
}

/// Bytes of one full row: 14 six-vectors (time-stamped pose, twist, desired pose, the leg
/// references, true and measured legs, force, current, voltage, disturbance) and six scalars
/// (time, two energies, the Lyapunov function, two task-space errors).
pub const ROW_BYTES: u64 = 14 * 48 + 6 * 8;

/// The summary metrics of one run (docs/batch.md). Error metrics are NaN when no tick fell
/// in the window (a run that stopped before it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Control ticks run (the rows a full record would hold, the last included).
    pub ticks: usize,
    /// Ticks inside the error window.
    pub window_ticks: usize,
    /// Max `|q − q_d|` over legs and window ticks (m).
    pub max_joint_error: f64,
    /// RMS of `q − q_d` over legs and window ticks (m).
    pub rms_joint_error: f64,
    /// Max `|P − P_d|` over the window (m).
    pub max_position_error: f64,
    /// Max rotation angle of `R_dᵀ R` over the window (rad).
    pub max_orientation_error: f64,
    /// Max `|u|` (N), the commanded leg forces.
    pub max_force: f64,
    /// Max `|i|` (A).
    pub max_current: f64,
    /// Max `|v|` (V), the voltage over a period.
    pub max_voltage: f64,
    /// Time (s) with some leg's period-mean voltage at `±V_max`.
    pub time_at_voltage_limit: f64,
    /// Time (s) with some leg's current at its limit (0 without a current limit).
    pub time_at_current_limit: f64,
    /// End-stop contacts seen at the ticks: a leg beyond its stroke after a tick within it
    /// (0 without end stops).
    pub end_stop_contacts: usize,
}

impl Default for Summary {
    fn default() -> Self {
        Summary {
            ticks: 0,
            window_ticks: 0,
            max_joint_error: f64::NAN,
            rms_joint_error: f64::NAN,
            max_position_error: f64::NAN,
            max_orientation_error: f64::NAN,
            max_force: 0.0,
            max_current: 0.0,
            max_voltage: 0.0,
            time_at_voltage_limit: 0.0,
            time_at_current_limit: 0.0,
            end_stop_contacts: 0,
        }
    }
}

/// One tick as the summary sees it.
#[derive(Debug, Clone, Copy)]
pub struct TickSample<'a> {
    pub time: f64,
    pub q: &'a Vector6<f64>,
    pub q_desired: &'a Vector6<f64>,
    pub position_error: f64,
    pub orientation_error: f64,
    pub force: &'a Vector6<f64>,
    pub current: &'a Vector6<f64>,
    pub voltage: &'a Vector6<f64>,
}

/// Accumulates [`Summary`] tick by tick.
#[derive(Debug, Clone)]
pub struct SummaryAccumulator {
    window: (f64, f64),
    period: f64,
    max_voltage_limit: Option<f64>,
    max_current_limit: Option<f64>,
    end_stops: Option<(f64, f64)>,
    in_contact: [bool; 6],
    sum_sq: f64,
    s: Summary,
}

impl SummaryAccumulator {
    /// For a run of control period `period` (s); `voltage_limit` and `current_limit` are the
    /// drives' bounds if they have them.
    pub fn new(
        window: (f64, f64),
        period: f64,
        voltage_limit: Option<f64>,
        current_limit: Option<f64>,
    ) -> Self {
        SummaryAccumulator {
            window,
            period,
            max_voltage_limit: voltage_limit,
            max_current_limit: current_limit,
            end_stops: None,
            in_contact: [false; 6],
            sum_sq: 0.0,
            s: Summary::default(),
        }
    }

    /// Counts end-stop contacts: a leg outside the stroke `[min, max]` at a tick after a tick
    /// inside it (contacts shorter than a control period between two ticks go uncounted).
    pub fn with_end_stops(mut self, stroke_min: f64, stroke_max: f64) -> Self {
        self.end_stops = Some((stroke_min, stroke_max));
        self
    }

    /// Adds one control tick.
    pub fn add(&mut self, x: &TickSample<'_>) {
        let s = &mut self.s;
        s.ticks += 1;
        // The same slack as the recorded window selection of SimulationResult.max_abs_error.
        let (a, b) = self.window;
        if x.time >= a - 1e-12 && x.time <= b + 1e-12 {
            let e = x.q - x.q_desired;
            let first = s.window_ticks == 0;
            s.window_ticks += 1;
            self.sum_sq += e.norm_squared();
            let m = e.amax();
            if first {
                s.max_joint_error = m;
                s.max_position_error = x.position_error;
                s.max_orientation_error = x.orientation_error;
            } else {
                s.max_joint_error = s.max_joint_error.max(m);
                s.max_position_error = s.max_position_error.max(x.position_error);
                s.max_orientation_error = s.max_orientation_error.max(x.orientation_error);
            }
            s.rms_joint_error = (self.sum_sq / (6.0 * s.window_ticks as f64)).sqrt();
        }
        s.max_force = s.max_force.max(x.force.amax());
        s.max_current = s.max_current.max(x.current.amax());
        s.max_voltage = s.max_voltage.max(x.voltage.amax());
        if let Some(v) = self.max_voltage_limit {
            if x.voltage.amax() >= v * (1.0 - 1e-12) {
                s.time_at_voltage_limit += self.period;
            }
        }
        if let Some((lo, hi)) = self.end_stops {
            for (leg, q) in x.q.iter().enumerate() {
                let outside = *q > hi || *q < lo;
                if outside && !self.in_contact[leg] {
                    s.end_stop_contacts += 1;
                }
                self.in_contact[leg] = outside;
            }
        }
        if let Some(i) = self.max_current_limit {
            if x.current.amax() >= i * (1.0 - 1e-12) {
                s.time_at_current_limit += self.period;
            }
        }
    }

    /// The metrics so far.
    pub fn summary(&self) -> Summary {
        self.s
    }
}

/// The rotation angle of `R_dᵀ R` (rad, in `[0, π]`), accurate near zero: `atan2` of the
/// skew part's norm over the symmetric part's trace.
pub fn orientation_error(desired: &Matrix3<f64>, actual: &Matrix3<f64>) -> f64 {
    let m = desired.transpose() * actual;
    let s = 0.5
        * ((m[(2, 1)] - m[(1, 2)]).powi(2)
            + (m[(0, 2)] - m[(2, 0)]).powi(2)
            + (m[(1, 0)] - m[(0, 1)]).powi(2))
        .sqrt();
    let c = 0.5 * (m.trace() - 1.0);
    s.atan2(c)
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// It ran for the whole duration.
    Completed,
    /// An event stopped it at `time` (s).
    Stopped { time: f64, event: Event },
    /// The caller interrupted it (e.g. Ctrl-C).
    Interrupted { time: f64 },
}

/// The record of a run, one row per recorded control tick `t_k = k T_c` (the state before
/// `u_k` acts; every tick, or every `record_every`-th, none with `record = summary`), and the
/// summary metrics of every tick.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimResult {
    /// Time (s).
    pub time: Vec<f64>,
    /// True pose `[px, py, pz, roll, pitch, yaw]` (m, rad).
    pub pose: Vec<Vector6<f64>>,
    /// True twist `[v; w]` in B (m/s, rad/s).
    pub twist: Vec<Vector6<f64>>,
    /// The trajectory's pose at `t_k` (m, rad).
    pub pose_desired: Vec<Vector6<f64>>,
    /// The pose the controller used: the true pose, or its estimate from the measured legs.
    pub pose_measured: Vec<Vector6<f64>>,
    /// Task-space position error `|P − P_d|` (m).
    pub position_error: Vec<f64>,
    /// Task-space orientation error, the rotation angle of `R_dᵀ R` (rad).
    pub orientation_error: Vec<f64>,
    /// Desired leg lengths (m), rates (m/s) and accelerations (m/s²).
    pub q_desired: Vec<Vector6<f64>>,
    pub qd_desired: Vec<Vector6<f64>>,
    pub qdd_desired: Vec<Vector6<f64>>,
    /// True leg lengths (m) and rates (m/s).
    pub q: Vec<Vector6<f64>>,
    pub qd: Vec<Vector6<f64>>,
    /// Measured leg lengths (m) and rates (m/s), as the controller saw them.
    pub q_measured: Vec<Vector6<f64>>,
    pub qd_measured: Vec<Vector6<f64>>,
    /// Commanded leg forces `u_k` (N), held over `[t_k, t_{k+1})`.
    pub force: Vec<Vector6<f64>>,
    /// Armature currents (A) at `t_k`.
    pub current: Vec<Vector6<f64>>,
    /// Mean armature voltage over `[t_{k-1}, t_k)` (V).
    pub voltage: Vec<Vector6<f64>>,
    /// Disturbance over `[t_k, t_{k+1})` (N).
    pub disturbance: Vec<Vector6<f64>>,
    /// Mechanical energy of platform and legs (J).
    pub energy: Vec<f64>,
    /// Energy stored in the actuators, `½ J_r |q̇|² + ½ L_a |i|²` (J).
    pub actuator_energy: Vec<f64>,
    /// The controller's Lyapunov function (J).
    pub lyapunov: Vec<f64>,
    /// The law's on-line estimate per recorded tick (an adaptive law's `θ̂`, the one its
    /// command used), `estimate_names.len()` numbers per row; empty for a law without one.
    pub theta_hat: Vec<f64>,
    /// The names of the estimate's entries (empty for a law without one).
    pub estimate_names: Vec<String>,
    /// How the run ended.
    pub status: Option<RunStatus>,
    /// End-stop contacts over the run (empty without end stops).
    pub contacts: Vec<Contact>,
    /// The summary metrics over every tick run (docs/batch.md).
    pub summary: Summary,
}

impl SimResult {
    /// Makes room for `additional` more rows in every array, or says why it cannot.
    fn try_reserve(&mut self, additional: usize) -> std::result::Result<(), ()> {
        macro_rules! each {
            ($($f:ident),*) => { $( self.$f.try_reserve_exact(additional).map_err(|_| ())?; )* };
        }
        each!(
            time,
            pose,
            twist,
            pose_desired,
            pose_measured,
            position_error,
            orientation_error,
            q_desired,
            qd_desired,
            qdd_desired,
            q,
            qd,
            q_measured,
            qd_measured,
            force,
            current,
            voltage,
            disturbance,
            energy,
            actuator_energy,
            lyapunov
        );
        Ok(())
    }

    /// Grows the record geometrically (never past `rows` in all) when it is full.
    pub fn grow(&mut self, rows: usize) -> Result<()> {
        let len = self.time.len();
        if len < self.time.capacity() {
            return Ok(());
        }
        let target = (len.max(512) * 2).min(rows).max(len + 1);
        self.try_reserve(target - len)
            .map_err(|()| Error::RecordTooLarge {
                needed: rows as u64 * ROW_BYTES,
                available: available_memory(),
                reason: format!("growing the record past {len} rows failed"),
            })
    }
}

impl SimResult {
    /// Appends `row` (room for it made beforehand, see [`SimResult::grow`]).
    pub fn push(&mut self, row: &Row) {
        self.time.push(row.time);
        self.pose.push(row.pose);
        self.twist.push(row.twist);
        self.pose_desired.push(row.pose_desired);
        self.pose_measured.push(row.pose_measured);
        self.position_error.push(row.position_error);
        self.orientation_error.push(row.orientation_error);
        self.q_desired.push(row.q_desired);
        self.qd_desired.push(row.qd_desired);
        self.qdd_desired.push(row.qdd_desired);
        self.q.push(row.q);
        self.qd.push(row.qd);
        self.q_measured.push(row.q_measured);
        self.qd_measured.push(row.qd_measured);
        self.force.push(row.force);
        self.current.push(row.current);
        self.voltage.push(row.voltage);
        self.disturbance.push(row.disturbance);
        self.energy.push(row.energy);
        self.actuator_energy.push(row.actuator_energy);
        self.lyapunov.push(row.lyapunov);
    }
}

/// A run's record as it goes: the summary of every tick and the rows kept
/// ([`RunOptions::record`], [`RunOptions::record_every`]).
#[derive(Debug, Clone)]
pub struct Recorder {
    result: SimResult,
    summary: SummaryAccumulator,
    /// Keep the rows of ticks `k % every == 0`; `None` keeps none.
    every: Option<usize>,
    /// Rows of the whole run.
    rows: usize,
}

impl Recorder {
    /// For a run of `ticks` control periods of `platform` under `options`.
    pub fn new(platform: &Platform, options: &RunOptions, ticks: usize) -> Self {
        let (voltage_limit, current_limit) = platform.actuator.summary_limits();
        let mut summary = SummaryAccumulator::new(
            options.window(),
            options.control_period(),
            voltage_limit,
            current_limit,
        );
        if platform.legs.end_stop.is_some() {
            summary = summary.with_end_stops(platform.legs.stroke_min, platform.legs.stroke_max);
        }
        let every = (options.record == RecordMode::Full).then_some(options.record_every);
        Recorder {
            result: SimResult::default(),
            summary,
            every,
            rows: every.map_or(0, |e| ticks / e + 1),
        }
    }

    /// Whether tick `k` has a row.
    pub fn keeps_row(&self, k: usize) -> bool {
        self.every.is_some_and(|e| k % e == 0)
    }

    /// Adds a tick to the summary.
    pub fn add(&mut self, sample: &TickSample<'_>) {
        self.summary.add(sample);
    }

    /// Appends a row and the law's `estimate` at it (see [`SimResult::theta_hat`]), growing
    /// the record (or saying why it cannot).
    pub fn push(&mut self, row: &Row, estimate: &[f64]) -> Result<()> {
        self.result.grow(self.rows)?;
        self.result.push(row);
        self.result.theta_hat.extend_from_slice(estimate);
        Ok(())
    }

    /// Names the entries of the law's estimate (empty for a law without one).
    pub fn set_estimate_names(&mut self, names: Vec<String>) {
        self.result.estimate_names = names;
    }

    /// The record of a run that ended with `status` and had `contacts`.
    pub fn finish(mut self, status: RunStatus, contacts: &[Contact]) -> SimResult {
        self.result.status = Some(status);
        self.result.contacts = contacts.to_vec();
        self.result.summary = self.summary.summary();
        self.result
    }
}

/// Memory the system can still give (bytes), where the system says (Linux `MemAvailable`
/// plus free swap).
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let field = |name: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(name))?;
        let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb * 1024)
    };
    Some(field("MemAvailable:")? + field("SwapFree:").unwrap_or(0))
}

/// Refuses a full record of `rows` rows that cannot fit in memory, naming the size it needs.
pub fn check_record_fits(rows: u64, duration: f64) -> Result<()> {
    let needed = rows.saturating_mul(ROW_BYTES);
    let fits_address_space = needed <= isize::MAX as u64 / 2;
    let available = available_memory();
    if fits_address_space && available.is_none_or(|a| needed <= a) {
        return Ok(());
    }
    Err(Error::RecordTooLarge {
        needed,
        available,
        reason: format!(
            "a full record of {duration} s is {rows} rows of {ROW_BYTES} B; \
             use record=\"summary\" (constant memory) or record_every=N"
        ),
    })
}

pub use crate::error::format_bytes;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::rotation_zyx;

    #[test]
    fn orientation_error_is_the_rotation_angle() {
        // R_d = R(a), R = R_d · exp(θ n): the angle between them is θ, also at tiny θ and near π.
        let rd = rotation_zyx(&nalgebra::Vector3::new(0.3, -0.2, 1.1));
        for &theta in &[0.0, 1e-9, 1e-4, 0.3, 2.0, 3.1] {
            let n = nalgebra::Vector3::new(1.0, -2.0, 0.5).normalize();
            let r = rd
                * nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(n), theta)
                    .into_inner();
            let got = orientation_error(&rd, &r);
            assert!(
                (got - theta).abs() < 1e-13 * theta.max(1.0),
                "{theta}: {got}"
            );
        }
    }

    #[test]
    fn summary_window_and_rms() {
        let mut acc = SummaryAccumulator::new((0.1, 0.2), 0.1, Some(24.0), None);
        let z = Vector6::zeros();
        let v = Vector6::new(0.0, 24.0, 0.0, 0.0, 0.0, 0.0);
        for k in 0..4 {
            let e = Vector6::repeat((k + 1) as f64);
            acc.add(&TickSample {
                time: k as f64 * 0.1,
                q: &e,
                q_desired: &z,
                position_error: k as f64,
                orientation_error: 0.0,
                force: &e,
                current: &z,
                voltage: if k == 3 { &v } else { &z },
            });
        }
        let s = acc.summary();
        assert_eq!((s.ticks, s.window_ticks), (4, 2));
        assert_eq!(s.max_joint_error, 3.0);
        assert!((s.rms_joint_error - ((4.0 + 9.0) / 2.0f64).sqrt()).abs() < 1e-15);
        assert_eq!(s.max_position_error, 2.0);
        assert_eq!(s.max_force, 4.0);
        assert_eq!(s.time_at_voltage_limit, 0.1);
    }

    #[test]
    fn end_stop_contacts_count_entries() {
        let mut acc = SummaryAccumulator::new((0.0, 1.0), 0.1, None, None).with_end_stops(0.0, 1.0);
        let z = Vector6::zeros();
        for q0 in [0.5, 1.1, 1.2, 0.9, 1.1, -0.1] {
            let q = Vector6::new(q0, 0.5, 0.5, 0.5, 0.5, if q0 < 0.0 { 2.0 } else { 0.5 });
            acc.add(&TickSample {
                time: 0.0,
                q: &q,
                q_desired: &z,
                position_error: 0.0,
                orientation_error: 0.0,
                force: &z,
                current: &z,
                voltage: &z,
            });
        }
        // Leg 1 enters at 1.1, again at 1.1 after 0.9, and stays out at -0.1; leg 6 enters once.
        assert_eq!(acc.summary().end_stop_contacts, 3);
    }

    #[test]
    fn a_record_beyond_memory_is_refused_with_its_size() {
        let e = check_record_fits(u64::MAX / 1024, 1e12).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("record") && msg.contains("summary"), "{msg}");
        assert!(check_record_fits(1001, 1.0).is_ok());
    }
}
