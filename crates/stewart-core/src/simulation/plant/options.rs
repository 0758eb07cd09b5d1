//! The options of a run, in one type: [`RunOptions`], read by the plant, the closed loop and
//! the record alike, with every default from [`crate::defaults`] and one
//! [`RunOptions::validate`].

use nalgebra::Vector6;
use serde::{Deserialize, Serialize};

use super::disturbance::Disturbance;
use super::integrator::{Integrator, MotorScheme};
use super::sensors::{SensorOptions, MAX_DELAY};
use crate::defaults;
use crate::error::{num, Error, Result};
use crate::model::actuator::{ActuatorModel, CommandKind};
use crate::model::kinematics::Pose;
use crate::model::platform::Platform;

/// What a run records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordMode {
    /// Every recorded tick's full row (see [`crate::SimResult`]).
    #[default]
    Full,
    /// Only the summary metrics, in constant memory.
    Summary,
}

impl RecordMode {
    /// Its name in bindings and scenario files (`full`, `summary`).
    pub fn name(&self) -> &'static str {
        match self {
            RecordMode::Full => "full",
            RecordMode::Summary => "summary",
        }
    }

    /// The mode of a name, or an error naming `record`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "full" => Ok(RecordMode::Full),
            "summary" => Ok(RecordMode::Summary),
            other => Err(Error::input(
                "record",
                format!("{other:?}; expected \"full\" or \"summary\""),
            )),
        }
    }
}

