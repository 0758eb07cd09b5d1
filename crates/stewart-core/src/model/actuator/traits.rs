//! The traits an actuator implements: [`ActuatorModel`], what it contributes to the plant,
//! the laws, the linear model, the run summary and the HIL protocol, and [`Parameters`], how
//! it is read from its parameter table. Below the actuators, above their data and the drive.

use nalgebra::{DMatrix, Vector6};

use super::drive::Drive;
use super::types::{CommandKind, Electrical, LinearBlock, Table};
use crate::error::Result;
use crate::pose::Legs;

/// What an actuator contributes to the plant, the laws and the tools around them.
pub trait ActuatorModel {
    /// Its name as parameter files, bindings, outputs and errors give it.
    fn name(&self) -> &'static str;
    /// RK4 substeps per control period a plant takes by default (its states' stiffness).
    fn default_substeps(&self) -> usize;
    /// The axial force on each leg (N): its own (from its states `current`) plus `external`
    /// (the held command of a force actuator, disturbances).
    fn applied_force(&self, current: &Vector6<f64>, external: &Vector6<f64>) -> Vector6<f64>;
    /// The drive that turns commands of `kind` into its inputs, with a current loop of
    /// bandwidth `bandwidth` (rad/s) where it has one; refuses a kind it cannot take.
    fn drive(&self, kind: CommandKind, bandwidth: f64) -> Result<Drive>;
    /// Checks its parameters (named by their file keys).
    fn validate(&self) -> Result<()>;
    /// Its keys in the parameter file's `[actuator]` table (without `kind`).
    fn table(&self) -> Table;
    /// The HIL protocol's code of this actuator in the welcome packet (docs/hil.md).
    fn wire_code(&self) -> u16;

    // The rest describe an actuator's own dynamics; the defaults are those of an actuator
    // without any (no states, no reflected inertia or damping, no stored energy).

    /// Whether it has states of its own (the armature currents), integrated with the mechanics.
    #[inline]
    fn has_states(&self) -> bool {
        false
    }
    /// Inertia reflected to each leg, `J_r` (kg); the laws and the mechanics add `J_r I` to `M_q`.
    #[inline]
    fn reflected_inertia(&self) -> f64 {
        0.0
    }
    /// Damping reflected to each leg, `b_r` (N·s/m).
    #[inline]
    fn reflected_damping(&self) -> f64 {
        0.0
    }
    /// The derivative of its states under the held `voltage` (its input), the legs at the
    /// state being `legs` moving with `twist`.
    #[inline]
    fn state_rate(
        &self,
        voltage: &Vector6<f64>,
        current: &Vector6<f64>,
        legs: &Legs,
        twist: &Vector6<f64>,
    ) -> Vector6<f64> {
        self.state_rate_at(voltage, current, &legs.rates(twist))
    }
    /// [`ActuatorModel::state_rate`] from the leg rates `q̇ = J t` already computed.
    #[inline]
    fn state_rate_at(
        &self,
        _voltage: &Vector6<f64>,
        _current: &Vector6<f64>,
        _leg_rates: &Vector6<f64>,
    ) -> Vector6<f64> {
        Vector6::zeros()
    }
    /// The energy it stores (J): rotor kinetic `½ J_r |q̇|²` and inductors `½ L_a |i|²`.
    #[inline]
    fn stored_energy(&self, _legs: &Legs, _twist: &Vector6<f64>, _current: &Vector6<f64>) -> f64 {
        0.0
    }
    /// The states that hold the leg forces `force` at rest (the DC motor's `F / (N k_T)`).
    fn holding_state(&self, _force: &Vector6<f64>) -> Vector6<f64> {
        Vector6::zeros()
    }
    /// The command of `kind` that holds the leg forces `force` at rest (the force itself, the
    /// currents that make it, or their voltages `R_a i`).
    fn holding_command(&self, _kind: CommandKind, force: &Vector6<f64>) -> Vector6<f64> {
        *force
    }
    /// The largest meaningful magnitude of a command of `kind` (a HIL server's default
    /// command limit): infinite for a force actuator; the supply voltage, the stall current
    /// `V_max/R_a` or its force with DC motors.
    fn command_limit(&self, _kind: CommandKind) -> f64 {
        f64::INFINITY
    }
    /// The limits a run's summary counts saturation against: `(voltage, current)`.
    fn summary_limits(&self) -> (Option<f64>, Option<f64>) {
        (None, None)
    }
    /// The actuators' block of the linear model at the operating forces `force` and leg
    /// rates `leg_rates`: driven by `voltage` (the actuator's raw input, where it has one) or
    /// through its drive with a current loop of bandwidth `bandwidth` (rad/s).
    fn linear_block(
        &self,
        force: &Vector6<f64>,
        leg_rates: &Vector6<f64>,
        voltage: bool,
        bandwidth: f64,
    ) -> Result<LinearBlock>;
    /// One control period of `substeps` drive substeps `h` of the linear plant with the drive
    /// in the loop, from `(Φ, Γ)` of one substep of the [`ActuatorModel::linear_block`] driven
    /// by `voltage` (inputs voltage, disturbance, wrench) and its leg-rate rows `c_qd`:
    /// `(F, G_command, G_disturbance, G_wrench)`; `None` when the drive has no discrete state
    /// of its own (the period is then the zero-order hold of the continuous model).
    #[allow(clippy::too_many_arguments)]
    fn drive_period(
        &self,
        _phi: &DMatrix<f64>,
        _gamma: &DMatrix<f64>,
        _c_qd: &DMatrix<f64>,
        _h: f64,
        _substeps: usize,
        _bandwidth: f64,
    ) -> Option<Result<[DMatrix<f64>; 4]>> {
        None
    }
    /// Takes the reflected inertia `j_r` (kg) and, of the total viscous damping `viscous`
    /// (N·s/m) of an identified leg, the share it carries (its reflected damping, at most
    /// `viscous`); returns the legs' share. Refuses, with the reason, a `j_r` it cannot have
    /// (without a rotor: any but 0).
    fn set_reflected(&mut self, j_r: f64, viscous: f64) -> std::result::Result<f64, String> {
        if j_r != 0.0 {
            return Err(format!(
                "{j_r} kg: the platform has {} actuators (no rotor)",
                self.name()
            ));
        }
        Ok(viscous)
    }
    /// The data of an exact electrical solution for the multirate scheme, if it has one.
    fn electrical(&self) -> Option<Electrical> {
        None
    }
}

/// How an actuator is read from its parameter table.
pub trait Parameters: Sized {
    /// Its parameters where the table gives none.
    fn defaults() -> Self;
    /// Reads `table` over [`Parameters::defaults`]; refuses unknown keys naming them.
    fn from_table(table: Table) -> Result<Self>;
}
