//! Modes against speed and the critical speeds where a mode's damping crosses zero
//! (docs/model.md §13): between two speeds of the sweep whose least stable modes lie on
//! either side of zero, the crossing is found by bisection to a stated tolerance.

use super::modes::{analyse, Analysis};
use super::steady::About;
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

/// A speed the sweep could not analyse, and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skipped {
    pub speed: f64,
    pub reason: String,
}

/// What a sweep over speeds found.
#[derive(Clone, Debug)]
pub struct SpeedSweep {
    /// The modes at each speed analysed, in the order given.
    pub analyses: Vec<Analysis>,
    /// The speeds without a steady run (a governor at its limit, say), with the reason.
    pub skipped: Vec<Skipped>,
    pub critical: Vec<CriticalSpeed>,
}

/// The modes at each of `speeds`, and the critical speeds between neighbours analysed to
/// `tolerance` [m/s] (docs/model.md §13). A speed that cannot be analysed is skipped,
/// named with its reason; none that can is an error.
pub fn sweep(
    units: &[UnitModel],
    forces: ForceSwitches,
    world: &World,
    speeds: &[f64],
    about: About,
    names: &[String],
    tolerance: f64,
) -> Result<SpeedSweep, DynamicsError> {
    let at = |v: f64| {
        analyse(units, forces, world, v, about, names).map_err(|e| match e {
            e @ DynamicsError::Modes(_) => e,
            e => DynamicsError::Modes(format!("at {v} m/s: {e}")),
        })
    };
    let (mut analyses, mut skipped) = (Vec::new(), Vec::new());
    for &v in speeds {
        match at(v) {
            Ok(a) => analyses.push(a),
            Err(e) => skipped.push(Skipped {
                speed: v,
                reason: e.to_string(),
            }),
        }
    }
    if analyses.is_empty() {
        let why = skipped
            .first()
            .map_or("no speeds given".into(), |s| s.reason.clone());
        return Err(DynamicsError::Modes(format!(
            "no speed could be analysed ({} tried): {why}",
            speeds.len()
        )));
    }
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
        let (mut at_a, mut at_b) = (None, None);
        while (b - a).abs() > tolerance {
            let m = 0.5 * (a + b);
            let x = at(m)?;
            if unstable(&x) == onset {
                b = m;
                at_b = Some(x);
            } else {
                a = m;
                at_a = Some(x);
            }
        }
        // The unstable side's least stable mode is the one that crossed.
        let side = if onset {
            at_b.as_ref().unwrap_or(hi)
        } else {
            at_a.as_ref().unwrap_or(lo)
        };
        let mode = side.least_stable().expect("an unstable side has a mode");
        critical.push(CriticalSpeed {
            speed: 0.5 * (a + b),
            tolerance: 0.5 * (b - a).abs(),
            mode: mode.name.clone(),
            frequency: mode.frequency,
            onset,
        });
    }
    Ok(SpeedSweep {
        analyses,
        skipped,
        critical,
    })
}
