//! The velocity channels of a unit: every body velocity and force-point velocity that
//! enters the equations of motion, with its momentum (docs/model.md §5).
//!
//! Channel order: chassis v_C, chassis ω, then per wheel its centre velocity and its
//! angular velocity, then the tool point, then a hinged body's v_C and ω (the
//! articulated tractor's front half-frame). Each channel is a world-frame 3-vector;
//! force points carry zero momentum. Kane's equations for the unit are then
//! Σ_channels (∂V/∂u)ᵀ (Π̇ − Φ) = (rear hitch terms), Φ the applied force or torque.

use super::{Motion, Unit, UnitModel};
use crate::scalar::{self, Scalar};
use nalgebra::Vector3;

/// Number of channels of a unit with `wheels` wheels, an optional tool point and an
/// optional hinged body.
pub(crate) fn count(wheels: usize, tool: bool, hinged: bool) -> usize {
    hinged_cm(wheels, tool) + 2 * usize::from(hinged)
}

/// Index of a hinged body's CM-velocity channel (its ω channel is the next one).
pub(crate) fn hinged_cm(wheels: usize, tool: bool) -> usize {
    2 + 2 * wheels + usize::from(tool)
}

/// Index of the angular-velocity channel of the body carrying wheel `w`: the chassis,
/// or the hinged body (which then takes the reaction of the wheel's drive torque).
pub(crate) fn mount(unit: &UnitModel, w: usize) -> usize {
    match unit.hinged() {
        Some(h) if h.wheels.contains(&w) => {
            hinged_cm(unit.chassis().wheels.len(), unit.draft().is_some()) + 1
        }
        _ => 1,
    }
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
    unit: &UnitModel,
    m: &Motion<T>,
    mut f: impl FnMut(usize, &Vector3<T>, &Vector3<T>),
) {
    let chassis = unit.chassis();
    let zero = Vector3::zeros();
    f(0, &m.v_cm, &scalar::scale(&m.v_cm, T::c(chassis.mass)));
    // H = R J Rᵀ ω about the CM, world axes.
    let j = chassis.inertia.map(T::c);
    let h = scalar::mul(
        &m.rotation,
        &scalar::mul(&j, &scalar::tr_mul(&m.rotation, &m.omega)),
    );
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
    if let (Some(body), Some(bm)) = (unit.hinged(), &m.hinged) {
        let c = hinged_cm(m.wheels.len(), m.tool.is_some());
        f(c, &bm.v_cm, &scalar::scale(&bm.v_cm, T::c(body.mass)));
        let j = body.inertia.map(T::c);
        let h = scalar::mul(
            &bm.rotation,
            &scalar::mul(&j, &scalar::tr_mul(&bm.rotation, &bm.omega)),
        );
        f(c + 1, &bm.omega, &h);
    }
}

/// Gravitational potential energy of the unit's bodies, −Σ m g⃗ · C [J], for a world
/// whose gravity is the vector g⃗ (docs/model.md §11).
pub(crate) fn potential_along<T: Scalar>(unit: &UnitModel, m: &Motion<T>, g: &Vector3<f64>) -> T {
    let g = g.map(T::c);
    let own = -g.dot(&m.cm) * T::c(unit.chassis().mass);
    match (unit.hinged(), &m.hinged) {
        (Some(body), Some(bm)) => own - g.dot(&bm.cm) * T::c(body.mass),
        _ => own,
    }
}

/// Gravitational potential energy of the unit's bodies, Σ m g Z_C [J].
pub(crate) fn potential<T: Scalar>(unit: &UnitModel, m: &Motion<T>, g: f64) -> T {
    let own = T::c(unit.chassis().mass * g) * m.cm.z;
    match (unit.hinged(), &m.hinged) {
        (Some(body), Some(bm)) => own + T::c(body.mass * g) * bm.cm.z,
        _ => own,
    }
}
