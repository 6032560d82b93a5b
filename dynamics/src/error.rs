//! The two kinds of failure: a parameter that fails its check, and a motion that
//! cannot be computed.

/// A parameter that fails its check: its key (dotted, as the unit names it) and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {reason}")]
pub struct ParamError {
    pub key: String,
    pub reason: String,
}

impl ParamError {
    pub fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            reason: reason.into(),
        }
    }
}

/// What can go wrong while computing the motion.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    #[error("state is not finite at t = {t} s (the integration diverged; try a smaller step)")]
    NonFinite { t: f64 },
    #[error("Krylov angles are singular at t = {t} s (α = {alpha} rad, ±90° is not allowed)")]
    Singular { t: f64, alpha: f64 },
    #[error("the mass matrix is not positive definite at t = {t} s")]
    MassMatrix { t: f64 },
    #[error("invalid train: {0}")]
    Chain(String),
    #[error("static equilibrium: {0}")]
    Equilibrium(String),
}