/// Every option of a run: of the plant (rate, substeps, scheme, command, drive, condition
/// check, disturbance, sensors, command delay), of the loop (duration, start, continuous
/// control, the controller's own model) and of the record (mode, decimation, window).
///
/// One flat type, its field names those of the keyword arguments of Python's `simulate`,
/// so that the Python side mirrors it field for field as one `stewart.RunOptions` (a nested
/// form would need `#[serde(flatten)]`, which serde cannot combine with
/// `deny_unknown_fields`). The run's objects (the plant's platform, the trajectory, the
/// controller) are arguments, not options. Each part reads its own fields: [`crate::Plant`]
/// the plant's, [`crate::simulate`] the loop's, the summary and record the record's.
///
/// Serde: `#[serde(default, deny_unknown_fields)]`, so any subset of the fields deserialises
/// (the rest at their defaults) and a misspelt key is refused by name. Enums are their
/// snake-case names (`"force"`, `"multirate"`, `"rk4"`, `"full"`); `disturbance` is
/// `"none"`, `{"step": {"time", "amplitude"}}` or `{"series": {"times", "values"}}`;
/// `initial_pose` the vector `[px, py, pz, roll, pitch, yaw]`; `model` the controller's
/// parameter file (docs/parameters.md). JSON has no infinity: a `kappa_max` of `inf` needs
/// a format that has.
///
/// Every default is a named constant of [`crate::defaults`] (or an enum's `#[default]`
/// variant); [`RunOptions::validate`] refuses a bad value naming the option and the value.
/// [`RunOptions::substeps`] says what the substeps resolve to on a platform without
/// building a plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunOptions {
    /// Duration (s); the run has `duration · control_rate` control periods (a whole number).
    pub duration: f64,
    /// Control rate (Hz); the control period is `1 / control_rate`
    /// ([`RunOptions::control_period`]).
    pub control_rate: f64,
    /// RK4 substeps per control period; `None` is the actuator's own
    /// ([`defaults::SUBSTEPS_DC_MOTOR`] with DC motors: docs/equations.md §3.3,
    /// `h ≤ 0.15 / max(R_a/L_a, |λ|max)`; [`defaults::SUBSTEPS_IDEAL`] with ideal actuators,
    /// whose mechanics RK4 resolves at 1 ms).
    pub substeps: Option<usize>,
    /// What the plant's command means (a closed loop's law gives forces).
    pub command: CommandKind,
    /// Current-loop bandwidth `ω_c` (rad/s) of the DC-motor drive.
    pub current_bandwidth: f64,
    /// Stop when the scaled condition number exceeds this.
    pub kappa_max: f64,
    /// Ticks between checks of the condition number (it costs an SVD).
    pub kappa_check_every: usize,
    /// Disturbance on the legs (the plant only; the controller never sees it).
    pub disturbance: Disturbance,
    /// Sensors.
    pub sensors: SensorOptions,
    /// Command (computation) delay in control ticks: `u_k` acts over `[t_{k+d}, t_{k+d+1})`;
    /// before, the command that holds the start pose at rest acts.
    pub command_delay: usize,
    /// How DC motors are integrated (dynamics.md §6); ideal actuators have one scheme.
    pub motor_scheme: MotorScheme,
    /// RK4 steps of the mechanics per control period under [`MotorScheme::Multirate`]
    /// (`None`: [`defaults::MECHANICAL_SUBSTEPS`]); must divide the drive substeps. When it
    /// equals them (e.g. `substeps = 1`) the plant runs the reference scheme, which then
    /// costs the same.
    pub mechanical_substeps: Option<usize>,
    /// The Runge–Kutta method of the mechanics with ideal actuators.
    pub integrator: Integrator,
    /// Initial pose; `None` starts on the trajectory at `t = 0`.
    #[serde(with = "pose_vector")]
    pub initial_pose: Option<Pose>,
    /// Initial twist; `None` takes the trajectory's at `t = 0` (zero with `initial_pose`).
    pub initial_twist: Option<Vector6<f64>>,
    /// Evaluate the law at every RK4 stage on the true state instead of holding it over the
    /// control period. Only for the checks of docs/equations.md §7; ideal actuators only.
    pub continuous_control: bool,
    /// The controller's own model of the platform; `None` is the plant's platform.
    /// References, model terms, friction compensation and the pose estimate then come from
    /// it and the measurement only.
    #[serde(with = "platform_file")]
    pub model: Option<Platform>,
    /// Full rows or the summary only.
    pub record: RecordMode,
    /// Keep every `record_every`-th tick's row (`k % record_every == 0`); 1 keeps all. The
    /// summary always sees every tick.
    pub record_every: usize,
    /// The time window `[from, to]` (s) of the summary's error metrics; `None` is the whole
    /// run ([`defaults::SUMMARY_WINDOW`]).
    pub summary_window: Option<(f64, f64)>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            duration: defaults::DURATION,
            control_rate: defaults::CONTROL_RATE,
            substeps: None,
            command: CommandKind::default(),
            current_bandwidth: defaults::CURRENT_BANDWIDTH,
            kappa_max: defaults::KAPPA_MAX,
            kappa_check_every: defaults::KAPPA_CHECK_EVERY,
            disturbance: Disturbance::default(),
            sensors: SensorOptions::default(),
            command_delay: defaults::COMMAND_DELAY,
            motor_scheme: MotorScheme::default(),
            mechanical_substeps: None,
            integrator: Integrator::default(),
            initial_pose: None,
            initial_twist: None,
            continuous_control: false,
            model: None,
            record: RecordMode::default(),
            record_every: defaults::RECORD_EVERY,
            summary_window: None,
        }
    }
}

/// The substeps a configuration resolves to on a platform ([`RunOptions::substeps`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Substeps {
    /// RK4 (drive) substeps per control period.
    pub per_period: usize,
    /// Mechanical RK4 steps per period when the multirate DC-motor scheme runs; 0 when it
    /// does not (ideal actuators, the reference scheme, or as many as `per_period`).
    pub mechanical: usize,
}

impl RunOptions {
    /// Only the summary metrics, the rest at the defaults.
    pub fn summary() -> Self {
        RunOptions {
            record: RecordMode::Summary,
            ..RunOptions::default()
        }
    }

    /// The control period `T_c = 1 / control_rate` (s).
    pub fn control_period(&self) -> f64 {
        1.0 / self.control_rate
    }

    /// The summary's error window, `[from, to]` (s).
    pub fn window(&self) -> (f64, f64) {
        self.summary_window.unwrap_or(defaults::SUMMARY_WINDOW)
    }

