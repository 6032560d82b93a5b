//! The kinematics of a unit at one instant (world frame): what its [`Unit::motion`]
//! returns, generic over the scalar, and [`assemble`], which completes it from the
//! chassis motion (docs/model.md §3).
//!
//! [`Unit::motion`]: super::Unit::motion

use super::chassis::Chassis;
use super::hitch::HitchMotion;
use super::wheel::Wheel;
use crate::ground::{self, Contact, Ground};
use crate::scalar::{self, Scalar};
use nalgebra::{Matrix3, Vector3};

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
    /// The ground the wheels roll on.
    pub ground: &'a Ground,
    /// The contacts found at the real part of this state, per wheel and then the tool
    /// point: the kinematics in dual numbers expands around them (first order, exact),
    /// not evaluating the surface again. `None`: find the foot on the surface.
    pub contacts: Option<&'a [Contact]>,
    /// Each wheel's spin relative to the chassis [rad/s], a unit in slip contact's speeds
    /// of their own (no partial-velocity direction of their own: they enter the wheels'
    /// angular velocities alone, and `Link` adds their rows). `None`: at rest, or rolling.
    pub spins: Option<&'a [T]>,
}

/// Motion of one wheel, world frame.
#[derive(Clone, Debug)]
pub struct WheelMotion<T> {
    /// Wheel centre and its velocity.
    pub centre: Vector3<T>,
    pub velocity: Vector3<T>,
    /// Rolling direction h and axle direction a (unit vectors, steer angle applied).
    pub heading: Vector3<T>,
    pub axle: Vector3<T>,
    /// Angular velocity of the spinning wheel.
    pub omega: Vector3<T>,
    /// Distance d of the centre from the ground along the normal (Z_centre on flat
    /// ground): the dynamic rolling radius [m].
    pub clearance: T,
    /// Spin rate about the axle [rad/s]: the reported wheel speed. Rolling it is
    /// (v_centre · h) / d (eq. 15); slipping it is the spin plus the chassis's ω · a.
    pub rolling: T,
    /// Spin rate relative to the chassis about the axle [rad/s].
    pub spin: T,
}

/// A force point that is not a wheel (the seeder's tool line).
#[derive(Clone, Debug)]
pub struct ToolMotion<T> {
    pub position: Vector3<T>,
    pub velocity: Vector3<T>,
    /// Unit vector along the unit's heading in the ground's tangent plane (horizontal
    /// on flat ground).
    pub heading: Vector3<T>,
}

/// Everything the dynamics needs of a unit's kinematics at one instant (world frame).
#[derive(Clone, Debug)]
pub struct Motion<T> {
    /// Rotation R, body → world: the matrix of the unit's Krylov angles
    /// (docs/model.md §1).
    pub rotation: Matrix3<T>,
    /// CM position and velocity.
    pub cm: Vector3<T>,
    pub v_cm: Vector3<T>,
    /// Chassis angular velocity, world axes.
    pub omega: Vector3<T>,
    /// Chassis angular velocity, body axes.
    pub omega_body: Vector3<T>,
    pub wheels: Vec<WheelMotion<T>>,
    pub rear_hitch: Option<HitchMotion<T>>,
    pub tool: Option<ToolMotion<T>>,
    /// The body hinged to the chassis (an articulated tractor's front half-frame).
    pub hinged: Option<BodyMotion<T>>,
    /// Coordinate rates q̇ (the kinematic equations).
    pub qdot: Vec<T>,
}

/// Motion of a rigid body other than the chassis, world frame.
#[derive(Clone, Debug)]
pub struct BodyMotion<T> {
    /// Rotation, body → world.
    pub rotation: Matrix3<T>,
    /// CM position and velocity.
    pub cm: Vector3<T>,
    pub v_cm: Vector3<T>,
    /// Angular velocity, world axes.
    pub omega: Vector3<T>,
}

/// Where a wheel centre sits relative to the chassis: `None` for a point fixed in it,
/// else its arm from the CM and its velocity relative to the chassis (body axes).
pub(crate) type Placed<T> = Option<(Vector3<T>, Vector3<T>)>;

/// What a unit's kinematics reads beside its own coordinates and speeds: the surface,
/// the contacts found at the state's real part if known (see [`MotionInput::contacts`]),
/// and the wheels' spins in slip contact.
#[derive(Clone, Copy)]
pub(crate) struct Under<'a, T> {
    pub ground: &'a Ground,
    pub contacts: Option<&'a [Contact]>,
    pub spins: Option<&'a [T]>,
}

impl<'a, T> Under<'a, T> {
    pub fn of(input: &MotionInput<'a, T>) -> Self {
        Self {
            ground: input.ground,
            contacts: input.contacts,
            spins: input.spins,
        }
    }
}

/// A body free in space, as a unit in slip contact is: the body-axes velocity of its
/// reference point and its angular velocity, from u = (v_x, v_y, v_z, ω_x, ω_y, ω_z).
pub(crate) fn free_body<T: Scalar>(u: &[T]) -> (Vector3<T>, Vector3<T>) {
    (
        Vector3::new(u[0], u[1], u[2]),
        Vector3::new(u[3], u[4], u[5]),
    )
}

