//! A single-axle trailer (hopper, paper Fig. 2; seeder, Fig. 3) on a spherical hitch.
//!
//! Coordinates q = (α, β, γ); its CM follows from the hitch: C = r_D − R r_H (holonomic).
//! Independent speeds u = (ω_x, ω_y), body roll and pitch rates about the hitch; N3
//! (no lateral velocity of the axle midpoint) fixes ω_z. In slip contact (§12) N3 does
//! not hold: u = (ω_x, ω_y, ω_z).

use super::{
    assemble, Chassis, ChassisMotion, Drive, HalfFrame, Motion, MotionInput, Outline, Under, Unit,
};
use crate::error::ParamError;
use crate::krylov;
use crate::scalar::{self, Scalar};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Implement draft D = w (A_d + B_d s²), s in km/h, against the heading at the tool
/// line (docs/model.md §4, the shape of ASABE D497); the law is in `forces/draft.rs`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Draft {
    /// Working width w [m].
    pub width: f64,
    /// A_d [N/m].
    pub a: f64,
    /// B_d [N/m/(km/h)²].
    pub b: f64,
    /// Point of the tool line where the draft acts, body coordinates.
    pub tool: Vector3<f64>,
}

/// A trailer with one axle line of unsteered wheels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trailer {
    pub chassis: Chassis,
    /// Front hitch point, body coordinates.
    pub front_hitch: Vector3<f64>,
    /// Axle midpoint, body coordinates: the point whose lateral velocity N3 holds
    /// at zero.
    pub axle: Vector3<f64>,
    /// Rear hitch point for the next unit, body coordinates.
    pub rear_hitch: Option<Vector3<f64>>,
    pub draft: Option<Draft>,
}

impl Trailer {
    pub(super) fn validate(&self) -> Result<(), ParamError> {
        self.chassis.validate()?;
        if (self.front_hitch.x - self.axle.x).abs() < 1e-3 {
            return Err(ParamError::new(
                "hitch_to_axle",
                format!(
                    "the axle sits at the hitch (hitch-to-axle distance {} m along body x); N3 then fixes no yaw rate",
                    self.front_hitch.x - self.axle.x
                ),
            ));
        }
        if let Some(d) = &self.draft {
            for (k, v) in [("draft.width", d.width), ("draft.a", d.a), ("draft.b", d.b)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(ParamError::new(k, format!("{v} is not physical")));
                }
            }
        }
        Ok(())
    }
}

impl Unit for Trailer {
    fn is_leader(&self) -> bool {
        false
    }
    fn steers_rear_hitch(&self) -> bool {
        false
    }
    fn chassis(&self) -> &Chassis {
        &self.chassis
    }
    fn hinged(&self) -> Option<&HalfFrame> {
        None
    }
    fn mass(&self) -> f64 {
        self.chassis.mass
    }
    fn coords(&self) -> usize {
        3
    }
    fn rear_hitch(&self) -> Option<Vector3<f64>> {
        self.rear_hitch
    }
    fn speeds(&self) -> usize {
        if self.chassis.slips() {
            3
        } else {
            2
        }
    }
    fn angles<T: Scalar>(&self, q: &[T]) -> krylov::Angles<T> {
        Vector3::new(q[0], q[1], q[2])
    }
    fn drive(&self) -> Option<&Drive> {
        None
    }
    fn draft(&self) -> Option<&Draft> {
        self.draft.as_ref()
    }
    fn free_coords(&self) -> &'static [usize] {
        // Roll α and pitch β about the hitch; the heading is held.
        &[0, 1]
    }
    fn heading_coord(&self) -> usize {
        2
    }
    fn plan_coords(&self) -> &'static [usize] {
        &[]
    }
    fn coord_dofs(&self) -> &'static [Option<super::Dof>] {
        super::dof::TRAILER_COORDS
    }
    fn speed_dofs(&self) -> &'static [super::Dof] {
        &super::dof::TRAILER_SPEEDS[..self.speeds()]
    }
    fn undeformed_coords(&self, _x: f64, _y: f64, heading: f64) -> Vec<f64> {
        vec![0.0, 0.0, heading]
    }
    fn start_speeds(&self, _q: &[f64], _speed: f64, _u: &mut [f64]) {
        // Roll and pitch rates start at zero; the hitch carries the trailer along.
    }
    fn freed_speeds(&self) -> &'static [usize] {
        // ω_z (N3).
        if self.chassis.slips() {
            &[2]
        } else {
            &[]
        }
    }
    fn slip_speeds(&self, m: &Motion<f64>, u: &mut [f64]) {
        u[..3].copy_from_slice(m.omega_body.as_slice());
    }
    fn steer_input(&self, _t: f64) -> Option<f64> {
        None
    }
    fn wheel_steer(&self, _wheel: usize, _t: f64) -> f64 {
        0.0
    }
    fn outline(&self) -> Outline {
        let reach = self.axle.x + 0.6 * (self.front_hitch.x - self.axle.x);
        let tool = self.draft.as_ref().map(|d| (d.tool, d.width));
        Outline::new(
            &self.chassis,
            Some(reach),
            Some(self.front_hitch),
            self.rear_hitch,
            tool,
        )
    }

    fn motion<T: Scalar>(&self, inp: &MotionInput<T>) -> Motion<T> {
        let front = inp
            .front
            .as_ref()
            .expect("a trailer's kinematics needs its front hitch motion");
        let angles = self.angles(inp.q);
        let rotation = krylov::rotation(&angles);
        let hitch = self.front_hitch.map(T::c);
        let omega_body = if self.chassis.slips() {
            Vector3::new(inp.u[0], inp.u[1], inp.u[2])
        } else {
            // N3: (Rᵀ v_D + ω × e)·e_y = 0, e = axle − hitch, solved for ω_z.
            let e = (self.axle - self.front_hitch).map(T::c);
            let v_d_body = scalar::tr_mul(&rotation, &front.velocity);
            let (w_x, w_y) = (inp.u[0], inp.u[1]);
            let w_z = (w_x * e.z - v_d_body.y) / e.x;
            Vector3::new(w_x, w_y, w_z)
        };
        // Spherical hitch: C = r_D − R r_H, so v_C = v_D − R (ω × r_H).
        let cm = front.position - scalar::mul(&rotation, &hitch);
        let v_cm = front.velocity - scalar::mul(&rotation, &scalar::cross(&omega_body, &hitch));
        let rates = krylov::angle_rates(&angles, &omega_body);
        assemble(
            Under::of(inp),
            &self.chassis,
            ChassisMotion {
                rotation,
                cm,
                v_cm,
                omega_body,
                qdot: vec![rates.x, rates.y, rates.z],
            },
            |_| None,
            self.rear_hitch.as_ref(),
            self.draft.as_ref().map(|d| &d.tool),
        )
    }
}
