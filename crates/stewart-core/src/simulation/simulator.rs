//! The fixed-step closed loop: sample, control, hold, integrate (docs/equations.md §6).

use nalgebra::Vector6;

use crate::actuator::ActuatorModel;
use crate::controller::{ControlInput, Controller};
use crate::error::{num, Error, Result};
use crate::kinematics::Pose;
use crate::plant::{Event, Measurement, Plant};
use crate::platform::Platform;
use crate::record::{check_record_fits, task_errors, Actual, Recorder, Row};
pub use crate::record::{RunStatus, SimResult};
use crate::simulation::plant::options::{RecordMode, RunOptions};
// Their old paths.
pub use crate::control::step::{check_command, control_step, control_with, control_with_lyapunov};
pub use crate::simulation::plant::options::whole_periods;
use crate::trajectory::{JointReference, PoseSample, TaskReference, Trajectory};

/// Checks what [`simulate`] checks before it runs: the duration, the options, the plant's
/// settings and that a full record fits in memory. Returns the number of control periods.
pub fn check_run_options(platform: &Platform, options: &RunOptions) -> Result<usize> {
    let tc = options.control_period();
    if !(tc.is_finite() && tc > 0.0) {
        return Err(Error::input(
            "control_rate",
            format!(
                "{} must be a finite, positive rate (Hz)",
                options.control_rate
            ),
        ));
    }
    let ticks = options.ticks()?;
    if options.continuous_control && platform.actuator.has_states() {
        return Err(Error::input(
            "continuous_control",
            "continuous control applies forces directly: it needs ideal actuators",
        ));
    }
    options.validate_record()?;
    if options.record == RecordMode::Full {
        check_record_fits((ticks / options.record_every + 1) as u64, options.duration)?;
    }
    Ok(ticks)
}

/// Runs the closed loop `controller` → plant along `trajectory` with `options` (a
/// [`RunOptions`] or a reference to one): full rows (every tick or
/// every `record_every`-th) or only the summary metrics, which every result carries. The
/// record grows as the run goes; a full record that cannot fit in memory is refused before
/// the run starts ([`Error::RecordTooLarge`]).
///
/// `interrupt(t)` is called every `interrupt_every` ticks; returning `true` ends the run
/// with [`RunStatus::Interrupted`]. Events end it with [`RunStatus::Stopped`]; invalid
/// settings return an error before anything runs.
pub fn simulate<O: Into<RunOptions>>(
    platform: &Platform,
    trajectory: &Trajectory,
    controller: &mut dyn Controller,
    options: O,
    interrupt: &mut dyn FnMut(f64) -> bool,
    interrupt_every: usize,
) -> Result<SimResult> {
    run(
        platform,
        trajectory,
        controller,
        &options.into(),
        interrupt,
        interrupt_every,
    )
}

fn run(
    platform: &Platform,
    trajectory: &Trajectory,
    controller: &mut dyn Controller,
    options: &RunOptions,
    interrupt: &mut dyn FnMut(f64) -> bool,
    interrupt_every: usize,
) -> Result<SimResult> {
    // The plant first: it refuses a bad control period before the duration is divided by it.
    let mut plant = Plant::new(platform.clone(), options.clone())?;
    let ticks = check_run_options(platform, options)?;
    controller.fits_run(ticks, options.continuous_control)?;
    plant.set_model(options.model.clone())?;
    let run = Loop::new(platform, trajectory, options, &plant, &*controller, ticks)?;
    let mut recorder = Recorder::new(platform, options, ticks);
    let (pose, twist) = run.start();
    let mut measurement = match plant.reset(&pose, &twist) {
        Ok(m) => m,
        // The first reading can fail (forward kinematics of noisy legs): a stop at t = 0.
        Err(Error::Simulation { time, event }) => {
            let status = RunStatus::Stopped { time, event };
            return Ok(recorder.finish(status, plant.contacts()));
        }
        Err(e) => return Err(e),
    };
    controller.begin_run(Some(platform), run.period);
    controller.reset();
    recorder.set_estimate_names(controller.estimate_names());
    let mut k = 0;
    let status = loop {
        let ticked = run.tick(k, &mut plant, controller, &mut recorder, &measurement);
        let next =
            |u: Vector6<f64>| run.next(k, &mut plant, controller, &u, (interrupt, interrupt_every));
        match ticked.and_then(next) {
            Ok(m) => measurement = m,
            Err(Halt::End(status)) => break status,
            Err(Halt::Fail(e)) => return Err(e),
        }
        k += 1;
    };
    Ok(recorder.finish(status, plant.contacts()))
}

/// Why the loop does not go on to the next tick: the run ends with a status, or fails.
enum Halt {
    End(RunStatus),
    Fail(Error),
}

