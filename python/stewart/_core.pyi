"""Type stubs for the compiled extension ``stewart._core``.

Conventions (SI units): a pose is ``[px, py, pz, roll, pitch, yaw]`` (m, rad) with
``R = Rz(yaw) Ry(pitch) Rx(roll)``; a twist ``[v; w]`` is the velocity of the platform frame's
origin and the angular velocity, both in the base frame. Methods taking a pose accept shape
``(6,)`` for one result or ``(N, 6)`` for N, unless documented as single-state.
"""

import os
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stewart.events import Event

# Named defaults of the core (one definition for Rust and Python).
#: Limit of the scaled condition number κ (checks, forward kinematics, the plant's event).
DEFAULT_KAPPA_MAX: float
#: Control rate (Hz) and period (s).
DEFAULT_CONTROL_RATE: float
DEFAULT_CONTROL_PERIOD: float
#: RK4 substeps per control period by default: ideal actuators, DC motors; the largest allowed.
DEFAULT_SUBSTEPS_IDEAL: int
DEFAULT_SUBSTEPS_DC_MOTOR: int
DEFAULT_MAX_SUBSTEPS: int
#: Ticks between checks of the condition number.
DEFAULT_KAPPA_CHECK_EVERY: int
#: Current-loop bandwidth of the DC-motor drive (rad/s): 2π·300 Hz.
DEFAULT_CURRENT_BANDWIDTH: float
#: Forward kinematics: residual tolerance (m) and iteration limit.
DEFAULT_FK_TOLERANCE: float
DEFAULT_FK_MAX_ITERATIONS: int
#: HIL lockstep: how long (s) the server and the clients spin on the socket before blocking.
DEFAULT_HIL_BUSY_POLL: float
#: HIL watchdog's brake: the time constant (s) of its leg-rate damping and its ramp (s).
DEFAULT_HIL_BRAKE_TIME_CONSTANT: float
DEFAULT_HIL_BRAKE_RAMP: float

__all__ = [
    "__version__",
    "_ping",
    "Platform",
    "Trajectory",
    "JointReference",
    "Controller",
    "Measurement",
    "RunOptions",
    "Plant",
    "PlantState",
    "PlantVector",
    "TaskVector",
    "Disturbance",
    "Sensors",
    "simulate",
    "rotation_matrix",
    "euler_angles",
    "euler_rates_to_angular_velocity",
    "angular_velocity_to_euler_rates",
    "DEFAULT_KAPPA_MAX",
    "DEFAULT_CONTROL_RATE",
    "DEFAULT_CONTROL_PERIOD",
    "DEFAULT_SUBSTEPS_IDEAL",
    "DEFAULT_SUBSTEPS_DC_MOTOR",
    "DEFAULT_MAX_SUBSTEPS",
    "DEFAULT_KAPPA_CHECK_EVERY",
    "DEFAULT_CURRENT_BANDWIDTH",
    "DEFAULT_FK_TOLERANCE",
    "DEFAULT_FK_MAX_ITERATIONS",
    "DEFAULT_HIL_BUSY_POLL",
    "DEFAULT_HIL_BRAKE_TIME_CONSTANT",
    "DEFAULT_HIL_BRAKE_RAMP",
    "HilServer",
    "hil_decode",
    "hil_encode",
    "hil_auto_busy_poll",
    "hil_layout",
    "hil_measurement",
    "workspace_boundaries",
    "workspace_combined",
    "workspace_dexterous",
    "workspace_grid",
    "workspace_travel",
    "workspace_volume",
    "_linearize",
    "_linearize_period",
    "_law_jacobian",
    "_zoh",
    "simulate_batch",
    "_restore",
    "Cueing",
    "cueing_defaults",
    "cueing_differentiate",
    "cueing_perceive",
    "cueing_platform_cues",
]

_Array = NDArray[np.float64]

__version__: str

def _ping() -> str:
    """Return ``"pong"``; proves the extension loaded."""

def rotation_matrix(angles: ArrayLike) -> _Array:
    """Rotation matrix ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (3×3) of ``[roll, pitch, yaw]`` (rad)."""

def euler_angles(rotation: ArrayLike) -> _Array:
    """Z-Y-X Euler angles ``[roll, pitch, yaw]`` of a 3×3 rotation matrix (pitch in [−π/2, π/2])."""

def euler_rates_to_angular_velocity(angles: ArrayLike, rates: ArrayLike) -> _Array:
    """Angular velocity ``w = E(η) η̇`` (base frame, rad/s) from Euler angles and their rates."""

def angular_velocity_to_euler_rates(angles: ArrayLike, omega: ArrayLike) -> _Array:
    """Euler-angle rates ``η̇ = E(η)⁻¹ w``; raises ``SingularityError`` at pitch ±90°."""

