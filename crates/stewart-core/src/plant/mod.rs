//! The plant: the platform's state integrated over control periods of a zero-order-held
//! command (dynamics.md §6), made of parts in their own modules: the actuators and their
//! drive ([`crate::actuator`]), [`disturbance`], [`sensors`], the [`integrator`] and the
//! run [`events`]. `impl Plant` is here, and only here.

pub mod disturbance;
pub mod events;
pub mod integrator;
pub mod sensors;

use nalgebra::{UnitQuaternion, Vector3, Vector6};

pub use crate::actuator::CommandKind;
pub use disturbance::Disturbance;
pub use events::Event;
pub use integrator::ForceLaw;
pub use sensors::{Measurement, SensorOptions};

use crate::actuator::{ActuatorModel, Drive};
use crate::controller::Controller;
use crate::defaults;
use crate::dynamics::{JointDynamics, PoseDynamics};
use crate::error::{Error, Result};
use crate::kinematics::{Legs, Pose};
use crate::platform::Platform;
use crate::rotation::quaternion_to_matrix;
use crate::trajectory::JointReference;
use integrator::{Input, Raw};
use sensors::SensorState;

/// Settings of the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantOptions {
    /// Control period `T_c` (s); default 1 ms (1 kHz).
    pub control_period: f64,
    /// RK4 substeps per control period; `None` picks 10 with DC motors (dynamics.md §3.3:
    /// `h ≤ 0.15 / max(R_a/L_a, |λ|max)`) and 1 with ideal actuators, whose mechanics RK4
    /// resolves at 1 ms (doubling it changes Case 2's legs by less than 1e-9 m).
    pub substeps: Option<usize>,
    /// What the command means.
    pub command: CommandKind,
    /// Current-loop bandwidth `ω_c` (rad/s) of the DC-motor drive; default 2π·300 Hz.
    pub current_bandwidth: f64,
    /// Stop when the scaled condition number exceeds this; default 1e3.
    pub kappa_max: f64,
    /// Ticks between checks of the condition number (it costs an SVD); default 1.
    pub kappa_check_every: usize,
    /// Disturbance on the legs.
    pub disturbance: Disturbance,
    /// Sensors.
    pub sensors: SensorOptions,
    /// How DC motors are integrated (dynamics.md §6); ideal actuators have one scheme.
    pub motor_scheme: MotorScheme,
    /// RK4 steps of the mechanics per control period under [`MotorScheme::Multirate`]
    /// (`None`: [`defaults::MECHANICAL_SUBSTEPS`]); must divide the drive substeps. When it
    /// equals them (e.g. `substeps = 1`) the plant runs the reference scheme, which then
    /// costs the same.
    pub mechanical_substeps: Option<usize>,
}

/// How a plant with DC motors integrates a control period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MotorScheme {
    /// The current loop and the electrical states at the drive rate (`substeps` per period),
    /// each drive period solved exactly; the mechanics by fewer RK4 steps
    /// (`mechanical_substeps`). The default.
    #[default]
    Multirate,
    /// Full RK4 of mechanics and electrics at every drive substep.
    Reference,
}

impl MotorScheme {
    /// Its name in bindings and scenario files (`multirate`, `reference`).
    pub fn name(&self) -> &'static str {
        match self {
            MotorScheme::Multirate => "multirate",
            MotorScheme::Reference => "reference",
        }
    }

    /// The scheme of a name, or an error naming `motor_scheme`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "multirate" => Ok(MotorScheme::Multirate),
            "reference" => Ok(MotorScheme::Reference),
            other => Err(Error::input(
                "motor_scheme",
                format!("{other:?} is not one of \"multirate\", \"reference\""),
            )),
        }
    }
}

impl Default for PlantOptions {
    fn default() -> Self {
        PlantOptions {
            control_period: defaults::CONTROL_PERIOD,
            substeps: None,
            command: CommandKind::Force,
            current_bandwidth: defaults::CURRENT_BANDWIDTH,
            kappa_max: defaults::KAPPA_MAX,
            kappa_check_every: defaults::KAPPA_CHECK_EVERY,
            disturbance: Disturbance::None,
            sensors: SensorOptions::default(),
            motor_scheme: MotorScheme::default(),
            mechanical_substeps: None,
        }
    }
}

/// The integrated state: position, unit quaternion (scalar first), twist, armature currents.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// Position `P` of T's origin in B (m).
    pub position: Vector3<f64>,
    /// Orientation (T to B).
    pub orientation: UnitQuaternion<f64>,
    /// Twist `[v; w]` in B (m/s, rad/s).
    pub twist: Vector6<f64>,
    /// Armature currents (A); zero with ideal actuators.
    pub current: Vector6<f64>,
}

impl PlantState {
    /// The pose of this state.
    pub fn pose(&self) -> Pose {
        Pose {
            position: self.position,
            rotation: quaternion_to_matrix(&self.orientation),
        }
    }
}