    /// The number of control periods of the run (see [`whole_periods`]).
    pub fn ticks(&self) -> Result<usize> {
        whole_periods(self.duration, self.control_period())
    }

    /// Refuses every option out of its range, naming it and its value: the plant's
    /// ([`RunOptions::validate_plant`]), then the duration, the decimation and the window.
    /// What depends on the platform as well (the substeps' divisibility, the integrator, the
    /// explicit-integration bound of stiff legs, continuous control with DC motors) is
    /// checked by [`RunOptions::substeps`] and when a plant or run is made.
    pub fn validate(&self) -> Result<()> {
        self.validate_plant()?;
        self.ticks()?;
        let pose = self.initial_pose.map(|p| p.to_vector());
        for (name, v) in [
            ("initial_pose", pose),
            ("initial_twist", self.initial_twist),
        ] {
            if let Some(i) = v.and_then(|v| v.iter().position(|x| !x.is_finite())) {
                return Err(Error::input(
                    name,
                    format!("element {i} is {} (must be finite)", v.unwrap()[i]),
                ));
            }
        }
        self.validate_record()
    }

    /// Refuses the plant's options out of their range (the ones a [`crate::Plant`] reads).
    pub fn validate_plant(&self) -> Result<()> {
        let rate = self.control_rate;
        if !(rate.is_finite() && rate > 0.0) {
            return Err(Error::input(
                "control_rate",
                format!("{rate} must be a finite, positive rate (Hz)"),
            ));
        }
        if let Some(n) = self.substeps {
            check_substeps(n)?;
        }
        if self.kappa_max.is_nan() || self.kappa_max <= 1.0 {
            return Err(Error::input(
                "kappa_max",
                format!("{} must exceed 1", self.kappa_max),
            ));
        }
        if self.current_bandwidth.is_nan() {
            return Err(Error::input(
                "current_bandwidth",
                "is NaN (must be a number)",
            ));
        }
        if self.kappa_check_every == 0 {
            return Err(Error::input(
                "kappa_check_every",
                "0; give at least one tick between checks",
            ));
        }
        self.sensors.validate()?;
        if self.command_delay > MAX_DELAY {
            return Err(Error::input(
                "command_delay",
                format!("{} ticks is more than {MAX_DELAY}", self.command_delay),
            ));
        }
        Ok(())
    }

    /// Refuses a zero decimation and an empty or non-numeric window.
    pub fn validate_record(&self) -> Result<()> {
        if self.record_every == 0 {
            return Err(Error::input(
                "record_every",
                "0; keep every N-th tick with N >= 1",
            ));
        }
        let (a, b) = self.window();
        if a.is_nan() || b.is_nan() || b < a || a == f64::INFINITY {
            return Err(Error::input(
                "summary_window",
                format!("[{a}, {b}] is not a time window from <= to (s)"),
            ));
        }
        Ok(())
    }

    /// The substeps these options resolve to on `platform`'s actuators, without building a
    /// plant: the actuator's own when `substeps` is `None`, and the multirate scheme's
    /// mechanical steps. Refuses a count out of range, or mechanical steps that do not divide
    /// the substeps.
    pub fn substeps(&self, platform: &Platform) -> Result<Substeps> {
        let per_period = self
            .substeps
            .unwrap_or(platform.actuator.default_substeps());
        check_substeps(per_period)?;
        let multirate =
            self.motor_scheme == MotorScheme::Multirate && platform.actuator.electrical().is_some();
        let mechanical = if multirate {
            let m = self
                .mechanical_substeps
                .unwrap_or(defaults::MECHANICAL_SUBSTEPS.min(per_period));
            if m == 0 || per_period % m != 0 {
                return Err(Error::input(
                    "mechanical_substeps",
                    format!("{m} must be at least 1 and divide substeps ({per_period})"),
                ));
            }
            // With one drive period per mechanical step the scheme saves nothing: full RK4
            // of the coupled states costs the same stages and is more accurate.
            if m < per_period {
                m
            } else {
                0
            }
        } else {
            0
        };
        Ok(Substeps {
            per_period,
            mechanical,
        })
    }
}

