//! The plant: the platform's state integrated over control periods of a zero-order-held
//! command (docs/equations.md §6), made of parts in their own modules: the actuators and their
//! drive ([`crate::actuator`]), [`disturbance`], [`sensors`], the [`integrator`] and the
//! run [`events`]. `impl Plant` is here, and only here.

pub mod disturbance;
pub mod events;
pub mod integrator;
pub mod options;
pub mod sensors;
pub mod state;

use std::collections::VecDeque;

use nalgebra::{UnitQuaternion, Vector6};

pub use crate::actuator::CommandKind;
pub use disturbance::Disturbance;
pub use events::Event;
pub use integrator::{ForceLaw, Integrator, MotorScheme};
pub use sensors::{Measurement, RateSource, SensorOptions};
pub use state::PlantState;

use crate::actuator::{ActuatorModel, Drive};
use crate::controller::Controller;
use crate::defaults;
use crate::dynamics::{JointDynamics, PoseDynamics};
use crate::error::{Error, Result};
use crate::kinematics::{Legs, Pose};
use crate::platform::Platform;
use crate::trajectory::JointReference;
use integrator::{Input, Raw};
pub use options::{RunOptions, Substeps};
use sensors::SensorState;

/// The platform as a sampled plant: one [`Plant::step`] advances one control period.
///
/// Plain data (no shared or global state), so plants are `Send` and run in threads.
#[derive(Debug, Clone)]
pub struct Plant {
    platform: Platform,
    options: RunOptions,
    /// `options.control_period()`, once.
    control_period: f64,
    substeps: usize,
    /// Mechanical RK4 steps per period when the multirate scheme runs (0: it does not).
    mechanical_substeps: usize,
    state: PlantState,
    /// The pose of `state` (computed once per state).
    pose: Pose,
    /// `1/ℓ`, the platform radius's inverse, for the condition check.
    inv_radius: f64,
    /// The condition check's bound near the last pose it certified (see
    /// [`Platform::kappa_exceeds_bounded`]).
    kappa_bound: Option<crate::kinematics::KappaBound>,
    tick: u64,
    /// The drive between command and actuators, with its state (the current loop).
    drive: Drive,
    /// The sensors' noise and last estimate.
    sensors: SensorState,
    /// The model at the current state, filled in place once asked for (see [`Terms`]): the
    /// controller's model and the first RK4 stage of the next step share its pose terms.
    /// Its legs (`at_state.task.legs`) are always those of the state: a tick computes them
    /// once.
    at_state: Box<JointDynamics>,
    /// Where a step computes the legs of its new state; swapped with `at_state` when the step
    /// is committed (two pointers, nothing copied).
    at_next: Box<JointDynamics>,
    /// How much of `at_state` is valid for the current state.
    at_state_terms: Terms,
    /// A workspace for the controller's model at another pose (estimated poses, a model of
    /// its own), filled in place.
    elsewhere: Box<JointDynamics>,
    /// The RK4 stages' workspace: each stage's pose terms are computed into it in place.
    stage: Box<PoseDynamics>,
    /// Mean voltage over the last period (V).
    voltage: Vector6<f64>,
    /// Disturbance in the last period (N).
    disturbance: Vector6<f64>,
    /// The controller's model when it is not the plant's own platform, and whether its joint
    /// positions differ from the plant's (then the pose is always estimated on its geometry).
    model: Option<Box<Platform>>,
    model_geometry_differs: bool,
    /// Commands issued but not acting yet (the command delay), oldest first.
    commands: VecDeque<Vector6<f64>>,
    /// End-stop contacts so far (time of entry, leg index, deepest depth) and, per leg,
    /// the index of its open contact.
    contacts: Vec<Contact>,
    open_contact: [Option<usize>; 6],
}

/// A plant's workspaces (the model at the state and at the next state, the model at another
/// pose, the RK4 stages'), to lend to plant after plant for a tick ([`Plant::lend`]): a
/// thread that steps many plants then writes its models into memory it just used, and each
/// plant's own workspaces stay cold, only its legs are read and written.
#[derive(Debug, Clone)]
pub struct Workspaces {
    at_state: Box<JointDynamics>,
    at_next: Box<JointDynamics>,
    elsewhere: Box<JointDynamics>,
    stage: Box<PoseDynamics>,
}

