//! The articulated tractor (the paper's other control mode, "the angle between the
//! tractor half-frames"; docs/model.md §2–§3): a rear half-frame with the rear axle and
//! the drawbar, a front half-frame with the front axle, joined by a hinge H whose axis
//! is the rear frame's body z. The articulation angle θ(t) is prescribed.
//!
//! Coordinates and speeds are the steered tractor's, of the rear half-frame:
//! q = (X, Y, Z, α, β, γ), u = (v_Bx, v_Bz, ω_x, ω_y). N1 makes v_By = 0; N2a (no
//! velocity of A across the front half-frame) fixes ω_z. Front-frame points are stored
//! in the straight pose (θ = 0), rear body coordinates; at θ they swing about H. In slip
//! contact (§12) u = (v_B, ω), all six in the rear frame's axes.

use super::steering::{SteerInput, Steering};
use super::{
    assemble_placed, free_body, free_body_speeds, horizontal_start, BodyMotion, Chassis,
    ChassisMotion, Draft, Drive, Under, FREE_BODY_FREED,
};
use super::{Motion, MotionInput, Outline, Unit};
use crate::error::{shown, ParamError};
use crate::krylov;
use crate::scalar::{self, Scalar};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// The front half-frame: a rigid body of its own, carrying the front wheels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HalfFrame {
    /// Mass with its wheels [kg].
    pub mass: f64,
    /// Inertia tensor about its CM, its own axes [kg·m²].
    pub inertia: Matrix3<f64>,
    /// CM in the straight pose, rear body coordinates relative to the rear CM [m].
    pub cm: Vector3<f64>,
    /// The wheels it carries (indices into the chassis's wheels).
    pub wheels: Vec<usize>,
}

/// A tractor whose two half-frames turn about a vertical hinge.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Articulated {
    /// The rear half-frame (mass, inertia about its CM) and every wheel; the front
    /// half-frame's wheels in the straight pose.
    pub chassis: Chassis,
    pub front: HalfFrame,
    /// Hinge point H, rear body coordinates.
    pub hinge: Vector3<f64>,
    /// Rear-axle midpoint B, rear body coordinates.
    pub rear_axle: Vector3<f64>,
    /// Front-axle midpoint A in the straight pose.
    pub front_axle: Vector3<f64>,
    /// Drawbar hitch point D, rear body coordinates.
    pub rear_hitch: Option<Vector3<f64>>,
    /// Articulation angle θ(t).
    pub steering: Steering,
    pub drive: Drive,
}

/// R_Z(θ) (docs/model.md §2: R_front = R_rear · R_Z(θ)).
fn rot_z<T: Scalar>(theta: T) -> Matrix3<T> {
    let (s, c) = theta.sin_cos();
    let (z, o) = (T::zero(), T::one());
    Matrix3::new(c, -s, z, s, c, z, z, z, o)
}

impl Articulated {
    /// Rear axle to hinge l_r and hinge to front axle l_f, along the half-frames' x.
    pub fn arms(&self) -> (f64, f64) {
        (
            self.hinge.x - self.rear_axle.x,
            self.front_axle.x - self.hinge.x,
        )
    }

    /// A front-frame point `p0` (straight pose) at articulation θ, θ̇: its arm from the
    /// rear CM and its velocity relative to the rear frame, θ̇ e_z × R_Z(θ)(p0 − H).
    fn swing<T: Scalar>(&self, p0: &Vector3<f64>, theta: T, rate: T) -> (Vector3<T>, Vector3<T>) {
        let r = scalar::mul(&rot_z(theta), &(p0 - self.hinge).map(T::c));
        let relative = Vector3::new(-r.y * rate, r.x * rate, T::zero());
        (self.hinge.map(T::c) + r, relative)
    }

    fn on_front(&self, wheel: usize) -> bool {
        self.front.wheels.contains(&wheel)
    }

