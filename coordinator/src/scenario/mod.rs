//! Scenario files (TOML): the train, the steering law, the start, the schedule and the
//! outputs. Every value is checked on reading; an error names the file, the key, the
//! line and the reason ([`ScenarioError`]).
//!
//! `file` holds the sections as written, `resolve` turns `[[unit]]` tables into units,
//! `error` locates errors in the file.

mod error;
mod file;
mod resolve;
#[cfg(test)]
mod tests;

pub use error::ScenarioError;
pub use file::OutputSection;
pub use resolve::default_role;

use dynamics::{ForceSwitches, Schedule, Start, Steering, Tolerance, UnitModel};
use error::Places;
use proto::Role;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One unit of the train, resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitEntry {
    /// Name used in outputs and on the wire ("tractor", "hopper", "seeder", …).
    pub name: String,
    /// Which node binary runs it ([`default_role`] unless the file says `node = …`).
    pub role: Role,
    pub model: UnitModel,
    /// Source of each parameter, by key.
    pub sources: BTreeMap<String, String>,
}

/// A checked scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub path: PathBuf,
    pub units: Vec<UnitEntry>,
    pub forces: ForceSwitches,
    pub start: Start,
    pub schedule: Schedule,
    pub steady_from: f64,
    /// The file as read, kept with the outputs.
    pub text: String,
}

impl Scenario {
    /// Read and check a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: path.display().to_string(),
            key: "-".into(),
            line: None,
            reason: format!("cannot read: {e}"),
        })?;
        Self::parse(&text, path)
    }

    /// Check a scenario given as text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        let places = Places::new(path.display().to_string(), text);
        let file: file::File = toml::from_str(text).map_err(|e| places.file_error(&e))?;
        let steering: Steering = file.steering.clone().into();
        steering
            .validate()
            .map_err(|p| places.problem("steering", p))?;
        let run = &file.run;
        let schedule = Schedule {
            method: run.integrator,
            duration: run.duration,
            step: run.step,
            output_interval: run.output_interval.unwrap_or(run.step),
            tolerance: Tolerance {
                rtol: run.rtol.unwrap_or(Tolerance::default().rtol),
                atol: run.atol.unwrap_or(Tolerance::default().atol),
            },
            max_step: run.max_step.unwrap_or(0.05),
        };
        schedule.validate().map_err(|p| places.problem("run", p))?;
        let start = start(&file.start).map_err(|(k, r)| places.error(k, r))?;
        let set_speed = file.start.set_speed.unwrap_or(file.start.speed);
        let units = resolve::resolve_units(&file, &steering, set_speed)
            .map_err(|u| places.unit_error(&u))?;
        let steady_from = file.output.steady_from.unwrap_or(0.5 * run.duration);
        if !(steady_from.is_finite() && (0.0..run.duration).contains(&steady_from)) {
            return Err(places.error(
                "output.steady_from",
                format!(
                    "{steady_from} s must lie within the run (0 to {} s)",
                    run.duration
                ),
            ));
        }
        let name = file.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or("scenario".into(), |s| s.to_string_lossy().into_owned())
        });
        Ok(Scenario {
            name,
            description: file.description.clone().unwrap_or_default(),
            path: path.to_path_buf(),
            units,
            forces: file.forces,
            start,
            schedule,
            steady_from,
            text: text.to_string(),
        })
    }

    /// The unit models in train order.
    pub fn models(&self) -> Vec<UnitModel> {
        self.units.iter().map(|u| u.model.clone()).collect()
    }
}

/// The checked `[start]` section; an error names its key.
fn start(s: &file::StartSection) -> Result<Start, (&'static str, String)> {
    for (k, v) in [
        ("start.x", s.x),
        ("start.y", s.y),
        ("start.heading", s.heading),
    ] {
        if !v.is_finite() {
            return Err((k, format!("{v} is not a finite number")));
        }
    }
    if !(s.speed.is_finite() && s.speed >= 0.0) {
        return Err((
            "start.speed",
            format!("{} must be a finite speed ≥ 0 m/s", s.speed),
        ));
    }
    let set_speed = s.set_speed.unwrap_or(s.speed);
    if !(set_speed.is_finite() && set_speed >= 0.0) {
        return Err((
            "start.set_speed",
            format!("{set_speed} must be a finite speed ≥ 0 m/s"),
        ));
    }
    Ok(Start {
        x: s.x,
        y: s.y,
        heading: s.heading,
        speed: s.speed,
        equilibrium: s.equilibrium,
    })
}
