//! Kinematics, dynamics, actuators, controllers and the fixed-step loop of a Gough–Stewart
//! (hexapod) platform with massive U-P-S legs.
//!
//! Conventions (SI units): pose `[px, py, pz, roll, pitch, yaw]` with `R = Rz Ry Rx`; twist
//! `[v; w]` with both in the base frame; joint space `q = [L1..L6]`, leg forces `u`.

#[macro_use]
mod dispatch;

pub mod actuator;
pub mod batch;
pub mod controller;
pub mod defaults;
pub mod dynamics;
pub mod error;
pub mod friction;
// Hardware-in-the-loop server (UDP).
pub mod hil;
pub mod kinematics;
pub mod lu6;
// Linearization (docs/linearization.md).
pub mod linearize;
// Open-loop forces from a table (docs/plant.md).
pub mod open_loop;
pub mod perturb;
pub mod plant;
pub mod platform;
pub mod record;
mod reduce;
pub mod rotation;
pub mod simulator;
#[cfg(test)]
mod test_states;
pub mod trajectory;
pub mod workspace;

pub use actuator::{ActuatorModel, CurrentLoop, Drive, IdealActuator};
pub use controller::{ComputedTorque, ControlInput, Controller, PdGravity, PdPlus, SlotineLi};
pub use dynamics::{Energy, JointDynamics, PoseDynamics};
pub use error::{Error, FkFailure, Result};
pub use kinematics::{FkOptions, FkSolution, FkStatus, Legs, Pose, StrokeViolation};
pub use plant::{
    CommandKind, Disturbance, Event, Integrator, Measurement, MotorScheme, Plant, PlantOptions,
    PlantState, SensorOptions,
};
pub use platform::{Actuator, DcMotorParams, LegParams, Platform};
pub use simulator::{control_step, control_with, simulate, RunStatus, SimOptions, SimResult};
// Recording options, summary metrics and batches.
pub use batch::{run_batch, BatchControl, Case, CaseOutcome};
pub use record::{RecordMode, RecordOptions, Summary as RunSummary};
pub use simulator::{check_run, simulate_recorded};
pub use trajectory::{
    HermiteTrajectory, JointReference, PoseSample, SampledTrajectory, TaskReference, Trajectory,
};
// Payload, perturbed platforms, dry friction and end stops (realism of the plant).
pub use friction::{DryFriction, EndStop};
pub use perturb::{Distribution, Perturbation, PerturbationSpec, Spread};
pub use platform::{Design, ParameterWarning};
pub use workspace::{Checker, Limit, Limits, PoseCheck, Summary};
// The controller's own model, sensor timing and end-stop contacts.
pub use open_loop::OpenLoop;
pub use plant::{Contact, RateSource};
