//! The drive: the PI governor's traction force (docs/model.md §4), shared over the
//! driven wheels as torques about their axles and reacted on the chassis, with the
//! governor's anti-windup.

use super::PowerChannel;
use super::{Applied, Context, ForceLaw};
use crate::scalar::Scalar;
use crate::unit::{channels, Drive, Unit};

/// Speed below which the power limit P_max / v is taken at this speed [m/s].
pub(crate) const POWER_LIMIT_MIN_SPEED: f64 = 0.5;

impl Drive {
    /// The traction force commanded by the governor and whether it is saturated:
    /// F = clamp(Kp (v_set − v) + Ki ξ, ±min(P_max / v, T_max / r)).
    pub fn force<T: Scalar>(&self, speed: T, integral: T, radius: T) -> (T, bool) {
        let demand = T::c(self.kp) * (T::c(self.set_speed) - speed) + T::c(self.ki) * integral;
        let limit = self.limit(speed, radius);
        (demand.clamp(-limit, limit), demand.abs() > limit)
    }

    /// The force limit min(P_max / max(|v|, 0.5 m/s), T_max / r) [N], never negative nor
    /// NaN (a lever r at or below the ground gives none; `Link::forward` stops such a run).
    pub(crate) fn limit<T: Scalar>(&self, speed: T, radius: T) -> T {
        let limit = (T::c(self.max_power) / speed.abs().max(T::c(POWER_LIMIT_MIN_SPEED)))
            .min(T::c(self.max_torque) / radius);
        if limit >= T::zero() {
            limit
        } else {
            T::zero()
        }
    }
}

/// Drive torques on the driven wheels of a unit with a drive.
pub(crate) struct DriveTorque;

impl ForceLaw for DriveTorque {
    fn apply<T: Scalar>(&self, cx: &Context<T>, out: &mut Applied<T>) {
        let chassis = cx.unit.chassis();
        let m = cx.motion;
        out.drive_force = T::zero();
        out.governor_rate = T::zero();
        out.torques.fill(T::zero());
        if let (Some(drive), Some(xi)) = (cx.unit.drive(), cx.integral) {
            let driven: Vec<usize> = (0..chassis.wheels.len())
                .filter(|&i| chassis.wheels[i].driven)
                .collect();
            // Summed as f64's `sum` does, from −0.
            let radius = (driven.iter()).fold(T::c(-0.0), |s, &i| s + m.wheels[i].clearance)
                / T::c(driven.len() as f64);
            let speed = cx.speed;
            let error = T::c(drive.set_speed) - speed;
            if cx.switches.drive {
                let (force, saturated) = drive.force(speed, xi, radius);
                out.drive_force = force;
                // Anti-windup: stop integrating while saturated in the error's direction.
                out.governor_rate = if saturated && error * force > T::zero() {
                    T::zero()
                } else {
                    error
                };
                for &i in &driven {
                    out.torques[i] = force * m.wheels[i].clearance / T::c(driven.len() as f64);
                }
            }
        }
        // Every wheel, driven or not, in wheel order (a zero torque adds zero).
        for (w, wm) in m.wheels.iter().enumerate() {
            let torque = wm.axle * out.torques[w];
            out.phi[channels::wheel_spin(w)] = torque;
            // Reacted on the body carrying the wheel (an articulated tractor's front
            // half-frame for its front wheels).
            out.phi[channels::mount(cx.unit, w)] -= torque;
            out.powers[PowerChannel::Drive] += out.torques[w] * wm.spin;
        }
    }
}
