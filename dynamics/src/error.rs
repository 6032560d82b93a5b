//! The two kinds of failure: a parameter that fails its check, and a motion that
//! cannot be computed.

/// A number as a message shows it: as Rust writes it in the usual range, in exponent
/// form beyond it (`1e-300`, not three hundred zeros).
pub fn shown(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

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
    /// The linearised train (docs/model.md §13): no steady run, or no eigenvalues.
    #[error("modes: {0}")]
    Modes(String),
    /// A wheel centre at or below the ground during the run: the tyre is compressed past
    /// its radius, which the rolling rate v / Z cannot take.
    #[error(
        "the centre of wheel {wheel} is at or below the ground (Z = {height} m) at t = {t} s: \
         its tyre is compressed past its radius (the train overturned, or the integration \
         diverged: try a smaller step)"
    )]
    Grounded { t: f64, wheel: String, height: f64 },
    /// A wheel in slip contact whose slip ratio passed `tyre::SPIN_OUT`: it spun (or
    /// locked) out of control, the drive too strong for the ground or the step too long.
    #[error(
        "wheel {wheel} spun out of control at t = {t:.4} s: its slip ratio is {kappa:.3}, beyond \
         ±{limit} (the drive is too strong for the tyre's grip, or the step too long for the \
         tyre's stiffness: try a smaller step)"
    )]
    SpinOut {
        t: f64,
        wheel: String,
        kappa: f64,
        limit: f64,
    },
    /// A wheel (or the tool line) whose contact the ground cannot give: off a grid, or
    /// next to NODATA. `what` names it ("wheel 11").
    #[error("{what} (at X = {x} m, Y = {y} m, Z = {z} m) at t = {t} s: {reason}")]
    OffGround {
        t: f64,
        what: String,
        x: f64,
        y: f64,
        z: f64,
        reason: String,
    },
    /// A start pose the ground does not cover: `what` names the wheel or the point.
    #[error("the start pose is not on the ground: {what} at X = {x} m, Y = {y} m: {reason}")]
    StartOffGround {
        what: String,
        x: f64,
        y: f64,
        reason: String,
    },
    /// A ground that cannot be built.
    #[error("{0}")]
    Ground(#[from] crate::ground::GroundError),
    /// A tyre compressed to or past its free radius in the start pose.
    #[error(
        "in the start pose the tyre of wheel {name} is compressed by {deflection:.3} m, not \
         less than its free radius {radius} m (too soft a tyre for its load)"
    )]
    Compressed {
        unit: usize,
        wheel: usize,
        name: String,
        deflection: f64,
        radius: f64,
    },
    /// The governor's start integral ξ0 = demand / K_i does not fit a number.
    #[error(
        "the governor's start integral {integral} is not finite (K_i too small for the demand)"
    )]
    Governor { integral: f64 },
}
