"""stewart: a simulator and controller workbench for Gough–Stewart platforms.

Conventions (SI units): a pose is ``[px, py, pz, roll, pitch, yaw]`` (m, rad) with
``R = Rz(yaw) Ry(pitch) Rx(roll)``; a twist ``[v; w]`` is the velocity of the platform frame's
origin and the angular velocity, both in the base frame; joint space is the six leg lengths
``q`` and the axial leg forces ``u``.
"""

from stewart._core import (
    Controller,
    Disturbance,
    JointReference,
    Measurement,
    Plant,
    PlantState,
    Platform,
    Sensors,
    Trajectory,
    __version__,
    angular_velocity_to_euler_rates,
    euler_angles,
    euler_rates_to_angular_velocity,
    rotation_matrix,
)
from stewart.errors import (
    ConvergenceError,
    InputError,
    ParameterError,
    RecordTooLargeError,
    SimulationError,
    SingularityError,
    StewartError,
    UnreachablePoseError,
)
from stewart.results import SimulationResult, load
from stewart.simulation import simulate

# isort: split
# Batches and sweeps (docs/batch.md).
from stewart.batch import Case, simulate_batch
from stewart.sweep import sweep, sweep_stats

__all__ = [
    "Case",
    "RecordTooLargeError",
    "simulate_batch",
    "sweep",
    "sweep_stats",
    "ConvergenceError",
    "Controller",
    "Disturbance",
    "InputError",
    "JointReference",
    "Measurement",
    "ParameterError",
    "Plant",
    "PlantState",
    "Platform",
    "Sensors",
    "SimulationError",
    "SimulationResult",
    "SingularityError",
    "StewartError",
    "Trajectory",
    "UnreachablePoseError",
    "__version__",
    "angular_velocity_to_euler_rates",
    "euler_angles",
    "euler_rates_to_angular_velocity",
    "load",
    "rotation_matrix",
    "simulate",
]
