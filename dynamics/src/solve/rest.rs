//! The train at rest at given coordinates: each unit's motion, the potential energy, and
//! the check of an equilibrium pose. Shared by the equilibrium (`equilibrium.rs`) and the
//! start off flat ground (`statics.rs`).

use crate::error::DynamicsError;
use crate::forces::ForceSwitches;
use crate::ground::{Ground, World};
use crate::krylov;
use crate::scalar::Scalar;
use crate::unit::{channels, HitchMotion, Motion, MotionInput, Unit, UnitModel};
use nalgebra::Vector3;

/// Each unit's motion at rest at coordinates q, front to back, handed to `each`.
pub(super) fn at_rest<T: Scalar>(
    units: &[UnitModel],
    q: &[Vec<T>],
    ground: &Ground,
    mut each: impl FnMut(&UnitModel, &Motion<T>),
) {
    let mut front: Option<HitchMotion<T>> = None;
    for (unit, q) in units.iter().zip(q) {
        let u = vec![T::zero(); unit.speeds()];
        let m = unit.motion(&MotionInput {
            t: T::zero(),
            q,
            u: &u,
            front: front.map(|f| HitchMotion {
                position: f.position,
                velocity: Vector3::zeros(),
            }),
            ground,
            contacts: None,
            spins: None,
        });
        each(unit, &m);
        front = m.rear_hitch;
    }
}

/// Potential energy of the train at coordinates q (generic for exact derivatives), with
/// gravity g along −Z or the world's gravity vector, and the tyres' deflections along the
/// ground's normal (their centres' heights on flat ground).
pub(super) fn potential<T: Scalar>(
    units: &[UnitModel],
    q: &[Vec<T>],
    forces: &ForceSwitches,
    world: &World,
) -> T {
    let mut total = T::zero();
    let along = world
        .gravity
        .map(|g| g * f64::from(u8::from(forces.gravity)));
    at_rest(units, q, &world.ground, |unit, m| {
        total += match &along {
            None => channels::potential(unit, m, forces.g()),
            Some(g) => channels::potential_along(unit, m, g),
        };
        for (w, wm) in unit.chassis().wheels.iter().zip(&m.wheels) {
            total += w.spring_energy(wm.clearance);
        }
    });
    total
}

pub(super) fn check(units: &[UnitModel], q: Vec<Vec<f64>>) -> Result<Vec<Vec<f64>>, DynamicsError> {
    for (unit, qi) in units.iter().zip(&q) {
        if !krylov::is_regular(&unit.angles(qi)) || qi.iter().any(|x| !x.is_finite()) {
            return Err(DynamicsError::Equilibrium(
                "the equilibrium pose is degenerate (the train tips over)".into(),
            ));
        }
    }
    Ok(q)
}
