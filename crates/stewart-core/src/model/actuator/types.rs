//! The data an actuator exchanges with the plant and the tools around it: what a command
//! means ([`CommandKind`]), its parameter table ([`Table`]), its block of a linear model
//! ([`LinearBlock`]) and the electrical data of the multirate scheme ([`Electrical`]). It
//! imports nothing else of the actuator module.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, Vector6};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// What the plant's command means, chosen when the plant is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CommandKind {
    /// Leg forces (N). Ideal actuators apply them; DC motors track them through the plant's
    /// own current loop (`i* = F*/(N k_T)`), as a drive with a current loop would. The default.
    #[default]
    Force,
    /// Armature current references (A), tracked by the plant's current loop. DC motors only.
    Current,
    /// Raw armature voltages (V), clamped to `±V_max`. DC motors only.
    Voltage,
}

/// A value of an actuator's table in the parameter file: a number, or anything else (refused
/// by the actuator, naming its key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TableValue {
    /// A number.
    Number(f64),
    /// Anything else.
    Other(serde_json::Value),
}

/// The keys of an `[actuator]` table other than `kind`, for the actuator to read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    keys: BTreeMap<String, TableValue>,
}

impl Table {
    /// A table of the given values.
    pub fn new(keys: BTreeMap<String, TableValue>) -> Self {
        Table { keys }
    }
    /// Whether it has no key.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }
    /// Takes the number under `key` (`None` when absent); refuses a value that is not a number.
    pub fn take(&mut self, key: &str) -> Result<Option<f64>> {
        match self.keys.remove(key) {
            None => Ok(None),
            Some(TableValue::Number(x)) => Ok(Some(x)),
            Some(TableValue::Other(v)) => Err(Error::parameter(
                format!("actuator.{key}"),
                format!("expected a number, got {v}"),
            )),
        }
    }
    /// Refuses any key not taken, naming it and the keys `known` of the actuator `kind`.
    pub fn finish(self, kind: &str, known: &[&str]) -> Result<()> {
        match self.keys.keys().next() {
            None => Ok(()),
            Some(k) if known.is_empty() => Err(Error::parameter(
                format!("actuator.{k}"),
                format!("unknown key: an actuator of kind {kind:?} takes no parameters"),
            )),
            Some(k) => Err(Error::parameter(
                format!("actuator.{k}"),
                format!(
                    "unknown key for kind {kind:?}; expected one of kind, {}",
                    known.join(", ")
                ),
            )),
        }
    }
    /// The values, for writing a parameter file.
    pub fn into_keys(self) -> BTreeMap<String, TableValue> {
        self.keys
    }
    /// Writes `value` under `key` (an actuator's [`ActuatorModel::table`](super::ActuatorModel::table)).
    pub fn put(&mut self, key: &str, value: f64) {
        self.keys.insert(key.to_string(), TableValue::Number(value));
    }
}

/// The actuators' block of a linear model (docs/linearization.md): `k` states `δx_a` of their
/// own, the axial force `δF = F_x δx_a + F_u δu` they add to the mechanics, and
/// `δẋ_a = X_L δL̇ + X_a δx_a + X_u δu` (`δL̇` the leg rates' deviation).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearBlock {
    /// What the command is: `"force"`, `"voltage"` or `"current"` (the drive's reference).
    pub command: &'static str,
    /// Leg force per unit of command at rest (`N k_T` for a current reference, 1 for a force).
    pub force_per_command: f64,
    /// `F_x` (6 × k).
    pub force_of_states: DMatrix<f64>,
    /// `F_u` (6 × 6): the identity when the command is the force itself, zero otherwise.
    pub force_of_command: DMatrix<f64>,
    /// `X_L` (k × 6).
    pub rate_of_leg_rates: DMatrix<f64>,
    /// `X_a` (k × k).
    pub rate_of_states: DMatrix<f64>,
    /// `X_u` (k × 6).
    pub rate_of_command: DMatrix<f64>,
    /// The operating point's currents (A), zero without any.
    pub current: Vector6<f64>,
    /// The operating point's voltages (V), zero without any.
    pub voltage: Vector6<f64>,
}

impl LinearBlock {
    /// The block of an actuator without states whose command is the force: `δF = δu`.
    pub fn direct() -> Self {
        Self::empty("force", 1.0, 0, DMatrix::identity(6, 6))
    }
    /// A block of `k` states, all maps zero but `F_u`.
    pub fn empty(
        command: &'static str,
        force_per_command: f64,
        k: usize,
        force_of_command: DMatrix<f64>,
    ) -> Self {
        LinearBlock {
            command,
            force_per_command,
            force_of_states: DMatrix::zeros(6, k),
            force_of_command,
            rate_of_leg_rates: DMatrix::zeros(k, 6),
            rate_of_states: DMatrix::zeros(k, k),
            rate_of_command: DMatrix::zeros(k, 6),
            current: Vector6::zeros(),
            voltage: Vector6::zeros(),
        }
    }
    /// Its number of states `k`.
    pub fn states(&self) -> usize {
        self.rate_of_states.nrows()
    }
}

/// The DC motor's electrical data the multirate scheme solves exactly (dynamics.md §6):
/// `L_a di/dt = V − R_a i − k_e L̇`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Electrical {
    /// `R_a` (Ω).
    pub resistance: f64,
    /// `L_a` (H).
    pub inductance: f64,
    /// `k_e = k_b N` (V·s/m).
    pub emf: f64,
}
