//! The DC motor and ball screw's data per leg (seed eq. 9–10, docs/equations.md §3): its
//! parameters and what follows from them alone (screw ratio, reflected inertia and damping,
//! the armature's current rate, the steady state). Its [`super::ActuatorModel`] impl is in
//! [`super::dc_motor`]; the drive reads these numbers. It imports nothing else of the
//! actuator module.

use nalgebra::Vector6;

/// A DC motor driving a ball screw (seed eq. 9–10, docs/parameters.md §4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcMotorParams {
    /// Armature resistance `R_a`, Ω.
    pub armature_resistance: f64,
    /// Armature inductance `L_a`, H.
    pub armature_inductance: f64,
    /// Torque constant `k_T`, N·m/A.
    pub torque_constant: f64,
    /// Back-EMF constant `k_b`, V·s/rad.
    pub back_emf_constant: f64,
    /// Rotor inertia `J_m`, kg·m².
    pub rotor_inertia: f64,
    /// Rotor viscous damping `b_m`, N·m·s/rad.
    pub rotor_damping: f64,
    /// Screw lead `p_s`, m per revolution.
    pub screw_lead: f64,
    /// Supply voltage bound `V_max`, V.
    pub max_voltage: f64,
    /// The drive's current limit (A): the current loop's reference is clamped to it; `None`
    /// for no limit (key `actuator.max_current`, optional).
    pub max_current: Option<f64>,
}

impl DcMotorParams {
    /// Screw ratio `N = 2π/p_s`, rad of motor per metre of leg.
    pub fn ratio(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.screw_lead
    }
    /// Rotor inertia reflected to the leg, `J_r = J_m N²`, kg.
    pub fn reflected_inertia(&self) -> f64 {
        self.rotor_inertia * self.ratio().powi(2)
    }
    /// Rotor damping reflected to the leg, `b_r = b_m N²`, N·s/m.
    pub fn reflected_damping(&self) -> f64 {
        self.rotor_damping * self.ratio().powi(2)
    }
    /// Force per ampere, `N k_T`, N/A.
    pub fn force_constant(&self) -> f64 {
        self.ratio() * self.torque_constant
    }
}

impl DcMotorParams {
    /// Armature current derivative `di/dt = (V − R_a i − k_b N L̇) / L_a` (A/s), per leg.
    pub fn current_rate(
        &self,
        voltage: &Vector6<f64>,
        current: &Vector6<f64>,
        leg_rate: &Vector6<f64>,
    ) -> Vector6<f64> {
        let emf = self.back_emf_constant * self.ratio();
        (voltage - current * self.armature_resistance - leg_rate * emf) / self.armature_inductance
    }

    /// Axial force per leg from the motor torque alone, `N k_T i` (N); the rotor's inertia and
    /// damping enter the equations of motion separately.
    pub fn torque_force(&self, current: &Vector6<f64>) -> Vector6<f64> {
        current * self.force_constant()
    }

    /// Steady-state current and leg speed under a constant voltage `v` against a constant
    /// external axial load `load` (N, resisting extension), from seed eq. 9–10 with `L̈ = 0`:
    /// `N k_T i = load + b_r L̇` and `V = R_a i + k_b N L̇`.
    pub fn steady_state(&self, v: f64, load: f64) -> (f64, f64) {
        let n = self.ratio();
        let kt = self.torque_constant;
        let kb = self.back_emf_constant;
        let br = self.reflected_damping();
        // Unknowns i, s: [N kT, -br; R, kb N] [i; s] = [load; v]
        let det = n * kt * kb * n + br * self.armature_resistance;
        let i = (load * kb * n + br * v) / det;
        let s = (n * kt * v - self.armature_resistance * load) / det;
        (i, s)
    }
}
