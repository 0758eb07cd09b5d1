//! Adaptive Slotine–Li (Slotine & Li 1987), the passivity-based law that learns the payload
//! and the drives on line (docs/adaptive.md).
//!
//! With `q̇_r = q̇_d − Λ e`, `s = ė + Λ e`:
//!
//! `u = Y(q, q̇, q̇_r, q̈_r) θ̂ − K_D s`, and per control tick
//! `θ̂_{k+1} = Π(θ̂_k − T_c Γ Y_kᵀ s_k)`,
//!
//! `Π` the projection onto the bounds `lo ≤ θ̂ ≤ hi` in the metric of `Γ⁻¹` (so that
//! `½ θ̃ᵀ Γ⁻¹ θ̃` cannot grow by it). The law is written as today's Slotine–Li on the model
//! plus the regressor times the estimate's difference from the model, `u = u_SL + Y (θ̂ − θ_0)`,
//! which is `Y θ̂ − K_D s` because `Y θ_0` is the model's own terms (θ_0 the model's
//! parameters, the estimate's start): with `Γ = 0` the estimate never moves and the law is
//! Slotine–Li bit for bit.
//!
//! `θ` is the model's parameter vector of the regressor (the shared form, 17
//! numbers: the platform's ten inertial parameters in T, the legs' four base parameters, the
//! reflected rotor inertia, the viscous coefficient and the Coulomb level) and `Y` its
//! regressor ([`crate::regressor`]), evaluated from the pose terms the law already has. The
//! model's Stribeck excess `F_s − F_c`, which `θ` does not hold, stays in `u_SL` as modelled.
//!
//! In the registry ([`Law`]) its parameters are `lambda`, `kd`, `gamma` (17 × 17), `lower`,
//! `upper` (17 each) and `force_limit`; its serde form adds the run's state (the update
//! period, the true parameters if known, `θ̂` and the estimate last used), so that a law
//! pickled mid-run continues bit for bit.

use nalgebra::{DMatrix, SMatrix, SVector, Vector6};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use crate::control::feedback::{SlotineLi, KD_SLIDING, LAMBDA};
use crate::controller::{ControlInput, Controller};
use crate::error::{Error, Result};
use crate::platform::Platform;
use crate::registry::{Extended, Law, Param, ParamDefault, Shape, FORCE_LIMIT};
use crate::regressor::{parameter_info, Regressor, Sharing};

/// The number of adapted parameters (θ shared by the legs).
pub const N_THETA: usize = 17;

/// A parameter vector of the adaptive law.
pub type Theta = SVector<f64, N_THETA>;

/// A `Γ` or any other square matrix over the parameters.
pub type ThetaMatrix = SMatrix<f64, N_THETA, N_THETA>;

/// The adapted parameters of a platform: [`Platform::parameters`] (shared).
pub fn parameters(platform: &Platform) -> Theta {
    Theta::from_column_slice(&platform.parameters(Sharing::Shared))
}

/// The adapted parameters' names, in order.
pub fn parameter_names() -> Vec<String> {
    parameter_info(Sharing::Shared)
        .into_iter()
        .map(|p| p.name)
        .collect()
}

/// `Y(q, q̇, v, a)` at the input's state, into `out`.
fn regressor_into(input: &ControlInput, v: &Vector6<f64>, a: &Vector6<f64>, out: &mut Regressor) {
    let task = &input.model.task;
    input.platform.regressor_into(
        &task.pose,
        &task.legs,
        input.model.jacobian_factor(),
        &input.qd,
        v,
        a,
        Sharing::Shared,
        out,
    );
}

/// The diagonal of `Γ` in the law's PD tuning ([`Law::tuning`], the robustness study's):
/// the platform's (a payload's) ten inertial parameters adapted, 500 for the mass, 5 for the
/// first moment, 0.05 for the inertia (SI units); the legs, the drives and the friction kept
/// at the model's values (docs/adaptive.md).
pub const TUNED_GAMMA: [f64; N_THETA] = [
    500.0, 5.0, 5.0, 5.0, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
];

/// The adaptive Slotine–Li law (see the module's documentation).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "Form", into = "Form")]
pub struct AdaptiveSlotineLi {
    /// The fixed part: `Λ`, `K_D` and the force limit.
    pub base: SlotineLi,
    gamma: ThetaMatrix,
    /// The pseudo-inverse of `Γ` (its inverse on its range), for the Lyapunov function.
    gamma_pinv: ThetaMatrix,
    gamma_diagonal: bool,
    gamma_zero: bool,
    lower: Theta,
    upper: Theta,
    /// The control period `T_c` (s) of the update: the run's, set by [`Controller::begin_run`].
    period: f64,
    /// The true parameters (the plant's) when known: the Lyapunov function then holds
    /// `½ θ̃ᵀ Γ⁻¹ θ̃`.
    truth: Option<Theta>,
    /// `θ̂`, from the run's first tick on (the model's parameters clamped into the bounds).
    theta: Option<Theta>,
    /// `θ̂` used by the last command (the recorded estimate).
    used: Theta,
    /// The regressor's workspace.
    y: Regressor,
}

