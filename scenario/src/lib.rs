//! Scenario files (TOML): the train, the steering law, the start, the schedule and the
//! outputs. Every value is checked on reading; an error names the file, the key, the
//! line and column and the reason ([`ScenarioError`]).
//!
//! `read` reads the file within its [`Limits`], `file` holds the sections as written,
//! `resolve` turns `[[unit]]` tables into units, `places` locates keys in the file,
//! `start` checks the start the physics will begin from.

mod error;
mod file;
pub mod ground;
mod limits;
pub mod name;
mod places;
mod read;
mod resolve;
pub mod set;
mod start;
#[cfg(test)]
mod tests;
pub mod tyres;

pub use error::ScenarioError;
pub use file::OutputSection;
pub use limits::{Limits, DEFAULT_MAX_UNITS, MAX_UNITS};
pub use read::read as read_file;
pub use resolve::default_role;
pub use set::set_number;

use dynamics::{
    Coupling, ForceSwitches, LoadForecast, Method, ParamError, Schedule, Start, SteerInput,
    Steering, Tolerance, UnitModel, UnitSpec,
};
use places::Places;
use proto::Role;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Accepted steps between checkpoints unless the scenario says otherwise: a few
/// seconds of simulated time at usual steps. Unless the scenario sets the interval, a
/// checkpoint also waits for [`CHECKPOINT_PACE`] of wall time since the one before, so
/// that a fast run does not spend its time writing them (one costs ~25 ms here, dev profile).
pub const CHECKPOINT_EVERY: u64 = 1000;
pub const CHECKPOINT_PACE: std::time::Duration = std::time::Duration::from_secs(5);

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
    /// Accepted steps between checkpoints as the scenario sets them (`[run]
    /// checkpoint_every`; 0: only at the start, the end and a fault), or `None` for
    /// [`CHECKPOINT_EVERY`] paced by [`CHECKPOINT_PACE`].
    #[serde(default)]
    pub checkpoint_every: Option<u64>,
    /// The file as read, kept with the outputs.
    pub text: String,
    /// The limits it was checked against; the run loop holds the adaptive method to
    /// its step limit.
    #[serde(default)]
    pub limits: Limits,
    /// Where the value of a steering law set at each step boundary comes from (law
    /// `live`, or a table with `hold = true`); `None` for a law of time.
    #[serde(default)]
    pub held: Option<HeldSteering>,
    /// The ground and gravity the train runs in (`[ground]`; flat by default).
    #[serde(default)]
    pub world: dynamics::World,
}

/// The source of a steering value set at each step boundary and held over the step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum HeldSteering {
    /// The live input key (docs/protocol.md, "Live input and state"): the latest good
    /// value, or `safe` [rad] when none came within `timeout` [s of wall time].
    Input { safe: f64, timeout: f64 },
    /// A held table: the value of the last point at or before the boundary (the first
    /// point's before them all), as a live run recorded it.
    Table { points: Vec<[f64; 2]> },
}

impl HeldSteering {
    /// A held table's value at step boundary t; `None` for the live input.
    pub fn table_value(&self, t: f64) -> Option<f64> {
        match self {
            HeldSteering::Table { points } => {
                let i = points.partition_point(|p| p[0] <= t);
                Some(points[i.saturating_sub(1)][1])
            }
            HeldSteering::Input { .. } => None,
        }
    }
}