fn check_substeps(n: usize) -> Result<()> {
    if n == 0 || n > defaults::MAX_SUBSTEPS {
        return Err(Error::input(
            "substeps",
            format!("{n} must be between 1 and {}", defaults::MAX_SUBSTEPS),
        ));
    }
    Ok(())
}

/// The number of control periods of `period` (s) in `duration` (s): refuses a duration that
/// is not finite and positive, or not a whole number of periods within 1e-9 relative (naming
/// the nearest valid durations), or more than 1e8 periods.
pub fn whole_periods(duration: f64, period: f64) -> Result<usize> {
    if !(duration.is_finite() && duration > 0.0) {
        return Err(Error::input(
            "duration",
            format!("{duration} must be finite and positive (s)"),
        ));
    }
    let n = duration / period;
    if n > 1e8 {
        return Err(Error::input(
            "duration` and `control_rate",
            format!(
                "{} s at {} Hz is {} control periods, more than 1e8",
                num(duration),
                num(1.0 / period),
                num(n)
            ),
        ));
    }
    let k = n.round();
    if (n - k).abs() > 1e-9 * n || k < 1.0 {
        let (lo, hi) = (n.floor(), n.floor() + 1.0);
        let nearest = if lo >= 1.0 {
            format!("{} s or {} s", num(lo * period), num(hi * period))
        } else {
            format!("{} s", num(hi * period))
        };
        return Err(Error::input(
            "duration",
            format!(
                "{} s is {} control periods of {} s, not a whole number; the nearest valid \
                 durations are {nearest}",
                num(duration),
                num(n),
                num(period)
            ),
        ));
    }
    Ok(k as usize)
}

/// `initial_pose` as the pose vector `[px, py, pz, roll, pitch, yaw]`.
mod pose_vector {
    use nalgebra::Vector6;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use crate::model::kinematics::Pose;

    pub fn serialize<S: Serializer>(pose: &Option<Pose>, s: S) -> Result<S::Ok, S::Error> {
        pose.map(|p| p.to_vector()).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Pose>, D::Error> {
        Ok(Option::<Vector6<f64>>::deserialize(d)?.map(|x| Pose::from_vector(&x)))
    }
}

/// `model` as its parameter file (docs/parameters.md), validated when read.
mod platform_file {
    use serde::{de::Error as _, Deserialize, Deserializer, Serialize, Serializer};

    use crate::model::parameters::FileRoot;
    use crate::model::platform::Platform;