impl PartialEq for AdaptiveSlotineLi {
    /// Settings and state; the regressor's workspace is not compared.
    fn eq(&self, o: &Self) -> bool {
        self.base == o.base
            && self.gamma == o.gamma
            && self.lower == o.lower
            && self.upper == o.upper
            && self.period == o.period
            && self.truth == o.truth
            && self.theta == o.theta
            && self.used == o.used
    }
}

/// Checks that `gamma` is symmetric positive semidefinite (within rounding) and returns its
/// pseudo-inverse.
fn check_gamma(gamma: &ThetaMatrix) -> Result<ThetaMatrix> {
    if let Some(i) = gamma.iter().position(|x| !x.is_finite()) {
        return Err(Error::input(
            "gamma",
            format!(
                "entry ({}, {}) is {}; Γ must be finite",
                i % N_THETA,
                i / N_THETA,
                gamma[i]
            ),
        ));
    }
    let scale = gamma.amax();
    for i in 0..N_THETA {
        for j in 0..i {
            if (gamma[(i, j)] - gamma[(j, i)]).abs() > 1e-12 * scale {
                return Err(Error::input(
                    "gamma",
                    format!(
                        "Γ is not symmetric: entry ({i}, {j}) is {} and ({j}, {i}) is {}",
                        gamma[(i, j)],
                        gamma[(j, i)]
                    ),
                ));
            }
        }
    }
    if scale == 0.0 {
        return Ok(ThetaMatrix::zeros());
    }
    let eig = DMatrix::from_column_slice(N_THETA, N_THETA, gamma.as_slice()).symmetric_eigen();
    let tol = 1e-12 * scale * N_THETA as f64;
    if let Some(k) = eig.eigenvalues.iter().position(|l| *l < -tol) {
        return Err(Error::input(
            "gamma",
            format!(
                "Γ is not positive semidefinite: it has the eigenvalue {} (along {:?})",
                eig.eigenvalues[k],
                eig.eigenvectors.column(k).as_slice()
            ),
        ));
    }
    let mut pinv = ThetaMatrix::zeros();
    for k in 0..N_THETA {
        let l = eig.eigenvalues[k];
        if l > tol {
            let v = Theta::from_iterator(eig.eigenvectors.column(k).iter().copied());
            pinv += v * v.transpose() / l;
        }
    }
    Ok(pinv)
}

impl AdaptiveSlotineLi {
    /// The law with gains `Λ`, `K_D` (as [`SlotineLi::new`]), adaptation gain `Γ` (symmetric
    /// positive semidefinite; zero rows and columns leave their parameters at the model's)
    /// and bounds `lower ≤ upper` (infinite for none). Refuses, naming it, a `Γ` that is not
    /// symmetric positive semidefinite or a bound that is NaN or crosses its partner.
    pub fn new(base: SlotineLi, gamma: ThetaMatrix, lower: Theta, upper: Theta) -> Result<Self> {
        let law = Self::assemble(base, gamma, lower, upper);
        law.check_settings()?;
        Ok(law)
    }

    /// The law at the start of a run, its derived terms computed (`Γ⁺` zero for a `Γ` that
    /// [`Self::check_settings`] refuses).
    fn assemble(base: SlotineLi, gamma: ThetaMatrix, lower: Theta, upper: Theta) -> Self {
        let gamma_pinv = check_gamma(&gamma).unwrap_or_else(|_| ThetaMatrix::zeros());
        let gamma_diagonal =
            (0..N_THETA).all(|i| (0..N_THETA).all(|j| i == j || gamma[(i, j)] == 0.0));
        let gamma_zero = gamma.iter().all(|x| *x == 0.0);
        AdaptiveSlotineLi {
            base,
            gamma,
            gamma_pinv,
            gamma_diagonal,
            gamma_zero,
            lower,
            upper,
            period: crate::defaults::CONTROL_PERIOD,
            truth: None,
            theta: None,
            used: Theta::zeros(),
            y: Regressor::zeros(N_THETA),
        }
    }

