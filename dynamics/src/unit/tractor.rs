//! The tractor (paper Fig. 1): four wheels, Ackermann front axle, steered by ψ(t).
//!
//! Coordinates q = (X, Y, Z, α, β, γ) of the CM and Krylov angles; independent speeds
//! u = (v_Bx, v_Bz, ω_x, ω_y): body-frame velocity of the rear-axle midpoint B and the
//! body roll and pitch rates (docs/model.md §3). N1 makes v_By = 0; N2 fixes ω_z. In
//! slip contact (§12) neither holds: u = (v_B, ω), all six in body axes.

use super::steering::{Steer, Steering};
use super::{
    assemble, free_body, free_body_speeds, horizontal_start, Chassis, ChassisMotion, Draft,
    HalfFrame, Motion, MotionInput, Outline, Under, Unit, FREE_BODY_FREED,
};
use crate::error::ParamError;
use crate::krylov;
use crate::scalar::{self, Scalar};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// PI speed governor on the forward speed v_Bx, clamped to P_max / v and a torque
/// limit (docs/model.md §4). The law itself is in `forces/drive.rs`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Drive {
    /// Set speed [m/s].
    pub set_speed: f64,
    /// Proportional gain [N·s/m].
    pub kp: f64,
    /// Integral gain [N/m].
    pub ki: f64,
    /// Engine power at the wheels P_max [W].
    pub max_power: f64,
    /// Total torque limit on the driven wheels [N·m].
    pub max_torque: f64,
}

impl Drive {
    pub(super) fn validate(&self) -> Result<(), ParamError> {
        let checks = [
            ("drive.set_speed", self.set_speed, self.set_speed >= 0.0),
            ("drive.kp", self.kp, self.kp >= 0.0),
            ("drive.ki", self.ki, self.ki > 0.0),
            ("drive.max_power", self.max_power, self.max_power > 0.0),
            ("drive.max_torque", self.max_torque, self.max_torque > 0.0),
        ];
        for (k, v, ok) in checks {
            if !v.is_finite() || !ok {
                return Err(ParamError::new(k, format!("{v} is not physical")));
            }
        }
        Ok(())
    }
}

/// A tractor with a steered front axle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tractor {
    pub chassis: Chassis,
    /// Rear-axle midpoint B (midpoint of the rear wheel centres), body coordinates.
    pub rear_axle: Vector3<f64>,
    /// Front-axle midpoint A (midpoint of the front wheel centres), body coordinates.
    pub front_axle: Vector3<f64>,
    /// Drawbar hitch point D, body coordinates.
    pub rear_hitch: Option<Vector3<f64>>,
    /// Steering input ψ(t).
    pub steering: Steering,
    pub drive: Drive,
}

impl Tractor {
    /// Ackermann ratio μ = b / (2 l) from the front track and the wheelbase.
    pub fn ackermann_ratio(&self) -> f64 {
        let ys: Vec<f64> = self
            .chassis
            .wheels
            .iter()
            .filter(|w| w.steer != Steer::None)
            .map(|w| w.centre.y)
            .collect();
        let track = ys.iter().cloned().fold(f64::MIN, f64::max)
            - ys.iter().cloned().fold(f64::MAX, f64::min);
        if ys.len() < 2 {
            return 0.0;
        }
        track / (2.0 * self.wheelbase())
    }

    /// Wheelbase l, along body x.
    pub fn wheelbase(&self) -> f64 {
        self.front_axle.x - self.rear_axle.x
    }

    pub(super) fn validate(&self) -> Result<(), ParamError> {
        self.chassis.validate()?;
        self.drive.validate()?;
        self.steering.validate()?;
        if self.wheelbase().is_nan() || self.wheelbase() <= 0.0 {
            return Err(ParamError::new(
                "wheelbase",
                format!(
                    "the front axle must be ahead of the rear axle (wheelbase {} m)",
                    self.wheelbase()
                ),
            ));
        }
        if !self.chassis.wheels.iter().any(|w| w.driven) {
            return Err(ParamError::new(
                "wheels",
                "a tractor needs at least one driven wheel",
            ));
        }
        Ok(())
    }
}

impl Unit for Tractor {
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
        None
    }
    fn mass(&self) -> f64 {
        self.chassis.mass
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
        // N2 holds ω_z to the speeds alone: ψ̇ moves no point of the chassis.
        false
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
        let w = &self.chassis.wheels[0];
        let height = w.radius - w.centre.z;
        vec![x, y, height, 0.0, 0.0, heading]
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
        let psi = self.steering.angle(t);
        self.chassis.wheels[wheel]
            .steer
            .angle_rate(psi, 0.0, self.ackermann_ratio())
            .0
    }
    fn outline(&self) -> Outline {
        Outline::new(&self.chassis, None, None, self.rear_hitch, None)
    }

    fn motion<T: Scalar>(&self, inp: &MotionInput<T>) -> Motion<T> {
        let (q, u) = (inp.q, inp.u);
        let angles = self.angles(q);
        let rotation = krylov::rotation(&angles);
        let psi = self.steering.angle(inp.t);
        let psi_dot = self.steering.rate(inp.t);
        let (v_b, omega_body) = if self.chassis.slips() {
            free_body(u)
        } else {
            let (s, c) = psi.sin_cos();
            // N2: v_A · R(−sin ψ, cos ψ, 0) = 0 with v_A = v_B + ω × (A − B), for ω_z.
            let d = (self.front_axle - self.rear_axle).map(T::c);
            let (v_bx, v_bz, w_x, w_y) = (u[0], u[1], u[2], u[3]);
            let w_z = (s * v_bx + d.z * (c * w_x + s * w_y)) / (d.x * c + d.y * s);
            // N1: v_B has no body-y component.
            (
                Vector3::new(v_bx, T::zero(), v_bz),
                Vector3::new(w_x, w_y, w_z),
            )
        };
        let v_cm_body = v_b - scalar::cross(&omega_body, &self.rear_axle.map(T::c));
        let v_cm = scalar::mul(&rotation, &v_cm_body);
        let rates = krylov::angle_rates(&angles, &omega_body);
        let qdot = vec![v_cm.x, v_cm.y, v_cm.z, rates.x, rates.y, rates.z];
        let mu = self.ackermann_ratio();
        let wheels = &self.chassis.wheels;
        assemble(
            Under::of(inp),
            &self.chassis,
            ChassisMotion {
                rotation,
                cm: Vector3::new(q[0], q[1], q[2]),
                v_cm,
                omega_body,
                qdot,
            },
            |i| {
                (wheels[i].steer != Steer::None)
                    .then(|| wheels[i].steer.angle_rate(psi, psi_dot, mu))
            },
            self.rear_hitch.as_ref(),
            None,
        )
    }
}
