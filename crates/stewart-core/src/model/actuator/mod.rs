//! Actuators behind one trait, [`ActuatorModel`]: what each contributes to the plant, the
//! laws, the linear model, the run summary and the HIL protocol (docs/equations.md §3,
//! docs/plant.md). One file per actuator:
//! - [`ideal`]: the commanded axial force acts directly;
//! - [`dc_motor`]: a DC motor and ball screw per leg, its armature current as state;
//! - [`drive`]: the drive between the plant's command and the actuators' inputs, with the
//!   DC motor's PI current loop.
//!
//! [`Actuator`], the platform's parameter, is the list of actuators made by
//! `register_actuators!`: one line per actuator names its variant, its type and its kinds in
//! the parameter file. The macro writes the enum and its [`ActuatorModel`] impl, one `match`
//! per method, so the plant's inner loop pays no indirection. Nothing outside this module
//! matches on the variants: code asks the trait.
//!
//! # Adding an actuator
//! A new file here with a type implementing [`ActuatorModel`] (its states' rate, the force it
//! applies, its drive, its parameter table, ...) and one line in the registration below. The
//! plant integrates any actuator with states by full RK4 (`MotorScheme::Reference` is chosen
//! for it); the multirate scheme is for actuators that give [`ActuatorModel::electrical`].
//! `test_first_order_lag.rs` (built with the tests only) is such an actuator: a force lag
//! `τ u̇ = u* − u`, driven in closed loop by the tests in that file.

pub mod dc_motor;
pub mod drive;
pub mod ideal;
pub mod motor;
#[cfg(test)]
mod test_first_order_lag;
pub mod traits;
pub mod types;

pub use drive::{CurrentLoop, Drive, DEFAULT_CURRENT_BANDWIDTH};
pub use ideal::IdealActuator;
pub use motor::DcMotorParams;
pub use traits::{ActuatorModel, Parameters};
pub use types::{CommandKind, Electrical, LinearBlock, Table, TableValue};

use nalgebra::{DMatrix, Vector6};

use crate::error::{Error, Result};
use crate::pose::Legs;

