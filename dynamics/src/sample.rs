//! What a unit reports at an output instant: the columns of `timeseries.csv`.

use crate::forces::Powers;
use crate::krylov;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// One wheel at an output instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WheelSample {
    /// Rolling rate ω_ij = (v_centre · h) / Z_centre [rad/s] (eq. 15).
    pub speed: f64,
    /// Tyre load N [N]; zero means the wheel has lifted off.
    pub load: f64,
    /// Spin angle relative to the chassis [rad] (for display).
    pub angle: f64,
    /// In slip contact: the tyre's slips and forces.
    pub tyre: Option<TyreSample>,
}

/// A tyre in slip contact at an output instant (docs/model.md §12).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TyreSample {
    /// Slip ratio κ [-] and slip angle α [rad] of the contact's motion.
    pub kappa: f64,
    pub alpha: f64,
    /// Force at the contact along the wheel's heading and to its left [N].
    pub fx: f64,
    pub fy: f64,
}

/// A tractor in slip contact: how its driven wheels pull (docs/model.md §12).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TractionSample {
    /// Wheel slip, D497's travel reduction 1 − v/(ω r), mean over the driven wheels [-].
    pub slip: f64,
    /// Tractive efficiency: the driven wheels' net pull times their speed over the drive's
    /// power [-] (zero while the drive gives none).
    pub efficiency: f64,
}

/// One unit at an output instant (world frame unless named otherwise).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnitSample {
    pub t: f64,
    /// CM position [m].
    pub position: Vector3<f64>,
    /// Krylov angles (α, β, γ) [rad].
    pub angles: Vector3<f64>,
    /// Body roll and pitch derived from R [rad].
    pub roll: f64,
    pub pitch: f64,
    /// CM velocity, world and body frames [m/s].
    pub velocity: Vector3<f64>,
    pub velocity_body: Vector3<f64>,
    /// Angular velocity, body frame [rad/s].
    pub omega_body: Vector3<f64>,
    pub wheels: Vec<WheelSample>,
    /// Force this unit and those behind it exert on the unit ahead at the front hitch,
    /// world frame [N] (none for the tractor).
    pub hitch_force: Option<Vector3<f64>>,
    /// Steering input ψ [rad] (tractor only).
    pub steer: Option<f64>,
    /// Traction force commanded by the governor [N].
    pub drive_force: f64,
    /// Kinetic, gravitational and tyre-spring energy [J].
    pub kinetic: f64,
    pub potential: f64,
    pub spring: f64,
    /// Power of each non-conservative channel [W] and its work so far [J].
    pub powers: Powers,
    pub work: Powers,
    /// In slip contact: the crab angle, heading less the CM velocity's direction [rad]
    /// (positive moving to the right of the heading, as a slip angle).
    pub crab: Option<f64>,
    /// In slip contact, a unit that drives: its wheel slip and tractive efficiency.
    pub traction: Option<TractionSample>,
}

impl UnitSample {
    /// The unit's rotation R, body → world, from its Krylov angles (docs/model.md §1).
    pub fn rotation(&self) -> Matrix3<f64> {
        krylov::rotation(&self.angles)
    }

    /// Kinetic + gravitational + tyre-spring energy [J].
    pub fn energy(&self) -> f64 {
        self.kinetic + self.potential + self.spring
    }
}
