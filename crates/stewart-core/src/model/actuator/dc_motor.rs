//! The DC motor and ball screw per leg as an actuator (seed eq. 9–10, docs/equations.md §3):
//! the force it applies, the reflected inertia and damping the laws see, its parameter table,
//! limits and linear block. Its data, [`DcMotorParams`], is in [`super::motor`].

use nalgebra::{DMatrix, Vector6};

use super::drive::{CurrentLoop, Drive};
use super::motor::DcMotorParams;
use super::traits::{ActuatorModel, Parameters};
use super::types::{CommandKind, Electrical, LinearBlock, Table};
use crate::error::Result;
use crate::pose::Legs;

/// The parameter file's keys of a DC motor, in the order files are written.
const KEYS: [&str; 9] = [
    "armature_resistance",
    "armature_inductance",
    "torque_constant",
    "back_emf_constant",
    "rotor_inertia",
    "rotor_damping",
    "screw_lead",
    "max_voltage",
    "max_current",
];

impl Parameters for DcMotorParams {
    fn defaults() -> Self {
        DcMotorParams {
            armature_resistance: 1.0,
            armature_inductance: 1.0e-3,
            torque_constant: 0.05,
            back_emf_constant: 0.05,
            rotor_inertia: 1.0e-6,
            rotor_damping: 1.0e-6,
            screw_lead: 0.004,
            max_voltage: 24.0,
            max_current: None,
        }
    }
    fn from_table(mut t: Table) -> Result<Self> {
        let d = Self::defaults();
        let m = DcMotorParams {
            armature_resistance: t.take(KEYS[0])?.unwrap_or(d.armature_resistance),
            armature_inductance: t.take(KEYS[1])?.unwrap_or(d.armature_inductance),
            torque_constant: t.take(KEYS[2])?.unwrap_or(d.torque_constant),
            back_emf_constant: t.take(KEYS[3])?.unwrap_or(d.back_emf_constant),
            rotor_inertia: t.take(KEYS[4])?.unwrap_or(d.rotor_inertia),
            rotor_damping: t.take(KEYS[5])?.unwrap_or(d.rotor_damping),
            screw_lead: t.take(KEYS[6])?.unwrap_or(d.screw_lead),
            max_voltage: t.take(KEYS[7])?.unwrap_or(d.max_voltage),
            max_current: t.take(KEYS[8])?.or(d.max_current),
        };
        t.finish("dc_motor_ball_screw", &KEYS)?;
        Ok(m)
    }
}

