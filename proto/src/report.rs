//! What a node reports to the coordinator: its part of the error norm after a step, and
//! its sample (one unit's values of `timeseries.csv`) at an output instant. `net`
//! converts these to and from `dynamics::ErrorSum` / `dynamics::UnitSample`.

use serde::{Deserialize, Serialize};

/// Number of power channels in a sample, in the order drive, damping, resistance,
/// draft, steering, slip (the order of `dynamics::Powers::NAMES`).
pub const POWER_CHANNELS: usize = 6;

/// A unit's part of the adaptive error norm: Σ (err_i / sc_i)² over n components.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorSum {
    pub sum_sq: f64,
    pub n: u64,
}

/// One wheel at an output instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WheelSample {
    /// Rolling rate [rad/s].
    pub speed: f64,
    /// Tyre load [N].
    pub load: f64,
    /// Spin angle relative to the chassis [rad].
    pub angle: f64,
    /// In slip contact: the tyre's slips and forces.
    pub tyre: Option<TyreSample>,
}

/// A tyre in slip contact: slip ratio [-], slip angle [rad], and the force at the
/// contact along the wheel's heading and to its left [N].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TyreSample {
    pub kappa: f64,
    pub alpha: f64,
    pub fx: f64,
    pub fy: f64,
}

/// A driving unit in slip contact: wheel slip and tractive efficiency [-].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TractionSample {
    pub slip: f64,
    pub efficiency: f64,
}

/// One unit at an output instant, field for field `dynamics::UnitSample` (world frame
/// unless named otherwise; SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// CM position [m].
    pub position: [f64; 3],
    /// Krylov angles (α, β, γ) [rad].
    pub angles: [f64; 3],
    /// Body roll and pitch [rad].
    pub roll: f64,
    pub pitch: f64,
    /// CM velocity, world and body frames [m/s].
    pub velocity: [f64; 3],
    pub velocity_body: [f64; 3],
    /// Angular velocity, body frame [rad/s].
    pub omega_body: [f64; 3],
    pub wheels: Vec<WheelSample>,
    /// Force on the unit ahead at the front hitch [N] (none for the tractor).
    pub hitch_force: Option<[f64; 3]>,
    /// Steering input ψ [rad] (tractor only).
    pub steer: Option<f64>,
    /// Traction force commanded by the governor [N].
    pub drive_force: f64,
    /// Kinetic, gravitational and tyre-spring energy [J].
    pub kinetic: f64,
    pub potential: f64,
    pub spring: f64,
    /// Power of each channel [W] and its work so far [J] ([`POWER_CHANNELS`] order).
    pub powers: [f64; POWER_CHANNELS],
    pub work: [f64; POWER_CHANNELS],
    /// In slip contact: the crab angle [rad], and a driving unit's traction.
    pub crab: Option<f64>,
    pub traction: Option<TractionSample>,
}