    /// Refuses, naming it, a `Γ` that is not symmetric positive semidefinite, a bound that is
    /// NaN or crosses its partner, and (for a restored law) a state that is not finite.
    fn check_settings(&self) -> Result<()> {
        check_gamma(&self.gamma)?;
        for i in 0..N_THETA {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            if lo.is_nan() || hi.is_nan() || lo > hi || lo == f64::INFINITY || hi == -f64::INFINITY
            {
                return Err(Error::input(
                    "bounds",
                    format!(
                        "`{}` has lower bound {lo} and upper bound {hi}; they must be numbers \
                         with lower <= upper",
                        parameter_names()[i]
                    ),
                ));
            }
        }
        if !(self.period.is_finite() && self.period > 0.0) {
            return Err(Error::input(
                "period",
                format!("{} must be finite and positive (s)", self.period),
            ));
        }
        let state = [
            ("truth", self.truth.as_ref()),
            ("theta", self.theta.as_ref()),
            ("used", Some(&self.used)),
        ];
        for (name, v) in state {
            if let Some(i) = v.and_then(|v| v.iter().position(|x| !x.is_finite())) {
                return Err(Error::input(
                    name,
                    format!("`{}` is not finite", parameter_names()[i]),
                ));
            }
        }
        Ok(())
    }

    /// `Γ`.
    pub fn gamma(&self) -> &ThetaMatrix {
        &self.gamma
    }

    /// The bounds `(lower, upper)`.
    pub fn bounds(&self) -> (&Theta, &Theta) {
        (&self.lower, &self.upper)
    }

    /// The control period of the update (s).
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Sets the control period of the update (s), refusing one that is not finite and
    /// positive.
    pub fn set_period(&mut self, period: f64) -> Result<()> {
        if !(period.is_finite() && period > 0.0) {
            return Err(Error::input(
                "control_period",
                format!("{period} must be finite and positive (s)"),
            ));
        }
        self.period = period;
        Ok(())
    }

    /// The true parameters of the Lyapunov function's `θ̃`, if known.
    pub fn truth(&self) -> Option<&Theta> {
        self.truth.as_ref()
    }

    /// Sets (or clears) the true parameters.
    pub fn set_truth(&mut self, truth: Option<Theta>) {
        self.truth = truth;
    }

    /// The current estimate `θ̂`: on the model `platform`, its parameters (clamped into the
    /// bounds) before the first tick of a run.
    pub fn estimate_on(&self, platform: &Platform) -> Theta {
        self.theta
            .unwrap_or_else(|| self.clamped(&parameters(platform)))
    }

    fn clamped(&self, th: &Theta) -> Theta {
        th.zip_zip_map(&self.lower, &self.upper, |x, lo, hi| x.clamp(lo, hi))
    }

    /// The reference terms `q̇_r`, `q̈_r` and `s`, computed as [`SlotineLi`] does.
    fn references(&self, input: &ControlInput) -> (Vector6<f64>, Vector6<f64>, Vector6<f64>) {
        let (e, ed) = input.errors();
        let r = &input.reference;
        let lambda = &self.base.lambda;
        let qr_dot = r.qd - lambda.component_mul(&e);
        let qr_ddot = r.qdd - lambda.component_mul(&ed);
        let s = ed + lambda.component_mul(&e);
        (qr_dot, qr_ddot, s)
    }

    /// The forces at the present estimate; with `s` when `need` (the regressor then in
    /// `self.y`, at `q̇_r`, `q̈_r`).
    fn force_with(
        &mut self,
        input: &ControlInput,
        need: bool,
    ) -> (Vector6<f64>, Option<Vector6<f64>>) {
        // u = u_SL + Y (θ̂ − θ_P) on the input's model P: Y θ_P is P's own terms.
        let own = parameters(input.platform);
        let theta = match self.theta {
            Some(t) => t,
            None => *self.theta.insert(self.clamped(&own)),
        };
        let delta = theta - own;
        let u = self.base.force(input);
        let moved = delta.iter().any(|x| *x != 0.0);
        if !moved && !need {
            return (u, None);
        }
        let (qr_dot, qr_ddot, s) = self.references(input);
        regressor_into(input, &qr_dot, &qr_ddot, &mut self.y);
        let u = if moved {
            let mut yd = Vector6::zeros();
            for (j, d) in delta.iter().enumerate() {
                if *d != 0.0 {
                    yd += self.y.column(j) * *d;
                }
            }
            u + yd
        } else {
            u
        };
        (u, Some(s))
    }

