//! The bounds on a run that bad input must not get past: steps, output rows and the
//! size of the scenario file. Each has a default and a `coordinator run` flag.

use super::places::Places;
use super::ScenarioError;
use dynamics::{shown, Method, Schedule};
use serde::{Deserialize, Serialize};

/// How much work a scenario may ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Limits {
    /// Steps of the integrator, rejected ones included (`--max-steps`).
    pub max_steps: u64,
    /// Rows of timeseries.csv (`--max-rows`).
    pub max_rows: u64,
    /// Bytes of the scenario file (`--max-scenario-bytes`).
    pub max_scenario_bytes: u64,
    /// Units in the train (`--max-units`): a distributed run starts one process per unit.
    pub max_units: u32,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_steps: 10_000_000,
            max_rows: 1_000_000,
            max_scenario_bytes: 1 << 20,
            max_units: DEFAULT_MAX_UNITS,
        }
    }
}

/// The default most units: a distributed run on one machine starts a process per
/// unit, and 32 of them still share two cores at a few × real time.
pub const DEFAULT_MAX_UNITS: u32 = 32;
/// The most units any run may have (`--max-units` stops here; a node refuses more).
pub const MAX_UNITS: u32 = proto::MAX_UNITS;

/// A count for a message: whole below 10¹⁵, in exponent form above.
fn count(n: f64) -> String {
    if n < 1e15 {
        format!("{}", n as u64)
    } else {
        format!("{n:e}")
    }
}

impl Limits {
    /// Checks that a (valid) schedule stays within the step and row limits; the error
    /// names the key to change. `output_written`: whether the file sets output_interval.
    pub(super) fn check(
        &self,
        s: &Schedule,
        places: &Places,
        output_written: bool,
    ) -> Result<(), ScenarioError> {
        let steps = s.min_steps();
        if steps > self.max_steps as f64 {
            let per = match s.method {
                Method::Rk4 => format!("in steps of {} s is {} steps", shown(s.step), count(steps)),
                Method::Dopri5 => format!(
                    "in steps of at most {} s (max_step) is at least {} steps",
                    shown(s.max_step),
                    count(steps)
                ),
            };
            return Err(places.error(
                "run.duration",
                format!(
                    "{} s {per}, more than the limit of {} (--max-steps)",
                    shown(s.duration),
                    self.max_steps
                ),
            ));
        }
        let rows = s.rows();
        if rows > self.max_rows as f64 {
            let every = if output_written {
                format!("{} s", shown(s.output_interval))
            } else {
                format!(
                    "{} s (the step; output_interval is not set)",
                    s.output_interval
                )
            };
            return Err(places.error(
                "run.output_interval",
                format!(
                    "a row every {every} for {} s is {} rows, more than the limit of {} (--max-rows)",
                    shown(s.duration),
                    count(rows),
                    self.max_rows
                ),
            ));
        }
        Ok(())
    }
}
