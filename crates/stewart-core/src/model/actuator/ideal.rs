//! The ideal force actuator: the commanded axial force acts directly; no states.

use nalgebra::Vector6;

use super::drive::Drive;
use super::traits::{ActuatorModel, Parameters};
use super::types::{CommandKind, LinearBlock, Table};
use crate::error::{Error, Result};

/// The ideal actuator: the commanded axial force acts directly; no states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IdealActuator;

impl ActuatorModel for IdealActuator {
    fn name(&self) -> &'static str {
        "ideal"
    }
    fn default_substeps(&self) -> usize {
        crate::defaults::SUBSTEPS_IDEAL
    }
    #[inline]
    fn applied_force(&self, _current: &Vector6<f64>, external: &Vector6<f64>) -> Vector6<f64> {
        *external
    }
    fn drive(&self, kind: CommandKind, _bandwidth: f64) -> Result<Drive> {
        match kind {
            CommandKind::Force => Ok(Drive::Direct),
            kind => Err(Error::input(
                "command",
                format!("{kind:?} commands need DC-motor actuators; this platform has ideal ones"),
            )),
        }
    }
    fn validate(&self) -> Result<()> {
        Ok(())
    }
    fn table(&self) -> Table {
        Table::default()
    }
    fn wire_code(&self) -> u16 {
        0
    }
    fn linear_block(
        &self,
        _force: &Vector6<f64>,
        _leg_rates: &Vector6<f64>,
        _voltage: bool,
        _bandwidth: f64,
    ) -> Result<LinearBlock> {
        Ok(LinearBlock::direct())
    }
}

impl Parameters for IdealActuator {
    fn defaults() -> Self {
        IdealActuator
    }
    fn from_table(table: Table) -> Result<Self> {
        if !table.is_empty() {
            return Err(Error::parameter(
                "actuator",
                "an ideal actuator takes no motor parameters",
            ));
        }
        Ok(IdealActuator)
    }
}
