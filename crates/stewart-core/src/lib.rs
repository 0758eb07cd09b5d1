//! Kinematics, dynamics, actuators, controllers and the fixed-step loop of a Gough–Stewart
//! (hexapod) platform with massive U-P-S legs.
//!
//! Conventions (SI units): pose `[px, py, pz, roll, pitch, yaw]` with `R = Rz Ry Rx`; twist
//! `[v; w]` with both in the base frame; joint space `q = [L1..L6]`, leg forces `u`.

// The layers, each using only those above it in this list (ARCHITECTURE.md).
#[macro_use]
pub mod numerics;

pub mod defaults;
pub mod error;

pub mod model;

pub mod control;

pub mod simulation;

pub mod analysis;

#[cfg(test)]
mod test_states;

// Every module under its short name as well, so that `stewart_core::platform` and
// `crate::platform` keep naming the same item as `model::platform`.
pub(crate) use numerics::reduce;
pub use numerics::{lu6, rotation};

pub use model::{
    actuator, dynamics, friction, kinematics, limits, parameters, perturb, platform, pose,
    regressor,
};

pub use control::{adaptive, controller, open_loop, trajectory};

pub use simulation::plant::options;
pub use simulation::{batch, learning, plant, record, simulator, vector};

pub use analysis::{cueing, hil, linearize, workspace};

pub use actuator::{ActuatorModel, CurrentLoop, Drive, IdealActuator, Parameters};
pub use adaptive::AdaptiveSlotineLi;
pub use control::feedback::{ComputedTorque, PdGravity, PdPlus, SlotineLi};
pub use controller::{ControlInput, Controller};
pub use dynamics::{Energy, JointDynamics, PoseDynamics};
pub use error::{Error, FkFailure, Result};
pub use kinematics::{FkOptions, FkSolution, FkStatus, Legs, Pose, StrokeViolation};
pub use options::{RecordMode, RunOptions, Substeps};
pub use plant::{
    CommandKind, Disturbance, Event, Integrator, Measurement, MotorScheme, Plant, PlantState,
    SensorOptions,
};
pub use platform::{Actuator, DcMotorParams, LegParams, Platform};
pub use simulator::{control_step, control_with, simulate, RunStatus, SimResult};
// Recording options, summary metrics and batches.
pub use batch::{run_batch, BatchControl, Case, CaseOutcome};
pub use record::Summary as RunSummary;
pub use simulator::check_run_options;
pub use trajectory::{
    HermiteTrajectory, JointReference, PoseSample, SampledTrajectory, TaskReference, Trajectory,
};
// Payload, perturbed platforms, dry friction and end stops (realism of the plant).
pub use friction::{DryFriction, EndStop};
pub use parameters::{Design, ParameterWarning};
pub use perturb::{Distribution, Perturbation, PerturbationSpec, Spread};
// The dynamics linear in a parameter vector (identification, adaptive laws).
pub use regressor::{BaseParameters, ParameterInfo, Regressor, Sharing};
pub use workspace::{Checker, Limit, Limits, PoseCheck, Summary};
// The controller's own model, sensor timing and end-stop contacts.
pub use open_loop::OpenLoop;
// Many plants in lockstep and the learning tasks on them.
pub use learning::{Task, TaskOutputs, TaskVector};
// The registries of laws and trajectory kinds.
pub use control::registry::{
    self, AnyLaw, Law, LawEntry, Param, ParamDefault, Shape, TrajectoryKind,
};
pub use control::{build_trajectory, law_entry, restore_law, trajectory_kind, LAWS, TRAJECTORIES};
pub use plant::{Contact, RateSource};
pub use vector::{Member, PlantVector, Status};
