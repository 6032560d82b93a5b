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
//! - `ground/`: the ground surface (flat, plane, grid, rough) and the wheel contact.
//! - `solve/`: RK4 and Dormand–Prince 5(4), the schedule, the initial state.
//! - `linear/`: the train linearised about a state, its Jacobian exact by dual numbers.
//! - [`presets`]: the default machines and the reference trains built from them.
//! - [`exact`]: serde forms that restore `f64` state bit for bit (checkpoints).
//!
//! Modules are private; everything a caller needs is re-exported here.

mod analysis;
mod chain;
mod error;
pub mod exact;
mod forces;
mod ground;
mod krylov;
mod linear;
pub mod presets;
mod sample;
mod scalar;
mod solve;
/// The laws of tyres that slip (docs/model.md §12): slips, relaxation, the linear and
/// Magic Formula tyres, traction on soil; a wheel's `tyre` puts its unit in slip contact.
pub mod tyre;
mod unit;

// The model of a unit: kinds, parameters, kinematics, drawing geometry.
pub use unit::{
    Articulated, ArticulatedSpec, BodyMotion, Dof, Driven, HalfFrame, HalfFrameSpec, HingedOutline,
    MAX_ARTICULATION,
};
pub use unit::{
    Chassis, Draft, DraftSpec, Drive, DriveSpec, Motion, MotionInput, Outline, Placement, Steer,
    SteerInput, Steering, ToolMotion, Tractor, TractorSpec, Trailer, TrailerSpec, TyreSpec, Unit,
    UnitModel, UnitSpec, Wheel, WheelMotion, WheelOutline, TYRE_WIDTH_PER_RADIUS,
};
// A unit's state vector and what crosses its hitches.
pub use solve::Layout;
pub use unit::{HitchLoad, HitchMotion};
// The ground and gravity the train runs in.
pub use ground::{
    parse_asc, Contact, Grid, GridData, Ground, GroundError, IsoClass, Plane, PlaneSpec, Rough,
    RoughSpec, Surface, World, BAND_LOW, BAND_RATIO, CONTACT_EVALUATIONS, HARMONICS,
    MAX_GRID_SAMPLES, MAX_SLOPE_DEG, N0,
};
// Force laws and their powers.
pub use forces::{ForceSwitches, GRAVITY};
pub use forces::{PowerChannel, Powers};
// The chain: one unit's passes, a member, the choreography, the train.
pub use chain::{
    Exchange, Knot, Link, Member, MemberState, Pass, PassStage, Side, StepReport, Track, Train,
    MAX_SUB_STEPS,
};
// Integration, schedule and start.
pub use solve::{
    start_states, start_states_in, Controller, Coupling, Decision, Dense, ErrorSum, LoadForecast,
    MemberCoupling, Method, Planner, PlannerState, Progress, Schedule, Start, SubSteps, Tableau,
    Tolerance, MAX_SPEED, MIN_STEP, MIN_TOLERANCE,
};
pub use solve::{walk, Walker};
// The train linearised: exact Jacobians, modes, critical speeds.
pub use linear::{CriticalSpeed, Tangent};
/// The train linearised about its steady straight run: modes and critical speeds.
pub mod modes {
    pub use crate::linear::{
        analyse, straight, straight_units, sweep, turn, About, Analysis, Mode, Skipped, SpeedSweep,
        Steady,
    };
}
// Outputs and their analysis.
pub use analysis::{peak_to_peak, period, Crossings, Range, HYSTERESIS};
pub use sample::{TractionSample, TyreSample, UnitSample, WheelSample};
// Errors and the scalar the kinematics is generic over.
pub use error::{shown, DynamicsError, ParamError};
pub use scalar::Scalar;
