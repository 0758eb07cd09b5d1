//! DC motor and ball-screw actuators (docs/equations.md §3) and their inner current loop.

use nalgebra::Vector6;

use crate::error::{Error, Result};
use crate::platform::DcMotorParams;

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
}

/// The default current-loop bandwidth, rad/s (300 Hz: `ω_c h` = 0.19 at 10 kHz substeps).
pub const DEFAULT_CURRENT_BANDWIDTH: f64 = 2.0 * std::f64::consts::PI * 300.0;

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

    /// Clears the integrator.
    pub fn reset(&mut self) {
        self.integrator = Vector6::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::platform::{Actuator, Platform};

    /// One classical RK4 step of a two-state system `ẋ = f(x)`.
    fn rk4_step(f: &impl Fn(f64, f64) -> (f64, f64), x: (f64, f64), h: f64) -> (f64, f64) {
        let (a1, b1) = f(x.0, x.1);
        let (a2, b2) = f(x.0 + 0.5 * h * a1, x.1 + 0.5 * h * b1);
        let (a3, b3) = f(x.0 + 0.5 * h * a2, x.1 + 0.5 * h * b2);
        let (a4, b4) = f(x.0 + h * a3, x.1 + h * b3);
        (
            x.0 + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            x.1 + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
        )
    }

    fn motor() -> DcMotorParams {
        match Platform::default().actuator {
            Actuator::DcMotor(m) => m,
            Actuator::Ideal => unreachable!(),
        }
    }

    #[test]
    fn reference_numbers_of_the_default_motor() {
        let m = motor();
        assert!((m.ratio() - 1570.8).abs() < 0.1);
        assert!((m.reflected_inertia() - 2.467).abs() < 1e-3);
        assert!((m.force_constant() - 78.54).abs() < 0.01);
        // No-load leg speed at 24 V.
        let (_, s) = m.steady_state(24.0, 0.0);
        assert!((s - 0.306).abs() < 1e-3, "{s}");
    }

    #[test]
    fn free_motor_settles_at_the_analytic_steady_state() {
        // A single leg as a mass-less load: (J_r) L̈ = N kT i − b_r L̇ − load.
        let m = motor();
        let (v, load) = (6.0, 3.0);
        let (i_ss, s_ss) = m.steady_state(v, load);
        let (jr, br, nkt) = (
            m.reflected_inertia(),
            m.reflected_damping(),
            m.force_constant(),
        );
        let (mut i, mut s) = (0.0, 0.0);
        let h = 1e-5;
        let f = |i: f64, s: f64| {
            let di = m.current_rate(
                &Vector6::repeat(v),
                &Vector6::repeat(i),
                &Vector6::repeat(s),
            )[0];
            let ds = (nkt * i - br * s - load) / jr;
            (di, ds)
        };
        for _ in 0..200_000 {
            (i, s) = rk4_step(&f, (i, s), h);
        }
        assert!((i - i_ss).abs() < 1e-9 * (1.0 + i_ss.abs()), "{i} {i_ss}");
        assert!((s - s_ss).abs() < 1e-9, "{s} {s_ss}");
    }

    #[test]
    fn step_response_has_the_electrical_time_constant_and_the_analytic_shape() {
        // Leg and motor alone, a voltage step from rest: x = [i, L̇] obeys ẋ = A x + b with
        // A = [[−R/L, −k_b N/L], [N k_T/J_r, −b_r/J_r]], so x(t) = (e^{At} − I) A⁻¹ b.
        let m = motor();
        let (v, load) = (2.0, 0.5);
        let (n, jr, br) = (m.ratio(), m.reflected_inertia(), m.reflected_damping());
        let (r, l) = (m.armature_resistance, m.armature_inductance);
        let a = nalgebra::Matrix2::new(
            -r / l,
            -m.back_emf_constant * n / l,
            n * m.torque_constant / jr,
            -br / jr,
        );
        let b = nalgebra::Vector2::new(v / l, -load / jr);
        let a_inv_b = a.try_inverse().unwrap() * b;
        let f = |i: f64, s: f64| {
            let di = m.current_rate(
                &Vector6::repeat(v),
                &Vector6::repeat(i),
                &Vector6::repeat(s),
            )[0];
            (di, (m.force_constant() * i - br * s - load) / jr)
        };
        let (mut i, mut s, h) = (0.0, 0.0, 1e-6);
        for k in 1..=20_000 {
            (i, s) = rk4_step(&f, (i, s), h);
            if k % 1000 == 0 {
                let t = k as f64 * h;
                let x = ((a * t).exp() - nalgebra::Matrix2::identity()) * a_inv_b;
                assert!(
                    (i - x[0]).abs() < 1e-9 * (1.0 + x[0].abs()),
                    "t = {t}: {i} vs {}",
                    x[0]
                );
                assert!((s - x[1]).abs() < 1e-9, "t = {t}: {s} vs {}", x[1]);
            }
        }
        // With the rotor held, the current rises with τ_e = L_a/R_a: 1 − e⁻¹ of V/R at τ_e.
        let tau = l / r;
        let locked = |i: f64, _: f64| {
            let di = m.current_rate(&Vector6::repeat(v), &Vector6::repeat(i), &Vector6::zeros())[0];
            (di, 0.0)
        };
        let (mut i, h) = (0.0, tau / 10_000.0);
        for _ in 0..10_000 {
            (i, _) = rk4_step(&locked, (i, 0.0), h);
        }
        assert!((i / (v / r) - (1.0 - (-1.0f64).exp())).abs() < 1e-12, "{i}");
        assert!((tau - 1e-3).abs() < 1e-15);
    }

    #[test]
    fn current_loop_saturates_and_does_not_wind_up() {
        let m = motor();
        let mut cl = CurrentLoop::new(&m, DEFAULT_CURRENT_BANDWIDTH).unwrap();
        let big = Vector6::repeat(1e3);
        let v = cl.update(&m, &big, &Vector6::zeros(), &Vector6::zeros(), 1e-4);
        assert!(v.iter().all(|x| (*x - m.max_voltage).abs() < 1e-12));
        for _ in 0..10_000 {
            cl.update(&m, &big, &Vector6::zeros(), &Vector6::zeros(), 1e-4);
        }
        // Back-calculation bounds the integrator near the saturation level.
        assert!(cl.integrator.amax() < 2.0 * m.max_voltage + big[0] * cl.kp);
        assert!(CurrentLoop::new(&m, -1.0).is_err());
    }
}
