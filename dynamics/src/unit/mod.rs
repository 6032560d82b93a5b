//! The units of a train and the kinematics each states once (MODEL.md §2–§3).
//!
//! A [`Unit`] maps its coordinates q, independent speeds u and the motion of its front
//! hitch to the velocity of every body and force point. The map is generic over the
//! scalar, so `f64` gives values and `Dual64` gives the partial velocities exactly.

mod tractor;
mod trailer;

pub use tractor::{Drive, Tractor};
pub use trailer::{Draft, Trailer};

use crate::hitch::HitchMotion;
use crate::krylov;
use crate::scalar::Scalar;
use crate::wheel::Wheel;
use crate::ParamError;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// A rigid chassis: mass and inertia include the wheels' masses (MODEL.md §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Chassis {
    /// Total mass m of chassis and wheels [kg].
    pub mass: f64,
    /// Inertia tensor J about the CM, body axes [kg·m²].
    pub inertia: Matrix3<f64>,
    /// The wheels, centres in body coordinates relative to the CM.
    pub wheels: Vec<Wheel>,
}

impl Chassis {
    /// What is wrong with these parameters, if anything.
    pub fn validate(&self) -> Result<(), ParamError> {
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(ParamError::new(
                "mass",
                format!("{} must be a positive number", self.mass),
            ));
        }
        let j = &self.inertia;
        if !j.iter().all(|x| x.is_finite()) || (j - j.transpose()).norm() > 1e-9 * j.norm() {
            return Err(ParamError::new(
                "inertia",
                "must be a finite symmetric tensor",
            ));
        }
        if j.cholesky().is_none() {
            return Err(ParamError::new("inertia", "must be positive definite"));
        }
        if self.wheels.is_empty() {
            return Err(ParamError::new("wheels", "a unit needs at least one wheel"));
        }
        self.wheels.iter().try_for_each(Wheel::validate)
    }
}

/// Inputs of the kinematics of one unit at one instant.
pub struct MotionInput<'a, T> {
    /// Time [s].
    pub t: T,
    /// The unit's coordinates.
    pub q: &'a [T],
    /// The unit's independent speeds.
    pub u: &'a [T],
    /// Position and velocity of the front hitch (world); `None` for the tractor.
    pub front: Option<HitchMotion<T>>,
}

/// Motion of one wheel, world frame.
#[derive(Clone, Debug)]
pub struct WheelMotion<T> {
    pub centre: Vector3<T>,
    pub velocity: Vector3<T>,
    pub heading: Vector3<T>,
    pub axle: Vector3<T>,
    /// Angular velocity of the spinning wheel.
    pub omega: Vector3<T>,
    /// Rolling rate (v_centre · h) / Z_centre [rad/s] (eq. 15): the reported wheel speed.
    pub rolling: T,
    /// Spin rate relative to the chassis about the axle [rad/s].
    pub spin: T,
}

/// A force point that is not a wheel (the seeder's tool line).
#[derive(Clone, Debug)]
pub struct ToolMotion<T> {
    pub position: Vector3<T>,
    pub velocity: Vector3<T>,
    /// Horizontal unit vector along the unit's heading.
    pub heading: Vector3<T>,
}

/// Everything the dynamics needs of a unit's kinematics at one instant (world frame).
#[derive(Clone, Debug)]
pub struct Motion<T> {
    pub rotation: Matrix3<T>,
    pub cm: Vector3<T>,
    pub v_cm: Vector3<T>,
    /// Chassis angular velocity, world axes.
    pub omega: Vector3<T>,
    /// Chassis angular velocity, body axes.
    pub omega_body: Vector3<T>,
    pub wheels: Vec<WheelMotion<T>>,
    pub rear_hitch: Option<HitchMotion<T>>,
    pub tool: Option<ToolMotion<T>>,
    /// Coordinate rates q̇ (the kinematic equations).
    pub qdot: Vec<T>,
}

/// A unit of the train: it states its kinematics once, generic over the scalar.
pub trait Unit {
    /// Number of coordinates q.
    fn coords(&self) -> usize;
    /// Number of independent speeds u (degrees of freedom of the unit).
    fn speeds(&self) -> usize;
    /// Chassis with wheels.
    fn chassis(&self) -> &Chassis;
    /// Rear hitch point, body coordinates, if the unit has one.
    fn rear_hitch(&self) -> Option<Vector3<f64>>;
    /// Krylov angles (α, β, γ) stored in q.
    fn angles<T: Scalar>(&self, q: &[T]) -> krylov::Angles<T>;
    /// The kinematics: velocities of every body and force point, and q̇.
    fn motion<T: Scalar>(&self, input: &MotionInput<T>) -> Motion<T>;
}

