//! The units of a train and the kinematics each states once (docs/model.md §2–§3).
//!
//! A [`Unit`] maps its coordinates q, independent speeds u and the motion of its front
//! hitch to the velocity of every body and force point. The map is generic over the
//! scalar, so `f64` gives values and `Dual64` gives the partial velocities exactly.
//! Everything that differs between kinds of unit is a method of [`Unit`]; this folder
//! is the only place that matches on [`UnitModel`]'s variants.

mod articulated;
pub(crate) mod channels;
mod chassis;
mod dof;
mod hitch;
mod kind;
mod measured;
mod motion;
mod outline;
mod spec;
mod steering;
mod tractor;
mod trailer;
mod wheel;

pub use articulated::{Articulated, HalfFrame};
pub use chassis::Chassis;
pub use dof::Dof;
pub use hitch::{HitchLoad, HitchMotion};
pub use kind::{Placement, UnitSpec};
pub(crate) use motion::{
    assemble, assemble_placed, free_body, free_body_speeds, horizontal_start, ChassisMotion, Under,
    FREE_BODY_FREED,
};
pub use motion::{BodyMotion, Motion, MotionInput, ToolMotion, WheelMotion};
pub use outline::{HingedOutline, Outline, WheelOutline, TYRE_WIDTH_PER_RADIUS};
pub use spec::{
    ArticulatedSpec, DraftSpec, DriveSpec, Driven, HalfFrameSpec, TractorSpec, TrailerSpec,
    TyreSpec,
};
pub use steering::{Steer, SteerInput, Steering, MAX_ARTICULATION};
pub use tractor::{Drive, Tractor};
pub use trailer::{Draft, Trailer};
pub use wheel::{Wheel, SIGN_SMOOTHING_SPEED};

use crate::error::ParamError;
use crate::krylov;
use crate::scalar::Scalar;
use crate::tyre::SlipTyre;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Dual directions of one evaluation: the unit's speeds, three for the front hitch
/// velocity, one for the velocity-product terms. Enough for every unit here (a rolling
/// trailer uses 2 + 3 + 1, a slipping one 3 + 3 + 1, a slipping tractor 6 + 1; the
/// wheels' spins take none, `Link` adds their rows); [`UnitModel::validate`] rejects a
/// unit needing more.
pub const DIRECTIONS: usize = 7;

/// Most coordinates of a unit (a tractor's six): the evaluation seeds them on the stack.
/// [`UnitModel::validate`] rejects a unit with more.
pub const MAX_COORDS: usize = 6;

/// A unit of the train: it states its kinematics once, generic over the scalar, and
/// answers everything else that depends on its kind.
pub trait Unit {
    /// Number of coordinates q.
    fn coords(&self) -> usize;
    /// Number of independent speeds u (degrees of freedom of the unit).
    fn speeds(&self) -> usize;
    /// Chassis with wheels.
    fn chassis(&self) -> &Chassis;
    /// A second body hinged to the chassis (an articulated tractor's front half-frame).
    fn hinged(&self) -> Option<&HalfFrame>;
    /// Mass of every body of the unit [kg].
    fn mass(&self) -> f64;
    /// Rear hitch point, body coordinates, if the unit has one.
    fn rear_hitch(&self) -> Option<Vector3<f64>>;
    /// Krylov angles (α, β, γ) stored in q.
    fn angles<T: Scalar>(&self, q: &[T]) -> krylov::Angles<T>;
    /// The kinematics: velocities of every body and force point, and q̇.
    fn motion<T: Scalar>(&self, input: &MotionInput<T>) -> Motion<T>;
    /// Whether this unit leads the train (has no front hitch).
    fn is_leader(&self) -> bool;
    /// Whether the steering input moves the rear hitch by itself (its velocity keeps a
    /// part at zero speeds): so the subtrain's force there takes part in the steering
    /// power. True where the hinge turns the frame carrying the drawbar.
    fn steers_rear_hitch(&self) -> bool;
    /// The drive of a unit that pulls.
    fn drive(&self) -> Option<&Drive>;
    /// The draft of an implement.
    fn draft(&self) -> Option<&Draft>;
    /// The coordinates the static equilibrium solves for (heave, roll and pitch).
    fn free_coords(&self) -> &'static [usize];
    /// The index in q of the heading γ: turning every unit's by one angle, with the plan
    /// position, is a symmetry of the equations on level ground (docs/model.md §13).
    fn heading_coord(&self) -> usize;
    /// The plan position (X, Y) in q, which no force reads on level ground: a leader's.
    fn plan_coords(&self) -> &'static [usize];
    /// What each coordinate moves (`None`: nothing of the body by itself).
    fn coord_dofs(&self) -> &'static [Option<Dof>];
    /// What each independent speed moves.
    fn speed_dofs(&self) -> &'static [Dof];
    /// Undeformed start pose: level, tyres just touching, heading γ; a leader's CM at
    /// plan position (x, y).
    fn undeformed_coords(&self, x: f64, y: f64, heading: f64) -> Vec<f64>;
    /// Start speeds at coordinates q for a train starting at `speed` along its
    /// heading, written into `u` (zero on entry).
    fn start_speeds(&self, q: &[f64], speed: f64, u: &mut [f64]);
    /// The speeds that slip contact frees, indices into u: those the rolling constraints
    /// held (the tractor kinds' lateral and yaw speeds, a trailer's yaw); none rolling.
    fn freed_speeds(&self) -> &'static [usize];
    /// This unit's speeds in slip contact that move it as motion `m` does (a motion of
    /// the same unit rolling): how a slip run starts on the rolling start (§12).
    fn slip_speeds(&self, m: &Motion<f64>, u: &mut [f64]);
    /// The steering input ψ(t) this unit reports, if it steers [rad].
    fn steer_input(&self, t: f64) -> Option<f64>;
    /// Steer angle of wheel `wheel` at time t [rad] (zero for an unsteered wheel).
    fn wheel_steer(&self, wheel: usize, t: f64) -> f64;
    /// What a viewer needs to draw this unit.
    fn outline(&self) -> Outline;
}