    /// One adaptation step from `Yᵀ s`, projected onto the bounds.
    fn adapt(&mut self, g: &Theta) {
        let Some(theta) = self.theta else {
            return;
        };
        let step = if self.gamma_diagonal {
            -self.gamma.diagonal().component_mul(g) * self.period
        } else {
            self.projected_step(&theta, g)
        };
        self.theta = Some(self.clamped(&(theta + step)));
    }

    /// `−T_c Γ_A g` with `Γ_A = Γ − Γ_{:,A} Γ_AA⁺ Γ_{A,:}`, `A` the parameters at a bound that
    /// the step would push out (Ioannou & Sun's projection onto the active faces of the box).
    fn projected_step(&self, theta: &Theta, g: &Theta) -> Theta {
        let gamma = DMatrix::from_column_slice(N_THETA, N_THETA, self.gamma.as_slice());
        let gv = nalgebra::DVector::from_column_slice(g.as_slice());
        let mut active: Vec<usize> = Vec::new();
        let mut step = -(&gamma * &gv) * self.period;
        for _ in 0..N_THETA {
            let new: Vec<usize> = (0..N_THETA)
                .filter(|i| {
                    !active.contains(i)
                        && ((theta[*i] <= self.lower[*i] && step[*i] < 0.0)
                            || (theta[*i] >= self.upper[*i] && step[*i] > 0.0))
                })
                .collect();
            if new.is_empty() {
                break;
            }
            active.extend(new);
            let cols = gamma.select_columns(active.iter());
            let aa = cols.select_rows(active.iter());
            let eps = 1e-14 * aa.amax().max(f64::MIN_POSITIVE);
            let Some(inv) = aa.pseudo_inverse(eps).ok() else {
                break;
            };
            let reduced = &gamma - &cols * inv * cols.transpose();
            step = -(reduced * &gv) * self.period;
            for i in &active {
                step[*i] = 0.0;
            }
        }
        Theta::from_iterator(step.iter().copied())
    }
}

impl Controller for AdaptiveSlotineLi {
    fn name(&self) -> &'static str {
        "adaptive_slotine_li"
    }
    /// The forces at the present estimate, which stays as it is.
    fn force(&mut self, input: &ControlInput) -> Vector6<f64> {
        self.force_with(input, false).0
    }
    /// `½ sᵀ (M_q + J_r I) s + eᵀ Λ K_D e`, plus `½ θ̃ᵀ Γ⁻¹ θ̃` (on the range of `Γ`) when
    /// the true parameters are known.
    fn lyapunov(&self, input: &ControlInput) -> f64 {
        let v = self.base.lyapunov(input);
        match &self.truth {
            Some(truth) => {
                let err = self.estimate_on(input.platform) - truth;
                v + 0.5 * err.dot(&(self.gamma_pinv * err))
            }
            None => v,
        }
    }
    fn force_limit(&self) -> Option<f64> {
        self.base.force_limit
    }
    /// Forgets the estimate: the next tick starts again from the model's parameters.
    fn reset(&mut self) {
        self.theta = None;
        self.used = Theta::zeros();
    }
    fn begin_run(&mut self, plant: Option<&Platform>, control_period: f64) {
        self.truth = plant.map(parameters);
        if control_period.is_finite() && control_period > 0.0 {
            self.period = control_period;
        }
    }
    /// The command at the present estimate, then one adaptation step.
    fn command(&mut self, input: &ControlInput) -> Vector6<f64> {
        let (u, s) = self.force_with(input, !self.gamma_zero);
        self.used = self.theta.unwrap_or_else(Theta::zeros);
        if let (Some(s), false) = (s, self.gamma_zero) {
            let g = Theta::from_fn(|j, _| self.y.column(j).dot(&s));
            if g.iter().all(|x| x.is_finite()) {
                self.adapt(&g);
            }
        }
        self.clamp(u)
    }
    fn command_held(&mut self, input: &ControlInput) -> Vector6<f64> {
        let u = self.force(input);
        self.clamp(u)
    }
    fn estimate(&self) -> &[f64] {
        self.used.as_slice()
    }
    fn estimate_names(&self) -> Vec<String> {
        parameter_names()
    }
}

const GAMMA: Param = Param::required(
    "gamma",
    "SI, per parameter pair",
    Shape::Square(N_THETA),
    "adaptation gain Γ over θ (symmetric positive semidefinite): a number γ for γ I, 17 \
     numbers for its diagonal, or 17 rows of 17",
);
const LOWER: Param = Param::with_default(
    "lower",
    "θ's units",
    Shape::Vector(N_THETA),
    ParamDefault::Absent,
    "lower bounds of θ̂ (-inf for none); none when absent",
);
const UPPER: Param = Param::with_default(
    "upper",
    "θ's units",
    Shape::Vector(N_THETA),
    ParamDefault::Absent,
    "upper bounds of θ̂ (inf for none); none when absent",
);

