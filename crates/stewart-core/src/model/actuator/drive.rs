//! The drive between the plant's command and the actuators' inputs: the command applied as a
//! force, fed to the actuator as its input, or (DC motors) through the PI current loop with
//! back-EMF feed-forward, saturation and anti-windup (docs/equations.md §3.4). The current
//! loop is written here once: the plant runs it per substep, and the linear model's
//! discrete drive period ([`CurrentLoop::period_map`]) is built from the same update.

use nalgebra::{DMatrix, Vector6};

use super::motor::DcMotorParams;
use super::types::CommandKind;
use crate::error::{Error, Result};

/// The drive between the plant's command and its actuators, with its own state (the current
/// loop's integrator). The plant holds one and runs it once per substep.
#[derive(Debug, Clone, PartialEq)]
pub enum Drive {
    /// The command is the leg force, applied as is (ideal actuators).
    Direct,
    /// The command is the actuators' input, held over each substep (an actuator with states
    /// driven by its command directly, such as a force lag).
    Input,
    /// A DC-motor drive: force (`i* = F*/(N k_T)`) and current commands go through its
    /// current loop, voltage commands are clamped to `±V_max`.
    Motor {
        motor: DcMotorParams,
        kind: CommandKind,
        current_loop: CurrentLoop,
    },
}

impl Drive {
    /// The external axial force held over a substep: the command itself (plus the
    /// disturbance) for a direct drive; only the disturbance when the motors make the force.
    #[inline]
    pub fn held_force(&self, command: &Vector6<f64>, disturbance: &Vector6<f64>) -> Vector6<f64> {
        match self {
            Drive::Direct => command + disturbance,
            Drive::Input | Drive::Motor { .. } => *disturbance,
        }
    }

    /// The voltage to hold over a substep of length `h` (zero for a direct drive), from the
    /// command and the armature currents; `leg_rate` gives the leg rates when the current
    /// loop needs them (its back-EMF feed-forward).
    #[inline]
    pub fn voltage(
        &mut self,
        command: &Vector6<f64>,
        current: &Vector6<f64>,
        leg_rate: impl FnOnce() -> Result<Vector6<f64>>,
        h: f64,
    ) -> Result<Vector6<f64>> {
        match self {
            Drive::Direct => Ok(Vector6::zeros()),
            Drive::Input => Ok(*command),
            Drive::Motor {
                motor,
                kind,
                current_loop,
            } => Ok(match kind {
                CommandKind::Voltage => {
                    command.map(|x| x.clamp(-motor.max_voltage, motor.max_voltage))
                }
                kind => {
                    let mut i_ref = if *kind == CommandKind::Force {
                        command / motor.force_constant()
                    } else {
                        *command
                    };
                    if let Some(imax) = motor.max_current {
                        if i_ref.amax() > imax {
                            i_ref = i_ref.map(|x| x.clamp(-imax, imax));
                            current_loop.limited_substeps += 1;
                        }
                    }
                    let ldot = leg_rate()?;
                    current_loop.update(motor, &i_ref, current, &ldot, h)
                }
            }),
        }
    }

    /// Whether the command acts as the leg force itself (no actuator states in between).
    pub fn is_direct(&self) -> bool {
        matches!(self, Drive::Direct)
    }

    /// Substeps in which the current loop's reference was clamped to the drive's current
    /// limit (0 without a current loop).
    pub fn limited_substeps(&self) -> u64 {
        match self {
            Drive::Motor { current_loop, .. } => current_loop.limited_substeps,
            Drive::Direct | Drive::Input => 0,
        }
    }

    /// Sets the drive's state to hold the armature currents `current` at rest (the current
    /// loop's integrator at the matching voltage `R_a i`).
    pub fn hold(&mut self, current: &Vector6<f64>) {
        if let Drive::Motor {
            motor,
            current_loop,
            ..
        } = self
        {
            current_loop.integrator = current * motor.armature_resistance;
        }
    }
}

/// PI current control per leg with back-EMF feed-forward, voltage saturation and
/// back-calculation anti-windup (docs/equations.md §3.4). Runs once per plant substep.
#[derive(Debug, Clone, PartialEq)]
pub struct CurrentLoop {
    /// Proportional gain `K_pi = L_a ω_c` (V/A).
    pub kp: f64,
    /// Integral gain `K_ii = R_a ω_c` (V/(A·s)).
    pub ki: f64,
    /// Anti-windup gain `K_aw = K_ii / K_pi` (1/s).
    pub kaw: f64,
    /// Integrator state `x_I` per leg (V).
    pub integrator: Vector6<f64>,
    /// Substeps in which the current reference was clamped to the drive's current limit.
    pub limited_substeps: u64,
}

/// The default current-loop bandwidth, rad/s (300 Hz: `ω_c h` = 0.19 at 10 kHz substeps).
pub const DEFAULT_CURRENT_BANDWIDTH: f64 = crate::defaults::CURRENT_BANDWIDTH;