/// One unit of any kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum UnitModel {
    Tractor(Tractor),
    Articulated(Articulated),
    Trailer(Trailer),
}

impl UnitModel {
    /// The tractor, if this unit is one (for code that reads a tractor's geometry).
    pub fn as_tractor(&self) -> Option<&Tractor> {
        match self {
            UnitModel::Tractor(t) => Some(t),
            UnitModel::Articulated(_) | UnitModel::Trailer(_) => None,
        }
    }

    /// The trailer, if this unit is one.
    pub fn as_trailer(&self) -> Option<&Trailer> {
        match self {
            UnitModel::Trailer(t) => Some(t),
            UnitModel::Tractor(_) | UnitModel::Articulated(_) => None,
        }
    }

    /// The steering law of a unit that leads.
    pub fn steering(&self) -> Option<&Steering> {
        match self {
            UnitModel::Tractor(t) => Some(&t.steering),
            UnitModel::Articulated(a) => Some(&a.steering),
            UnitModel::Trailer(_) => None,
        }
    }

    /// The steering law of a unit that leads (set from outside when it is `live`).
    pub fn steering_mut(&mut self) -> Option<&mut Steering> {
        match self {
            UnitModel::Tractor(t) => Some(&mut t.steering),
            UnitModel::Articulated(a) => Some(&mut a.steering),
            UnitModel::Trailer(_) => None,
        }
    }

    /// The angle its steering law prescribes, if it leads: ψ or θ.
    pub fn steered_by(&self) -> Option<SteerInput> {
        match self {
            UnitModel::Tractor(_) => Some(SteerInput::Psi),
            UnitModel::Articulated(_) => Some(SteerInput::Theta),
            UnitModel::Trailer(_) => None,
        }
    }

    /// The articulated tractor, if this unit is one.
    pub fn as_articulated(&self) -> Option<&Articulated> {
        match self {
            UnitModel::Articulated(t) => Some(t),
            UnitModel::Tractor(_) | UnitModel::Trailer(_) => None,
        }
    }

    /// The same unit rolling: its wheels' slip laws taken off.
    pub fn rolling(&self) -> UnitModel {
        self.clone().with_tyres(|_| None)
    }

    /// This unit with each wheel's tyre as `tyre` gives it: `Some` puts the wheel in
    /// slip contact (docs/model.md §12), `None` rolls it.
    pub fn with_tyres(mut self, mut tyre: impl FnMut(&Wheel) -> Option<SlipTyre>) -> UnitModel {
        let chassis = match &mut self {
            UnitModel::Tractor(t) => &mut t.chassis,
            UnitModel::Articulated(t) => &mut t.chassis,
            UnitModel::Trailer(t) => &mut t.chassis,
        };
        for w in &mut chassis.wheels {
            w.tyre = tyre(w);
        }
        self
    }