@final
class Platform:
    """A Stewart platform: geometry, bodies, legs, actuators and gravity (SI units)."""

    __hash__: ClassVar[None]  # type: ignore[assignment]

    # construction and the parameter file
    @staticmethod
    def default() -> Platform:
        """The built-in default platform (every value in docs/parameters.md)."""
    @staticmethod
    def from_dict(d: dict[str, Any]) -> Platform:
        """A platform from the parameter file's keys as a dict; raises ``ParameterError``."""
    @staticmethod
    def from_toml_string(text: str) -> Platform:
        """A platform from TOML text of the parameter file; raises ``ParameterError``."""
    @staticmethod
    def from_toml(path: str | os.PathLike[str]) -> Platform:
        """A platform from a TOML parameter file; raises ``ParameterError``."""
    def to_toml(self, path: str | os.PathLike[str]) -> None:
        """Writes the parameter file as TOML (every key written)."""
    def to_toml_string(self) -> str:
        """The parameter file as TOML text (every key written)."""
    def to_dict(self) -> dict[str, Any]:
        """The parameter file as a dict, exactly the schema of docs/parameters.md."""
    def with_ideal_actuators(self) -> Platform:
        """The same platform with ideal force actuators."""
    def _with_actuator_kind(self, kind: str) -> Platform:
        """This platform with the actuators of ``kind`` (``"ideal"`` or its own kind)."""
    def with_massless_legs(self) -> Platform:
        """The same platform with massless legs."""
    # payload, perturbed platforms, design builder, dry friction and end stops
    @staticmethod
    def build(
        *,
        base_radius: float = 0.10,
        platform_radius: float = 0.08,
        base_pair_angle: float | None = None,
        platform_pair_angle: float | None = None,
        home_height: float = 0.21,
        leg_length: float | None = None,
        platform_mass: float = 1.5,
        lower_mass: float = 0.3,
        upper_mass: float = 0.15,
        lower_inertia: float | None = None,
        upper_inertia: float | None = None,
        stroke: tuple[float, float] | None = None,
        actuator: str = "dc_motor_ball_screw",
    ) -> Platform:
        """A platform from the usual design parameters (radii, pair angles in rad, home height,
        masses); the defaults give ``Platform.default()``. Raises ``InputError``."""
    def with_payload(
        self, mass: float, com: ArrayLike | None = None, inertia: ArrayLike | None = None
    ) -> Platform:
        """This platform carrying a rigid payload (parallel-axis theorem); ``InputError``."""
    def perturbed(self, seed: int, spec: dict[str, Any]) -> Platform:
        """Parameters drawn around this platform's, reproducibly; see docs/realism.md."""
    def friction_forces(self, qd: ArrayLike) -> _Array:
        """Dry friction forces (N) at leg rates ``qd``, with the sign of the rates."""
    def friction_slopes(self, qd: ArrayLike) -> _Array:
        """``∂f_i/∂q̇_i`` (N·s/m) of ``friction_forces`` (the Jacobian is diagonal)."""
    def end_stop_forces(self, q: ArrayLike, qd: ArrayLike) -> _Array:
        """End-stop forces (N) at leg lengths and rates, applied like actuator forces."""
    def effective_leg_mass(self, pose: ArrayLike | None = None) -> float:
        """Smallest eigenvalue of ``M_q + J_r 1`` (kg) at a pose (default: home)."""
    def friction_substep_limit(self) -> float | None:
        """Longest explicit substep ``2 m_eff v_s / F_s`` (s); None without dry friction."""
    def check_substep(self, h: float) -> None:
        """Refuses a substep (s) beyond the dry friction's or end stops' explicit bound."""
    def end_stop_substep_limit(self) -> float | None:
        """Longest explicit substep ``2/|λ|`` of the end stops (s); None without them."""
    # the dynamics linear in θ: parameters and regressor (docs/identification.md)
    def parameters(self, sharing: str | None = None) -> _Array:
        """θ (``"shared"``: 17, ``"per_leg"``: 52); names and units from ``parameter_names``."""
    @staticmethod
    def parameter_names(sharing: str | None = None) -> list[tuple[str, str]]:
        """``(name, unit)`` of each entry of θ, in order."""
    def with_parameters(self, theta: ArrayLike, sharing: str | None = None) -> Platform:
        """This platform with θ; a non-physical θ raises ``ParameterError`` naming it."""
    def regressor(
        self,
        pose: ArrayLike,
        qdot: ArrayLike,
        v: ArrayLike,
        a: ArrayLike,
        sharing: str | None = None,
    ) -> _Array:
        """``Y`` with ``Y θ = (M_q + J_r) a + C_q(q, q̇) v + G_q + (c_v + b_r) q̇ + F_c tanh``:
        ``(6, n_θ)``, or ``(N, 6, n_θ)`` for ``(N, 6)`` arguments."""
    def regressor_at_lengths(
        self,
        q: ArrayLike,
        qdot: ArrayLike,
        v: ArrayLike,
        a: ArrayLike,
        guess: ArrayLike | None = None,
        sharing: str | None = None,
    ) -> tuple[_Array, _Array]:
        """``(Y, poses)`` at the poses of leg lengths ``q`` (warm-started forward kinematics)."""
    def model_terms(self, pose: ArrayLike, qdot: ArrayLike, v: ArrayLike, a: ArrayLike) -> _Array:
        """What ``regressor(...) @ parameters()`` equals, from the dynamics (N)."""
    def base_parameters(
        self, sharing: str | None = None, samples: int = 60, seed: int = 0
    ) -> dict[str, Any]:
        """Base parameters by pivoted QR: ``independent``, ``dependent``, ``combination``,
        ``pivots``, ``tolerance``, ``description``."""
    def __eq__(self, value: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]: ...

    # parameters
    @property
    def home_pose(self) -> _Array:
        """Home pose ``[px, py, pz, roll, pitch, yaw]`` (m, rad)."""
    @property
    def base_joints(self) -> _Array:
        """Base joint centres in B, ``(6, 3)`` m."""
    @property
    def platform_joints(self) -> _Array:
        """Platform joint centres in T, ``(6, 3)`` m."""
    @property
    def stroke(self) -> tuple[float, float]:
        """Stroke limits ``(L_min, L_max)``, m."""
    @property
    def platform_radius(self) -> float:
        """Platform radius ``ℓ`` used to scale the condition number, m."""
    @property
    def actuator_kind(self) -> str:
        """``"ideal"`` or ``"dc_motor_ball_screw"``."""
    @property
    def actuator_states(self) -> bool:
        """Whether the actuators have states of their own (the DC motors' currents)."""
    @property
    def reflected_inertia(self) -> float:
        """Rotor inertia reflected to each leg ``J_r = J_m (2π/p_s)²`` (kg); 0 if ideal."""

    # kinematics
    def inverse_kinematics(self, pose: ArrayLike) -> _Array:
        """Leg lengths (m): ``(6,)`` for a pose, ``(N, 6)`` for N poses."""
    def leg_vectors(self, pose: ArrayLike) -> _Array:
        """Leg vectors ``l_i = R p_i + P − b_i`` in B, ``(6, 3)`` m, at one pose."""
    def leg_unit_vectors(self, pose: ArrayLike) -> _Array:
        """Unit vectors ``n_i`` along the legs, base to platform, in B, ``(6, 3)``."""
    def jacobian(self, pose: ArrayLike) -> _Array:
        """``J`` (6×6) with ``dL/dt = J [v; w]``, or ``(N, 6, 6)`` at N poses."""
    def leg_rates(self, pose: ArrayLike, twist: ArrayLike) -> _Array:
        """Leg rates ``dL/dt = J t`` (m/s)."""
    def leg_accelerations(self, pose: ArrayLike, twist: ArrayLike, accel: ArrayLike) -> _Array:
        """Leg accelerations ``L̈ = J ṫ + J̇ t`` (m/s²)."""
    def forward_kinematics(
        self,
        lengths: ArrayLike,
        guess: ArrayLike | None = None,
        tolerance: float | None = None,
        max_iterations: int | None = None,
        kappa_max: float | None = None,
        raise_on_failure: bool = True,
    ) -> tuple[_Array, bool, int, float]:
        """Newton–Raphson on SE(3): ``(pose, converged, iterations, residual)``.

        With ``raise_on_failure`` a failure raises ``ConvergenceError``; ``guess`` defaults to
        the home pose; ``None`` is ``DEFAULT_FK_TOLERANCE``, ``DEFAULT_FK_MAX_ITERATIONS``,
        ``DEFAULT_KAPPA_MAX``.
        """
    def condition_number(self, pose: ArrayLike) -> float:
        """Scaled condition number ``κ = cond₂(J D)``, ``D = diag(1, 1, 1, 1/ℓ, 1/ℓ, 1/ℓ)``."""
    def stroke_violations(self, lengths: ArrayLike) -> list[tuple[int, float, float]]:
        """Legs outside the stroke as ``(leg, length, excess)``, legs numbered 1 to 6."""
    def check_pose(self, pose: ArrayLike, kappa_max: float | None = None) -> _Array:
        """Leg lengths at a reachable, non-singular pose; raises ``UnreachablePoseError`` or
        ``SingularityError`` otherwise."""

    # workspace (stewart.workspace wraps the results)
    def check_poses(
        self,
        poses: ArrayLike,
        kappa_max: float | None = None,
        threads: int | None = None,
        max_memory: int = 2147483648,
    ) -> Any:
        """Every limit at one pose or N poses (parallel, GIL released): a
        ``stewart.workspace.PoseChecks`` of named arrays."""
    def check_trajectory(
        self,
        trajectory: Trajectory,
        duration: float,
        rate: float | None = None,
        kappa_max: float | None = None,
    ) -> Any:
        """The first crossing of any limit along a trajectory: a
        ``stewart.workspace.TrajectoryCheck``."""
    @property
    def limits(self) -> dict[str, Any]:
        """The optional limits: ``base_max_angle``, ``platform_max_angle``, ``base_axes``,
        ``platform_axes``, ``leg_radius`` (``None`` when absent)."""

    # dynamics
    def forward_dynamics(
        self,
        pose: ArrayLike,
        twist: ArrayLike,
        leg_forces: ArrayLike,
        check: bool = True,
        kappa_max: float | None = None,
    ) -> _Array:
        """Platform acceleration ``[v̇; ẇ]`` (base frame) under axial leg forces (N).

        Includes the viscous friction ``c_v q̇``; not rotor inertia, dry friction or end stops.
        With ``check``, a pose outside the stroke or beyond ``kappa_max`` is refused.
        """
    def inverse_dynamics(
        self,
        pose: ArrayLike,
        twist: ArrayLike,
        accel: ArrayLike,
        check: bool = True,
        kappa_max: float | None = None,
    ) -> _Array:
        """Leg forces (N) that give the acceleration ``[v̇; ẇ]`` at this pose and twist.

        Includes ``c_v q̇`` (it inverts ``forward_dynamics``); not dry friction or end stops."""
    def actuator_power(self, pose: ArrayLike, twist: ArrayLike, leg_forces: ArrayLike) -> float:
        """Power ``uᵀ q̇`` the leg forces deliver at this state (W)."""
    def mass_matrix(self, pose: ArrayLike) -> _Array:
        """Task-space mass matrix ``M_x`` (6×6, or ``(N, 6, 6)``)."""
    def joint_mass_matrix(self, pose: ArrayLike) -> _Array:
        """Joint-space mass matrix ``M_q = J⁻ᵀ M_x J⁻¹`` (kg), without rotor inertia.

        ``M_q``, ``c_q`` and ``G_q`` hold no friction: the model is
        ``M_q q̈ + c_q + G_q + c_v q̇ (+ dry friction) = u + d``."""
    def gravity_wrench(self, pose: ArrayLike) -> _Array:
        """Task-space gravity wrench ``g_x`` (N, N·m)."""
    def gravity_forces(self, pose: ArrayLike) -> _Array:
        """``G_q = J⁻ᵀ g_x`` (N): the leg forces that hold the platform against gravity (gravity
        only: no friction)."""
    def bias_wrench(self, pose: ArrayLike, twist: ArrayLike) -> _Array:
        """Task-space velocity-product wrench ``h_x(x, t)`` (N, N·m)."""
    def coriolis_forces(self, pose: ArrayLike, leg_rates: ArrayLike) -> _Array:
        """Joint-space Coriolis vector ``c_q(q, q̇)`` (N): velocity-quadratic terms only, without
        gravity or the viscous friction ``c_v q̇``."""
    def christoffel_product(self, pose: ArrayLike, leg_rates: ArrayLike, y: ArrayLike) -> _Array:
        """``C_q(q, q̇) y`` (N) by exact polarisation."""
    def christoffel_matrix(self, pose: ArrayLike, leg_rates: ArrayLike) -> _Array:
        """The Christoffel matrix ``C_q(q, q̇)`` (6×6, kg/s) at one state."""
    def energy(self, pose: ArrayLike, twist: ArrayLike) -> dict[str, float]:
        """Energy of platform and legs: ``{"kinetic", "potential", "total"}`` (J)."""

