//! The plant: platform state, RK4 integration in substeps of a zero-order-held command,
//! actuators, disturbances, sensors and events (dynamics.md §6).

use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};

use crate::actuator::{CurrentLoop, DEFAULT_CURRENT_BANDWIDTH};
use crate::dynamics::PoseDynamics;
use crate::error::{Error, Result};
use crate::kinematics::{FkOptions, FkStatus, Legs, Pose};
use crate::platform::{Actuator, DcMotorParams, Platform};
use crate::rotation::quaternion_to_matrix;

/// A leg-force law `u(t, pose, twist)` evaluated at RK4 stages.
pub type ForceLaw<'a> = dyn FnMut(f64, &Pose, &Vector6<f64>) -> Result<Vector6<f64>> + 'a;

/// What the plant's command means, chosen when the plant is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandKind {
    /// Leg forces (N). Ideal actuators apply them; DC motors track them through the plant's
    /// own current loop (`i* = F*/(N k_T)`), as a drive with a current loop would.
    Force,
    /// Armature current references (A), tracked by the plant's current loop. DC motors only.
    Current,
    /// Raw armature voltages (V), clamped to `±V_max`. DC motors only.
    Voltage,
}

/// A joint-space disturbance added to the leg forces in the plant only.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Disturbance {
    /// No disturbance.
    #[default]
    None,
    /// `d(t) = amplitude` for `t ≥ time` (a step; the seed's "unit step" is 1 N on every leg).
    Step { time: f64, amplitude: Vector6<f64> },
    /// Sampled values held from each sample time to the next (zero before the first).
    Series {
        times: Vec<f64>,
        values: Vec<Vector6<f64>>,
    },
}

impl Disturbance {
    /// A step, refusing non-finite values.
    pub fn step(time: f64, amplitude: Vector6<f64>) -> Result<Self> {
        crate::error::check_finite("disturbance.time", &[time])?;
        crate::error::check_finite("disturbance.amplitude", amplitude.as_slice())?;
        Ok(Disturbance::Step { time, amplitude })
    }

    /// A sampled series with strictly increasing times.
    pub fn series(times: Vec<f64>, values: Vec<Vector6<f64>>) -> Result<Self> {
        if times.len() != values.len() || times.is_empty() {
            return Err(Error::input(
                "disturbance",
                format!(
                    "{} times and {} values; need as many of each, at least one",
                    times.len(),
                    values.len()
                ),
            ));
        }
        crate::error::check_finite("disturbance.times", &times)?;
        for (k, v) in values.iter().enumerate() {
            crate::error::check_finite(&format!("disturbance.values[{k}]"), v.as_slice())?;
        }
        if times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::input(
                "disturbance.times",
                "must be strictly increasing",
            ));
        }
        Ok(Disturbance::Series { times, values })
    }

    /// The disturbance at time `t` (N per leg). A sample or step at `t` counts from `t` on;
    /// `slack` absorbs the rounding of `t` computed as `k·T_c`.
    pub fn at(&self, t: f64, slack: f64) -> Vector6<f64> {
        match self {
            Disturbance::None => Vector6::zeros(),
            Disturbance::Step { time, amplitude } => {
                if t + slack >= *time {
                    *amplitude
                } else {
                    Vector6::zeros()
                }
            }
            Disturbance::Series { times, values } => {
                let k = times.partition_point(|&s| s <= t + slack);
                if k == 0 {
                    Vector6::zeros()
                } else {
                    values[k - 1]
                }
            }
        }
    }
}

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
}