    pub(super) fn validate(&self) -> Result<(), ParamError> {
        self.chassis.validate()?;
        let f = &self.front;
        if !(f.mass.is_finite() && f.mass > 0.0) {
            return Err(ParamError::new(
                "front_frame.mass",
                format!("{} must be a positive number", shown(f.mass)),
            ));
        }
        let j = &f.inertia;
        let symmetric = (j - j.transpose()).norm() <= 1e-9 * j.norm();
        if !(j.iter().all(|x| x.is_finite()) && symmetric && j.cholesky().is_some()) {
            return Err(ParamError::new(
                "front_frame.inertia",
                "must be a finite symmetric positive definite tensor",
            ));
        }
        if f.wheels.is_empty() || f.wheels.iter().any(|&w| w >= self.chassis.wheels.len()) {
            return Err(ParamError::new(
                "wheels",
                "the front half-frame must carry wheels of the tractor",
            ));
        }
        self.drive.validate()?;
        SteerInput::Theta.validate(&self.steering)?;
        let (l_r, l_f) = self.arms();
        if !(l_r > 0.0 && l_f > 0.0) {
            return Err(ParamError::new(
                "hinge_ahead_of_rear_axle",
                format!(
                    "the hinge must lie between the axles (rear axle to hinge {} m, hinge to front axle {} m)",
                    shown(l_r),
                    shown(l_f)
                ),
            ));
        }
        if !self.chassis.wheels.iter().any(|w| w.driven) {
            return Err(ParamError::new(
                "driven",
                "a tractor needs at least one driven wheel",
            ));
        }
        Ok(())
    }
}

