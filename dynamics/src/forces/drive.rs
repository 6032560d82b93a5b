//! The drive: the PI governor's traction force (docs/model.md §4), shared over the
//! driven wheels as torques about their axles and reacted on the chassis, with the
//! governor's anti-windup.

use super::PowerChannel;
use super::{Applied, Context, ForceLaw};
use crate::unit::{channels, Drive, Unit};

/// Speed below which the power limit P_max / v is taken at this speed [m/s].
pub(crate) const POWER_LIMIT_MIN_SPEED: f64 = 0.5;

impl Drive {
    /// The traction force commanded by the governor and whether it is saturated:
    /// F = clamp(Kp (v_set − v) + Ki ξ, ±min(P_max / v, T_max / r)).
    pub fn force(&self, speed: f64, integral: f64, radius: f64) -> (f64, bool) {
        let demand = self.kp * (self.set_speed - speed) + self.ki * integral;
        let limit = self.limit(speed, radius);
        (demand.clamp(-limit, limit), demand.abs() > limit)
    }

    /// The force limit min(P_max / max(|v|, 0.5 m/s), T_max / r) [N], never negative nor
    /// NaN (a lever r at or below the ground gives none; `Link::forward` stops such a run).
    pub(crate) fn limit(&self, speed: f64, radius: f64) -> f64 {
        let limit =
            (self.max_power / speed.abs().max(POWER_LIMIT_MIN_SPEED)).min(self.max_torque / radius);
        if limit >= 0.0 {
            limit
        } else {
            0.0
        }
    }
}

/// Drive torques on the driven wheels of a unit with a drive.
pub(crate) struct DriveTorque;

impl ForceLaw for DriveTorque {
    fn apply(&self, cx: &Context, out: &mut Applied) {
        let chassis = cx.unit.chassis();
        let m = cx.motion;
        out.drive_force = 0.0;
        out.governor_rate = 0.0;
        out.torques.fill(0.0);
        if let (Some(drive), Some(xi)) = (cx.unit.drive(), cx.integral) {
            let driven: Vec<usize> = (0..chassis.wheels.len())
                .filter(|&i| chassis.wheels[i].driven)
                .collect();
            let radius =
                driven.iter().map(|&i| m.wheels[i].clearance).sum::<f64>() / driven.len() as f64;
            let speed = cx.speed;
            let error = drive.set_speed - speed;
            if cx.switches.drive {
                let (force, saturated) = drive.force(speed, xi, radius);
                out.drive_force = force;
                // Anti-windup: stop integrating while saturated in the error's direction.
                out.governor_rate = if saturated && error * force > 0.0 {
                    0.0
                } else {
                    error
                };
                for &i in &driven {
                    out.torques[i] = force * m.wheels[i].clearance / driven.len() as f64;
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
