//! The velocity channels of a unit: every body velocity and force-point velocity that
//! enters the equations of motion, with its momentum (docs/model.md §5).
//!
//! Channel order: chassis v_C, chassis ω, then per wheel its centre velocity and its
//! angular velocity, then the tool point. Each channel is a world-frame 3-vector;
//! force points carry zero momentum. Kane's equations for the unit are then
//! Σ_channels (∂V/∂u)ᵀ (Π̇ − Φ) = (rear hitch terms), Φ the applied force or torque.

use super::{Chassis, Motion};
use crate::scalar::Scalar;
use nalgebra::Vector3;

/// Number of channels of a unit with `wheels` wheels and an optional tool point.
pub(crate) fn count(wheels: usize, tool: bool) -> usize {
    2 + 2 * wheels + usize::from(tool)
}

/// Index of wheel `w`'s centre-velocity channel.
pub(crate) fn wheel_centre(w: usize) -> usize {
    2 + 2 * w
}

/// Index of wheel `w`'s angular-velocity channel.
pub(crate) fn wheel_spin(w: usize) -> usize {
    3 + 2 * w
}

/// Calls `f(channel, velocity, momentum)` for every channel, in order.
pub(crate) fn for_each<T: Scalar>(
    chassis: &Chassis,
    m: &Motion<T>,
    mut f: impl FnMut(usize, &Vector3<T>, &Vector3<T>),
) {
    let zero = Vector3::zeros();
    f(0, &m.v_cm, &(m.v_cm * T::c(chassis.mass)));
    // H = R J Rᵀ ω about the CM, world axes.
    let j = chassis.inertia.map(T::c);
    let h = m.rotation * (j * (m.rotation.transpose() * m.omega));
    f(1, &m.omega, &h);
    for (w, (wheel, wm)) in chassis.wheels.iter().zip(&m.wheels).enumerate() {
        f(wheel_centre(w), &wm.velocity, &zero);
        f(
            wheel_spin(w),
            &wm.omega,
            &wheel.momentum(&wm.axle, &wm.omega),
        );
    }
    if let Some(tool) = &m.tool {
        f(2 + 2 * m.wheels.len(), &tool.velocity, &zero);
    }
}