impl Law for AdaptiveSlotineLi {
    const NAME: &'static str = "adaptive_slotine_li";
    const LABEL: &'static str = "adaptive Slotine–Li";
    const SUMMARY: &'static str = "u = Y(q, q̇, q̇_r, q̈_r) θ̂ − K_D s, θ̂ ← Π(θ̂ − T_c Γ Yᵀ s)";
    const PARAMS: &'static [Param] = &[LAMBDA, KD_SLIDING, GAMMA, LOWER, UPPER, FORCE_LIMIT];
    fn check(&self) -> Result<()> {
        Law::check(&self.base)?;
        self.check_settings()
    }
    /// Slotine–Li's tuning (`Λ = K_p / K_d`, the same `K_D`) and `Γ` = [`TUNED_GAMMA`].
    fn tuning(kp: f64, kd: f64, _mass: f64) -> Option<Value> {
        Some(json!({"lambda": kp / kd, "kd": kd, "gamma": TUNED_GAMMA.to_vec()}))
    }
}

/// The law's serde form: its parameters under their registry names, then the run's state.
#[derive(Serialize, Deserialize)]
struct Form {
    lambda: Vector6<f64>,
    kd: Vector6<f64>,
    /// `Γ`, row by row.
    gamma: Vec<Vec<f64>>,
    /// `None`: no bounds.
    #[serde(default)]
    lower: Option<Vec<Extended>>,
    #[serde(default)]
    upper: Option<Vec<Extended>>,
    #[serde(default)]
    force_limit: Option<f64>,
    /// Not a parameter: absent in a parameter table, present in a law's bytes.
    #[serde(default)]
    state: Option<State>,
}

/// The run's state of [`Form`].
#[derive(Serialize, Deserialize)]
struct State {
    period: f64,
    truth: Option<Vec<f64>>,
    theta: Option<Vec<f64>>,
    used: Vec<f64>,
}

/// A vector of θ's length from `v`, naming `name` otherwise.
fn theta_of(name: &str, v: &[f64]) -> Result<Theta> {
    if v.len() != N_THETA {
        return Err(Error::input(
            name,
            format!("expected {N_THETA} numbers, got {}", v.len()),
        ));
    }
    Ok(Theta::from_column_slice(v))
}

fn bound_of(name: &str, v: Option<Vec<Extended>>, none: f64) -> Result<Theta> {
    match v {
        None => Ok(Theta::repeat(none)),
        Some(v) => theta_of(name, &v.iter().map(|x| x.0).collect::<Vec<_>>()),
    }
}

impl TryFrom<Form> for AdaptiveSlotineLi {
    type Error = Error;
    /// The law of a serde form, its sizes checked; [`Law::check`] checks the values.
    fn try_from(f: Form) -> Result<Self> {
        if f.gamma.len() != N_THETA || f.gamma.iter().any(|r| r.len() != N_THETA) {
            return Err(Error::input(
                "gamma",
                format!("expected {N_THETA} rows of {N_THETA} numbers"),
            ));
        }
        let rows: Vec<f64> = f.gamma.concat();
        let base = SlotineLi {
            lambda: f.lambda,
            kd: f.kd,
            force_limit: f.force_limit,
        };
        let lower = bound_of("lower", f.lower, f64::NEG_INFINITY)?;
        let upper = bound_of("upper", f.upper, f64::INFINITY)?;
        let mut law = Self::assemble(base, ThetaMatrix::from_row_slice(&rows), lower, upper);
        if let Some(s) = f.state {
            law.period = s.period;
            law.truth = s.truth.map(|t| theta_of("truth", &t)).transpose()?;
            law.theta = s.theta.map(|t| theta_of("theta", &t)).transpose()?;
            law.used = theta_of("used", &s.used)?;
        }
        Ok(law)
    }
}

impl From<AdaptiveSlotineLi> for Form {
    fn from(law: AdaptiveSlotineLi) -> Form {
        let ext = |t: &Theta| Some(t.iter().map(|x| Extended(*x)).collect());
        Form {
            lambda: law.base.lambda,
            kd: law.base.kd,
            gamma: law
                .gamma
                .row_iter()
                .map(|r| r.iter().copied().collect())
                .collect(),
            lower: ext(&law.lower),
            upper: ext(&law.upper),
            force_limit: law.base.force_limit,
            state: Some(State {
                period: law.period,
                truth: law.truth.map(|t| t.as_slice().to_vec()),
                theta: law.theta.map(|t| t.as_slice().to_vec()),
                used: law.used.as_slice().to_vec(),
            }),
        }
    }
}