impl Workspaces {
    /// Zeroed workspaces.
    pub fn new() -> Self {
        Workspaces {
            at_state: Box::new(JointDynamics::zeroed()),
            at_next: Box::new(JointDynamics::zeroed()),
            elsewhere: Box::new(JointDynamics::zeroed()),
            stage: Box::new(PoseDynamics::zeroed()),
        }
    }
}

impl Default for Workspaces {
    fn default() -> Self {
        Self::new()
    }
}

/// How much of the plant's model at its state is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Terms {
    /// Nothing: the state moved since.
    None,
    /// The pose terms (`M_x`, `g_x`, the legs).
    Pose,
    /// The pose terms and the joint-space ones (the factorisation of `J`, `G_q`).
    Joint,
}

/// A leg's contact with an end stop: from its first tick outside the stroke until it is back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Time of the first tick outside the stroke (s).
    pub time: f64,
    /// Leg, 1 to 6.
    pub leg: usize,
    /// The deepest penetration past the limit over the contact (m): positive above `L_max`,
    /// negative below `L_min`.
    pub depth: f64,
    /// Ticks the contact lasted so far.
    pub ticks: u64,
}

impl Contact {
    /// The contact as an [`Event`].
    pub fn event(&self) -> Event {
        Event::EndStopContact {
            leg: self.leg,
            depth: self.depth,
        }
    }
}

impl Plant {
    /// A plant at the platform's home pose, at rest.
    pub fn new(platform: Platform, options: impl Into<RunOptions>) -> Result<Self> {
        let options = options.into();
        platform.validate()?;
        options.validate_plant()?;
        let control_period = options.control_period();
        let Substeps {
            per_period: substeps,
            mechanical: mechanical_substeps,
        } = options.substeps(&platform)?;
        if options.integrator != Integrator::Rk4 {
            let name = options.integrator.name();
            let why = if platform.actuator.has_states() {
                Some("DC motors integrate by RK4 (motor_scheme multirate or reference)")
            } else if platform.legs.end_stop.is_some() {
                Some("the end stops' explicit-integration bound is RK4's")
            } else if platform.dry_friction().is_active() {
                Some("the dry friction's explicit-integration bound is RK4's")
            } else {
                None
            };
            if let Some(why) = why {
                return Err(Error::input(
                    "integrator",
                    format!("{name:?} needs ideal actuators and smooth legs: {why}; use \"rk4\""),
                ));
            }
        }
        let s = &options.sensors;
        // The legs' dry friction and end stops are stiff: refuse a substep explicit RK4
        // would integrate into oscillation (the error names the keys and the bound).
        platform.check_substep(control_period / substeps as f64)?;
        let drive = platform
            .actuator
            .drive(options.command, options.current_bandwidth)?;
        let sensors = SensorState::new(s);
        let home = platform.home();
        let inv_radius = 1.0 / platform.platform_radius();
        let mut plant = Plant {
            platform,
            options,
            control_period,
            substeps,
            mechanical_substeps,
            state: PlantState {
                position: home.position,
                orientation: UnitQuaternion::identity(),
                twist: Vector6::zeros(),
                current: Vector6::zeros(),
            },
            pose: home,
            inv_radius,
            kappa_bound: None,
            tick: 0,
            drive,
            sensors,
            at_state: Box::new(JointDynamics::zeroed()),
            at_next: Box::new(JointDynamics::zeroed()),
            at_state_terms: Terms::None,
            elsewhere: Box::new(JointDynamics::zeroed()),
            stage: Box::new(PoseDynamics::zeroed()),
            voltage: Vector6::zeros(),
            disturbance: Vector6::zeros(),
            model: None,
            model_geometry_differs: false,
            commands: VecDeque::new(),
            contacts: Vec::new(),
            open_contact: [None; 6],
        };
        plant.reset_state(&home, &Vector6::zeros())?;
        Ok(plant)
    }