    /// What is wrong with this unit's parameters, if anything.
    pub fn validate(&self) -> Result<(), ParamError> {
        let directions = self.speeds() + if self.is_leader() { 0 } else { 3 } + 1;
        if directions > DIRECTIONS {
            return Err(ParamError::new(
                "kind",
                format!(
                    "a unit with {} speeds needs {directions} dual directions, more than DIRECTIONS",
                    self.speeds()
                ),
            ));
        }
        if self.coords() > MAX_COORDS {
            return Err(ParamError::new(
                "kind",
                format!(
                    "a unit with {} coordinates, more than MAX_COORDS",
                    self.coords()
                ),
            ));
        }
        match self {
            UnitModel::Tractor(t) => t.validate(),
            UnitModel::Articulated(t) => t.validate(),
            UnitModel::Trailer(t) => t.validate(),
        }
    }
}

macro_rules! dispatch {
    ($self:ident, $u:ident => $e:expr) => {
        match $self {
            UnitModel::Tractor($u) => $e,
            UnitModel::Articulated($u) => $e,
            UnitModel::Trailer($u) => $e,
        }
    };
}

impl Unit for UnitModel {
    fn coords(&self) -> usize {
        dispatch!(self, u => u.coords())
    }
    fn speeds(&self) -> usize {
        dispatch!(self, u => u.speeds())
    }
    fn chassis(&self) -> &Chassis {
        dispatch!(self, u => u.chassis())
    }
    fn hinged(&self) -> Option<&HalfFrame> {
        dispatch!(self, u => u.hinged())
    }
    fn mass(&self) -> f64 {
        dispatch!(self, u => u.mass())
    }
    fn rear_hitch(&self) -> Option<Vector3<f64>> {
        dispatch!(self, u => u.rear_hitch())
    }
    fn angles<T: Scalar>(&self, q: &[T]) -> krylov::Angles<T> {
        dispatch!(self, u => u.angles(q))
    }
    fn motion<T: Scalar>(&self, input: &MotionInput<T>) -> Motion<T> {
        dispatch!(self, u => u.motion(input))
    }
    fn is_leader(&self) -> bool {
        dispatch!(self, u => u.is_leader())
    }
    fn steers_rear_hitch(&self) -> bool {
        dispatch!(self, u => u.steers_rear_hitch())
    }
    fn drive(&self) -> Option<&Drive> {
        dispatch!(self, u => u.drive())
    }
    fn draft(&self) -> Option<&Draft> {
        dispatch!(self, u => u.draft())
    }
    fn free_coords(&self) -> &'static [usize] {
        dispatch!(self, u => u.free_coords())
    }
    fn heading_coord(&self) -> usize {
        dispatch!(self, u => u.heading_coord())
    }
    fn plan_coords(&self) -> &'static [usize] {
        dispatch!(self, u => u.plan_coords())
    }
    fn coord_dofs(&self) -> &'static [Option<Dof>] {
        dispatch!(self, u => u.coord_dofs())
    }
    fn speed_dofs(&self) -> &'static [Dof] {
        dispatch!(self, u => u.speed_dofs())
    }
    fn undeformed_coords(&self, x: f64, y: f64, heading: f64) -> Vec<f64> {
        dispatch!(self, u => u.undeformed_coords(x, y, heading))
    }
    fn start_speeds(&self, q: &[f64], speed: f64, out: &mut [f64]) {
        dispatch!(self, u => u.start_speeds(q, speed, out))
    }
    fn slip_speeds(&self, m: &Motion<f64>, out: &mut [f64]) {
        dispatch!(self, u => u.slip_speeds(m, out))
    }
    fn freed_speeds(&self) -> &'static [usize] {
        dispatch!(self, u => u.freed_speeds())
    }
    fn steer_input(&self, t: f64) -> Option<f64> {
        dispatch!(self, u => u.steer_input(t))
    }
    fn wheel_steer(&self, wheel: usize, t: f64) -> f64 {
        dispatch!(self, u => u.wheel_steer(wheel, t))
    }
    fn outline(&self) -> Outline {
        dispatch!(self, u => u.outline())
    }
}

#[cfg(test)]
mod tests;