impl From<Error> for Halt {
    fn from(e: Error) -> Self {
        Halt::Fail(e)
    }
}

/// An error of a stage as the status it ends the run with at `t`: an event the plant raised
/// keeps its own time.
fn stopped(t: f64, e: Error) -> Halt {
    Halt::End(match e {
        Error::Simulation { time, event } => RunStatus::Stopped { time, event },
        other => RunStatus::Stopped {
            time: t,
            event: Event::from_error(other),
        },
    })
}

/// What the trajectory asks at a tick: its sample, the task pose of it and the joint
/// reference on the controller's model.
struct Target {
    time: f64,
    sample: PoseSample,
    task: TaskReference,
    reference: JointReference,
}

/// The closed loop's settings and its own parts: the controller's model (its own platform,
/// or the plant's) and what the run records. One tick is its stages in order, each calling
/// down into the trajectory, the law, the record or the plant, never back up:
/// [`Loop::reference`] → [`Loop::control`] → [`Loop::record`] → [`Loop::next`] (the step).
struct Loop<'a> {
    platform: &'a Platform,
    trajectory: &'a Trajectory,
    options: &'a RunOptions,
    /// The controller's own model, when it is not the plant's platform.
    model: Option<Platform>,
    ticks: usize,
    period: f64,
    /// The law reads the joint-space terms ([`Controller::reads_input`]).
    joint_terms: bool,
    /// The reference's rates and accelerations serve the law and the record only.
    reference_rates: bool,
}

impl<'a> Loop<'a> {
    fn new(
        platform: &'a Platform,
        trajectory: &'a Trajectory,
        options: &'a RunOptions,
        plant: &Plant,
        controller: &dyn Controller,
        ticks: usize,
    ) -> Result<Self> {
        let model = plant.has_own_model().then(|| plant.model().clone());
        if let (true, Some(m)) = (options.continuous_control, &model) {
            if m.base_joints != platform.base_joints
                || m.platform_joints != platform.platform_joints
            {
                return Err(Error::input(
                    "model",
                    "continuous control hands the law the true pose: its geometry must be the \
                     plant's",
                ));
            }
        }
        let full = options.record == RecordMode::Full;
        let joint_terms = controller.reads_input();
        Ok(Loop {
            platform,
            trajectory,
            options,
            model,
            ticks,
            period: plant.control_period(),
            joint_terms,
            reference_rates: joint_terms || full,
        })
    }

    /// The controller's platform: its own model, or the plant's.
    fn control_platform(&self) -> &Platform {
        self.model.as_ref().unwrap_or(self.platform)
    }

    /// The start pose and twist: the options', or the trajectory's at `t = 0`.
    fn start(&self) -> (Pose, Vector6<f64>) {
        let start = self.trajectory.sample(0.0).to_task();
        let o = self.options;
        let twist = o.initial_twist.unwrap_or(if o.initial_pose.is_some() {
            Vector6::zeros()
        } else {
            start.twist
        });
        (o.initial_pose.unwrap_or(start.pose), twist)
    }

    /// Tick `k` up to its command: reference, control, record. Returns the command.
    fn tick(
        &self,
        k: usize,
        plant: &mut Plant,
        controller: &mut dyn Controller,
        recorder: &mut Recorder,
        measurement: &Measurement,
    ) -> std::result::Result<Vector6<f64>, Halt> {
        let target = self.reference(k)?;
        // The Lyapunov function is recorded only: a tick without a row skips it.
        let lyapunov = recorder.keeps_row(k);
        let (u, v) = self.control(plant, controller, measurement, &target, lyapunov)?;
        self.record(
            k,
            plant,
            recorder,
            measurement,
            &target,
            (&u, v, &*controller),
        )?;
        Ok(u)
    }

    /// The reference stage: the trajectory's sample at `t_k` and its joint reference on the
    /// controller's model (without rates when neither the law nor the record reads them). A
    /// reference that is not finite stops the run.
    fn reference(&self, k: usize) -> std::result::Result<Target, Halt> {
        let t = k as f64 * self.period;
        let sample = self.trajectory.sample(t);
        let task = sample.to_task();
        let model = self.control_platform();
        let reference = if self.reference_rates {
            model.joint_reference_of_task(&task)?
        } else {
            JointReference {
                q: model.inverse_kinematics(&task.pose)?.length,
                qd: Vector6::zeros(),
                qdd: Vector6::zeros(),
            }
        };
        let parts = [
            ("q", &reference.q),
            ("qd", &reference.qd),
            ("qdd", &reference.qdd),
        ];
        if let Some((name, v)) = parts.iter().find(|(_, v)| !v.iter().all(|x| x.is_finite())) {
            let cause = Error::input(
                "trajectory",
                format!(
                    "its joint reference `{name}` is not finite at t = {} s ({:?}): its pose, \
                     rate or acceleration overflows",
                    num(t),
                    v.as_slice()
                ),
            );
            return Err(Halt::End(RunStatus::Stopped {
                time: t,
                event: Event::NonFiniteSignal {
                    leg: None,
                    cause: Box::new(cause),
                },
            }));
        }
        Ok(Target {
            time: t,
            sample,
            task,
            reference,
        })
    }