    /// Swaps `ws` in for the plant's own workspaces, carrying over what of them holds the
    /// state (the legs at the state, and the model there when it is computed). Everything the
    /// plant does is then the same, bit for bit: a workspace is always written before it is
    /// read, except the model at the state, which is carried over. [`Plant::take_back`]
    /// undoes it; a plant that keeps the lent workspaces works as well (they are its own
    /// now), it only loses the point of lending.
    pub fn lend(&mut self, ws: &mut Workspaces) {
        Self::carry(&self.at_state, &mut ws.at_state, self.at_state_terms);
        self.swap_workspaces(ws);
    }

    /// Gives back workspaces lent by [`Plant::lend`], the state's legs (and model, when it is
    /// computed) copied into the plant's own.
    pub fn take_back(&mut self, ws: &mut Workspaces) {
        self.swap_workspaces(ws);
        Self::carry(&ws.at_state, &mut self.at_state, self.at_state_terms);
    }

    /// Copies what of the model at the state `from` holds (`terms`) into `to`.
    fn carry(from: &JointDynamics, to: &mut JointDynamics, terms: Terms) {
        match terms {
            Terms::None => to.task.legs = from.task.legs,
            _ => to.clone_from(from),
        }
    }

    fn swap_workspaces(&mut self, ws: &mut Workspaces) {
        std::mem::swap(&mut self.at_state, &mut ws.at_state);
        std::mem::swap(&mut self.at_next, &mut ws.at_next);
        std::mem::swap(&mut self.elsewhere, &mut ws.elsewhere);
        std::mem::swap(&mut self.stage, &mut ws.stage);
    }

    /// Gives the controller its own model of the platform (`None`: the plant's own, the
    /// default). Everything the controller computes through [`Plant::control`] and
    /// [`Plant::model_for`] then comes from the model; when the model's joint positions differ
    /// from the plant's, the measured pose is always forward kinematics of the measured
    /// lengths on the model's geometry (the true pose is never handed over). A model equal to
    /// the plant's platform is the same as none. Takes effect from the next reading.
    pub fn set_model(&mut self, model: Option<Platform>) -> Result<()> {
        match model {
            Some(m) if m != self.platform => {
                m.validate().map_err(|e| match e {
                    Error::Parameter { key, reason } => Error::Parameter {
                        key: format!("model.{key}"),
                        reason,
                    },
                    other => other,
                })?;
                self.model_geometry_differs = m.base_joints != self.platform.base_joints
                    || m.platform_joints != self.platform.platform_joints;
                self.model = Some(Box::new(m));
            }
            _ => {
                self.model = None;
                self.model_geometry_differs = false;
            }
        }
        Ok(())
    }

    /// The controller's model: its own platform if one was given, the plant's otherwise.
    pub fn model(&self) -> &Platform {
        self.model.as_deref().unwrap_or(&self.platform)
    }

    /// Whether the controller has a model other than the plant's platform.
    pub fn has_own_model(&self) -> bool {
        self.model.is_some()
    }

    /// End-stop contacts so far, in order of entry.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Time (s) the DC-motor drive's current reference spent clamped to `max_current`, summed
    /// over the substeps (0 without a limit or with ideal actuators).
    pub fn time_at_current_limit(&self) -> f64 {
        self.drive.limited_substeps() as f64 * self.control_period / self.substeps as f64
    }

    /// Puts the plant at `pose` with `twist` at time 0. With DC motors the currents start at
    /// the values that hold gravity (`i = G_q / (N k_T)`) and the current loop's integrator at
    /// the matching voltage, so that a plant reset at rest stays there under a hold command.
    pub fn reset(&mut self, pose: &Pose, twist: &Vector6<f64>) -> Result<Measurement> {
        self.reset_state(pose, twist)?;
        self.measure()
    }