    pub fn serialize<S: Serializer>(p: &Option<Platform>, s: S) -> Result<S::Ok, S::Error> {
        p.as_ref().map(Platform::to_file).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Platform>, D::Error> {
        match Option::<FileRoot>::deserialize(d)? {
            None => Ok(None),
            Some(f) => Platform::from_file(f).map(Some).map_err(D::Error::custom),
        }
    }
}

impl From<&RunOptions> for RunOptions {
    fn from(o: &RunOptions) -> Self {
        o.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::plant::Plant;

    /// Every field survives a trip through JSON, the model and a pose included.
    #[test]
    fn options_round_trip_through_json() {
        let mut model = Platform::default();
        model.mass *= 1.2;
        let o = RunOptions {
            duration: 0.25,
            control_rate: 500.0,
            substeps: Some(4),
            command: CommandKind::Current,
            kappa_max: 400.0,
            disturbance: Disturbance::step(0.1, Vector6::repeat(2.0)).unwrap(),
            sensors: SensorOptions {
                length_noise: 1e-6,
                seed: 3,
                ..SensorOptions::default()
            },
            command_delay: 2,
            motor_scheme: MotorScheme::Reference,
            integrator: Integrator::Rk3,
            initial_twist: Some(Vector6::repeat(0.01)),
            continuous_control: true,
            model: Some(model),
            record: RecordMode::Summary,
            record_every: 5,
            summary_window: Some((0.1, 0.2)),
            ..RunOptions::default()
        };
        let text = serde_json::to_string(&o).unwrap();
        let back: RunOptions = serde_json::from_str(&text).unwrap();
        assert_eq!(back, o, "{text}");
        // A pose goes as its vector: the same pose, to rounding of the angles.
        let pose = Pose::from_vector(&Vector6::new(0.01, 0.0, 0.3, 0.1, -0.05, 0.2));
        let with_pose = RunOptions {
            initial_pose: Some(pose),
            ..RunOptions::default()
        };
        let back: RunOptions =
            serde_json::from_str(&serde_json::to_string(&with_pose).unwrap()).unwrap();
        let d = back.initial_pose.unwrap().to_vector() - pose.to_vector();
        assert!(d.amax() < 1e-15, "{d:?}");
    }

    /// Absent keys take the defaults; a misspelt key is refused by name.
    #[test]
    fn missing_keys_default_and_unknown_keys_are_refused() {
        let o: RunOptions = serde_json::from_str(r#"{"kappa_max": 200.0}"#).unwrap();
        assert_eq!(
            o,
            RunOptions {
                kappa_max: 200.0,
                ..RunOptions::default()
            }
        );
        let e = serde_json::from_str::<RunOptions>(r#"{"kapa_max": 200.0}"#).unwrap_err();
        assert!(e.to_string().contains("kapa_max"), "{e}");
        let e = serde_json::from_str::<RunOptions>(r#"{"sensors": {"noise": 1}}"#).unwrap_err();
        assert!(e.to_string().contains("noise"), "{e}");
    }

    /// `validate` names the option and its value.
    #[test]
    fn validate_names_the_option_and_its_value() {
        let bad = [
            (
                "control_rate",
                "-5",
                RunOptions {
                    control_rate: -5.0,
                    ..RunOptions::default()
                },
            ),
            (
                "substeps",
                "0",
                RunOptions {
                    substeps: Some(0),
                    ..RunOptions::default()
                },
            ),
            (
                "kappa_max",
                "0.5",
                RunOptions {
                    kappa_max: 0.5,
                    ..RunOptions::default()
                },
            ),
            (
                "duration",
                "0.0005",
                RunOptions {
                    duration: 0.0005,
                    ..RunOptions::default()
                },
            ),
            (
                "record_every",
                "0",
                RunOptions {
                    record_every: 0,
                    ..RunOptions::default()
                },
            ),
            (
                "summary_window",
                "[2, 1]",
                RunOptions {
                    summary_window: Some((2.0, 1.0)),
                    ..RunOptions::default()
                },
            ),
            (
                "command_delay",
                "200000",
                RunOptions {
                    command_delay: 200_000,
                    ..RunOptions::default()
                },
            ),
        ];
        for (name, value, o) in bad {
            let msg = o.validate().unwrap_err().to_string();
            assert!(msg.contains(name) && msg.contains(value), "{name}: {msg}");
        }
        assert!(RunOptions::default().validate().is_ok());
    }

    /// The substeps the options resolve to are the plant's, for either actuator and scheme.
    #[test]
    fn substeps_are_the_plants() {
        for platform in [
            Platform::default(),
            Platform::default().with_ideal_actuators(),
        ] {
            for o in [
                RunOptions::default(),
                RunOptions {
                    substeps: Some(6),
                    mechanical_substeps: Some(3),
                    ..RunOptions::default()
                },
                RunOptions {
                    motor_scheme: MotorScheme::Reference,
                    ..RunOptions::default()
                },
            ] {
                let s = o.substeps(&platform).unwrap();
                let plant = Plant::new(platform.clone(), o.clone()).unwrap();
                assert_eq!(s.per_period, plant.substeps());
            }
        }
        let o = RunOptions {
            substeps: Some(6),
            mechanical_substeps: Some(4),
            ..RunOptions::default()
        };
        let msg = o.substeps(&Platform::default()).unwrap_err().to_string();
        assert!(
            msg.contains("mechanical_substeps") && msg.contains('4'),
            "{msg}"
        );
    }
}