impl Default for PlantOptions {
    fn default() -> Self {
        PlantOptions {
            control_period: 1e-3,
            substeps: None,
            command: CommandKind::Force,
            current_bandwidth: DEFAULT_CURRENT_BANDWIDTH,
            kappa_max: 1e3,
            kappa_check_every: 1,
            disturbance: Disturbance::None,
            sensors: SensorOptions::default(),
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

/// The raw state during RK4 stages (quaternion not normalised).
#[derive(Debug, Clone, Copy)]
struct Raw {
    p: Vector3<f64>,
    q: Quaternion<f64>,
    t: Vector6<f64>,
    i: Vector6<f64>,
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

/// The platform as a sampled plant: one [`Plant::step`] advances one control period.
#[derive(Debug, Clone)]
pub struct Plant {
    platform: Platform,
    options: PlantOptions,
    substeps: usize,
    state: PlantState,
    tick: u64,
    current_loop: Option<CurrentLoop>,
    noise: Noise,
    /// Last estimate of the pose and twist (for the warm start of forward kinematics).
    estimate: Option<(Pose, Vector6<f64>)>,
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
        let substeps = options.substeps.unwrap_or(match platform.actuator {
            Actuator::Ideal => 1,
            Actuator::DcMotor(_) => 10,
        });
        if substeps == 0 || substeps > 100_000 {
            return Err(Error::input(
                "substeps",
                format!("{substeps} must be between 1 and 100000"),
            ));
        }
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
        let current_loop = match (&platform.actuator, options.command) {
            (Actuator::Ideal, CommandKind::Force) => None,
            (Actuator::Ideal, kind) => {
                return Err(Error::input(
                    "command",
                    format!(
                        "{kind:?} commands need DC-motor actuators; this platform has ideal ones"
                    ),
                ))
            }
            (Actuator::DcMotor(m), _) => Some(CurrentLoop::new(m, options.current_bandwidth)?),
        };
        let noise = Noise::new(s.seed);
        let home = platform.home();
        let legs = platform.inverse_kinematics(&home)?;
        let mut plant = Plant {
            platform,
            options,
            substeps,
            state: PlantState {
                position: home.position,
                orientation: UnitQuaternion::identity(),
                twist: Vector6::zeros(),
                current: Vector6::zeros(),
            },
            tick: 0,
            current_loop,
            noise,
            estimate: None,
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
        if let (Actuator::DcMotor(m), Some(cl)) = (&self.platform.actuator, &mut self.current_loop)
        {
            let jd = self.platform.joint_dynamics(pose)?;
            current = jd.gravity / m.force_constant();
            cl.integrator = current * m.armature_resistance;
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
        self.noise = Noise::new(self.options.sensors.seed);
        self.estimate = None;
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
    /// RK4 substeps per control period.
    pub fn substeps(&self) -> usize {
        self.substeps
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
    /// The DC motor, if any.
    fn motor(&self) -> Option<DcMotorParams> {
        match self.platform.actuator {
            Actuator::Ideal => None,
            Actuator::DcMotor(m) => Some(m),
        }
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

    /// Mechanical energy of platform and legs, plus the rotor's kinetic energy
    /// `½ J_r |q̇|²` and the inductors' `½ L_a |i|²` with DC motors (J).
    pub fn energy(&self) -> Result<(f64, f64)> {
        let pose = self.state.pose();
        let d = self.platform.pose_dynamics_of(&pose, self.legs);
        Ok(self.energy_from(&d))
    }

    /// [`Plant::energy`] from pose terms already computed at the true state.
    pub fn energy_from(&self, d: &crate::dynamics::PoseDynamics) -> (f64, f64) {
        let pose = self.state.pose();
        let mechanical =
            d.kinetic_energy(&self.state.twist) + self.platform.potential_energy(&pose, &d.legs);
        let stored = match self.motor() {
            None => 0.0,
            Some(m) => {
                let qd = d.legs.rates(&self.state.twist);
                0.5 * m.reflected_inertia() * qd.norm_squared()
                    + 0.5 * m.armature_inductance * self.state.current.norm_squared()
            }
        };
        (mechanical, stored)
    }

    /// The sensors' reading now (advances the noise when noise is on).
    pub fn measure(&mut self) -> Result<Measurement> {
        let pose_true = self.state.pose();
        let mut q = self.legs.length;
        let mut qdot = self.legs.rates(&self.state.twist);
        let s = self.options.sensors.clone();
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
        let time = self.time();
        let (pose, fk_iterations) = if s.estimate_pose {
            let guess = match &self.estimate {
                Some((p, t)) => p.advanced(t, self.options.control_period),
                None => pose_true,
            };
            let sol = self.platform.forward_kinematics(
                &q,
                &guess,
                &FkOptions {
                    kappa_max: self.options.kappa_max,
                    ..FkOptions::default()
                },
            );
            if let FkStatus::Failed(reason) = sol.status {
                return Err(Error::Simulation {
                    time,
                    leg: None,
                    reason: format!(
                        "forward kinematics of the measured legs failed ({reason}) after {} iterations, residual {:.3e} m",
                        sol.iterations, sol.residual
                    ),
                });
            }
            let est_legs = self.platform.inverse_kinematics(&sol.pose)?;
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
            current: self.state.current,
            fk_iterations,
        })
    }

    fn raw_pose(s: &Raw) -> Pose {
        let unit = UnitQuaternion::new_normalize(s.q);
        Pose {
            position: s.p,
            rotation: quaternion_to_matrix(&unit),
        }
    }

    fn derivative(&self, s: &Raw, axial: &Vector6<f64>, voltage: &Vector6<f64>) -> Result<Raw> {
        let d = self.platform.pose_dynamics(&Self::raw_pose(s))?;
        self.derivative_with(s, &d, axial, voltage)
    }

    /// The state derivative with the pose terms at `s` already computed.
    fn derivative_with(
        &self,
        s: &Raw,
        d: &PoseDynamics,
        axial: &Vector6<f64>,
        voltage: &Vector6<f64>,
    ) -> Result<Raw> {
        let w = Vector3::new(s.t[3], s.t[4], s.t[5]);
        // w is in B, so q̇ = ½ [0; w] ⊗ q (left product).
        let qdot = Quaternion::from_imag(w) * s.q * 0.5;
        let (accel, di) = match self.motor() {
            None => (
                self.platform.accelerations(d, &s.t, axial, 0.0, 0.0)?,
                Vector6::zeros(),
            ),
            Some(m) => {
                let f = m.torque_force(&s.i) + axial;
                let a = self.platform.accelerations(
                    d,
                    &s.t,
                    &f,
                    m.reflected_inertia(),
                    m.reflected_damping(),
                )?;
                let ldot = d.legs.rates(&s.t);
                (a, m.current_rate(voltage, &s.i, &ldot))
            }
        };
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
        &self,
        s: &Raw,
        t: f64,
        h: f64,
        forces: &mut ForceLaw<'_>,
        v: &Vector6<f64>,
        first: Option<&PoseDynamics>,
    ) -> Result<Raw> {
        let mut stage = |tt: f64, x: &Raw, d: Option<&PoseDynamics>| -> Result<Raw> {
            let axial = forces(tt, &Self::raw_pose(x), &x.t)?;
            match d {
                Some(d) => self.derivative_with(x, d, &axial, v),
                None => self.derivative(x, &axial, v),
            }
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

    /// Advances one control period with leg forces from `law(t, pose, twist)` evaluated at
    /// every RK4 stage (continuous control). For the checks of dynamics.md §7 only: real
    /// controllers run at the control rate through [`Plant::step`]. Ideal actuators only.
    pub fn step_continuous(&mut self, law: &mut ForceLaw<'_>) -> Result<Measurement> {
        if self.motor().is_some() {
            return Err(Error::input(
                "actuator",
                "continuous control applies forces directly: it needs ideal actuators",
            ));
        }
        let tc = self.options.control_period;
        let slack = 1e-9 * tc;
        let disturbance = self.options.disturbance.clone();
        let mut forces = |t: f64, pose: &Pose, twist: &Vector6<f64>| -> Result<Vector6<f64>> {
            Ok(law(t, pose, twist)? + disturbance.at(t, slack))
        };
        self.advance(&mut forces, None)
    }

    /// Advances one control period holding `command` (meaning per [`CommandKind`]) and
    /// returns the measurement at the new tick. An event (a leg out of its stroke, a
    /// singular pose, a non-finite state, forward kinematics failing) stops it with an error
    /// that gives the time and the leg; the plant then keeps the last valid state.
    pub fn step(&mut self, command: &Vector6<f64>) -> Result<Measurement> {
        crate::error::check_finite("command", command.as_slice())?;
        let c = *command;
        let mut forces = |_: f64, _: &Pose, _: &Vector6<f64>| -> Result<Vector6<f64>> { Ok(c) };
        self.advance(&mut forces, Some(command))
    }

    /// Integrates one control period. With `command` (ZOH) the motors' current loop turns it
    /// into voltages per substep and `forces` is the held force of ideal actuators; without,
    /// `forces` is a continuous law. The disturbance is held per substep in the ZOH case.
    fn advance(
        &mut self,
        forces: &mut ForceLaw<'_>,
        command: Option<&Vector6<f64>>,
    ) -> Result<Measurement> {
        let tc = self.options.control_period;
        let h = tc / self.substeps as f64;
        let t0 = self.time();
        let slack = 1e-9 * tc;
        let mut raw = Raw {
            p: self.state.position,
            q: *self.state.orientation.quaternion(),
            t: self.state.twist,
            i: self.state.current,
        };
        let motor = self.motor();
        let mut vsum = Vector6::zeros();
        let mut dsum = Vector6::zeros();
        let mut cl = self.current_loop.clone();
        let start = match self.dynamics.take() {
            Some(d) => d,
            None => self
                .platform
                .pose_dynamics_of(&self.state.pose(), self.legs),
        };
        for j in 0..self.substeps {
            let ts = t0 + j as f64 * h;
            let first = (j == 0).then_some(&start);
            let next = match command {
                None => self.rk4(&raw, ts, h, forces, &Vector6::zeros(), first),
                Some(command) => {
                    let d = self.options.disturbance.at(ts, slack);
                    dsum += d;
                    match (&motor, &mut cl) {
                        (Some(m), Some(cl)) => {
                            let v = match self.options.command {
                                CommandKind::Voltage => {
                                    command.map(|x| x.clamp(-m.max_voltage, m.max_voltage))
                                }
                                kind => {
                                    let i_ref = if kind == CommandKind::Force {
                                        command / m.force_constant()
                                    } else {
                                        *command
                                    };
                                    let ldot = self
                                        .platform
                                        .inverse_kinematics(&Self::raw_pose(&raw))?
                                        .rates(&raw.t);
                                    cl.update(m, &i_ref, &raw.i, &ldot, h)
                                }
                            };
                            vsum += v;
                            let mut held = |_: f64, _: &Pose, _: &Vector6<f64>| Ok(d);
                            self.rk4(&raw, ts, h, &mut held, &v, first)
                        }
                        _ => {
                            let mut held = |_: f64, _: &Pose, _: &Vector6<f64>| Ok(command + d);
                            self.rk4(&raw, ts, h, &mut held, &Vector6::zeros(), first)
                        }
                    }
                }
            }
            .map_err(|e| {
                self.event(
                    ts + h,
                    None,
                    format!("the integration failed, the state diverged ({e})"),
                )
            })?;
            raw = Raw {
                q: next.q.normalize(),
                ..next
            };
        }
        let finite = raw
            .p
            .iter()
            .chain(raw.q.coords.iter())
            .chain(raw.t.iter())
            .chain(raw.i.iter())
            .all(|x| x.is_finite());
        let t1 = (self.tick + 1) as f64 * tc;
        if !finite {
            return Err(self.event(t1, None, "the state became non-finite (diverged)".into()));
        }
        let new_state = PlantState {
            position: raw.p,
            orientation: UnitQuaternion::new_unchecked(raw.q),
            twist: raw.t,
            current: raw.i,
        };
        let pose = new_state.pose();
        let legs = self
            .platform
            .inverse_kinematics(&pose)
            .map_err(|e| self.event(t1, None, e.to_string()))?;
        if let Some(v) = self.platform.stroke_violations(&legs.length).first() {
            return Err(self.event(
                t1,
                Some(v.leg),
                format!(
                    "leg {} left its stroke [{}, {}] m: length {:.6} m",
                    v.leg, self.platform.legs.stroke_min, self.platform.legs.stroke_max, v.length
                ),
            ));
        }
        if (self.tick + 1) % self.options.kappa_check_every as u64 == 0 {
            if let Some(kappa) = self.platform.kappa_exceeds(&legs, self.options.kappa_max) {
                return Err(self.event(
                    t1,
                    None,
                    format!(
                        "near a singularity: scaled condition number {kappa:.4e} exceeds {:.4e}",
                        self.options.kappa_max
                    ),
                ));
            }
        }
        // Commit the step only if the sensors can read the new state (forward kinematics of
        // the measured legs may fail); otherwise the plant keeps its last valid state.
        let saved = (
            self.state,
            self.tick,
            self.noise.clone(),
            self.estimate,
            self.legs,
        );
        self.state = new_state;
        self.legs = legs;
        self.tick += 1;
        match self.measure() {
            Ok(m) => {
                self.current_loop = cl;
                if command.is_some() {
                    self.voltage = vsum / self.substeps as f64;
                    self.disturbance = dsum / self.substeps as f64;
                }
                Ok(m)
            }
            Err(e) => {
                (self.state, self.tick, self.noise, self.estimate, self.legs) = saved;
                Err(e)
            }
        }
    }

    fn event(&self, time: f64, leg: Option<usize>, reason: String) -> Error {
        Error::Simulation { time, leg, reason }
    }
}