impl CurrentLoop {
    /// Pole-zero cancelling gains for a bandwidth `omega_c` (rad/s): `i/i* ≈ ω_c/(s + ω_c)`.
    pub fn new(motor: &DcMotorParams, omega_c: f64) -> Result<Self> {
        if !(omega_c.is_finite() && omega_c > 0.0) {
            return Err(Error::input(
                "current_bandwidth",
                format!("{omega_c} must be finite and positive (rad/s)"),
            ));
        }
        let kp = motor.armature_inductance * omega_c;
        let ki = motor.armature_resistance * omega_c;
        Ok(CurrentLoop {
            kp,
            ki,
            kaw: ki / kp,
            integrator: Vector6::zeros(),
            limited_substeps: 0,
        })
    }

    /// One update over a substep `h` (s): returns the saturated voltage to hold over it.
    pub fn update(
        &mut self,
        motor: &DcMotorParams,
        reference: &Vector6<f64>,
        current: &Vector6<f64>,
        leg_rate: &Vector6<f64>,
        h: f64,
    ) -> Vector6<f64> {
        let emf = motor.back_emf_constant * motor.ratio();
        let err = reference - current;
        let unsat = err * self.kp + self.integrator + leg_rate * emf;
        let vmax = motor.max_voltage;
        let sat = unsat.map(|v| v.clamp(-vmax, vmax));
        self.integrator += (err * self.ki + (sat - unsat) * self.kaw) * h;
        sat
    }

    /// The loop's linear update over one substep `h`, unsaturated, as maps on the plant's
    /// linear states: with `V = K_pi (i* − i) + x_I + k_e L̇` held over the substep and
    /// `x_I ← x_I + h K_ii (i* − i)`, the voltage is `V = v_x x + v_i i*` on the states
    /// `x` (of which `current_rows` are the currents and `leg_rate_rows` give `L̇ = C x`), and
    /// the integrator moves by `h K_ii (i* − i)`. Returns `(v_x, K_pi, h K_ii)`.
    pub fn linear_voltage(
        &self,
        motor: &DcMotorParams,
        leg_rate_rows: &DMatrix<f64>,
        current_offset: usize,
        h: f64,
    ) -> (DMatrix<f64>, f64, f64) {
        let emf = motor.back_emf_constant * motor.ratio();
        let mut v_x = leg_rate_rows * emf;
        for k in 0..6 {
            v_x[(k, current_offset + k)] -= self.kp;
        }
        (v_x, self.kp, h * self.ki)
    }

    /// One control period of `substeps` substeps of the linear plant `(Φ, Γ)` (one substep,
    /// states `[mechanics (12), currents (6)]`, inputs voltage, disturbance, wrench, each
    /// 6 columns) under this loop: the maps `(F, G_i*, G_d, G_w)` on the states
    /// `[mechanics, currents, x_I]` (24), with `c_qd` the leg-rate rows (6 × 18).
    pub fn period_map(
        &self,
        motor: &DcMotorParams,
        phi: &DMatrix<f64>,
        gamma: &DMatrix<f64>,
        c_qd: &DMatrix<f64>,
        h: f64,
        substeps: usize,
    ) -> [DMatrix<f64>; 4] {
        let n = phi.nrows();
        let big = n + 6;
        let g_v = gamma.columns(0, 6);
        let (v_x, kp, hki) = self.linear_voltage(motor, c_qd, n - 6, h);
        let mut m = DMatrix::zeros(big, big);
        m.view_mut((0, 0), (n, n)).copy_from(&(phi + g_v * v_x));
        m.view_mut((0, n), (n, 6)).copy_from(&g_v);
        for k in 0..6 {
            m[(n + k, n - 6 + k)] = -hki;
            m[(n + k, n + k)] = 1.0;
        }
        let mut nu = DMatrix::zeros(big, 6);
        nu.view_mut((0, 0), (n, 6)).copy_from(&(g_v * kp));
        for k in 0..6 {
            nu[(n + k, k)] = hki;
        }
        let mut nd = DMatrix::zeros(big, 6);
        nd.view_mut((0, 0), (n, 6)).copy_from(&gamma.columns(6, 6));
        let mut nw = DMatrix::zeros(big, 6);
        nw.view_mut((0, 0), (n, 6)).copy_from(&gamma.columns(12, 6));
        let mut f = DMatrix::identity(big, big);
        let (mut gi, mut gd, mut gw) = (
            DMatrix::zeros(big, 6),
            DMatrix::zeros(big, 6),
            DMatrix::zeros(big, 6),
        );
        for _ in 0..substeps {
            gi = &m * gi + &nu;
            gd = &m * gd + &nd;
            gw = &m * gw + &nw;
            f = &m * f;
        }
        [f, gi, gd, gw]
    }

    /// Clears the integrator.
    pub fn reset(&mut self) {
        self.integrator = Vector6::zeros();
    }
}
