//! The scenario file's sections as written, before any check (docs/model.md §7 for the
//! default machines the presets name).

use super::HeldSteering;
use dynamics::{ForceSwitches, LoadForecast, Method, SteerInput, Steering};
use serde::{Deserialize, Serialize};

/// The top level of a scenario file, as written.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct File {
    pub name: Option<String>,
    pub description: Option<String>,
    pub run: RunSection,
    pub start: StartSection,
    pub steering: SteeringSection,
    #[serde(default)]
    pub forces: ForceSwitches,
    #[serde(default)]
    pub output: OutputSection,
    #[serde(default)]
    pub ground: crate::ground::GroundSection,
    #[serde(default)]
    pub tyres: crate::tyres::Settings,
    pub unit: Vec<toml::Table>,
}

/// `[run]`: the schedule [s] and the integrator with its tolerances.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RunSection {
    pub duration: f64,
    pub step: f64,
    pub integrator: Method,
    pub output_interval: Option<f64>,
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub max_step: Option<f64>,
    /// Accepted steps between checkpoints (0: none but at a fault).
    pub checkpoint_every: Option<u64>,
    /// "exact" (default) or "macro" (docs/model.md §6).
    pub coupling: Option<CouplingKind>,
    /// The macro step H [s] (macro coupling only).
    pub macro_step: Option<f64>,
    /// How a unit forecasts the load from behind over a macro step (macro only).
    pub macro_load: Option<LoadForecast>,
}

/// `[run] coupling`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CouplingKind {
    Exact,
    Macro,
}

/// `[start]`: where the tractor starts [m, rad] and how fast [m/s].
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StartSection {
    #[serde(default)]
    pub x: f64,
    #[serde(default)]
    pub y: f64,
    #[serde(default)]
    pub heading: f64,
    pub speed: f64,
    pub set_speed: Option<f64>,
    #[serde(default = "yes")]
    pub equilibrium: bool,
}

fn yes() -> bool {
    true
}

/// The steering law as written: `law = "constant" | "harmonic" | "table"` and its
/// values. A plain struct rather than an enum tagged by `law`, so that toml's errors
/// keep their place in the file (serde buffers a tagged enum and loses it).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SteeringSection {
    pub law: Law,
    /// The angle the law prescribes, if the file names it: `psi` (a steered tractor's
    /// ψ) or `theta` (an articulated tractor's θ); the tractor's own when absent.
    pub input: Option<SteerInput>,
    /// Constant: ψ (or θ) = angle [rad].
    pub angle: Option<f64>,
    /// Harmonic: ψ = offset + amplitude · sin(omega · t + phase) [rad, rad/s].
    pub amplitude: Option<f64>,
    pub omega: Option<f64>,
    pub phase: Option<f64>,
    pub offset: Option<f64>,
    /// Table: piecewise-linear through `points = [[t, ψ], …]` [s, rad].
    pub points: Option<Vec<[f64; 2]>>,
    /// Table: `hold = true` holds the value of the last point at or before each step
    /// boundary over the step (ψ̇ = 0), as a live run did: how one is replayed.
    pub hold: Option<bool>,
    /// Live: the value [rad] in force before the first input and whenever none came
    /// within `timeout` [s of wall time].
    pub safe: Option<f64>,
    pub timeout: Option<f64>,
}

/// The steering laws a scenario may name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum Law {
    Constant,
    Harmonic,
    Table,
    /// The angle comes from the live input key at each step boundary (docs/protocol.md).
    Live,
}

impl SteeringSection {
    /// The law, or the key (below `steering.`) that is missing or does not belong to it.
    pub fn law(&self) -> Result<Steering, (&'static str, String)> {
        let (name, wanted): (&str, &[&str]) = match self.law {
            Law::Constant => ("constant", &["angle"]),
            Law::Harmonic => ("harmonic", &["amplitude", "omega", "phase", "offset"]),
            Law::Table => ("table", &["points", "hold"]),
            Law::Live => ("live", &["safe", "timeout"]),
        };
        let given = [
            ("angle", self.angle.is_some()),
            ("amplitude", self.amplitude.is_some()),
            ("omega", self.omega.is_some()),
            ("phase", self.phase.is_some()),
            ("offset", self.offset.is_some()),
            ("points", self.points.is_some()),
            ("hold", self.hold.is_some()),
            ("safe", self.safe.is_some()),
            ("timeout", self.timeout.is_some()),
        ];
        if let Some((k, _)) = given.iter().find(|(k, on)| *on && !wanted.contains(k)) {
            return Err((
                k,
                format!(
                    "not a value of law = \"{name}\" (it takes {})",
                    wanted.join(", ")
                ),
            ));
        }
        let missing = |k: &'static str| (k, format!("missing: law = \"{name}\" needs it"));
        Ok(match self.law {
            Law::Constant => Steering::Constant {
                angle: self.angle.ok_or_else(|| missing("angle"))?,
            },
            Law::Harmonic => Steering::Harmonic {
                amplitude: self.amplitude.ok_or_else(|| missing("amplitude"))?,
                omega: self.omega.ok_or_else(|| missing("omega"))?,
                phase: self.phase.unwrap_or(0.0),
                offset: self.offset.unwrap_or(0.0),
            },
            Law::Table => {
                let points = self.points.clone().ok_or_else(|| missing("points"))?;
                match self.held() {
                    // The coordinator sets the value at each step boundary.
                    Some(_) => Steering::Live {
                        angle: points.first().map_or(0.0, |p| p[1]),
                    },
                    None => Steering::Table { points },
                }
            }
            Law::Live => Steering::Live {
                angle: self.safe.unwrap_or(0.0),
            },
        })
    }

    /// Where the value of a law set at each step boundary comes from: the live input, or
    /// a held table; `None` for a law of time.
    pub fn held(&self) -> Option<HeldSteering> {
        match self.law {
            Law::Live => Some(HeldSteering::Input {
                safe: self.safe.unwrap_or(0.0),
                timeout: self.timeout.unwrap_or(DEFAULT_TIMEOUT),
            }),
            Law::Table if self.hold == Some(true) => Some(HeldSteering::Table {
                points: self.points.clone().unwrap_or_default(),
            }),
            _ => None,
        }
    }
}

/// Seconds of wall time without a good live input before the safe value takes over.
pub const DEFAULT_TIMEOUT: f64 = 1.0;

/// `[output]`: output options.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Start of the steady part analysed in summary.json [s]; half the duration by default.
    pub steady_from: Option<f64>,
}