impl Unit for Articulated {
    fn coords(&self) -> usize {
        6
    }
    fn speeds(&self) -> usize {
        if self.chassis.slips() {
            6
        } else {
            4
        }
    }
    fn chassis(&self) -> &Chassis {
        &self.chassis
    }
    fn hinged(&self) -> Option<&HalfFrame> {
        Some(&self.front)
    }
    fn mass(&self) -> f64 {
        self.chassis.mass + self.front.mass
    }
    fn rear_hitch(&self) -> Option<Vector3<f64>> {
        self.rear_hitch
    }
    fn angles<T: Scalar>(&self, q: &[T]) -> krylov::Angles<T> {
        Vector3::new(q[3], q[4], q[5])
    }
    fn is_leader(&self) -> bool {
        true
    }
    fn steers_rear_hitch(&self) -> bool {
        // N2a gives ω_z a part in θ̇: the rear frame turns with the hinge (rolling; in
        // slip contact ω_z is a speed of its own).
        !self.chassis.slips()
    }
    fn drive(&self) -> Option<&Drive> {
        Some(&self.drive)
    }
    fn draft(&self) -> Option<&Draft> {
        None
    }
    fn free_coords(&self) -> &'static [usize] {
        // Heave Z, roll α and pitch β; plan position and heading are held.
        &[2, 3, 4]
    }
    fn heading_coord(&self) -> usize {
        5
    }
    fn plan_coords(&self) -> &'static [usize] {
        &[0, 1]
    }
    fn coord_dofs(&self) -> &'static [Option<super::Dof>] {
        super::dof::LEADER_COORDS
    }
    fn speed_dofs(&self) -> &'static [super::Dof] {
        if self.chassis.slips() {
            super::dof::FREE_BODY
        } else {
            super::dof::LEADER_ROLLING
        }
    }
    fn undeformed_coords(&self, x: f64, y: f64, heading: f64) -> Vec<f64> {
        // The hinge axis is vertical: θ moves no wheel centre up or down.
        let w = &self.chassis.wheels[0];
        vec![x, y, w.radius - w.centre.z, 0.0, 0.0, heading]
    }
    fn start_speeds(&self, q: &[f64], speed: f64, u: &mut [f64]) {
        let vertical = if self.chassis.slips() { 2 } else { 1 };
        horizontal_start(&krylov::rotation(&self.angles(q)), speed, vertical, u);
    }
    fn freed_speeds(&self) -> &'static [usize] {
        if self.chassis.slips() {
            FREE_BODY_FREED
        } else {
            &[]
        }
    }
    fn slip_speeds(&self, m: &Motion<f64>, u: &mut [f64]) {
        free_body_speeds(m, &self.rear_axle, u);
    }
    fn steer_input(&self, t: f64) -> Option<f64> {
        Some(self.steering.angle(t))
    }
    fn wheel_steer(&self, wheel: usize, t: f64) -> f64 {
        // A front wheel's heading relative to the rear frame is the front frame's.
        if self.on_front(wheel) {
            self.steering.angle(t)
        } else {
            0.0
        }
    }
    fn outline(&self) -> Outline {
        Outline::new(&self.chassis, None, None, self.rear_hitch, None)
            .hinged(self.hinge, &self.front.wheels)
    }

    fn motion<T: Scalar>(&self, inp: &MotionInput<T>) -> Motion<T> {
        let (q, u) = (inp.q, inp.u);
        let angles = self.angles(q);
        let rotation = krylov::rotation(&angles);
        let theta = self.steering.angle(inp.t);
        let theta_dot = self.steering.rate(inp.t);
        let (v_b, omega_body) = if self.chassis.slips() {
            free_body(u)
        } else {
            let (s, c) = theta.sin_cos();
            // N2a: v_A · R R_Z(θ) e_y = 0, v_A = v_B + ω × (A − B) + θ̇ e_z × (A − H),
            // solved for ω_z; (A − H)·R_Z(θ) e_x is the straight pose's (A − H)_x.
            let (a, _) = self.swing(&self.front_axle, theta, theta_dot);
            let d = a - self.rear_axle.map(T::c);
            let l_f = T::c(self.front_axle.x - self.hinge.x);
            let (v_bx, v_bz, w_x, w_y) = (u[0], u[1], u[2], u[3]);
            let w_z =
                (s * v_bx + d.z * (c * w_x + s * w_y) - theta_dot * l_f) / (d.x * c + d.y * s);
            // N1: v_B has no body-y component.
            (
                Vector3::new(v_bx, T::zero(), v_bz),
                Vector3::new(w_x, w_y, w_z),
            )
        };
        let (w_x, w_y, w_z) = (omega_body.x, omega_body.y, omega_body.z);
        let v_cm = scalar::mul(
            &rotation,
            &(v_b - scalar::cross(&omega_body, &self.rear_axle.map(T::c))),
        );
        let cm = Vector3::new(q[0], q[1], q[2]);
        let rates = krylov::angle_rates(&angles, &omega_body);
        let qdot = vec![v_cm.x, v_cm.y, v_cm.z, rates.x, rates.y, rates.z];
        // The front half-frame: R_front = R R_Z(θ), ω_front = ω + θ̇ e_z (body axes).
        let omega = scalar::mul(&rotation, &omega_body);
        let (arm, relative) = self.swing(&self.front.cm, theta, theta_dot);
        let arm_world = scalar::mul(&rotation, &arm);
        let front = BodyMotion {
            rotation: scalar::mat_mul(&rotation, &rot_z(theta)),
            cm: cm + arm_world,
            v_cm: v_cm + scalar::cross(&omega, &arm_world) + scalar::mul(&rotation, &relative),
            omega: scalar::mul(&rotation, &Vector3::new(w_x, w_y, w_z + theta_dot)),
        };
        let mut motion = assemble_placed(
            Under::of(inp),
            &self.chassis,
            ChassisMotion {
                rotation,
                cm,
                v_cm,
                omega_body,
                qdot,
            },
            |i| self.on_front(i).then_some((theta, theta_dot)),
            |i| {
                self.on_front(i)
                    .then(|| self.swing(&self.chassis.wheels[i].centre, theta, theta_dot))
            },
            self.rear_hitch.as_ref(),
            None,
        );
        motion.hinged = Some(front);
        motion
    }
}