/// The platform as a sampled plant: one [`Plant::step`] advances one control period.
///
/// Plain data (no shared or global state), so plants are `Send` and run in threads.
#[derive(Debug, Clone)]
pub struct Plant {
    platform: Platform,
    options: PlantOptions,
    substeps: usize,
    /// Mechanical RK4 steps per period when the multirate scheme runs (0: it does not).
    mechanical_substeps: usize,
    state: PlantState,
    tick: u64,
    /// The drive between command and actuators, with its state (the current loop).
    drive: Drive,
    /// The sensors' noise and last estimate.
    sensors: SensorState,
    /// The legs at the current state (kept so that a tick computes them once).
    legs: Legs,
    /// The pose terms of the dynamics at the current state, once asked for: the controller's
    /// model and the first RK4 stage of the next step share them.
    dynamics: Option<PoseDynamics>,
    /// Mean voltage over the last period (V).
    voltage: Vector6<f64>,
    /// Disturbance in the last period (N).
    disturbance: Vector6<f64>,
}

impl Plant {
    /// A plant at the platform's home pose, at rest.
    pub fn new(platform: Platform, options: PlantOptions) -> Result<Self> {
        platform.validate()?;
        if !(options.control_period.is_finite() && options.control_period > 0.0) {
            return Err(Error::input(
                "control_period",
                format!("{} must be finite and positive (s)", options.control_period),
            ));
        }
        let substeps = options
            .substeps
            .unwrap_or(platform.actuator.default_substeps());
        if substeps == 0 || substeps > defaults::MAX_SUBSTEPS {
            return Err(Error::input(
                "substeps",
                format!(
                    "{substeps} must be between 1 and {}",
                    defaults::MAX_SUBSTEPS
                ),
            ));
        }
        let multirate =
            options.motor_scheme == MotorScheme::Multirate && platform.actuator.has_states();
        let mechanical_substeps = if multirate {
            let m = options
                .mechanical_substeps
                .unwrap_or(defaults::MECHANICAL_SUBSTEPS.min(substeps));
            if m == 0 || substeps % m != 0 {
                return Err(Error::input(
                    "mechanical_substeps",
                    format!("{m} must be at least 1 and divide substeps ({substeps})"),
                ));
            }
            // With one drive period per mechanical step the scheme saves nothing: full RK4
            // of the coupled states costs the same stages and is more accurate.
            if m < substeps {
                m
            } else {
                0
            }
        } else {
            0
        };
        if options.kappa_max.is_nan() || options.kappa_max <= 1.0 {
            return Err(Error::input(
                "kappa_max",
                format!("{} must exceed 1", options.kappa_max),
            ));
        }
        if options.kappa_check_every == 0 {
            return Err(Error::input("kappa_check_every", "must be at least 1"));
        }
        let s = &options.sensors;
        for (name, v) in [
            ("sensors.quantization", s.quantization),
            ("sensors.length_noise", s.length_noise),
            ("sensors.rate_noise", s.rate_noise),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::input(
                    name,
                    format!("{v} must be finite and non-negative"),
                ));
            }
        }
        let drive = platform
            .actuator
            .drive(options.command, options.current_bandwidth)?;
        let sensors = SensorState::new(s);
        let home = platform.home();
        let legs = platform.inverse_kinematics(&home)?;
        let mut plant = Plant {
            platform,
            options,
            substeps,
            mechanical_substeps,
            state: PlantState {
                position: home.position,
                orientation: UnitQuaternion::identity(),
                twist: Vector6::zeros(),
                current: Vector6::zeros(),
            },
            tick: 0,
            drive,
            sensors,
            legs,
            dynamics: None,
            voltage: Vector6::zeros(),
            disturbance: Vector6::zeros(),
        };
        plant.reset_state(&home, &Vector6::zeros())?;
        Ok(plant)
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
        self.legs = legs;
        self.dynamics = None;
        self.tick = 0;
        self.sensors = SensorState::new(&self.options.sensors);
        self.voltage = Vector6::zeros();
        self.disturbance = Vector6::zeros();
        Ok(())
    }

    /// The platform.
    pub fn platform(&self) -> &Platform {
        &self.platform
    }
    /// The options.
    pub fn options(&self) -> &PlantOptions {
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
    /// Time (s) of the current tick, `k T_c`.
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.options.control_period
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
        Ok((self.legs.length, self.legs.rates(&self.state.twist)))
    }

    /// The legs at the true state.
    pub fn legs(&self) -> &Legs {
        &self.legs
    }

    /// The pose terms of the dynamics (`M_x`, `g_x`, ...) at the true state, computed once
    /// per tick and reused by the next step's first RK4 stage.
    pub fn state_dynamics(&mut self) -> &PoseDynamics {
        let (platform, pose, legs) = (&self.platform, self.state.pose(), self.legs);
        self.dynamics
            .get_or_insert_with(|| platform.pose_dynamics_of(&pose, legs))
    }

    /// The joint-space model at the pose `measurement` reports: the plant's own pose terms when
    /// that is the plant's true pose now (they also serve its next RK4 stage), computed afresh
    /// otherwise (estimated poses, older measurements).
    pub fn model_for(&mut self, measurement: &Measurement) -> Result<JointDynamics> {
        if measurement.pose == self.state().pose() {
            let task = self.state_dynamics().clone();
            self.platform().joint_dynamics_of(task)
        } else {
            self.platform().joint_dynamics(&measurement.pose)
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
        let model = self.model_for(measurement)?;
        let (u, v) = crate::simulator::control_with(
            self.platform(),
            controller,
            measurement,
            reference,
            &model,
        );
        crate::simulator::check_command(controller, &u, measurement, reference)?;
        Ok((u, v))
    }

    /// Mechanical energy of platform and legs, plus the rotor's kinetic energy
    /// `½ J_r |q̇|²` and the inductors' `½ L_a |i|²` with DC motors (J).
    pub fn energy(&self) -> Result<(f64, f64)> {
        let pose = self.state.pose();
        let d = self.platform.pose_dynamics_of(&pose, self.legs);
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
        self.sensors.read(
            &self.options.sensors,
            &self.platform,
            &self.state,
            &self.legs,
            time,
            self.options.control_period,
            self.options.kappa_max,
        )
    }

    /// Advances one control period with leg forces from `law(t, pose, twist)` evaluated at
    /// every RK4 stage (continuous control). For the checks of dynamics.md §7 only: real
    /// controllers run at the control rate through [`Plant::step`]. Ideal actuators only.
    pub fn step_continuous(&mut self, law: &mut ForceLaw<'_>) -> Result<Measurement> {
        if !matches!(self.drive, Drive::Direct) {
            return Err(Error::input(
                "actuator",
                "continuous control applies forces directly: it needs ideal actuators",
            ));
        }
        let tc = self.options.control_period;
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
        self.advance(Input::Held(command))
    }

    /// Integrates one control period, checks the events at the new state and commits it
    /// only if the sensors can read it.
    fn advance(&mut self, input: Input<'_, '_>) -> Result<Measurement> {
        let tc = self.options.control_period;
        let t0 = self.time();
        let held = matches!(input, Input::Held(_));
        let raw = Raw {
            p: self.state.position,
            q: *self.state.orientation.quaternion(),
            t: self.state.twist,
            i: self.state.current,
        };
        let mut drive = self.drive.clone();
        let start = match self.dynamics.take() {
            Some(d) => d,
            None => self
                .platform
                .pose_dynamics_of(&self.state.pose(), self.legs),
        };
        let period = match input {
            Input::Held(command) if self.mechanical_substeps > 0 => integrator::multirate_period(
                &self.platform,
                &mut drive,
                &self.options.disturbance,
                command,
                raw,
                t0,
                tc,
                self.substeps,
                self.mechanical_substeps,
                &start,
            )?,
            input => integrator::rk4_period(
                &self.platform,
                &mut drive,
                &self.options.disturbance,
                input,
                raw,
                t0,
                tc,
                self.substeps,
                &start,
            )?,
        };
        let raw = period.state;
        let t1 = (self.tick + 1) as f64 * tc;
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
        let legs = self.platform.inverse_kinematics(&pose).map_err(|e| {
            stop(Event::NonFinite {
                cause: Some(Box::new(e)),
            })
        })?;
        if let Some(v) = self.platform.stroke_violations(&legs.length).first() {
            return Err(stop(Event::StrokeExceeded {
                leg: v.leg,
                length: v.length,
                min: self.platform.legs.stroke_min,
                max: self.platform.legs.stroke_max,
            }));
        }
        if (self.tick + 1) % self.options.kappa_check_every as u64 == 0 {
            if let Some(kappa) = self.platform.kappa_exceeds(&legs, self.options.kappa_max) {
                return Err(stop(Event::Singular {
                    kappa,
                    limit: self.options.kappa_max,
                }));
            }
        }
        // Commit the step only if the sensors can read the new state (forward kinematics of
        // the measured legs may fail); otherwise the plant keeps its last valid state.
        let saved = (self.state, self.tick, self.sensors.clone(), self.legs);
        self.state = new_state;
        self.legs = legs;
        self.tick += 1;
        match self.measure() {
            Ok(m) => {
                self.drive = drive;
                if held {
                    self.voltage = period.voltage_sum / self.substeps as f64;
                    self.disturbance = period.disturbance_sum / self.substeps as f64;
                }
                Ok(m)
            }
            Err(e) => {
                (self.state, self.tick, self.sensors, self.legs) = saved;
                Err(e)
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