impl Scenario {
    /// Read and check a scenario file within the default [`Limits`].
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        Self::load_within(path, &Limits::default())
    }

    /// Read and check a scenario file within `limits`.
    pub fn load_within(path: &Path, limits: &Limits) -> Result<Scenario, ScenarioError> {
        let text = read::read(path, limits.max_scenario_bytes)?;
        Self::parse_within(&text, path, limits)
    }

    /// [`Scenario::load_within`] with keys of `[run]` set from the command line
    /// (`--coupling`, `--macro-step`). The text is edited in place, its comments kept, so
    /// the run folder's copy says what ran and a resumed run does the same.
    pub fn load_setting(
        path: &Path,
        limits: &Limits,
        run: &[(&str, toml_edit::Value)],
    ) -> Result<Scenario, ScenarioError> {
        let text = read::read(path, limits.max_scenario_bytes)?;
        let edited = match text.parse::<toml_edit::DocumentMut>() {
            Ok(mut doc) if !run.is_empty() => {
                let table = doc["run"].or_insert(toml_edit::table());
                for (key, value) in run {
                    table[*key] = toml_edit::value(value.clone());
                }
                doc.to_string()
            }
            // Nothing to set, or a file that does not parse: its own error follows.
            _ => text,
        };
        Self::parse_within(&edited, path, limits)
    }

    /// Check a scenario given as text within the default [`Limits`]; `path` names it in
    /// errors.
    pub fn parse(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        Self::parse_within(text, path, &Limits::default())
    }

    /// Check a scenario given as text within `limits`; `path` names it in errors.
    /// (The coupling keys are read by [`coupling`].)
    pub fn parse_within(
        text: &str,
        path: &Path,
        limits: &Limits,
    ) -> Result<Scenario, ScenarioError> {
        let places = Places::new(path.display().to_string(), text);
        let file: file::File = toml::from_str(text).map_err(|e| places.file_error(&e))?;
        let steering: Steering = file
            .steering
            .law()
            .map_err(|(k, r)| places.error(&format!("steering.{k}"), r))?;
        // The law prescribes the leader's angle: ψ of a steered tractor, θ of an
        // articulated one, each within its own limit.
        let leader = resolve::leader_kind(&file).and_then(|k| UnitSpec::steered_by(&k));
        let input = match (leader, file.steering.input) {
            (Some(own), Some(named)) if own != named => {
                return Err(places.error("steering.input", wrong_input(own, named)));
            }
            (own, named) => own.or(named).unwrap_or(SteerInput::Psi),
        };
        let held = file.steering.held();
        match &held {
            None => input.validate(&steering),
            Some(HeldSteering::Table { points }) => input.validate(&Steering::Table {
                points: points.clone(),
            }),
            Some(HeldSteering::Input { safe, timeout }) => {
                if !(timeout.is_finite() && (0.001..=3600.0).contains(timeout)) {
                    return Err(places.error(
                        "steering.timeout",
                        format!("{timeout} s: the wait for a live input must lie within 0.001 to 3600 s"),
                    ));
                }
                input
                    .validate(&Steering::Constant { angle: *safe })
                    .map_err(|p| ParamError::new("steering.safe", p.reason))
            }
        }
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
            coupling: coupling(run).map_err(|(k, r)| places.error(&format!("run.{k}"), r))?,
        };
        schedule.validate().map_err(|p| places.problem("run", p))?;
        let every_step = run.output_interval.is_none_or(|o| o == run.step);
        if matches!(held, Some(HeldSteering::Input { .. }))
            && (schedule.method != Method::Rk4
                || !every_step
                || schedule.coupling != Coupling::Exact)
        {
            return Err(places.error(
                "steering.law",
                "a live value is held over each step and recorded in the row there, so that the run can be replayed: give integrator = \"rk4\", the exact coupling and no output_interval (or one equal to the step)",
            ));
        }
        limits.check(&schedule, &places, run.output_interval.is_some())?;
        if file.unit.len() > limits.max_units as usize {
            return Err(places.error(
                "unit",
                format!(
                    "{} units, more than the limit of {} (--max-units; a distributed run starts one process per unit)",
                    file.unit.len(),
                    limits.max_units
                ),
            ));
        }
        let start = start::section(&file.start).map_err(|(k, r)| places.error(k, r))?;
        let set_speed = file.start.set_speed.unwrap_or(file.start.speed);
        let (mut units, specs): (Vec<UnitEntry>, Vec<_>) =
            resolve::resolve_units(&file, &steering, set_speed)
                .map_err(|u| places.unit_error(&u))?
                .into_iter()
                .unzip();
        let world = ground::world(&file.ground, path).map_err(|(k, r)| places.error(&k, r))?;
        let soil = world.soil.is_some();
        let mut named: Vec<(&str, &mut UnitModel)> = units
            .iter_mut()
            .map(|u| (u.name.as_str(), &mut u.model))
            .collect();
        tyres::apply(&file.tyres, &mut named, soil).map_err(|(k, r)| places.error(&k, r))?;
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
        let models: Vec<UnitModel> = units.iter().map(|u| u.model.clone()).collect();
        if let Err(e) = world.ground.covers(start.x, start.y) {
            return Err(places.error("start.x", format!("the start is off the ground: {e}")));
        }
        start::states(&models, &specs, &start, &file.forces, &world).map_err(|p| match p {
            start::Problem::Key(k, r) => places.error(&k, r),
            start::Problem::Unit(mut u) => {
                u.name = Some(units[u.index].name.clone());
                places.unit_error(&u)
            }
        })?;
        let name = match &file.name {
            Some(n) => {
                if let Some(why) = name::problem(n) {
                    return Err(places.error("name", why));
                }
                n.clone()
            }
            None => path.file_stem().map_or("scenario".into(), |s| {
                name::from_stem(&s.to_string_lossy(), "scenario")
            }),
        };
        Ok(Scenario {
            name,
            description: file.description.clone().unwrap_or_default(),
            path: path.to_path_buf(),
            units,
            forces: file.forces,
            start,
            schedule,
            steady_from,
            checkpoint_every: run.checkpoint_every,
            text: text.to_string(),
            limits: *limits,
            held,
            world,
        })
    }

    /// The angle the steering law prescribes: ψ, or θ for an articulated tractor.
    pub fn steer_input(&self) -> SteerInput {
        self.units[0].model.steered_by().unwrap_or(SteerInput::Psi)
    }

    /// The unit models in train order.
    pub fn models(&self) -> Vec<UnitModel> {
        self.units.iter().map(|u| u.model.clone()).collect()
    }

    /// Every unit's state at the start (the static equilibrium or undeformed tyres,
    /// moving at the start speed), in train order: the one place a run's start is built.
    pub fn start_states(&self) -> Result<Vec<Vec<f64>>, dynamics::DynamicsError> {
        dynamics::start_states_in(&self.models(), &self.start, &self.forces, &self.world)
    }

    /// [`Scenario::start_states`] as the units' saved states at t = 0 (what a node is
    /// configured with).
    pub fn start_members(&self) -> Result<Vec<dynamics::MemberState>, dynamics::DynamicsError> {
        Ok(self
            .start_states()?
            .into_iter()
            .map(|state| dynamics::MemberState {
                state,
                rate: None,
                t: 0.0,
                memory: Vec::new(),
            })
            .collect())
    }
}

