"""stewart: a simulator and controller workbench for Gough–Stewart platforms.

Conventions (SI units): a pose is ``[px, py, pz, roll, pitch, yaw]`` (m, rad) with
``R = Rz(yaw) Ry(pitch) Rx(roll)``; a twist ``[v; w]`` is the velocity of the platform frame's
origin and the angular velocity, both in the base frame; joint space is the six leg lengths
``q`` and the axial leg forces ``u``.
"""

# Workspace: pose checks, maps, travel ranges (stewart.workspace).
# Hardware-in-the-loop serving: stewart.hil.Server, stewart.hil.Client.
# Kinematic calibration: stewart.calibration (docs/calibration.md).
# Identification of inertial, drive and friction parameters: stewart.identification.
from stewart import (
    calibration,  # noqa: E402
    hil,  # noqa: E402
    identification,  # noqa: E402
    workspace,  # noqa: E402
)
from stewart._core import (
    DEFAULT_CONTROL_PERIOD,
    DEFAULT_CONTROL_RATE,
    DEFAULT_CURRENT_BANDWIDTH,
    DEFAULT_FK_MAX_ITERATIONS,
    DEFAULT_FK_TOLERANCE,
    DEFAULT_HIL_BRAKE_RAMP,
    DEFAULT_HIL_BRAKE_TIME_CONSTANT,
    DEFAULT_HIL_BUSY_POLL,
    DEFAULT_KAPPA_CHECK_EVERY,
    DEFAULT_KAPPA_MAX,
    DEFAULT_MAX_SUBSTEPS,
    DEFAULT_SUBSTEPS_DC_MOTOR,
    DEFAULT_SUBSTEPS_IDEAL,
    Controller,
    Disturbance,
    JointReference,
    Measurement,
    Plant,
    PlantState,
    PlantVector,
    Platform,
    RunOptions,
    Sensors,
    TaskVector,
    Trajectory,
    __version__,
    angular_velocity_to_euler_rates,
    euler_angles,
    euler_rates_to_angular_velocity,
    rotation_matrix,
)
from stewart.errors import (
    CalibrationError,
    ConvergenceError,
    InputError,
    ParameterError,
    ParameterWarning,
    RecordTooLargeError,
    SimulationError,
    SingularityError,
    StewartError,
    StewartWarning,
    UnobservableError,
    UnreachablePoseError,
)
from stewart.events import Event
from stewart.linearize import LinearModel, Mode, linearize, static_stiffness
from stewart.results import Recorder, SimulationResult, load
from stewart.simulation import simulate

# isort: split
# Batches and sweeps (docs/batch.md).
from stewart.batch import Case, simulate_batch
from stewart.sweep import sweep, sweep_stats

# isort: split
# Scenarios (docs/scenarios.md): `stewart.scenarios.load_scenario` with `import stewart` alone.
from stewart import scenarios  # noqa: E402

# isort: split
# The figures (stewart.figures) fill the table of drawings behind `SimulationResult.plot` and
# `SimulationResult.to_rerun`; matplotlib and rerun are imported only when drawing.
import stewart.figures  # noqa: E402, F401

# `stewart.sweep` is the function; the module's names are its attributes too, so the
# documented `stewart.sweep.uniform(lo, hi)` works beside `stewart.sweep(...)`.
import sys as _sys  # noqa: E402  # isort: skip

for _name in _sys.modules["stewart.sweep"].__all__:
    if _name != "sweep":
        setattr(sweep, _name, getattr(_sys.modules["stewart.sweep"], _name))
del _name, _sys

__all__ = [
    "Case",
    "RecordTooLargeError",
    "simulate_batch",
    "sweep",
    "sweep_stats",
    "DEFAULT_CONTROL_PERIOD",
    "DEFAULT_CONTROL_RATE",
    "DEFAULT_CURRENT_BANDWIDTH",
    "DEFAULT_FK_MAX_ITERATIONS",
    "DEFAULT_FK_TOLERANCE",
    "DEFAULT_HIL_BUSY_POLL",
    "DEFAULT_HIL_BRAKE_TIME_CONSTANT",
    "DEFAULT_HIL_BRAKE_RAMP",
    "DEFAULT_KAPPA_CHECK_EVERY",
    "DEFAULT_KAPPA_MAX",
    "DEFAULT_MAX_SUBSTEPS",
    "DEFAULT_SUBSTEPS_DC_MOTOR",
    "DEFAULT_SUBSTEPS_IDEAL",
    "CalibrationError",
    "ConvergenceError",
    "Controller",
    "Disturbance",
    "Event",
    "InputError",
    "JointReference",
    "LinearModel",
    "Measurement",
    "Mode",
    "ParameterError",
    "ParameterWarning",
    "Plant",
    "PlantState",
    "PlantVector",
    "Platform",
    "Recorder",
    "RunOptions",
    "Sensors",
    "SimulationError",
    "SimulationResult",
    "SingularityError",
    "StewartError",
    "StewartWarning",
    "TaskVector",
    "Trajectory",
    "UnobservableError",
    "UnreachablePoseError",
    "__version__",
    "angular_velocity_to_euler_rates",
    "euler_angles",
    "euler_rates_to_angular_velocity",
    "linearize",
    "load",
    "rotation_matrix",
    "simulate",
    "static_stiffness",
    "workspace",
    "hil",
    "calibration",
    "scenarios",
    "identification",
]