/// One unit of any kind. An articulated tractor will be another variant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum UnitModel {
    Tractor(Tractor),
    Trailer(Trailer),
}

impl UnitModel {
    /// Whether this unit leads the train (has no front hitch).
    pub fn is_leader(&self) -> bool {
        matches!(self, UnitModel::Tractor(_))
    }

    /// The drive of a tractor.
    pub fn drive(&self) -> Option<&Drive> {
        match self {
            UnitModel::Tractor(t) => Some(&t.drive),
            UnitModel::Trailer(_) => None,
        }
    }

    /// The draft of an implement.
    pub fn draft(&self) -> Option<&Draft> {
        match self {
            UnitModel::Tractor(_) => None,
            UnitModel::Trailer(t) => t.draft.as_ref(),
        }
    }

    /// What is wrong with this unit's parameters, if anything.
    pub fn validate(&self) -> Result<(), ParamError> {
        let directions = self.speeds() + if self.is_leader() { 0 } else { 3 } + 1;
        if directions > crate::link::DIRECTIONS {
            return Err(ParamError::new(
                "kind",
                format!(
                    "a unit with {} speeds needs {directions} dual directions, more than link::DIRECTIONS",
                    self.speeds()
                ),
            ));
        }
        match self {
            UnitModel::Tractor(t) => t.validate(),
            UnitModel::Trailer(t) => t.validate(),
        }
    }
}

macro_rules! dispatch {
    ($self:ident, $u:ident => $e:expr) => {
        match $self {
            UnitModel::Tractor($u) => $e,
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
    fn rear_hitch(&self) -> Option<Vector3<f64>> {
        dispatch!(self, u => u.rear_hitch())
    }
    fn angles<T: Scalar>(&self, q: &[T]) -> krylov::Angles<T> {
        dispatch!(self, u => u.angles(q))
    }
    fn motion<T: Scalar>(&self, input: &MotionInput<T>) -> Motion<T> {
        dispatch!(self, u => u.motion(input))
    }
}

/// The chassis part of a unit's motion, from which [`assemble`] completes the rest.
pub(crate) struct ChassisMotion<T> {
    pub rotation: Matrix3<T>,
    pub cm: Vector3<T>,
    pub v_cm: Vector3<T>,
    pub omega_body: Vector3<T>,
    pub qdot: Vec<T>,
}

/// Completes a unit's motion from its chassis motion: wheels, rear hitch, tool point.
/// `steer(i)` is wheel i's steer angle and rate.
pub(crate) fn assemble<T: Scalar>(
    chassis: &Chassis,
    body: ChassisMotion<T>,
    steer: impl Fn(usize) -> (T, T),
    rear_hitch: Option<&Vector3<f64>>,
    tool: Option<&Vector3<f64>>,
) -> Motion<T> {
    let ChassisMotion {
        rotation,
        cm,
        v_cm,
        omega_body,
        qdot,
    } = body;
    let omega = rotation * omega_body;
    let up = rotation * Vector3::z();
    let point = |body: &Vector3<f64>| {
        let arm = rotation * body.map(T::c);
        (cm + arm, v_cm + omega.cross(&arm))
    };
    let wheels = chassis
        .wheels
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let (delta, delta_dot) = steer(i);
            let (h, a) = Wheel::frame(delta);
            let (heading, axle) = (rotation * h, rotation * a);
            let (centre, velocity) = point(&w.centre);
            let rolling = velocity.dot(&heading) / centre.z;
            let spin = rolling - omega.dot(&axle);
            WheelMotion {
                omega: omega + up * delta_dot + axle * spin,
                centre,
                velocity,
                heading,
                axle,
                rolling,
                spin,
            }
        })
        .collect();
    let rear_hitch = rear_hitch.map(|r| {
        let (position, velocity) = point(r);
        HitchMotion { position, velocity }
    });
    let tool = tool.map(|r| {
        let (position, velocity) = point(r);
        let x = rotation.column(0);
        let heading = Vector3::new(x[0], x[1], T::zero()).normalize();
        ToolMotion {
            position,
            velocity,
            heading,
        }
    });
    Motion {
        rotation,
        cm,
        v_cm,
        omega,
        omega_body,
        wheels,
        rear_hitch,
        tool,
        qdot,
    }
}