/// Defines [`Actuator`] from one line per actuator, `Variant(Type) = ["kind", "alias", ...]`
/// (the first kind is its name; aliases are still read from parameter files), and its
/// [`ActuatorModel`] impl and parameter-table reading by one `match` per method.
macro_rules! register_actuators {
    ($($(#[$m:meta])* $variant:ident($ty:ty) = [$($kind:literal),+];)+) => {
        /// What drives the legs: one of the registered actuators (module docs).
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum Actuator {
            $($(#[$m])* #[doc = concat!("Kind `", stringify!($($kind),+), "`.")] $variant($ty),)+
        }

        impl Actuator {
            /// The actuator of `kind` with the parameters of `table` (missing keys take the
            /// defaults of [`Parameters::defaults`]).
            pub fn from_table(kind: &str, table: Table) -> Result<Actuator> {
                $($(#[$m])*
                if [$($kind),+].contains(&kind) {
                    return <$ty as Parameters>::from_table(table).map(Actuator::$variant);
                })+
                Err(Error::parameter(
                    "actuator.kind",
                    format!("unknown kind {kind:?}; expected one of {:?}", Actuator::NAMES),
                ))
            }

            /// The name of the kind `kind` (itself, or the name an alias stands for).
            pub fn canonical(kind: &str) -> Option<&'static str> {
                $($(#[$m])*
                if [$($kind),+].contains(&kind) {
                    return Some([$($kind),+][0]);
                })+
                None
            }

            /// Every actuator's name.
            pub const NAMES: &'static [&'static str] = &[$($(#[$m])* [$($kind),+][0],)+];
        }

        impl ActuatorModel for Actuator {
            fn name(&self) -> &'static str {
                match self { $($(#[$m])* Actuator::$variant(a) => a.name(),)+ }
            }
            #[inline]
            fn has_states(&self) -> bool {
                match self { $($(#[$m])* Actuator::$variant(a) => a.has_states(),)+ }
            }
            fn default_substeps(&self) -> usize {
                match self { $($(#[$m])* Actuator::$variant(a) => a.default_substeps(),)+ }
            }
            #[inline]
            fn reflected_inertia(&self) -> f64 {
                match self { $($(#[$m])* Actuator::$variant(a) => ActuatorModel::reflected_inertia(a),)+ }
            }
            #[inline]
            fn reflected_damping(&self) -> f64 {
                match self { $($(#[$m])* Actuator::$variant(a) => ActuatorModel::reflected_damping(a),)+ }
            }
            #[inline]
            fn applied_force(&self, current: &Vector6<f64>, external: &Vector6<f64>) -> Vector6<f64> {
                match self { $($(#[$m])* Actuator::$variant(a) => a.applied_force(current, external),)+ }
            }
            #[inline]
            fn state_rate(
                &self,
                voltage: &Vector6<f64>,
                current: &Vector6<f64>,
                legs: &Legs,
                twist: &Vector6<f64>,
            ) -> Vector6<f64> {
                match self { $($(#[$m])* Actuator::$variant(a) => a.state_rate(voltage, current, legs, twist),)+ }
            }
            #[inline]
            fn state_rate_at(
                &self,
                voltage: &Vector6<f64>,
                current: &Vector6<f64>,
                leg_rates: &Vector6<f64>,
            ) -> Vector6<f64> {
                match self { $($(#[$m])* Actuator::$variant(a) => a.state_rate_at(voltage, current, leg_rates),)+ }
            }
            #[inline]
            fn stored_energy(&self, legs: &Legs, twist: &Vector6<f64>, current: &Vector6<f64>) -> f64 {
                match self { $($(#[$m])* Actuator::$variant(a) => a.stored_energy(legs, twist, current),)+ }
            }
            fn holding_state(&self, force: &Vector6<f64>) -> Vector6<f64> {
                match self { $($(#[$m])* Actuator::$variant(a) => a.holding_state(force),)+ }
            }
            fn holding_command(&self, kind: CommandKind, force: &Vector6<f64>) -> Vector6<f64> {
                match self { $($(#[$m])* Actuator::$variant(a) => a.holding_command(kind, force),)+ }
            }
            fn command_limit(&self, kind: CommandKind) -> f64 {
                match self { $($(#[$m])* Actuator::$variant(a) => a.command_limit(kind),)+ }
            }
            fn summary_limits(&self) -> (Option<f64>, Option<f64>) {
                match self { $($(#[$m])* Actuator::$variant(a) => a.summary_limits(),)+ }
            }
            fn linear_block(
                &self,
                force: &Vector6<f64>,
                leg_rates: &Vector6<f64>,
                voltage: bool,
                bandwidth: f64,
            ) -> Result<LinearBlock> {
                match self { $($(#[$m])* Actuator::$variant(a) => a.linear_block(force, leg_rates, voltage, bandwidth),)+ }
            }
            fn drive_period(
                &self,
                phi: &DMatrix<f64>,
                gamma: &DMatrix<f64>,
                c_qd: &DMatrix<f64>,
                h: f64,
                substeps: usize,
                bandwidth: f64,
            ) -> Option<Result<[DMatrix<f64>; 4]>> {
                match self { $($(#[$m])* Actuator::$variant(a) => a.drive_period(phi, gamma, c_qd, h, substeps, bandwidth),)+ }
            }
            fn set_reflected(&mut self, j_r: f64, viscous: f64) -> std::result::Result<f64, String> {
                match self { $($(#[$m])* Actuator::$variant(a) => a.set_reflected(j_r, viscous),)+ }
            }
            fn electrical(&self) -> Option<Electrical> {
                match self { $($(#[$m])* Actuator::$variant(a) => a.electrical(),)+ }
            }
            fn drive(&self, kind: CommandKind, bandwidth: f64) -> Result<Drive> {
                match self { $($(#[$m])* Actuator::$variant(a) => a.drive(kind, bandwidth),)+ }
            }
            fn validate(&self) -> Result<()> {
                match self { $($(#[$m])* Actuator::$variant(a) => a.validate(),)+ }
            }
            fn table(&self) -> Table {
                match self { $($(#[$m])* Actuator::$variant(a) => a.table(),)+ }
            }
            fn wire_code(&self) -> u16 {
                match self { $($(#[$m])* Actuator::$variant(a) => a.wire_code(),)+ }
            }
        }
    };
}

// The registration: one line per actuator.
register_actuators! {
    Ideal(IdealActuator) = ["ideal"];
    DcMotor(DcMotorParams) = ["dc_motor_ball_screw", "dc_motor"];
    #[cfg(test)] FirstOrderLag(test_first_order_lag::FirstOrderLag) = ["first_order_lag"];
}

impl Default for Actuator {
    /// The default platform's actuators: DC motors and ball screws of
    /// [`Parameters::defaults`].
    fn default() -> Self {
        Actuator::DcMotor(DcMotorParams::defaults())
    }
}

impl Actuator {
    /// Ideal force actuators.
    pub const IDEAL: Actuator = Actuator::Ideal(IdealActuator);

    /// The DC motors' parameters, if these are DC motors.
    pub fn dc_motor(&self) -> Option<&DcMotorParams> {
        match self {
            Actuator::DcMotor(m) => Some(m),
            _ => None,
        }
    }
}
