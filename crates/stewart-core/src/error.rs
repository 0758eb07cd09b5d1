//! Errors of the core: data, not strings, so that callers can act on them.

use thiserror::Error;

/// Why forward kinematics stopped without converging.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum FkFailure {
    /// The iteration limit was reached.
    MaxIterations,
    /// A Newton step was not finite.
    NonFiniteStep,
    /// The scaled condition number passed its limit (near a singularity).
    Singular,
}

impl std::fmt::Display for FkFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FkFailure::MaxIterations => "iteration limit reached",
            FkFailure::NonFiniteStep => "non-finite Newton step",
            FkFailure::Singular => "singular Jacobian",
        })
    }
}

/// Every failure the core reports. Variants carry the numbers a user needs.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter (file key) is missing its meaning: wrong shape, unknown, or physically impossible.
    #[error("parameter `{key}`: {reason}")]
    Parameter { key: String, reason: String },

    /// An input value that is not finite, or otherwise unusable.
    #[error("invalid `{name}`: {reason}")]
    InvalidInput { name: String, reason: String },

    /// A pose whose leg lengths leave the stroke limits.
    #[error("leg {leg} would be {length:.6} m long, outside the stroke [{min}, {max}] m")]
    UnreachablePose {
        leg: usize,
        length: f64,
        min: f64,
        max: f64,
    },

    /// A pose at or near a singularity of the Jacobian.
    #[error("singular configuration: scaled condition number {kappa:.4e} exceeds {limit:.4e}")]
    Singular { kappa: f64, limit: f64 },

    /// Forward kinematics did not converge.
    #[error(
        "forward kinematics did not converge ({reason}) after {iterations} iterations, residual {residual:.3e} m"
    )]
    ForwardKinematics {
        reason: FkFailure,
        iterations: usize,
        residual: f64,
    },

    /// A simulation stopped by an event at `time` (s).
    #[error("simulation stopped at t = {time:.6} s: {event}")]
    Simulation {
        time: f64,
        event: crate::plant::Event,
    },
}

impl Error {
    pub(crate) fn parameter(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Parameter {
            key: key.into(),
            reason: reason.into(),
        }
    }

    pub(crate) fn input(name: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidInput {
            name: name.into(),
            reason: reason.into(),
        }
    }
}

/// Result type of the core.
pub type Result<T> = std::result::Result<T, Error>;

/// Refuses a slice with a non-finite entry, naming it and the index.
pub(crate) fn check_finite(name: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::input(
            name,
            format!("element {i} is {} (must be finite)", values[i]),
        )),
    }
}

/// A number for a message: 12 significant digits, without the noise of binary fractions
/// (`1.0010000000000001` reads `1.001`), in exponent form when very large or small.
pub fn num(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    if rounded.abs() >= 1e7 || rounded.abs() < 1e-5 {
        format!("{rounded:e}")
    } else {
        format!("{rounded}")
    }
}
