//! Modes against speed and the critical speeds where a mode's damping crosses zero
//! (docs/model.md §13): between two speeds of the sweep whose least stable modes lie on
//! either side of zero, the crossing is found by bisection to a stated tolerance.

use super::modes::{analyse, Analysis};
use crate::error::DynamicsError;
use crate::forces::ForceSwitches;
use crate::ground::World;
use crate::unit::UnitModel;
use serde::{Deserialize, Serialize};

/// A speed at which a mode's damping ratio crosses zero.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CriticalSpeed {
    /// The crossing [m/s], within `tolerance` of it.
    pub speed: f64,
    pub tolerance: f64,
    /// The mode that crosses, its damped frequency there [Hz].
    pub mode: String,
    pub frequency: f64,
    /// True where the mode becomes unstable with rising speed, false where it settles.
    pub onset: bool,
}

/// The modes at each of `speeds`, and the critical speeds between them to `tolerance`
/// [m/s] (docs/model.md §13).
pub fn sweep(
    units: &[UnitModel],
    forces: ForceSwitches,
    world: &World,
    speeds: &[f64],
    names: &[String],
    tolerance: f64,
) -> Result<(Vec<Analysis>, Vec<CriticalSpeed>), DynamicsError> {
    let at = |v: f64| {
        analyse(units, forces, world, v, names).map_err(|e| match e {
            e @ DynamicsError::Modes(_) => e,
            e => DynamicsError::Modes(format!("at {v} m/s: {e}")),
        })
    };
    let analyses = speeds
        .iter()
        .map(|&v| at(v))
        .collect::<Result<Vec<_>, _>>()?;
    let unstable = |a: &Analysis| a.modes.iter().any(|m| m.unstable());
    let mut critical = Vec::new();
    for pair in analyses.windows(2) {
        let (lo, hi) = (&pair[0], &pair[1]);
        let onset = unstable(hi);
        if unstable(lo) == onset {
            continue;
        }
        // Bisection: `a` keeps the low speed's side, `b` the high speed's.
        let (mut a, mut b) = (lo.speed, hi.speed);
        let mut at_b = None;
        while (b - a).abs() > tolerance {
            let m = 0.5 * (a + b);
            let x = at(m)?;
            if unstable(&x) == onset {
                b = m;
                at_b = Some(x);
            } else {
                a = m;
            }
        }
        let side = at_b.as_ref().unwrap_or(hi);
        let mode = side.least_stable().expect("an unstable side has a mode");
        critical.push(CriticalSpeed {
            speed: 0.5 * (a + b),
            tolerance: 0.5 * (b - a).abs(),
            mode: mode.name.clone(),
            frequency: mode.frequency,
            onset,
        });
    }
    Ok((analyses, critical))
}
