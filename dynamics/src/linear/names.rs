//! A mode's name from its dominant motions (docs/model.md §13): each state of the train is
//! labelled with the part of the train it moves and a length that turns it into metres,
//! so that a heave, an angle (by the radius of gyration: like kinetic energies), a spin
//! and a tyre's lag compare as displacements.

use crate::solve::Layout;
use crate::unit::{Dof, Unit, UnitModel};
use nalgebra::Complex;

/// What a state moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Part {
    /// A rigid-body motion of unit `usize`.
    Body(usize, Dof),
    /// The speed governor of a driving unit (its integral is a position error).
    Governor(usize),
    /// A unit's wheels spinning against their tyres (slip contact).
    Spin(usize),
    /// A unit's tyres building up their force over the relaxation length.
    Lag(usize),
}

/// A state's part, its length [m per unit of the state], and whether it is a rate (a
/// speed: its displacement is its amplitude over |λ|).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Label {
    pub part: Part,
    pub length: f64,
    pub rate: bool,
}

/// The label of every state of the train (`None`: a state no motion is named after, the
/// plan position, the wheels' angles and the work integrals).
pub(crate) fn labels(units: &[UnitModel]) -> Vec<Option<Label>> {
    let mut out = Vec::new();
    for (i, unit) in units.iter().enumerate() {
        let l = Layout::of(unit);
        let mut state: Vec<Option<Label>> = vec![None; l.len()];
        let (roll, pitch, yaw) = lengths(unit);
        let length = |dof: Dof| match dof {
            Dof::Roll => roll,
            Dof::Pitch => pitch,
            Dof::Yaw => yaw,
            Dof::Surge | Dof::Sway | Dof::Bounce => 1.0,
        };
        let plan = unit.plan_coords();
        for (k, dof) in unit.coord_dofs().iter().enumerate() {
            if let (Some(dof), false) = (dof, plan.contains(&k)) {
                state[l.q().start + k] = Some(Label {
                    part: Part::Body(i, *dof),
                    length: length(*dof),
                    rate: false,
                });
            }
        }
        // A speed names what no coordinate does (a tractor's surge and sway, whose plan
        // position is no state here): the speeds are of a point, not the CM, and mix.
        let coords: Vec<Dof> = (unit.coord_dofs().iter().enumerate())
            .filter(|(k, _)| !plan.contains(k))
            .filter_map(|(_, d)| *d)
            .collect();
        for (k, dof) in unit.speed_dofs().iter().enumerate() {
            if coords.contains(dof) {
                continue;
            }
            state[l.u().start + k] = Some(Label {
                part: Part::Body(i, *dof),
                length: length(*dof),
                rate: true,
            });
        }
        if let Some(g) = l.governor() {
            state[g] = Some(Label {
                part: Part::Governor(i),
                length: 1.0,
                rate: false,
            });
        }
        let wheels = &unit.chassis().wheels;
        for (w, k) in l.rates().enumerate() {
            state[k] = Some(Label {
                part: Part::Spin(i),
                length: wheels[w].radius,
                rate: true,
            });
        }
        for (s, k) in l.relaxed().enumerate() {
            let sigma = wheels[s / 2]
                .tyre
                .as_ref()
                .map_or(0.0, |t| t.relaxation_length);
            state[k] = Some(Label {
                part: Part::Lag(i),
                length: sigma,
                rate: false,
            });
        }
        out.extend(state);
    }
    out
}

/// A unit's radii of gyration [m] about its roll, pitch and yaw axes, √(J/m): the lever
/// that gives an angle the displacement of like kinetic energy; a trailer's pitch and yaw
/// are about its hitch, √(J/m + l²) with l the hitch's distance from the CM.
fn lengths(unit: &UnitModel) -> (f64, f64, f64) {
    let c = unit.chassis();
    let k = |i: usize| (c.inertia[(i, i)] / c.mass).sqrt();
    let l = unit.as_trailer().map_or(0.0, |t| t.front_hitch.xy().norm());
    (k(0), k(1).hypot(l), k(2).hypot(l))
}

/// Each part's displacement amplitude in a mode of eigenvalue `lambda` with shape `shape`
/// (over the train's state), largest first.
pub(crate) fn amplitudes(
    labels: &[Option<Label>],
    shape: &[Complex<f64>],
    lambda: Complex<f64>,
) -> Vec<(Part, f64)> {
    let mut parts: Vec<(Part, f64)> = Vec::new();
    let speed = lambda.norm();
    for (label, v) in labels.iter().zip(shape) {
        let Some(label) = label else { continue };
        let a = if label.rate {
            if speed == 0.0 {
                continue;
            }
            v.norm() * label.length / speed
        } else {
            v.norm() * label.length
        };
        match parts.iter_mut().find(|(p, _)| *p == label.part) {
            Some((_, x)) => *x = x.max(a),
            None => parts.push((label.part, a)),
        }
    }
    parts.sort_by(|a, b| b.1.total_cmp(&a.1));
    parts
}

/// The part a mode is named after among its `amplitudes` (largest first): the largest
/// rigid-body motion where it is at least half the largest of all (a wheel's spin follows
/// its unit's surge, a tyre's lag its unit's sway), else the largest.
pub(crate) fn dominant(amplitudes: &[(Part, f64)]) -> Option<(Part, f64)> {
    let &(first, a) = amplitudes.first()?;
    let body = amplitudes.iter().find(|(p, _)| matches!(p, Part::Body(..)));
    Some(match body {
        Some(&(p, b)) if b >= 0.5 * a => (p, b),
        _ => (first, a),
    })
}

/// The name of a mode whose parts move by `amplitudes` (largest first), units named by
/// `names`: its [`dominant`] motion ("pitch of hopper"), or, where the units on both sides
/// of a hitch pitch or yaw about as much, that hitch's oscillation.
pub(crate) fn name(amplitudes: &[(Part, f64)], names: &[String]) -> String {
    let Some((first, a)) = dominant(amplitudes) else {
        return "none".into();
    };
    let next = amplitudes
        .iter()
        .find(|(p, _)| *p != first && matches!(p, Part::Body(..)));
    if let (Part::Body(i, dof), Some(&(Part::Body(j, dof2), b))) = (first, next) {
        if dof == dof2 && matches!(dof, Dof::Pitch | Dof::Yaw) && i.abs_diff(j) == 1 && b >= 0.5 * a
        {
            let (f, r) = (i.min(j), i.max(j));
            return format!("hitch {} {}–{}", dof.name(), names[f], names[r]);
        }
    }
    match first {
        Part::Body(i, dof) => format!("{} of {}", dof.name(), names[i]),
        Part::Governor(i) => format!("speed governor of {}", names[i]),
        Part::Spin(i) => format!("wheel spin of {}", names[i]),
        Part::Lag(i) => format!("tyre lag of {}", names[i]),
    }
}