impl AdaptiveSlotineLi {
    fn clamp(&self, u: Vector6<f64>) -> Vector6<f64> {
        match self.base.force_limit {
            Some(f) => u.map(|x| x.clamp(-f, f)),
            None => u,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Pose;
    use crate::test_states::{states, symmetric};
    use crate::trajectory::{JointReference, Trajectory};
    use crate::{simulate, RunOptions};
    use nalgebra::{Matrix3, Vector3};

    fn slotine_li() -> SlotineLi {
        SlotineLi::new(
            Vector6::repeat(4000.0 / 150.0),
            Vector6::repeat(150.0),
            None,
        )
        .unwrap()
    }

    fn unbounded(gamma: ThetaMatrix) -> AdaptiveSlotineLi {
        AdaptiveSlotineLi::new(
            slotine_li(),
            gamma,
            Theta::repeat(f64::NEG_INFINITY),
            Theta::repeat(f64::INFINITY),
        )
        .unwrap()
    }

    /// The law's `Y` at a state is the model's regressor: `Y θ_0` is the model's terms, so
    /// the law's `Y (θ̂ − θ_0)` correction is `Y θ̂ − u_SL − K_D s`, checked on the forces.
    #[test]
    fn forces_are_y_theta_hat_minus_kd_s() {
        let model = Platform::default();
        let mut law = unbounded(ThetaMatrix::zeros());
        let mut rnd = symmetric(3);
        for (k, (pose, twist)) in states().iter().enumerate().take(8) {
            let jd = model.joint_dynamics(pose).unwrap();
            let legs = jd.task.legs;
            let qd = legs.rates(twist);
            let reference = JointReference {
                q: legs.length + Vector6::from_fn(|_, _| 1e-3 * rnd()),
                qd: qd + Vector6::from_fn(|_, _| 0.01 * rnd()),
                qdd: Vector6::from_fn(|_, _| rnd()),
            };
            let input = ControlInput {
                platform: &model,
                model: &jd,
                q: legs.length,
                qd,
                reference,
            };
            law.reset();
            let th0 = parameters(&model);
            let change = Theta::from_fn(|i, _| 0.2 * th0[i].abs().max(1e-3) * rnd());
            law.theta = Some(th0 + change);
            let u = law.force(&input);
            let (qr_dot, qr_ddot, s) = law.references(&input);
            let y = model
                .regressor(pose, &qd, &qr_dot, &qr_ddot, Sharing::Shared)
                .unwrap();
            let th = th0 + change;
            let expected = &y * nalgebra::DVector::from_column_slice(th.as_slice())
                - law.base.kd.component_mul(&s);
            let scale = expected.amax().max(1.0);
            assert!(
                (u - Vector6::from_column_slice(expected.as_slice())).amax() <= 1e-10 * scale,
                "state {k}: {:?} vs {:?}",
                u.as_slice(),
                expected.as_slice()
            );
        }
    }

    /// Bytes of the law mid-run (θ̂ moved, a non-diagonal Γ, bounds, the plant's θ known)
    /// restore a law that gives the same commands, estimates and Lyapunov values from there
    /// on, bit for bit; its parameter table builds the law at the run's start.
    #[test]
    fn bytes_mid_run_continue_bit_for_bit() {
        use crate::control::{law_entry, restore_law};
        let model = Platform::default();
        let mut g = ThetaMatrix::from_diagonal(&Theta::from_column_slice(&TUNED_GAMMA));
        g[(0, 1)] = 1.0;
        g[(1, 0)] = 1.0;
        let th0 = parameters(&model);
        let mut lo = Theta::repeat(f64::NEG_INFINITY);
        lo[0] = th0[0] - 0.01;
        let law = AdaptiveSlotineLi::new(slotine_li(), g, lo, Theta::repeat(f64::INFINITY));
        let mut a = crate::registry::AnyLaw::new(law.unwrap());
        a.controller_mut().begin_run(Some(&payload()), 2e-3);
        let mut rnd = symmetric(5);
        let inputs: Vec<_> = states()
            .iter()
            .take(12)
            .map(|(pose, twist)| {
                let jd = model.joint_dynamics(pose).unwrap();
                let qd = jd.task.legs.rates(twist);
                let q = jd.task.legs.length;
                let r = JointReference {
                    q: q + Vector6::from_fn(|_, _| 1e-3 * rnd()),
                    qd: qd + Vector6::from_fn(|_, _| 0.01 * rnd()),
                    qdd: Vector6::from_fn(|_, _| rnd()),
                };
                (jd, q, qd, r)
            })
            .collect();
        let step = |law: &mut crate::registry::AnyLaw, k: usize| {
            let (jd, q, qd, reference) = &inputs[k];
            let input = ControlInput {
                platform: &model,
                model: jd,
                q: *q,
                qd: *qd,
                reference: *reference,
            };
            let u = law.controller_mut().command(&input);
            let v = law.controller().lyapunov(&input);
            (u, v, law.controller().estimate().to_vec())
        };
        for k in 0..6 {
            step(&mut a, k);
        }
        let mut b = restore_law(&a.to_bytes()).unwrap();
        assert_eq!(b, a);
        assert_ne!(a.controller().estimate(), th0.as_slice());
        for k in 6..12 {
            assert_eq!(step(&mut a, k), step(&mut b, k), "tick {k}");
        }
        assert_eq!(b, a);
        // The parameter table (without the state) is the law at a run's start.
        let mut table = a.to_json();
        table.as_object_mut().unwrap().remove("state");
        let fresh = law_entry("adaptive_slotine_li")
            .unwrap()
            .build(&table)
            .unwrap();
        let mut start = a.clone();
        start.controller_mut().reset();
        let f = fresh.downcast_ref::<AdaptiveSlotineLi>().unwrap();
        let s = start.downcast_ref::<AdaptiveSlotineLi>().unwrap();
        assert_eq!((f.gamma(), f.bounds()), (s.gamma(), s.bounds()));
        assert_eq!(f.base, s.base);
        // Bytes with a bad state or a Γ of the wrong size are refused by name.
        let mut bad = a.to_json();
        bad["state"]["period"] = json!(-1.0);
        let bytes = crate::registry::to_bytes(&("adaptive_slotine_li", &bad));
        let e = restore_law(&bytes).unwrap_err().to_string();
        assert!(e.contains("period"), "{e}");
        let mut bad = a.to_json();
        bad["gamma"] = json!(vec![vec![1.0; 3]; 3]);
        let bytes = crate::registry::to_bytes(&("adaptive_slotine_li", &bad));
        let e = restore_law(&bytes).unwrap_err().to_string();
        assert!(e.contains("gamma"), "{e}");
    }

    fn sine() -> Trajectory {
        let home = Platform::default().home_pose;
        Trajectory::per_axis_sine(
            home,
            Vector6::new(0.02, 0.02, 0.015, 0.05, 0.05, 0.08),
            Vector6::new(0.5, 0.7, 0.9, 0.6, 0.8, 0.4),
            Vector6::zeros(),
        )
        .unwrap()
    }

    fn run(
        plant: &Platform,
        model: &Platform,
        law: &mut dyn Controller,
        t: f64,
    ) -> crate::SimResult {
        let options = RunOptions {
            duration: t,
            model: Some(model.clone()),
            ..RunOptions::default()
        };
        simulate(plant, &sine(), law, &options, &mut |_| false, 0).unwrap()
    }

    fn payload() -> Platform {
        Platform::default()
            .with_payload(0.5, &Vector3::new(0.02, 0.0, 0.0), &Matrix3::zeros())
            .unwrap()
    }

    #[test]
    fn zero_gamma_is_slotine_li_bit_for_bit() {
        let model = Platform::default();
        let plant = payload();
        let fixed = run(&plant, &model, &mut slotine_li(), 0.3);
        let mut law = unbounded(ThetaMatrix::zeros());
        let adaptive = run(&plant, &model, &mut law, 0.3);
        assert_eq!(fixed.force, adaptive.force);
        assert_eq!(fixed.q, adaptive.q);
        // The estimate stays the model's, and is recorded per tick.
        let th0 = parameters(&model);
        assert_eq!(adaptive.theta_hat.len(), adaptive.time.len() * N_THETA);
        assert!(adaptive
            .theta_hat
            .chunks(N_THETA)
            .all(|r| r == th0.as_slice()));
    }

    #[test]
    fn adaptation_learns_the_payload_and_stays_in_bounds() {
        let model = Platform::default();
        let plant = payload();
        let gamma = ThetaMatrix::from_diagonal(&Theta::from_column_slice(&[
            50.0, 1.0, 1.0, 1.0, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0,
        ]));
        let mut law = unbounded(gamma);
        let free = run(&plant, &model, &mut law, 2.0);
        let fixed = run(&plant, &model, &mut slotine_li(), 2.0);
        let late = |r: &crate::SimResult| {
            r.q.iter()
                .zip(&r.q_desired)
                .zip(&r.time)
                .filter(|(_, t)| **t >= 1.5)
                .map(|((q, d), _)| (q - d).amax())
                .fold(0.0, f64::max)
        };
        assert!(
            late(&free) < 0.2 * late(&fixed),
            "adaptive {} vs fixed {}",
            late(&free),
            late(&fixed)
        );
        // Tight bounds around the model: the estimate never leaves them.
        let th0 = parameters(&model);
        let width = Theta::from_fn(|i, _| 0.05 * th0[i].abs() + 1e-4);
        let (lo, hi) = (th0 - width, th0 + width);
        let mut bounded = AdaptiveSlotineLi::new(slotine_li(), gamma, lo, hi).unwrap();
        let r = run(&plant, &model, &mut bounded, 1.0);
        let mut touched = false;
        for row in r.theta_hat.chunks(N_THETA) {
            for i in 0..N_THETA {
                assert!(
                    lo[i] <= row[i] && row[i] <= hi[i],
                    "{} = {}",
                    parameter_names()[i],
                    row[i]
                );
                touched |= row[i] == hi[i] || row[i] == lo[i];
            }
        }
        assert!(
            touched,
            "the bounds were never reached: the test shows nothing"
        );
    }

    #[test]
    fn non_diagonal_gamma_projection_stays_in_bounds() {
        let model = Platform::default();
        let plant = payload();
        let mut g = ThetaMatrix::zeros();
        for i in 0..4 {
            for j in 0..4 {
                g[(i, j)] = if i == j { 20.0 } else { 5.0 };
            }
        }
        let th0 = parameters(&model);
        let width = Theta::from_fn(|i, _| 0.05 * th0[i].abs() + 1e-4);
        let (lo, hi) = (th0 - width, th0 + width);
        let mut law = AdaptiveSlotineLi::new(slotine_li(), g, lo, hi).unwrap();
        let r = run(&plant, &model, &mut law, 1.0);
        for row in r.theta_hat.chunks(N_THETA) {
            for i in 0..N_THETA {
                assert!(lo[i] <= row[i] && row[i] <= hi[i]);
            }
        }
        assert!(r.theta_hat.chunks(N_THETA).any(|row| row[0] != th0[0]));
    }

    #[test]
    fn bad_gamma_and_bounds_are_refused_by_name() {
        let (lo, hi) = (Theta::repeat(-1e9), Theta::repeat(1e9));
        let mut g = ThetaMatrix::identity();
        g[(3, 3)] = -1.0;
        let e = AdaptiveSlotineLi::new(slotine_li(), g, lo, hi)
            .unwrap_err()
            .to_string();
        assert!(e.contains("gamma") && e.contains("semidefinite"), "{e}");
        let mut g = ThetaMatrix::identity();
        g[(0, 1)] = 0.5;
        let e = AdaptiveSlotineLi::new(slotine_li(), g, lo, hi)
            .unwrap_err()
            .to_string();
        assert!(e.contains("symmetric"), "{e}");
        let mut bad = lo;
        bad[2] = 2e9;
        let e = AdaptiveSlotineLi::new(slotine_li(), ThetaMatrix::identity(), bad, hi)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bounds") && e.contains(&parameter_names()[2]),
            "{e}"
        );
    }

    /// Continuous control, ideal actuators, plant = model = truth, started off the
    /// trajectory: `V` with `½ θ̃ᵀ Γ⁻¹ θ̃` never grows (to the Euler step of θ̂).
    #[test]
    fn lyapunov_function_does_not_grow_in_continuous_control() {
        let p = Platform::default().with_ideal_actuators();
        let gamma = ThetaMatrix::from_diagonal(&Theta::from_column_slice(&[
            20.0, 1.0, 1.0, 1.0, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            0.0,
        ]));
        let mut law = unbounded(gamma);
        let mut start = p.home_pose;
        start[0] += 0.004;
        start[5] += 0.02;
        let options = RunOptions {
            duration: 1.0,
            continuous_control: true,
            initial_pose: Some(Pose::from_vector(&start)),
            ..RunOptions::default()
        };
        let r = simulate(&p, &sine(), &mut law, &options, &mut |_| false, 0).unwrap();
        let v = &r.lyapunov;
        assert!(v[0] > 0.0);
        // The estimate moved (else the θ̃ term shows nothing).
        assert!(r.theta_hat.chunks(N_THETA).any(|row| row[0] != p.mass));
        for k in 1..v.len() {
            assert!(
                v[k] <= v[k - 1] * (1.0 + 1e-9) + 1e-12 * v[0],
                "V grows at tick {k}: {} -> {}",
                v[k - 1],
                v[k]
            );
        }
    }
}
