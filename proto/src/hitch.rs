//! What crosses a hitch between two nodes, as plain arrays (world frame, SI units).
//! `net` converts these to and from `dynamics::HitchMotion` / `dynamics::HitchLoad`.

use serde::{Deserialize, Serialize};

/// Position [m] and velocity [m/s] of a hitch point (forward pass).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HitchMotion {
    pub position: [f64; 3],
    pub velocity: [f64; 3],
}

/// The rear subtrain's load on the unit ahead, F_D = F0 − K a_D (backward pass).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HitchLoad {
    /// Force at zero hitch acceleration [N].
    pub f0: [f64; 3],
    /// Apparent mass [kg], row by row.
    pub k: [[f64; 3]; 3],
}

/// A hitch point at one instant of a macro step [s, m, m/s, m/s²] (macro coupling).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Knot {
    pub t: f64,
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    pub accel: [f64; 3],
}
