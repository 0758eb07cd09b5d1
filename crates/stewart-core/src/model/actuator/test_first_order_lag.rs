//! A toy third actuator, built with the tests only: a first-order force lag per leg,
//! `τ u̇ = u* − u` (a crude hydraulic cylinder behind a servo valve), its force `u` as state.
//! It exists to show what a new actuator takes: this file and one registration line in
//! `mod.rs`, nothing else; the tests below run it in closed loop through the plant.

use nalgebra::Vector6;

use nalgebra::DMatrix;

use super::drive::Drive;
use super::traits::{ActuatorModel, Parameters};
use super::types::{CommandKind, LinearBlock, Table};
use crate::error::{Error, Result};

/// A first-order lag from the commanded to the applied leg force, time constant `τ` (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrderLag {
    /// `τ` (s), key `actuator.time_constant`.
    pub time_constant: f64,
}

impl ActuatorModel for FirstOrderLag {
    fn name(&self) -> &'static str {
        "first_order_lag"
    }
    fn default_substeps(&self) -> usize {
        4
    }
    fn applied_force(&self, force: &Vector6<f64>, external: &Vector6<f64>) -> Vector6<f64> {
        force + external
    }
    fn drive(&self, kind: CommandKind, _bandwidth: f64) -> Result<Drive> {
        match kind {
            CommandKind::Force => Ok(Drive::Input),
            kind => Err(Error::input(
                "command",
                format!("{kind:?} commands need DC-motor actuators"),
            )),
        }
    }
    fn validate(&self) -> Result<()> {
        crate::error::check_scalar("actuator.time_constant", self.time_constant, 0.0, true)?;
        Ok(())
    }
    fn table(&self) -> Table {
        let mut t = Table::default();
        t.put("time_constant", self.time_constant);
        t
    }
    fn wire_code(&self) -> u16 {
        2
    }
    fn has_states(&self) -> bool {
        true
    }
    fn state_rate_at(
        &self,
        command: &Vector6<f64>,
        force: &Vector6<f64>,
        _leg_rates: &Vector6<f64>,
    ) -> Vector6<f64> {
        (command - force) / self.time_constant
    }
    fn holding_state(&self, force: &Vector6<f64>) -> Vector6<f64> {
        *force
    }
    fn linear_block(
        &self,
        _force: &Vector6<f64>,
        _leg_rates: &Vector6<f64>,
        _voltage: bool,
        _bandwidth: f64,
    ) -> Result<LinearBlock> {
        let eye = DMatrix::<f64>::identity(6, 6);
        let mut b = LinearBlock::empty("force", 1.0, 6, DMatrix::zeros(6, 6));
        b.force_of_states = eye.clone();
        b.rate_of_states = &eye * (-1.0 / self.time_constant);
        b.rate_of_command = &eye / self.time_constant;
        Ok(b)
    }
}

impl Parameters for FirstOrderLag {
    fn defaults() -> Self {
        FirstOrderLag {
            time_constant: 5e-3,
        }
    }
    fn from_table(mut t: Table) -> Result<Self> {
        let d = Self::defaults();
        let a = FirstOrderLag {
            time_constant: t.take("time_constant")?.unwrap_or(d.time_constant),
        };
        t.finish("first_order_lag", &["time_constant"])?;
        Ok(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Controller, PdPlus, Plant, Platform, Pose, RunOptions};
    use nalgebra::Vector3;

    fn lag_platform(tau: f64) -> Platform {
        let text = format!("[actuator]\nkind = \"first_order_lag\"\ntime_constant = {tau}\n");
        Platform::from_toml_str(&text).unwrap()
    }

    /// Holds a set point from an offset start by PD+; returns the final legs and, per tick,
    /// the command and the applied force before and after it.
    #[allow(clippy::type_complexity)]
    fn hold(
        platform: Platform,
    ) -> (
        Vector6<f64>,
        Vec<(Vector6<f64>, Vector6<f64>, Vector6<f64>)>,
    ) {
        let mut plant = Plant::new(platform.clone(), RunOptions::default()).unwrap();
        let home = platform.home();
        let start = Pose {
            position: home.position + Vector3::new(0.004, -0.003, 0.006),
            rotation: home.rotation,
        };
        let reference = crate::JointReference {
            q: platform.inverse_kinematics(&home).unwrap().length,
            qd: Vector6::zeros(),
            qdd: Vector6::zeros(),
        };
        let mut law = PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap();
        let mut m = plant.reset(&start, &Vector6::zeros()).unwrap();
        let mut ticks = Vec::new();
        for _ in 0..3000 {
            let (u, _) = plant.control(&mut law, &m, &reference).unwrap();
            let before = plant.state().current;
            m = plant.step(&u).unwrap();
            ticks.push((u, before, plant.state().current));
        }
        law.reset();
        (plant.true_joint_state().unwrap().0, ticks)
    }

    #[test]
    fn the_lag_is_read_written_and_checked_as_any_actuator() {
        let p = lag_platform(0.02);
        assert_eq!(p.actuator.name(), "first_order_lag");
        assert_eq!(Platform::from_toml_str(&p.to_toml_string()).unwrap(), p);
        assert!(Platform::from_toml_str(
            "[actuator]\nkind = \"first_order_lag\"\ntime_constant = 0"
        )
        .is_err());
        assert!(Platform::from_toml_str(
            "[actuator]\nkind = \"first_order_lag\"\nscrew_lead = 0.004"
        )
        .is_err());
    }

    #[test]
    fn in_closed_loop_the_force_lags_the_command_by_tau_and_settles_as_the_ideal_actuator() {
        let tau = 5e-3;
        let (legs, ticks) = hold(lag_platform(tau));
        // Over a period T the held command u* moves the force as u(T) = u* + (u0 − u*)e^{−T/τ}
        // (the lag does not see the legs): RK4 with 4 substeps of T/τ/4 = 0.05 is exact to
        // about 3e-9 of the step.
        let decay = (-1e-3 / tau).exp();
        for (u, before, after) in &ticks {
            let exact = u + (before - u) * decay;
            let step = (before - u).amax();
            assert!(
                (after - exact).amax() <= 1e-8 * step + 1e-12,
                "{after} vs {exact}"
            );
        }
        // The loop settles where the ideal actuator's does: on the set point, the force equal
        // to the command (the gravity hold).
        let (ideal, _) = hold(Platform::default().with_ideal_actuators());
        let target = lag_platform(tau)
            .inverse_kinematics(&Platform::default().home())
            .unwrap()
            .length;
        assert!((legs - target).amax() < 1e-9, "{legs} vs {target}");
        assert!((legs - ideal).amax() < 1e-9, "{legs} vs {ideal}");
        let (u, _, after) = ticks.last().unwrap();
        assert!((after - u).amax() < 1e-9 * u.amax(), "{after} vs {u}");
    }
}