    /// [`Plant::reset`] without the first sensor reading.
    fn reset_state(&mut self, pose: &Pose, twist: &Vector6<f64>) -> Result<()> {
        crate::error::check_finite("twist", twist.as_slice())?;
        crate::error::check_finite("pose", pose.position.as_slice())?;
        let legs = self.platform.checked_legs(pose, self.options.kappa_max)?;
        let mut current = Vector6::zeros();
        if self.platform.actuator.has_states() {
            let jd = self.platform.joint_dynamics(pose)?;
            current = self.platform.actuator.holding_state(&jd.gravity);
            self.drive.hold(&current);
        }
        self.state = PlantState {
            position: pose.position,
            orientation: crate::rotation::matrix_to_quaternion(&pose.rotation),
            twist: *twist,
            current,
        };
        self.at_state.task.legs = legs;
        self.pose = self.state.pose();
        self.at_state_terms = Terms::None;
        self.tick = 0;
        self.sensors = SensorState::new(&self.options.sensors);
        self.voltage = Vector6::zeros();
        self.disturbance = Vector6::zeros();
        self.contacts.clear();
        self.open_contact = [None; 6];
        self.commands.clear();
        if self.options.command_delay > 0 {
            // The command that holds the start pose at rest: the plant's gravity forces, or
            // the currents (and their voltage) that make them.
            let jd = self.platform.joint_dynamics(pose)?;
            let hold = self
                .platform
                .actuator
                .holding_command(self.options.command, &jd.gravity);
            self.commands
                .extend(std::iter::repeat_n(hold, self.options.command_delay));
        }
        Ok(())
    }

    /// The platform.
    pub fn platform(&self) -> &Platform {
        &self.platform
    }
    /// The control period `T_c` (s).
    pub fn control_period(&self) -> f64 {
        self.control_period
    }

