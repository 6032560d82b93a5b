//! The start: the `[start]` section's values, and the initial state the physics will
//! begin from, computed once here so that a start it cannot take (a tyre compressed
//! past its radius, an equilibrium that cannot be found) is bad input, not a failed run.

use super::error::UnitProblem;
use super::file::StartSection;
use dynamics::{shown, DynamicsError, ForceSwitches, Start, UnitModel, UnitSpec, MAX_SPEED};
use std::f64::consts::TAU;

/// The farthest start from the origin [m] (10 000 km): where a step's motion still
/// shows in the position's digits.
const MAX_PLACE: f64 = 1e7;

/// The checked `[start]` section (a place within ±[`MAX_PLACE`], a heading within ±2π,
/// speeds within 0–[`MAX_SPEED`]); an error names its key.
pub(super) fn section(s: &StartSection) -> Result<Start, (&'static str, String)> {
    for (k, v, limit, unit) in [
        ("start.x", s.x, MAX_PLACE, "m"),
        ("start.y", s.y, MAX_PLACE, "m"),
        ("start.heading", s.heading, TAU, "rad"),
    ] {
        if !(v.is_finite() && v.abs() <= limit) {
            return Err((
                k,
                format!(
                    "{} must be a number from -{} to {} {unit}",
                    shown(v),
                    shown(limit),
                    shown(limit)
                ),
            ));
        }
    }
    let set_speed = s.set_speed.unwrap_or(s.speed);
    for (k, v) in [("start.speed", s.speed), ("start.set_speed", set_speed)] {
        if !(v.is_finite() && (0.0..=MAX_SPEED).contains(&v)) {
            return Err((
                k,
                format!("{} must be a speed from 0 to {MAX_SPEED} m/s", shown(v)),
            ));
        }
    }
    Ok(Start {
        x: s.x,
        y: s.y,
        heading: s.heading,
        speed: s.speed,
        equilibrium: s.equilibrium,
    })
}

/// Why the start cannot be taken: a key of the file, or a key of one unit.
pub(super) enum Problem {
    Key(String, String),
    Unit(UnitProblem),
}

/// Computes the initial state of the train (as the engines will) and says what in the
/// file to change if the physics cannot take it.
pub(super) fn states(
    models: &[UnitModel],
    specs: &[UnitSpec],
    start: &Start,
    forces: &ForceSwitches,
    world: &dynamics::World,
) -> Result<(), Problem> {
    let unit = |index: usize, key: String, reason: String| {
        Problem::Unit(UnitProblem {
            index,
            name: None,
            key,
            reason,
        })
    };
    match dynamics::start_states_in(models, start, forces, world) {
        Ok(_) => Ok(()),
        Err(e @ DynamicsError::Compressed { unit: i, wheel, .. }) => Err(unit(
            i,
            format!("{}.stiffness", specs[i].tyre_key(wheel)),
            e.to_string(),
        )),
        Err(e @ DynamicsError::Governor { .. }) => Err(unit(0, "drive.ki".into(), e.to_string())),
        Err(e @ DynamicsError::Equilibrium(_)) => Err(Problem::Key(
            "start.equilibrium".into(),
            format!("{e} (equilibrium = false starts on undeformed tyres)"),
        )),
        Err(e) => Err(Problem::Key("start".into(), e.to_string())),
    }
}