impl ActuatorModel for DcMotorParams {
    fn name(&self) -> &'static str {
        "dc_motor_ball_screw"
    }
    #[inline]
    fn has_states(&self) -> bool {
        true
    }
    fn default_substeps(&self) -> usize {
        crate::defaults::SUBSTEPS_DC_MOTOR
    }
    #[inline]
    fn reflected_inertia(&self) -> f64 {
        DcMotorParams::reflected_inertia(self)
    }
    #[inline]
    fn reflected_damping(&self) -> f64 {
        DcMotorParams::reflected_damping(self)
    }
    #[inline]
    fn applied_force(&self, current: &Vector6<f64>, external: &Vector6<f64>) -> Vector6<f64> {
        self.torque_force(current) + external
    }
    #[inline]
    fn state_rate_at(
        &self,
        voltage: &Vector6<f64>,
        current: &Vector6<f64>,
        leg_rates: &Vector6<f64>,
    ) -> Vector6<f64> {
        self.current_rate(voltage, current, leg_rates)
    }
    #[inline]
    fn stored_energy(&self, legs: &Legs, twist: &Vector6<f64>, current: &Vector6<f64>) -> f64 {
        let qd = legs.rates(twist);
        0.5 * DcMotorParams::reflected_inertia(self) * qd.norm_squared()
            + 0.5 * self.armature_inductance * current.norm_squared()
    }
    fn holding_state(&self, force: &Vector6<f64>) -> Vector6<f64> {
        force / self.force_constant()
    }
    fn holding_command(&self, kind: CommandKind, force: &Vector6<f64>) -> Vector6<f64> {
        match kind {
            CommandKind::Force => *force,
            CommandKind::Current => self.holding_state(force),
            CommandKind::Voltage => self.holding_state(force) * self.armature_resistance,
        }
    }
    fn command_limit(&self, kind: CommandKind) -> f64 {
        let stall = self.max_voltage / self.armature_resistance;
        match kind {
            CommandKind::Voltage => self.max_voltage,
            CommandKind::Current => stall,
            CommandKind::Force => stall * self.force_constant(),
        }
    }
    fn summary_limits(&self) -> (Option<f64>, Option<f64>) {
        (Some(self.max_voltage), self.max_current)
    }
    fn wire_code(&self) -> u16 {
        1
    }
    fn table(&self) -> Table {
        let mut t = Table::default();
        let values = [
            self.armature_resistance,
            self.armature_inductance,
            self.torque_constant,
            self.back_emf_constant,
            self.rotor_inertia,
            self.rotor_damping,
            self.screw_lead,
            self.max_voltage,
        ];
        for (k, v) in KEYS.iter().zip(values) {
            t.put(k, v);
        }
        if let Some(c) = self.max_current {
            t.put(KEYS[8], c);
        }
        t
    }
    fn set_reflected(&mut self, j_r: f64, viscous: f64) -> std::result::Result<f64, String> {
        if j_r <= 0.0 {
            return Err(format!("{j_r} kg must be > 0 for a DC motor"));
        }
        let n2 = self.ratio().powi(2);
        self.rotor_inertia = j_r / n2;
        let b_r = DcMotorParams::reflected_damping(self);
        if b_r <= viscous {
            Ok(viscous - b_r)
        } else {
            self.rotor_damping = viscous / n2;
            Ok(0.0)
        }
    }
    fn electrical(&self) -> Option<Electrical> {
        Some(Electrical {
            resistance: self.armature_resistance,
            inductance: self.armature_inductance,
            emf: self.back_emf_constant * self.ratio(),
        })
    }
    fn linear_block(
        &self,
        force: &Vector6<f64>,
        leg_rates: &Vector6<f64>,
        voltage: bool,
        bandwidth: f64,
    ) -> Result<LinearBlock> {
        let nkt = self.force_constant();
        let emf = self.back_emf_constant * self.ratio();
        let (ra, la) = (self.armature_resistance, self.armature_inductance);
        let current = force / nkt;
        let eye = DMatrix::<f64>::identity(6, 6);
        let (command, per, k) = if voltage {
            ("voltage", 0.0, 6)
        } else {
            ("current", nkt, 12)
        };
        let mut b = LinearBlock::empty(command, per, k, DMatrix::zeros(6, 6));
        b.current = current;
        b.voltage = current * ra + leg_rates * emf;
        b.force_of_states
            .view_mut((0, 0), (6, 6))
            .copy_from(&(&eye * nkt));
        if voltage {
            // L_a di/dt = V − R_a i − k_b N L̇.
            b.rate_of_leg_rates.copy_from(&(&eye * (-emf / la)));
            b.rate_of_states.copy_from(&(&eye * (-ra / la)));
            b.rate_of_command.copy_from(&(&eye / la));
        } else {
            // V = K_pi (i* − i) + x_I + k_b N L̇ cancels the back-EMF:
            // L_a di/dt = K_pi (i* − i) + x_I − R_a i,  ẋ_I = K_ii (i* − i).
            let cl = CurrentLoop::new(self, bandwidth)?;
            let (kpi, kii) = (cl.kp, cl.ki);
            let r = &mut b.rate_of_states;
            r.view_mut((0, 0), (6, 6))
                .copy_from(&(&eye * (-(kpi + ra) / la)));
            r.view_mut((0, 6), (6, 6)).copy_from(&(&eye / la));
            r.view_mut((6, 0), (6, 6)).copy_from(&(&eye * -kii));
            let u = &mut b.rate_of_command;
            u.view_mut((0, 0), (6, 6)).copy_from(&(&eye * (kpi / la)));
            u.view_mut((6, 0), (6, 6)).copy_from(&(&eye * kii));
        }
        Ok(b)
    }
    fn drive_period(
        &self,
        phi: &DMatrix<f64>,
        gamma: &DMatrix<f64>,
        c_qd: &DMatrix<f64>,
        h: f64,
        substeps: usize,
        bandwidth: f64,
    ) -> Option<Result<[DMatrix<f64>; 4]>> {
        Some(
            CurrentLoop::new(self, bandwidth)
                .map(|cl| cl.period_map(self, phi, gamma, c_qd, h, substeps)),
        )
    }
    fn drive(&self, kind: CommandKind, bandwidth: f64) -> Result<Drive> {
        Ok(Drive::Motor {
            motor: *self,
            kind,
            current_loop: CurrentLoop::new(self, bandwidth)?,
        })
    }
    fn validate(&self) -> Result<()> {
        use crate::error::check_scalar as scalar;
        let m = self;
        scalar(
            "actuator.armature_resistance",
            m.armature_resistance,
            0.0,
            true,
        )?;
        scalar(
            "actuator.armature_inductance",
            m.armature_inductance,
            0.0,
            true,
        )?;
        scalar("actuator.torque_constant", m.torque_constant, 0.0, true)?;
        scalar("actuator.back_emf_constant", m.back_emf_constant, 0.0, true)?;
        scalar("actuator.rotor_inertia", m.rotor_inertia, 0.0, false)?;
        scalar("actuator.rotor_damping", m.rotor_damping, 0.0, false)?;
        scalar("actuator.screw_lead", m.screw_lead, 0.0, true)?;
        scalar("actuator.max_voltage", m.max_voltage, 0.0, true)?;
        if let Some(c) = m.max_current {
            scalar("actuator.max_current", c, 0.0, true)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::DEFAULT_CURRENT_BANDWIDTH;
    use super::*;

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
        DcMotorParams::defaults()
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