/// The speeds of [`free_body`] that move a body as `m` does, its reference point at
/// `point` (body coordinates): v = v_C + ω × (point − C) and ω, body axes.
pub(crate) fn free_body_speeds(m: &Motion<f64>, point: &Vector3<f64>, u: &mut [f64]) {
    let v = m.rotation.transpose() * m.v_cm + m.omega_body.cross(point);
    u[..3].copy_from_slice(v.as_slice());
    u[3..6].copy_from_slice(m.omega_body.as_slice());
}

/// A tractor kind's start speeds at coordinates with rotation `r`: B moving horizontally at
/// `speed` along the heading, v_B = R (v_Bx e_x + v_Bz e_z) with no vertical part; u[0] is
/// v_Bx and u[`vertical`] v_Bz.
pub(crate) fn horizontal_start(r: &Matrix3<f64>, speed: f64, vertical: usize, u: &mut [f64]) {
    let slope = r[(2, 0)] / r[(2, 2)];
    let v_bx = speed / (1.0 + slope * slope).sqrt();
    u[0] = v_bx;
    u[vertical] = -v_bx * slope;
}

/// The speeds of [`free_body`] that the rolling constraints N1 and N2 held: the lateral
/// v_y and the yaw rate ω_z.
pub(crate) const FREE_BODY_FREED: &[usize] = &[1, 5];

/// The chassis part of a unit's motion, from which [`assemble`] completes the rest.
pub(crate) struct ChassisMotion<T> {
    pub rotation: Matrix3<T>,
    pub cm: Vector3<T>,
    pub v_cm: Vector3<T>,
    pub omega_body: Vector3<T>,
    pub qdot: Vec<T>,
}

/// Completes a unit's motion from its chassis motion: wheels, rear hitch, tool point.
/// `steer(i)` is wheel i's steer angle and rate, `None` for a wheel heading along body x
/// (angle and rate zero): the world heading and axle of those are computed once.
pub(crate) fn assemble<T: Scalar>(
    under: Under<T>,
    chassis: &Chassis,
    body: ChassisMotion<T>,
    steer: impl Fn(usize) -> Option<(T, T)>,
    rear_hitch: Option<&Vector3<f64>>,
    tool: Option<&Vector3<f64>>,
) -> Motion<T> {
    assemble_placed(under, chassis, body, steer, |_| None, rear_hitch, tool)
}

/// [`assemble`] for wheels that may move relative to the chassis: `place(i)` says where
/// wheel i is (see [`Placed`]), as an articulated tractor's front wheels swing with θ.
pub(crate) fn assemble_placed<T: Scalar>(
    under: Under<T>,
    chassis: &Chassis,
    body: ChassisMotion<T>,
    steer: impl Fn(usize) -> Option<(T, T)>,
    place: impl Fn(usize) -> Placed<T>,
    rear_hitch: Option<&Vector3<f64>>,
    tool: Option<&Vector3<f64>>,
) -> Motion<T> {
    let (ground, contacts) = (under.ground, under.contacts);
    let slips = chassis.slips();
    let ChassisMotion {
        rotation,
        cm,
        v_cm,
        omega_body,
        qdot,
    } = body;
    let omega = scalar::mul(&rotation, &omega_body);
    let up = scalar::mul(&rotation, &Vector3::z());
    let point = |body: &Vector3<f64>| {
        let arm = scalar::mul(&rotation, &body.map(T::c));
        (cm + arm, v_cm + scalar::cross(&omega, &arm))
    };
    let world = |delta: T| {
        let (h, a) = Wheel::frame(delta);
        (scalar::mul(&rotation, &h), scalar::mul(&rotation, &a))
    };
    // Unsteered wheels share one frame: the same numbers as computing it per wheel.
    let mut straight = None;
    let wheels = chassis
        .wheels
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let (delta_dot, (heading, axle)) = match steer(i) {
                Some((delta, rate)) => (rate, world(delta)),
                None => (T::zero(), *straight.get_or_insert_with(|| world(T::zero()))),
            };
            let (centre, velocity) = match place(i) {
                None => point(&w.centre),
                Some((arm, relative)) => {
                    let arm = scalar::mul(&rotation, &arm);
                    (
                        cm + arm,
                        v_cm + scalar::cross(&omega, &arm) + scalar::mul(&rotation, &relative),
                    )
                }
            };
            // The rolling radius: the centre's height on flat ground, else its distance
            // from the ground along the normal (docs/model.md §11).
            let clearance = match (ground, contacts) {
                (Ground::Flat, _) => centre.z,
                (_, Some(k)) => k[i].distance_at(&centre),
                (_, None) => ground::foot(ground, &centre).distance,
            };
            let (rolling, spin) = if slips {
                let spin = under.spins.map_or(T::zero(), |s| s[i]);
                (spin + omega.dot(&axle), spin)
            } else {
                let rolling = velocity.dot(&heading) / clearance;
                (rolling, rolling - omega.dot(&axle))
            };
            WheelMotion {
                omega: omega + scalar::scale(&up, delta_dot) + scalar::scale(&axle, spin),
                centre,
                velocity,
                heading,
                axle,
                clearance,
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
        let heading = match ground {
            Ground::Flat => Vector3::new(x[0], x[1], T::zero()).normalize(),
            // Body x projected on the tangent plane below the tool.
            _ => {
                let n = match contacts {
                    Some(k) => k[chassis.wheels.len()].normal_at(&position),
                    None => ground::foot(ground, &position).normal,
                };
                let x = x.into_owned();
                (x - scalar::scale(&n, n.dot(&x))).normalize()
            }
        };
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
        hinged: None,
        qdot,
    }
}
