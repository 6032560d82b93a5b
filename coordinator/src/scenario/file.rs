//! The scenario file's sections as written, before any check (docs/model.md §7 for the
//! default machines the presets name).

use dynamics::{ForceSwitches, Method, Steering};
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

/// The steering law as written: `law = "constant" | "harmonic" | "table"`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "law", rename_all = "kebab-case", deny_unknown_fields)]
pub(super) enum SteeringSection {
    /// ψ = angle [rad].
    Constant { angle: f64 },
    /// ψ = offset + amplitude · sin(omega · t + phase) [rad, rad/s].
    Harmonic {
        amplitude: f64,
        omega: f64,
        #[serde(default)]
        phase: f64,
        #[serde(default)]
        offset: f64,
    },
    /// Piecewise-linear through `points = [[t, ψ], …]` [s, rad].
    Table { points: Vec<[f64; 2]> },
}

impl From<SteeringSection> for Steering {
    fn from(s: SteeringSection) -> Steering {
        match s {
            SteeringSection::Constant { angle } => Steering::Constant { angle },
            SteeringSection::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            } => Steering::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            },
            SteeringSection::Table { points } => Steering::Table { points },
        }
    }
}

/// `[output]`: output options.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Start of the steady part analysed in summary.json [s]; half the duration by default.
    pub steady_from: Option<f64>,
}