/// `[run] coupling`, `macro_step` and `macro_load`: the coupling they ask for, or the key
/// that is wrong and why. The macro step's own checks are the schedule's.
fn coupling(run: &file::RunSection) -> Result<Coupling, (&'static str, String)> {
    use file::CouplingKind;
    match (run.coupling.unwrap_or(CouplingKind::Exact), run.macro_step) {
        (CouplingKind::Macro, Some(step)) => Ok(Coupling::Macro {
            step,
            load: run.macro_load.unwrap_or(LoadForecast::Linear),
        }),
        (CouplingKind::Macro, None) => Err((
            "macro_step",
            "coupling = \"macro\" needs the macro step [s]".into(),
        )),
        (CouplingKind::Exact, Some(_)) => Err((
            "macro_step",
            "is for coupling = \"macro\" (the exact coupling exchanges every stage)".into(),
        )),
        (CouplingKind::Exact, None) if run.macro_load.is_some() => {
            Err(("macro_load", "is for coupling = \"macro\"".into()))
        }
        (CouplingKind::Exact, None) => Ok(Coupling::Exact),
    }
}

/// Why a steering law naming `named` cannot steer a tractor steered by `own`.
fn wrong_input(own: SteerInput, named: SteerInput) -> String {
    let tractor = match own {
        SteerInput::Psi => "a steered tractor",
        SteerInput::Theta => "an articulated tractor",
    };
    format!(
        "`{}` ({}) cannot steer {tractor}: it is steered by {} (input = \"{}\")",
        named.name(),
        named.symbol(),
        own.symbol(),
        own.name()
    )
}
