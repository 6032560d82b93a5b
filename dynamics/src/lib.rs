//! # dynamics
//!
//! Spatial dynamics of an agricultural train (tractor → hopper → seeder → …) on
//! elastic tyres with nonholonomic rolling constraints, as described in
//! `docs/model.md`. Pure computation: no I/O, no networking.
//!
//! - `unit/`: the model of one unit. The [`Unit`] trait carries everything that
//!   depends on the kind of unit; its kinematics is stated once, generic over the
//!   scalar, so dual numbers give the partial velocities exactly.
//! - `forces/`: the applied force laws, one file each, and their on/off switches.
//! - `chain/`: Kane's equations of one unit as the three passes of the chain
//!   elimination ([`Link`]), a unit being integrated ([`Member`]), the choreography
//!   of the passes between neighbours ([`Exchange`]) and the whole train ([`Train`]).
//! - `solve/`: RK4 and Dormand–Prince 5(4), the schedule, the initial state.
//! - [`presets`]: the default machines and the reference trains built from them.
//!
//! Modules are private; everything a caller needs is re-exported here.

mod analysis;
mod chain;
mod error;
mod forces;
mod krylov;
mod power;
pub mod presets;
mod sample;
mod scalar;
mod solve;
mod unit;

pub use analysis::{peak_to_peak, period};
pub use chain::{Exchange, Link, Member, Pass, PassStage, Side, StepReport, Train};
pub use error::{DynamicsError, ParamError};
pub use forces::{ForceSwitches, GRAVITY};
pub use power::{PowerChannel, Powers};
pub use sample::{UnitSample, WheelSample};
pub use scalar::Scalar;
pub use solve::{
    start_states, Controller, Decision, ErrorSum, Method, Planner, Progress, Schedule, Start,
    Tableau, Tolerance,
};
pub use unit::{
    Chassis, Draft, DraftSpec, Drive, DriveSpec, HitchLoad, HitchMotion, Layout, Motion,
    MotionInput, Outline, Steer, Steering, ToolMotion, Tractor, TractorSpec, Trailer, TrailerSpec,
    TyreSpec, Unit, UnitModel, Wheel, WheelMotion, WheelOutline, TYRE_WIDTH_PER_RADIUS,
};
