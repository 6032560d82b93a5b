//! `modes.csv`, a row per speed and mode, and `critical_speeds.json`.

use dynamics::modes::{Analysis, Skipped, SpeedSweep};
use dynamics::CriticalSpeed;
use serde::Serialize;

/// The header of `modes.csv`.
pub const HEADER: &str =
    "speed,mode,name,frequency_hz,natural_hz,damping_ratio,real,imag,unit,dof,neutral";

/// Every mode at every speed, complex pairs once (imag > 0), slowest first. Numbers in
/// their shortest round-trip form ([`num`]); a mode's name in quotes; a neutral mode (a
/// symmetry's zero) has no unit or motion.
pub fn csv(analyses: &[Analysis]) -> String {
    let mut s = String::from(HEADER);
    s.push('\n');
    for a in analyses {
        for (k, m) in a.modes.iter().enumerate() {
            let unit = m.unit.map_or(String::new(), |u| u.to_string());
            let dof = m.dof.map_or("", |d| d.name());
            let [f, n, z, re, im] = [m.frequency, m.natural, m.damping, m.re, m.im].map(num);
            s += &format!(
                "{},{k},\"{}\",{f},{n},{z},{re},{im},{unit},{dof},{}\n",
                num(a.speed),
                m.name,
                m.neutral
            );
        }
    }
    s
}

/// `x` exactly (it reads back to the same bits), in exponent form where the decimal one
/// would be long: below 10⁻⁴ or from 10¹⁵ on.
fn num(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-4 || x.abs() >= 1e15) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

#[derive(Serialize)]
struct Critical<'a> {
    /// The speeds asked for [m/s] and the bisection's tolerance [m/s].
    speeds: &'a [f64],
    tolerance: f64,
    critical_speeds: &'a [CriticalSpeed],
    /// The speeds without a steady run, and why.
    skipped: &'a [Skipped],
}

/// `critical_speeds.json`.
pub fn critical_json(speeds: &[f64], tolerance: f64, sweep: &SpeedSweep) -> anyhow::Result<String> {
    Ok(serde_json::to_string_pretty(&Critical {
        speeds,
        tolerance,
        critical_speeds: &sweep.critical,
        skipped: &sweep.skipped,
    })? + "\n")
}