    /// The options.
    pub fn options(&self) -> &RunOptions {
        &self.options
    }
    /// RK4 substeps per control period (drive substeps under the multirate scheme).
    pub fn substeps(&self) -> usize {
        self.substeps
    }
    /// The scheme in use: multirate (with its mechanical RK4 steps per period) or reference.
    pub fn scheme(&self) -> (MotorScheme, usize) {
        if self.mechanical_substeps > 0 {
            (MotorScheme::Multirate, self.mechanical_substeps)
        } else {
            (MotorScheme::Reference, self.substeps)
        }
    }
    /// The true state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }
    /// The current tick `k` (control periods since the last reset).
    pub fn tick(&self) -> u64 {
        self.tick
    }
    /// Time (s) of the current tick, `k T_c`.
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.control_period
    }
    /// Mean armature voltage over the last period (V).
    pub fn last_voltage(&self) -> Vector6<f64> {
        self.voltage
    }
    /// Disturbance applied over the last period (N).
    pub fn last_disturbance(&self) -> Vector6<f64> {
        self.disturbance
    }

    /// True leg lengths and rates.
    pub fn true_joint_state(&self) -> Result<(Vector6<f64>, Vector6<f64>)> {
        let legs = &self.at_state.task.legs;
        Ok((legs.length, legs.rates(&self.state.twist)))
    }

    /// The legs at the true state.
    pub fn legs(&self) -> &Legs {
        &self.at_state.task.legs
    }

    /// The pose terms of the dynamics (`M_x`, `g_x`, ...) at the true state, computed once
    /// per tick and reused by the next step's first RK4 stage.
    pub fn state_dynamics(&mut self) -> &PoseDynamics {
        self.ensure_state_terms(Terms::Pose)
            .expect("the pose terms at the state take no factorisation");
        &self.at_state.task
    }

    /// Computes the model at the true state in place up to `terms` (the pose terms from the
    /// legs the step already has; the factorisation of `J` on request).
    fn ensure_state_terms(&mut self, terms: Terms) -> Result<()> {
        if self.at_state_terms == Terms::None {
            self.platform
                .pose_terms_into(&self.pose, &mut self.at_state.task);
            self.at_state_terms = Terms::Pose;
        }
        if terms == Terms::Joint && self.at_state_terms == Terms::Pose {
            self.at_state.refresh_joint_terms(&self.platform)?;
            self.at_state_terms = Terms::Joint;
        }
        Ok(())
    }

    /// The joint-space model at the pose `measurement` reports: the plant's own pose terms when
    /// that is the plant's true pose now (they also serve its next RK4 stage), computed afresh
    /// otherwise (estimated poses, older measurements).
    pub fn model_for(&mut self, measurement: &Measurement) -> Result<JointDynamics> {
        self.model_at(measurement).cloned()
    }

    /// [`Plant::model_for`] without a copy: the model is computed in place in the plant's
    /// own workspaces (the one at its state is shared with the next RK4 stage).
    pub fn model_at(&mut self, measurement: &Measurement) -> Result<&JointDynamics> {
        self.model_at_for(measurement, true)
    }

    /// [`Plant::model_at`] for a law that may not read the joint-space terms
    /// ([`Controller::reads_input`]): with `joint_terms` false and the true pose
    /// measured, only the task-space terms at the state are brought up to date (the joint
    /// ones are left as they were, for the law to ignore).
    pub fn model_at_for(
        &mut self,
        measurement: &Measurement,
        joint_terms: bool,
    ) -> Result<&JointDynamics> {
        Ok(if self.prepare_model(measurement, joint_terms)? {
            &self.at_state
        } else {
            &self.elsewhere
        })
    }

    /// Computes the controller's model for `measurement`: `true` when it is the one at the
    /// state (`at_state`), `false` when it went into `elsewhere`.
    fn prepare_model(&mut self, measurement: &Measurement, joint_terms: bool) -> Result<bool> {
        if let Some(model) = &self.model {
            model.joint_dynamics_into(&measurement.pose, &mut self.elsewhere)?;
            return Ok(false);
        }
        if measurement.pose == self.pose {
            self.ensure_state_terms(if joint_terms {
                Terms::Joint
            } else {
                Terms::Pose
            })?;
            Ok(true)
        } else {
            self.platform
                .joint_dynamics_into(&measurement.pose, &mut self.elsewhere)?;
            Ok(false)
        }
    }

    /// [`crate::control_step`] against this plant, sharing its pose terms (see
    /// [`Plant::model_for`]).
    pub fn control(
        &mut self,
        controller: &mut dyn Controller,
        measurement: &Measurement,
        reference: &JointReference,
    ) -> Result<(Vector6<f64>, f64)> {
        self.control_lyapunov(controller, measurement, reference, true)
    }

    /// [`Plant::control`] without the law's Lyapunov function (for a loop that does not
    /// record it, such as [`crate::vector`]'s members): the same command, bit for bit.
    pub fn control_command(
        &mut self,
        controller: &mut dyn Controller,
        measurement: &Measurement,
        reference: &JointReference,
    ) -> Result<Vector6<f64>> {
        Ok(self
            .control_lyapunov(controller, measurement, reference, false)?
            .0)
    }

    fn control_lyapunov(
        &mut self,
        controller: &mut dyn Controller,
        measurement: &Measurement,
        reference: &JointReference,
        lyapunov: bool,
    ) -> Result<(Vector6<f64>, f64)> {
        let model = if self.prepare_model(measurement, controller.reads_input())? {
            &*self.at_state
        } else {
            &*self.elsewhere
        };
        let (u, v) = crate::control::step::control_with_lyapunov(
            self.model.as_deref().unwrap_or(&self.platform),
            controller,
            measurement,
            reference,
            model,
            lyapunov,
        );
        crate::control::step::check_command(controller, &u, measurement, reference)?;
        Ok((u, v))
    }

    /// [`Plant::energy`] from the pose terms at the true state, computed once per tick and
    /// shared with the controller's model and the next RK4 stage.
    pub fn state_energy(&mut self) -> (f64, f64) {
        self.state_dynamics();
        self.energy_from(&self.at_state.task)
    }

    /// Mechanical energy of platform and legs, plus the rotor's kinetic energy
    /// `½ J_r |q̇|²` and the inductors' `½ L_a |i|²` with DC motors (J).
    pub fn energy(&self) -> Result<(f64, f64)> {
        let pose = self.state.pose();
        let d = self.platform.pose_dynamics_of(&pose, *self.legs());
        Ok(self.energy_from(&d))
    }

    /// [`Plant::energy`] from pose terms already computed at the true state.
    pub fn energy_from(&self, d: &PoseDynamics) -> (f64, f64) {
        let pose = self.state.pose();
        let mechanical =
            d.kinetic_energy(&self.state.twist) + self.platform.potential_energy(&pose, &d.legs);
        let stored =
            self.platform
                .actuator
                .stored_energy(&d.legs, &self.state.twist, &self.state.current);
        (mechanical, stored)
    }

    /// The sensors' reading now (advances the noise when noise is on).
    pub fn measure(&mut self) -> Result<Measurement> {
        let time = self.time();
        let geometry = match &self.model {
            Some(m) if self.model_geometry_differs => m,
            _ => &self.platform,
        };
        self.sensors.read(
            &self.options.sensors,
            geometry,
            &self.state,
            &self.pose,
            &self.at_state.task.legs,
            time,
            self.control_period,
            self.options.kappa_max,
            self.model_geometry_differs,
        )
    }

    /// Advances one control period with leg forces from `law(t, pose, twist)` evaluated at
    /// every RK4 stage (continuous control). For the checks of docs/equations.md §7 only: real
    /// controllers run at the control rate through [`Plant::step`]. Ideal actuators only.
    pub fn step_continuous(&mut self, law: &mut ForceLaw<'_>) -> Result<Measurement> {
        if !self.drive.is_direct() {
            return Err(Error::input(
                "actuator",
                "continuous control applies forces directly: it needs ideal actuators",
            ));
        }
        let tc = self.control_period;
        let slack = defaults::TIME_SLACK * tc;
        let disturbance = self.options.disturbance.clone();
        let mut forces = |t: f64, pose: &Pose, twist: &Vector6<f64>| -> Result<Vector6<f64>> {
            Ok(law(t, pose, twist)? + disturbance.at(t, slack))
        };
        self.advance(Input::Continuous(&mut forces))
    }

    /// Advances one control period holding `command` (meaning per [`CommandKind`]) and
    /// returns the measurement at the new tick. An event (a leg out of its stroke, a
    /// singular pose, a non-finite state, forward kinematics failing) stops it with an
    /// [`Error::Simulation`] that carries the time and the [`Event`]; the plant then keeps
    /// the last valid state.
    pub fn step(&mut self, command: &Vector6<f64>) -> Result<Measurement> {
        crate::error::check_finite("command", command.as_slice())?;
        if self.options.command_delay == 0 {
            return self.advance(Input::Held(command));
        }
        let acting = self.commands.pop_front().unwrap_or(*command);
        self.commands.push_back(*command);
        let out = self.advance(Input::Held(&acting));
        if out.is_err() {
            // The step did not happen: the queue is as it was.
            self.commands.pop_back();
            self.commands.push_front(acting);
        }
        out
    }

    /// Integrates one control period, checks the events at the new state and commits it
    /// only if the sensors can read it.
    fn advance(&mut self, input: Input<'_, '_>) -> Result<Measurement> {
        let held = matches!(input, Input::Held(_));
        let mut drive = self.drive.clone();
        let period = self.integrate(input, &mut drive)?;
        let t1 = (self.tick + 1) as f64 * self.control_period;
        let (new_state, pose, violations) = self.check_events(&period, t1)?;
        self.commit(new_state, pose, drive, &period, &violations, held, t1)
    }

    /// One control period from the state by the scheme in use (multirate or RK4 substeps),
    /// `drive` advanced with it.
    #[inline(always)]
    fn integrate(&mut self, input: Input<'_, '_>, drive: &mut Drive) -> Result<integrator::Period> {
        let tc = self.control_period;
        let t0 = self.time();
        let raw = Raw {
            p: self.state.position,
            q: *self.state.orientation.quaternion(),
            t: self.state.twist,
            i: self.state.current,
        };
        self.state_dynamics();
        let start = &self.at_state.task;
        let stage = &mut *self.stage;
        Ok(match input {
            Input::Held(command) if self.mechanical_substeps > 0 => integrator::multirate_period(
                &self.platform,
                drive,
                &self.options.disturbance,
                command,
                raw,
                t0,
                tc,
                self.substeps,
                self.mechanical_substeps,
                start,
                stage,
            )?,
            input => integrator::rk4_period(
                &self.platform,
                drive,
                &self.options.disturbance,
                input,
                raw,
                t0,
                tc,
                self.substeps,
                self.options.integrator,
                (&self.pose, start),
                stage,
            )?,
        })
    }

    /// The events at the state a period reached (at `t1`): a non-finite state, a leg out of
    /// its stroke (without end stops), a singular pose. Returns the state, its pose (its legs
    /// in `at_next`) and the legs outside the stroke.
    #[inline(always)]
    fn check_events(
        &mut self,
        period: &integrator::Period,
        t1: f64,
    ) -> Result<(PlantState, Pose, Vec<crate::kinematics::StrokeViolation>)> {
        let raw = period.state;
        let stop = |event: Event| Error::Simulation { time: t1, event };
        if !raw.is_finite() {
            return Err(stop(Event::NonFinite { cause: None }));
        }
        let new_state = PlantState {
            position: raw.p,
            orientation: UnitQuaternion::new_unchecked(raw.q),
            twist: raw.t,
            current: raw.i,
        };
        let pose = new_state.pose();
        self.platform
            .inverse_kinematics_into(&pose, &mut self.at_next.task.legs)
            .map_err(|e| {
                stop(Event::NonFinite {
                    cause: Some(Box::new(e)),
                })
            })?;
        let legs = &self.at_next.task.legs;
        let violations = self.platform.stroke_violations(&legs.length);
        if let (Some(v), None) = (violations.first(), &self.platform.legs.end_stop) {
            return Err(stop(Event::StrokeExceeded {
                leg: v.leg,
                length: v.length,
                min: self.platform.legs.stroke_min,
                max: self.platform.legs.stroke_max,
            }));
        }
        if (self.tick + 1) % self.options.kappa_check_every as u64 == 0 {
            if let Some(kappa) = self.platform.kappa_exceeds_bounded(
                legs,
                self.options.kappa_max,
                self.inv_radius,
                &mut self.kappa_bound,
            ) {
                return Err(stop(Event::Singular {
                    kappa,
                    limit: self.options.kappa_max,
                }));
            }
        }
        Ok((new_state, pose, violations))
    }

    /// Commits the checked state if the sensors can read it (otherwise the plant keeps its
    /// last valid state) and returns the reading.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn commit(
        &mut self,
        new_state: PlantState,
        pose: Pose,
        drive: Drive,
        period: &integrator::Period,
        violations: &[crate::kinematics::StrokeViolation],
        held: bool,
        t1: f64,
    ) -> Result<Measurement> {
        // Commit the step only if the sensors can read the new state (forward kinematics of
        // the measured legs may fail); otherwise the plant keeps its last valid state.
        // Only a pose estimate (forward kinematics of the measured legs) can make the reading
        // fail: the sensors' state is saved for that case only.
        let can_fail = self.options.sensors.estimate_pose || self.model_geometry_differs;
        let saved = (
            self.state,
            self.pose,
            self.tick,
            can_fail.then(|| self.sensors.clone()),
        );
        self.state = new_state;
        self.pose = pose;
        std::mem::swap(&mut self.at_state, &mut self.at_next);
        self.tick += 1;
        let saved_terms = std::mem::replace(&mut self.at_state_terms, Terms::None);
        match self.measure() {
            Ok(m) => {
                self.drive = drive;
                if self.platform.legs.end_stop.is_some() {
                    self.track_contacts(t1, violations);
                }
                if held {
                    self.voltage = period.voltage_sum / self.substeps as f64;
                    self.disturbance = period.disturbance_sum / self.substeps as f64;
                }
                Ok(m)
            }
            Err(e) => {
                let sensors;
                (self.state, self.pose, self.tick, sensors) = saved;
                if let Some(sensors) = sensors {
                    self.sensors = sensors;
                }
                std::mem::swap(&mut self.at_state, &mut self.at_next);
                self.at_state_terms = saved_terms;
                Err(e)
            }
        }
    }

    /// Opens, deepens and closes the end-stop contacts from the legs outside the stroke now.
    fn track_contacts(&mut self, time: f64, violations: &[crate::kinematics::StrokeViolation]) {
        let mut outside = [None; 6];
        for v in violations {
            outside[v.leg - 1] = Some(v.excess);
        }
        for (leg, excess) in outside.iter().enumerate() {
            match (excess, self.open_contact[leg]) {
                (Some(x), Some(k)) => {
                    let c = &mut self.contacts[k];
                    if x.abs() > c.depth.abs() {
                        c.depth = *x;
                    }
                    c.ticks += 1;
                }
                (Some(x), None) => {
                    self.open_contact[leg] = Some(self.contacts.len());
                    self.contacts.push(Contact {
                        time,
                        leg: leg + 1,
                        depth: *x,
                        ticks: 1,
                    });
                }
                (None, _) => self.open_contact[leg] = None,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    /// Plants hold plain data: they move to (and are shared between) threads.
    #[test]
    fn a_plant_is_send_and_sync() {
        fn thread_safe<T: Send + Sync>() {}
        thread_safe::<super::Plant>();
        thread_safe::<super::Event>();
        thread_safe::<crate::SimResult>();
    }
}

#[cfg(test)]
mod realism_tests {
    use super::*;
    use crate::control::feedback::PdPlus;

    fn ideal() -> Platform {
        Platform::default().with_ideal_actuators()
    }

    /// A model equal to the plant is no model: the same commands and states, bit for bit.
    #[test]
    fn a_model_equal_to_the_plant_changes_nothing() {
        let mut a = Plant::new(ideal(), RunOptions::default()).unwrap();
        let mut b = Plant::new(ideal(), RunOptions::default()).unwrap();
        b.set_model(Some(ideal())).unwrap();
        assert!(!b.has_own_model());
        let mut law = PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap();
        let (mut ma, mut mb) = (a.measure().unwrap(), b.measure().unwrap());
        let reference = a
            .platform()
            .joint_reference(&crate::Trajectory::case2_printed(&ideal().home_pose).sample(0.0))
            .unwrap();
        for _ in 0..50 {
            let (ua, _) = a.control(&mut law, &ma, &reference).unwrap();
            let (ub, _) = b.control(&mut law, &mb, &reference).unwrap();
            assert_eq!(ua, ub);
            ma = a.step(&ua).unwrap();
            mb = b.step(&ub).unwrap();
        }
        assert_eq!(a.state(), b.state());
    }

    /// With end stops a plant that falls under gravity stays in the stops and records them.
    #[test]
    fn a_falling_plant_rests_in_its_end_stops() {
        let mut p = ideal();
        p.legs.end_stop = Some(crate::EndStop {
            stiffness: 2e4,
            damping: 20.0,
        });
        let mut plant = Plant::new(p.clone(), RunOptions::default()).unwrap();
        for _ in 0..1000 {
            plant.step(&Vector6::zeros()).unwrap();
        }
        let c = plant.contacts();
        assert!(!c.is_empty());
        assert!(c.iter().all(|c| c.depth < 0.0 && (1..=6).contains(&c.leg)));
        let (q, _) = plant.true_joint_state().unwrap();
        // At rest each stop carries its share of the weight: depth below a newton per 2e4 N/m
        // times the total weight.
        assert!(q.iter().all(|l| p.legs.stroke_min - l < 40.0 / 2e4));
    }

    /// A command delay of d ticks: the plant first holds the start, then acts u_k at k + d.
    #[test]
    fn a_command_delay_acts_each_command_d_ticks_later() {
        let opts = RunOptions {
            command_delay: 2,
            ..RunOptions::default()
        };
        let mut delayed = Plant::new(ideal(), opts).unwrap();
        let mut direct = Plant::new(ideal(), RunOptions::default()).unwrap();
        let hold = ideal().joint_dynamics(&ideal().home()).unwrap().gravity;
        let commands: Vec<Vector6<f64>> = (0..10)
            .map(|k| hold + Vector6::repeat(0.1 * k as f64))
            .collect();
        let acting: Vec<Vector6<f64>> = [hold, hold]
            .into_iter()
            .chain(commands.iter().copied())
            .collect();
        for k in 0..10 {
            delayed.step(&commands[k]).unwrap();
            direct.step(&acting[k]).unwrap();
            assert_eq!(delayed.state(), direct.state());
        }
    }
}