    /// The control stage: the law on the controller's model at the measured pose (the
    /// plant's pose terms when that is the true pose), its Lyapunov function when `lyapunov`
    /// is set (NaN otherwise). A model that cannot be built or a command that is not finite
    /// stops the run.
    fn control(
        &self,
        plant: &mut Plant,
        controller: &mut dyn Controller,
        measurement: &Measurement,
        target: &Target,
        lyapunov: bool,
    ) -> std::result::Result<(Vector6<f64>, f64), Halt> {
        let model = plant
            .model_at_for(measurement, self.joint_terms)
            .map_err(|e| stopped(target.time, e))?;
        let (u, v) = control_with_lyapunov(
            self.control_platform(),
            controller,
            measurement,
            &target.reference,
            model,
            lyapunov,
        );
        if let Err(cause) = check_command(controller, &u, measurement, &target.reference) {
            return Err(Halt::End(RunStatus::Stopped {
                time: target.time,
                event: Event::NonFiniteSignal {
                    leg: u.iter().position(|x| !x.is_finite()).map(|i| i + 1),
                    cause: Box::new(cause),
                },
            }));
        }
        Ok((u, v))
    }

    /// The record stage: the tick in the summary and, on a recorded tick, its row (with the
    /// command `u`, the law's Lyapunov function `v` and its estimate).
    fn record(
        &self,
        k: usize,
        plant: &mut Plant,
        recorder: &mut Recorder,
        measurement: &Measurement,
        target: &Target,
        (u, v, law): (&Vector6<f64>, f64, &dyn Controller),
    ) -> Result<()> {
        let actual = Actual::of(plant)?;
        let errors = task_errors(&target.task.pose, &actual.pose);
        recorder.add(&actual.sample(&target.reference.q, errors, u));
        if !recorder.keeps_row(k) {
            return Ok(());
        }
        // Without pose estimation or a model of its own the law's model is at the true
        // pose: its pose terms serve the energy too.
        let energy = if self.options.sensors.estimate_pose || self.model.is_some() {
            plant.energy()?
        } else {
            plant.state_energy()
        };
        let disturbance = Row::disturbance_at(plant, target.time);
        let row = Row::new(
            &actual,
            measurement,
            Some((&target.sample.pose, errors)),
            Some(&target.reference),
            Some(u),
        );
        recorder.push(&row.with(energy, v, disturbance), law.estimate())
    }

    /// The step stage, after tick `k`'s record: the end of the run, an interrupt, or one
    /// control period of the plant under the command `u` (or, with continuous control, the
    /// law at every RK4 stage). Returns the next measurement; an event stops the run.
    fn next(
        &self,
        k: usize,
        plant: &mut Plant,
        controller: &mut dyn Controller,
        u: &Vector6<f64>,
        interrupt: (&mut dyn FnMut(f64) -> bool, usize),
    ) -> std::result::Result<Measurement, Halt> {
        let t = k as f64 * self.period;
        if k == self.ticks {
            return Err(Halt::End(RunStatus::Completed));
        }
        let (interrupt, every) = interrupt;
        if every > 0 && k % every == 0 && k > 0 && interrupt(t) {
            return Err(Halt::End(RunStatus::Interrupted { time: t }));
        }
        let stepped = if self.options.continuous_control {
            let model = self.control_platform();
            let mut law = |tt: f64, pose: &Pose, twist: &Vector6<f64>| -> Result<Vector6<f64>> {
                let legs = self.platform.inverse_kinematics(pose)?;
                let m = Measurement {
                    time: tt,
                    q: legs.length,
                    qd: legs.rates(twist),
                    pose: *pose,
                    current: Vector6::zeros(),
                    fk_iterations: 0,
                };
                let reference = model.joint_reference(&self.trajectory.sample(tt))?;
                // Between ticks the law's state is held (an adaptive law adapts at ticks).
                let dynamics = model.joint_dynamics(&m.pose)?;
                let input = ControlInput {
                    platform: model,
                    model: &dynamics,
                    q: m.q,
                    qd: m.qd,
                    reference,
                };
                let u = controller.command_held(&input);
                check_command(controller, &u, &m, &reference)?;
                Ok(u)
            };
            plant.step_continuous(&mut law)
        } else {
            plant.step(u)
        };
        stepped.map_err(|e| stopped(t, e))
    }
}