@final
class JointReference:
    """Desired leg lengths ``q`` (m), rates ``qd`` (m/s) and accelerations ``qdd`` (m/s²)."""

    def __new__(cls, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> JointReference: ...
    @property
    def q(self) -> _Array:
        """Desired leg lengths (m)."""
    @property
    def qd(self) -> _Array:
        """Desired leg rates (m/s)."""
    @property
    def qdd(self) -> _Array:
        """Desired leg accelerations (m/s²)."""

@final
class Trajectory:
    """A reference trajectory in pose space, exact in its first two derivatives."""

    @staticmethod
    def kane(start: ArrayLike, end: ArrayLike, t0: float = 0.0, tf: float = 1.0) -> Trajectory:
        """Kane's (cycloidal) transition from ``start`` at ``t0`` to ``end`` at ``tf``."""
    @staticmethod
    def hold(pose: ArrayLike) -> Trajectory:
        """A constant pose (a set point)."""
    @staticmethod
    def ramp_sine(
        base: ArrayLike, a: ArrayLike, b: ArrayLike, omega: float = 3.141592653589793
    ) -> Trajectory:
        """``x(t) = base + a t − b sin(omega t)`` per pose coordinate (m, rad; ``omega`` rad/s).

        Mind the minus sign: a heave starting upwards by 2 cm, ``z0 + 0.02 sin(omega t)``,
        needs ``b = [0, 0, -0.02, 0, 0, 0]``. With ``a = b omega`` it starts at rest.
        """
    @staticmethod
    def sampled(times: ArrayLike, poses: ArrayLike) -> Trajectory:
        """Poses at strictly increasing ``times``, interpolated by a natural cubic spline."""
    @staticmethod
    def hermite(
        times: ArrayLike, poses: ArrayLike, rates: ArrayLike, accels: ArrayLike | None = None
    ) -> Trajectory:
        """Poses with their rates (and accelerations): a cubic (quintic) Hermite spline."""
    @staticmethod
    def per_axis_sine(
        amplitude: ArrayLike,
        frequency: ArrayLike,
        phase: ArrayLike | None = None,
        offset: ArrayLike | Platform | None = None,
        *,
        home: ArrayLike | Platform | None = None,
    ) -> Trajectory:
        """``offset + amplitude sin(2π frequency t + phase)`` per coordinate (Hz, rad); the
        offset (or ``home``) a pose or a platform (its home pose)."""
    @staticmethod
    def sum(terms: Sequence[Trajectory]) -> Trajectory:
        """The coordinate-wise sum of the terms' poses, rates and accelerations."""
    def __add__(self, other: Trajectory, /) -> Trajectory: ...
    def __radd__(self, other: Trajectory, /) -> Trajectory: ...
    @staticmethod
    def sequence(segments: Sequence[Trajectory], switch_times: ArrayLike) -> Trajectory:
        """``segments[k]`` from ``switch_times[k-1]`` on; the pose must be continuous."""
    @staticmethod
    def from_function(
        f: Callable[[float], Any], duration: float, rate: float | None = None
    ) -> Trajectory:
        """``f(t)`` sampled once on the tick grid: a pose, ``(pose, rate)`` or
        ``(pose, rate, accel)``, interpolated by a natural, cubic or quintic spline."""
    @staticmethod
    def case2_printed(home: ArrayLike | Platform | None = None) -> Trajectory:
        """The paper's Case 2 time law as printed, as offsets from ``home`` (a pose or a
        platform: its home pose)."""
    @staticmethod
    def case2_kane(home: ArrayLike | Platform | None = None) -> Trajectory:
        """The exact Kane law that Case 2 rounds: a transition to ``home + 2A`` over 2 s."""
    def sample(self, t: ArrayLike) -> tuple[_Array, _Array, _Array]:
        """``(pose, rate, accel)`` at ``t`` (Euler-angle rates); ``(N, 6)`` for a 1-D ``t``."""
    def task(self, t: ArrayLike) -> tuple[_Array, _Array, _Array]:
        """``(pose, twist, accel)`` at ``t``, with the twist ``[v; w]`` and ``[v̇; ẇ]`` in B."""
    def joint_reference(self, platform: Platform, t: float) -> JointReference:
        """The desired leg lengths, rates and accelerations at time ``t``."""
    def joint_references(
        self, platform: Platform, times: ArrayLike
    ) -> tuple[_Array, _Array, _Array]:
        """``(q, qd, qdd)`` as ``(N, 6)`` arrays at the times ``(N,)``."""
    @property
    def description(self) -> dict[str, Any]:
        """``kind`` and the constructor's arguments as plain values (saved in metadata)."""
    @property
    def kind(self) -> str:
        """The kind's name (``kane``, ``sum``, ...)."""
    @staticmethod
    def build(kind: str, /, **params: Any) -> Trajectory:
        """The trajectory of a registered kind from its parameters (see ``kinds``)."""
    @staticmethod
    def kinds() -> list[dict[str, Any]]:
        """The registry's kinds: ``name``, ``summary`` and ``params`` (``name``, ``unit``,
        ``shape``, ``size``, ``required``, ``default``, ``doc``)."""

_Reference = JointReference | tuple[ArrayLike, ArrayLike, ArrayLike]

@final
class Measurement:
    """What the sensors report at a control tick: leg lengths ``q`` (m), rates ``qd`` (m/s) and
    the pose the controller uses. Built by hand for a rig, from ``q``, ``qd`` and the pose if
    known (else forward kinematics of ``q`` from ``guess``); ``twist`` follows from the pose."""

    def __new__(
        cls,
        platform: Platform,
        q: ArrayLike,
        qd: ArrayLike,
        pose: ArrayLike | None = None,
        time: float = 0.0,
        guess: ArrayLike | None = None,
    ) -> Measurement: ...
    @property
    def time(self) -> float:
        """Time (s)."""
    @property
    def q(self) -> _Array:
        """Measured leg lengths (m)."""
    @property
    def qd(self) -> _Array:
        """Measured leg rates (m/s)."""
    @property
    def pose(self) -> _Array:
        """The pose the controller uses (true, or estimated by forward kinematics)."""
    @property
    def current(self) -> _Array:
        """Armature currents (A); zeros with ideal actuators."""
    @property
    def fk_iterations(self) -> int:
        """Forward-kinematics iterations of the pose estimate (0 when not estimated)."""
    @property
    def platform(self) -> Platform:
        """The platform measured."""
    @property
    def twist(self) -> _Array:
        """``J(pose)⁻¹ qd``: the twist ``[v; w]`` (base frame) the measured rates give at the
        measurement's pose; raises ``SingularityError`` where ``J`` is singular."""

@final
class Controller:
    """A joint-space control law (docs/equations.md §4) with diagonal gains."""

    @staticmethod
    def build(kind: str, /, **params: Any) -> Controller:
        """The registered law ``kind`` from its parameters (see ``laws``)."""
    @staticmethod
    def laws() -> list[dict[str, Any]]:
        """The registry's laws: ``name``, ``label``, ``summary``, ``tuning`` (bool) and
        ``params`` (``name``, ``unit``, ``shape``, ``size``, ``required``, ``default``,
        ``doc``)."""
    @staticmethod
    def tuned(kind: str, kp: float, kd: float, mass: float) -> Controller | None:
        """The law tuned like a PD law (``kp`` N/m, ``kd`` N s/m) on legs of mass ``mass``."""

    @staticmethod
    def pd_gravity(kp: ArrayLike, kd: ArrayLike, force_limit: float | None = None) -> Controller:
        """PD with gravity compensation for a set point: ``u = G_q − K_p (q − q*) − K_d q̇``."""
    @staticmethod
    def pd_plus(kp: ArrayLike, kd: ArrayLike, force_limit: float | None = None) -> Controller:
        """PD+ (Paden & Panja), the paper's tracking law."""
    @staticmethod
    def slotine_li(
        lambda_: ArrayLike | None = None,
        kd: ArrayLike | None = None,
        force_limit: float | None = None,
        *,
        kp: ArrayLike | None = None,
    ) -> Controller:
        """Slotine–Li with ``q̇_r = q̇_d − Λ e`` and ``s = ė + Λ e``; ``kp=`` gives
        ``Λ = kp/kd``; a positional Λ above 1000 1/s raises ``TypeError`` (ambiguous)."""
    @staticmethod
    def computed_torque(
        kp: ArrayLike, kd: ArrayLike, force_limit: float | None = None
    ) -> Controller:
        """Computed torque: ``u = M (q̈_d − K_d ė − K_p e) + c_q + G_q``."""
    @staticmethod
    def open_loop(commands: ArrayLike) -> Controller:
        """Open loop: row ``k`` of the (N, 6) table ``commands`` (N) held over tick ``k``."""
    @staticmethod
    def adaptive_slotine_li(
        lambda_: ArrayLike | None = None,
        kd: ArrayLike | None = None,
        gamma: ArrayLike | None = None,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        force_limit: float | None = None,
        *,
        kp: ArrayLike | None = None,
    ) -> Controller:
        """Adaptive Slotine–Li: ``u = Y θ̂ − K_D s``, ``θ̂ ← Π(θ̂ − T_c Γ Yᵀ s)`` per tick; the
        gains as for :meth:`slotine_li` (``kp=``; a positional Λ above 1000 1/s is refused)."""
    @property
    def parameter_names(self) -> list[str] | None:
        """The names of the law's on-line estimate (an adaptive law's θ), or None."""
    @property
    def theta_hat(self) -> _Array | None:
        """The on-line estimate (an adaptive law's θ̂) its last command used, or None."""
    def reset(self, plant: Platform | None = None, control_period: float | None = None) -> None:
        """Starts the law afresh, as every run does (an adaptive law forgets its estimate)."""
    @property
    def params(self) -> dict[str, Any]:
        """The law's parameters under their registry names, as ``build`` takes them."""
    @property
    def commands(self) -> _Array | None:
        """The law's table (N, 6) (the open-loop forces, N), or None."""
    @property
    def kind(self) -> str:
        """The law's name, one of ``Controller.laws()``."""
    @property
    def gains(self) -> dict[str, _Array]:
        """The gains as a dict of ``(6,)`` arrays."""
    @property
    def force_limit(self) -> float | None:
        """The symmetric force limit (N), or None."""
    def update(
        self, measurement: Measurement, reference: _Reference, model: Platform | None = None
    ) -> _Array:
        """The command (leg forces, N) for a measurement and a reference."""
    def lyapunov(
        self, measurement: Measurement, reference: _Reference, model: Platform | None = None
    ) -> float:
        """The law's Lyapunov function ``V`` (J) at a measurement and reference."""

@final
class Disturbance:
    """A joint-space disturbance added to the leg forces in the plant only."""

    @staticmethod
    def step(time: float = 0.0, amplitude: ArrayLike | None = None) -> Disturbance:
        """A step ``d(t) = amplitude`` (N per leg, default 1) for ``t ≥ time``."""
    @staticmethod
    def series(times: ArrayLike, values: ArrayLike) -> Disturbance:
        """Samples ``values`` ``(N, 6)`` at ``times`` ``(N,)``, each held until the next."""
    def at(self, t: float) -> _Array:
        """The disturbance (N per leg) at time ``t``."""

@final
class Sensors:
    """Quantization and seeded noise of leg lengths and rates, and pose estimation by FK."""

    def __new__(
        cls,
        quantization: float = 0.0,
        length_noise: float = 0.0,
        rate_noise: float = 0.0,
        seed: int = 0,
        estimate_pose: bool = False,
        *,
        bias: ArrayLike | float | None = None,
        delay: int = 0,
        dropout: float = 0.0,
        rate_source: str = "true",
        rate_cutoff: float | None = None,
    ) -> Sensors: ...
    @property
    def bias(self) -> _Array: ...
    @property
    def delay(self) -> int: ...
    @property
    def dropout(self) -> float: ...
    @property
    def rate_source(self) -> str: ...
    @property
    def rate_cutoff(self) -> float | None: ...
    @property
    def quantization(self) -> float: ...
    @property
    def length_noise(self) -> float: ...
    @property
    def rate_noise(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def estimate_pose(self) -> bool: ...

@final
class RunOptions:
    """Every option of a run, from the core's one serde type (its defaults and its check).

    ``RunOptions(**options)`` takes any subset of :meth:`fields` (``None``: the default)
    and checks them once; an unknown name or a bad value raises ``InputError`` naming it.
    The attributes below are the fields (tests/test_run_options.py checks this list against
    :meth:`fields`); their defaults are the core's (``RunOptions()``).
    """

    command: str
    command_delay: int
    continuous_control: bool
    control_rate: float
    current_bandwidth: float
    disturbance: Disturbance
    duration: float
    initial_pose: tuple[float, ...] | None
    initial_twist: tuple[float, ...] | None
    integrator: str
    kappa_check_every: int
    kappa_max: float
    mechanical_substeps: int | None
    model: Platform | None
    motor_scheme: str
    record: str
    record_every: int
    sensors: Sensors
    substeps: int | None
    summary_window: tuple[float, float] | None
    def __new__(cls, **options: Any) -> RunOptions: ...
    def replace(self, **changes: Any) -> RunOptions:
        """A copy with some options changed (``None``: back to the default), checked once."""
    @staticmethod
    def fields() -> list[str]:
        """The option names (alphabetical)."""
    def to_dict(self) -> dict[str, Any]:
        """The options as plain data (``RunOptions.from_dict`` reads it back)."""
    @staticmethod
    def from_dict(d: dict[str, Any]) -> RunOptions: ...
    def to_toml(self) -> str:
        """The options as a TOML document."""
    @staticmethod
    def from_toml(text: str) -> RunOptions: ...
    def resolved_substeps(self, platform: Platform) -> int:
        """RK4 substeps per control period on ``platform``'s actuators, without a plant."""

@final
class Plant:
    """The platform as a sampled plant: ``step(command)`` advances one control period (ZOH)."""

    def __new__(
        cls,
        platform: Platform,
        command: str | None = None,
        *,
        options: RunOptions | None = None,
        **changes: Any,
    ) -> Plant: ...
    def reset(self, pose: ArrayLike | None = None, twist: ArrayLike | None = None) -> Measurement:
        """Puts the plant at ``pose`` (default home) with ``twist`` (default rest) at time 0."""
    def step(self, command: ArrayLike) -> Measurement:
        """Advances one control period holding ``command``; an event raises ``SimulationError``."""
    def measure(self) -> Measurement:
        """A fresh sensor reading now, without advancing time."""
    @property
    def options(self) -> RunOptions:
        """The run options the plant was made with."""
    def control(
        self, controller: Controller, measurement: Measurement, reference: _Reference
    ) -> _Array:
        """The controller's command on the plant's model (its own ``model`` if given)."""
    def contacts(self) -> list[Event]:
        """End-stop contacts so far (events of kind ``end_stop_contact``)."""
    @property
    def model(self) -> Platform:
        """The controller's model (the plant's platform unless ``model`` was given)."""
    @property
    def time_at_current_limit(self) -> float:
        """Time (s) the drive's current reference spent clamped at ``max_current``."""
    @property
    def time(self) -> float:
        """Time of the current tick (s)."""
    @property
    def substeps(self) -> int:
        """RK4 substeps per control period."""
    @property
    def integrator(self) -> str:
        """The Runge–Kutta method of the mechanics: ``"rk4"`` (default) or ``"rk3"``."""
    @property
    def control_rate(self) -> float:
        """Control rate (Hz): each ``step`` advances ``1 / control_rate`` seconds."""
    @property
    def platform(self) -> Platform:
        """The platform."""
    @property
    def disturbance(self) -> Disturbance:
        """The disturbance added to the leg forces (zero if none was given)."""
    @property
    def sensors(self) -> Sensors:
        """The sensor models."""
    @property
    def state(self) -> PlantState:
        """The true state now, as a snapshot."""
    @property
    def last_voltage(self) -> _Array:
        """Mean armature voltage over the last period (V)."""
    def energy(self) -> dict[str, float]:
        """Energy at the true state (J): ``kinetic``, ``potential`` and ``total`` of platform and
        legs (as ``Platform.energy``) and ``actuator``, stored in rotors and inductors."""
    def row(
        self,
        measurement: Measurement,
        command: ArrayLike,
        reference: _Reference,
        trajectory: Trajectory | None = None,
        lyapunov: float | None = None,
    ) -> dict[str, Any]:
        """The record's row of the current tick as ``simulate`` records it: ``simulate``'s array
        names to this tick's values (NaN where ``trajectory`` or ``lyapunov`` is absent)."""

@final
class PlantVector:
    """N plants stepped in lockstep from one call (GIL released); outputs written in place."""

    def __new__(
        cls,
        platforms: Platform | Sequence[Platform],
        n: int | None = None,
        *,
        controller: Controller | None = None,
        trajectory: Trajectory | Sequence[Trajectory] | None = None,
        command: str = "force",
        control_rate: float | None = None,
        substeps: int | None = None,
        sensors: Sensors | Sequence[Sensors] | None = None,
        disturbance: Disturbance | None = None,
        threads: int = 0,
    ) -> PlantVector: ...
    def reset(
        self,
        indices: Sequence[int] | NDArray[np.integer[Any]] | None = None,
        poses: ArrayLike | None = None,
        twists: ArrayLike | None = None,
    ) -> None:
        """Puts plants ``indices`` (default all) at ``poses`` with ``twists`` at time 0."""
    def step(self, commands: _Array) -> None:
        """One control period of every running plant under ``commands`` ``(N, 6)`` float64."""
    def reason(self, i: int) -> str | None:
        """Why plant ``i`` stopped, None while it runs."""
    @staticmethod
    def status_name(code: int) -> str:
        """The name of a status code."""
    def __len__(self) -> int: ...
    @property
    def threads(self) -> int:
        """Threads a step runs on."""
    @property
    def control_rate(self) -> float:
        """Control rate (Hz)."""
    @property
    def q(self) -> _Array:
        """Measured leg lengths ``(N, 6)`` (m), overwritten in place."""
    @property
    def qd(self) -> _Array:
        """Measured leg rates ``(N, 6)`` (m/s), overwritten in place."""
    @property
    def current(self) -> _Array:
        """Measured currents ``(N, 6)`` (A), overwritten in place."""
    @property
    def pose(self) -> _Array:
        """The pose the controller uses ``(N, 6)`` (m, rad), overwritten in place."""
    @property
    def twist(self) -> _Array:
        """The true twist ``(N, 6)`` (m/s, rad/s), overwritten in place."""
    @property
    def time(self) -> _Array:
        """Each plant's time ``(N,)`` (s), overwritten in place."""
    @property
    def status(self) -> NDArray[np.uint8]:
        """Status codes ``(N,)``, overwritten in place."""

@final
class TaskVector:
    """A learning task on N plants: observation and reward in Rust, next-step autoreset."""

    def __new__(
        cls,
        platforms: Platform | Sequence[Platform],
        n: int | None = None,
        *,
        task: str = "track_case2",
        controller: Controller | None = None,
        reference: dict[str, Any] | None = None,
        randomization: dict[str, Any] | None = None,
        reward: dict[str, float] | None = None,
        action_scale: ArrayLike | None = ...,
        horizon: int = 1000,
        command: str = "force",
        control_rate: float | None = None,
        substeps: int | None = None,
        sensors: Sensors | Sequence[Sensors] | None = None,
        disturbance: Disturbance | None = None,
        threads: int = 0,
    ) -> TaskVector: ...
    def reset(self, seeds: Sequence[int], indices: Sequence[int] | None = None) -> None:
        """Starts new episodes for plants ``indices`` (default all) from ``seeds``."""
    def step(self, actions: _Array) -> None:
        """One step under ``actions`` ``(N, 6)`` float64 (clipped to [-1, 1])."""
    def episode(self, i: int) -> dict[str, Any] | None:
        """Plant ``i``'s episode draws (None before its first reset)."""
    def reason(self, i: int) -> str | None:
        """Why plant ``i`` stopped, None while it runs."""
    def __len__(self) -> int: ...
    @property
    def threads(self) -> int:
        """Threads a step runs on."""
    @property
    def control_rate(self) -> float:
        """Control rate (Hz)."""
    @property
    def horizon(self) -> int:
        """The horizon (control ticks)."""
    @property
    def action_scale(self) -> _Array:
        """Leg force (N) of a unit action per leg."""
    @property
    def observation(self) -> _Array:
        """Observations ``(N, 24)``, overwritten in place."""
    @property
    def reward(self) -> _Array:
        """Rewards ``(N,)``, overwritten in place."""
    @property
    def terminated(self) -> NDArray[np.bool_]:
        """An event ended the episode at this step ``(N,)``."""
    @property
    def truncated(self) -> NDArray[np.bool_]:
        """The horizon ended the episode at this step ``(N,)``."""
    @property
    def q(self) -> _Array:
        """Measured leg lengths ``(N, 6)`` (m)."""
    @property
    def qd(self) -> _Array:
        """Measured leg rates ``(N, 6)`` (m/s)."""
    @property
    def pose(self) -> _Array:
        """The pose the controller uses ``(N, 6)`` (m, rad)."""
    @property
    def time(self) -> _Array:
        """Each plant's time ``(N,)`` (s)."""
    @property
    def status(self) -> NDArray[np.uint8]:
        """Status codes ``(N,)`` (``PlantVector.status_name``)."""

@final
class PlantState:
    """The plant's true state at one tick (a snapshot)."""

    @property
    def time(self) -> float:
        """Time of the tick (s)."""
    @property
    def pose(self) -> _Array:
        """True pose ``[px, py, pz, roll, pitch, yaw]`` (m, rad)."""
    @property
    def quaternion(self) -> _Array:
        """Orientation as a unit quaternion ``[w, x, y, z]`` (scalar first)."""
    @property
    def twist(self) -> _Array:
        """True twist ``[v; w]`` in the base frame (m/s, rad/s)."""
    @property
    def current(self) -> _Array:
        """Armature currents (A); zeros with ideal actuators."""
    @property
    def q(self) -> _Array:
        """True leg lengths (m)."""
    @property
    def qd(self) -> _Array:
        """True leg rates (m/s)."""

def simulate(
    platform: Platform,
    trajectory: Trajectory,
    controller: Controller,
    duration: float | None = None,
    *,
    options: RunOptions | None = None,
    check_signals: bool = True,
    **changes: Any,
) -> tuple[dict[str, _Array], tuple[str, float, Event | None, str], dict[str, Any]]:
    """Runs the closed loop in Rust with the GIL released.

    Returns ``(arrays, (kind, time, event, message), summary)``: a dict of numpy arrays (empty
    with ``record="summary"``), the run status (``event``, a :class:`stewart.events.Event`, and
    the error ``message`` are set when an event stopped the run) and the summary metrics.
    """

# workspace maps (wrapped by stewart.workspace)
def workspace_grid(
    platform: Platform,
    axes: list[tuple[float, float, int]],
    kappa_max: float | None = None,
    threads: int | None = None,
    max_memory: int = 2147483648,
) -> _Array: ...
def workspace_dexterous(
    platform: Platform,
    axes: list[tuple[float, float, int]],
    orientations: ArrayLike,
    kappa_max: float | None = None,
    threads: int | None = None,
    max_memory: int = 2147483648,
) -> _Array: ...
def workspace_volume(
    platform: Platform,
    kind: str,
    lo: tuple[float, float, float],
    hi: tuple[float, float, float],
    fixed: ArrayLike,
    samples: int,
    seed: int = 0,
    kappa_max: float | None = None,
    threads: int | None = None,
) -> tuple[float, float, int, int]: ...
def workspace_boundaries(
    platform: Platform,
    centre: ArrayLike,
    directions: ArrayLike,
    t_max: float,
    step: float,
    tol: float,
    kappa_max: float | None = None,
    threads: int | None = None,
) -> tuple[_Array, _Array]: ...
def workspace_travel(
    platform: Platform,
    centre: ArrayLike,
    reach: float = 1.0,
    reach_angle: float = ...,
    step_position: float = 0.001,
    step_angle: float = ...,
    tol: float = 1e-9,
    kappa_max: float | None = None,
) -> tuple[_Array, _Array]: ...
def workspace_combined(
    platform: Platform,
    centre: ArrayLike,
    negative: ArrayLike,
    positive: ArrayLike,
    tol: float = 1e-6,
    kappa_max: float | None = None,
) -> float: ...

# Hardware-in-the-loop server (see stewart.hil, which wraps these).
@final
class HilServer:
    def __new__(
        cls,
        platform: Platform,
        bind: str = "127.0.0.1:0",
        mode: str = "lockstep",
        *,
        options: RunOptions | None = None,
        watchdog_periods: int = 20,
        safe_action: str = "brake",
        brake_time_constant: float = ...,
        brake_ramp: float = ...,
        command_limit: float | None = None,
        spin: float = 1e-4,
        busy_poll: float | None = None,
        ticks: int | None = None,
        start_pose: ArrayLike | None = None,
        start_twist: ArrayLike | None = None,
        trajectory: Trajectory | None = None,
        idle_timeout: float | None = None,
        allow_remote: bool = False,
        **changes: Any,
    ) -> HilServer:
        """Binds and starts serving one session on a Rust thread."""
    @property
    def address(self) -> str: ...
    @property
    def port(self) -> int: ...
    @property
    def finished(self) -> bool: ...
    @property
    def actuator(self) -> str: ...
    def stop(
        self,
    ) -> tuple[dict[str, NDArray[Any]], tuple[str, float, Any, str], str] | None:
        """Ends the session: ``(arrays, (status, time, event, message), stats_json)``."""

def hil_auto_busy_poll() -> float:
    """The lockstep busy-poll (s) for this machine now: the default when a core is idle, else 0."""

def hil_layout() -> dict[str, Any]:
    """The protocol's version, magic, packet sizes and types, and its fields."""

def hil_encode(packet: dict[str, Any]) -> bytes:
    """A packet dict encoded by the Rust codec."""

def hil_decode(data: bytes) -> dict[str, Any]:
    """A datagram decoded by the Rust codec (``InputError`` if malformed)."""

def hil_measurement(
    platform: Platform,
    time: float,
    q: ArrayLike,
    qd: ArrayLike,
    position: ArrayLike,
    rotation: ArrayLike,
    current: ArrayLike,
    fk_iterations: int = 0,
) -> Measurement:
    """A Measurement from a measurement packet's fields, bit for bit."""

# Linearization (public API: stewart.linearize).
def _linearize(
    platform: Platform,
    pose: ArrayLike,
    twist: ArrayLike | None = None,
    forces: ArrayLike | None = None,
    voltage: bool = False,
    current_bandwidth: float | None = None,
    kappa_max: float | None = None,
) -> dict[str, Any]:
    """The plant's exact linearization at a pose as a dict of arrays."""

def _linearize_period(
    platform: Platform,
    pose: ArrayLike,
    period: float,
    twist: ArrayLike | None = None,
    forces: ArrayLike | None = None,
    substeps: int | None = None,
    current_bandwidth: float | None = None,
    kappa_max: float | None = None,
) -> tuple[_Array, _Array, _Array, _Array] | None:
    """One control period of the linear plant with the drive in the loop, or ``None``."""

def _law_jacobian(
    platform: Platform,
    controller: Controller,
    pose: ArrayLike,
    reference: ArrayLike | None = None,
    model_derivative: bool = False,
) -> dict[str, Any]:
    """The derivative of a controller's law at rest, the reference held at the pose's legs
    (or at ``reference``); ``d_model`` with ``model_derivative``."""

def _zoh(a: ArrayLike, b: ArrayLike, period: float) -> tuple[_Array, _Array]:
    """Zero-order-hold discretisation ``(Φ, Γ)`` of ``(A, B)`` over ``period``."""

# Batches and pickling (docs/batch.md).
def simulate_batch(
    cases: Sequence[dict[str, Any]],
    threads: int | None = None,
    progress: Callable[[int, int], object] | None = None,
    check_signals: bool = True,
    poll: float = 0.02,
) -> list[tuple[dict[str, _Array] | None, tuple[str, float, Event | None, str], dict[str, Any]]]:
    """Runs the cases (dicts of ``simulate``'s arguments) on a rayon pool, GIL released."""

def _restore(kind: str, state: bytes, platform: Platform | None = None) -> Any:
    """Rebuilds a pickled core object."""

# Motion cueing (stewart.cueing, docs/cueing.md).
@final
class Cueing:
    """The classical washout with tilt coordination and its limiter for one platform."""

    def __new__(cls, platform: Platform, params: str = "{}") -> Cueing: ...
    @property
    def params(self) -> str:
        """The parameters in force, as JSON."""
    @property
    def leg_limits(self) -> tuple[float | None, float | None]:
        """The leg speed (m/s) and force (N) limits kept, ``None`` for none."""
    def stats(self) -> dict[str, int]:
        """The limiter's counts so far."""
    def reset(self) -> None:
        """Back to rest at neutral, the counts zeroed."""
    def step(self, f: ArrayLike, w: ArrayLike) -> tuple[list[float], list[float], int]:
        """One sample: ``(pose, legs, action)``."""
    def run(self, f: ArrayLike, w: ArrayLike) -> dict[str, _Array]:
        """A whole record: ``cue``, ``desired``, ``pose``, ``legs``, ``tilt``, ``action``."""

def cueing_defaults() -> str: ...
def cueing_perceive(dt: float, f: ArrayLike, w: ArrayLike) -> tuple[_Array, _Array]: ...
def cueing_platform_cues(
    platform: Platform, poses: ArrayLike, twists: ArrayLike, accels: ArrayLike, mrp: ArrayLike
) -> tuple[_Array, _Array]: ...
def cueing_differentiate(dt: float, poses: ArrayLike) -> tuple[_Array, _Array]: ...
