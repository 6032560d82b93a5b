//! # dynamics
//!
//! Spatial dynamics of an agricultural train (tractor → hopper → seeder → …) on
//! elastic tyres with nonholonomic rolling constraints, as defined in `MODEL.md`.
//! Pure computation: no I/O, no networking.
//!
//! - [`unit`]: each unit's kinematics, stated once and generic over the scalar;
//! - [`channels`], [`link`]: Kane's equations of one unit, organised as the three
//!   passes of the chain elimination (hitch force F0 and apparent mass K backward);
//! - [`train`]: the whole train in one process, the reference solution;
//! - [`integrator`], [`schedule`]: RK4 and Dormand–Prince 5(4);
//! - [`initial`]: static equilibrium and the initial state.

pub mod analysis;
pub mod channels;
pub mod forces;
pub mod hitch;
pub mod initial;
pub mod integrator;
pub mod krylov;
pub mod link;
pub mod machine;
pub mod member;
pub mod sample;
pub mod scalar;
pub mod schedule;
pub mod state;
pub mod steering;
pub mod train;
pub mod unit;
pub mod wheel;

pub use analysis::{peak_to_peak, period};
pub use forces::{ForceSwitches, Powers};
pub use hitch::{HitchLoad, HitchMotion};
pub use initial::{start_states, Start};
pub use integrator::{Decision, ErrorSum, Method, Tolerance};
pub use link::Link;
pub use machine::{presets, TractorSpec, TrailerSpec};
pub use member::Member;
pub use sample::{UnitSample, WheelSample};
pub use schedule::{Planner, Schedule};
pub use state::Layout;
pub use steering::{Steer, Steering};
pub use train::Train;
pub use unit::{Unit, UnitModel};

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
