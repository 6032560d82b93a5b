//! The keeper of a run's checkpoints: between steps it writes one when it is due (at the
//! start, then every `[run] checkpoint_every` accepted steps, and at the end), and at a
//! fault one of the state reached, if the engine can still give it. The latest is
//! kept in memory too, for a restart (`--restart-nodes`).

use super::checkpoint::{Checkpoint, Restart, PROGRAM};
use super::drive::Engine;
use crate::scenario::Scenario;
use crate::sinks::Outputs;
use dynamics::Planner;
use std::path::{Path, PathBuf};

/// Writes a run's checkpoints into its folder.
pub struct Keeper {
    dir: PathBuf,
    every: u64,
    scenario: String,
    name: String,
    restarts: Vec<Restart>,
    resumes: u32,
    /// The latest checkpoint written, if any.
    latest: Option<Checkpoint>,
    /// Why the state at a fault could not be saved.
    unsaved: Option<String>,
}

impl Keeper {
    /// The keeper of a new run.
    pub fn new(scenario: &Scenario, dir: &Path) -> Self {
        Keeper {
            dir: dir.to_path_buf(),
            every: scenario.checkpoint_every,
            scenario: scenario.text.clone(),
            name: scenario.name.clone(),
            restarts: Vec::new(),
            resumes: 0,
            latest: None,
            unsaved: None,
        }
    }

    /// The keeper of a run continued from `ck` by `coordinator resume`.
    pub fn resumed(scenario: &Scenario, dir: &Path, ck: &Checkpoint) -> Self {
        Keeper {
            restarts: ck.restarts.clone(),
            resumes: ck.resumes,
            latest: Some(ck.clone()),
            ..Self::new(scenario, dir)
        }
    }

    /// The latest checkpoint written.
    pub fn latest(&self) -> Option<&Checkpoint> {
        self.latest.as_ref()
    }

    /// The restarts so far, for summary.json.
    pub fn restarts(&self) -> &[Restart] {
        &self.restarts
    }

    /// Times the run was resumed so far.
    pub fn resumes(&self) -> u32 {
        self.resumes
    }

    /// Note a restart from the latest checkpoint.
    pub fn restarted(&mut self, restart: Restart) {
        self.restarts.push(restart);
    }

    /// Between two steps: write a checkpoint if one is due.
    pub fn between(
        &mut self,
        planner: &Planner,
        rows: u64,
        e0: Option<f64>,
        engine: &mut dyn Engine,
        sinks: &dyn Outputs,
    ) -> anyhow::Result<()> {
        let due = match &self.latest {
            None => true,
            Some(ck) => self.every > 0 && planner.steps() >= ck.planner.steps + self.every,
        };
        if due {
            self.save(planner, rows, e0, engine, sinks)?;
        }
        Ok(())
    }

    /// At a fault: a checkpoint of the state reached, if the engine still answers and
    /// the state is newer than the latest. A failure to write it is noted
    /// ([`Keeper::resumable`]), not raised: the fault is the run's error.
    pub fn at_fault(
        &mut self,
        planner: &Planner,
        rows: u64,
        e0: Option<f64>,
        engine: &mut dyn Engine,
        sinks: &dyn Outputs,
    ) {
        if self
            .latest
            .as_ref()
            .is_some_and(|ck| ck.planner == planner.saved())
        {
            return;
        }
        if let Err(e) = self.save(planner, rows, e0, engine, sinks) {
            self.unsaved = Some(format!("{e:#}"));
        }
    }

    /// After a run that failed: where it can be continued from, for the user.
    pub fn resumable(&self, step: f64) -> Option<String> {
        let ck = self.latest.as_ref()?;
        let why = match &self.unsaved {
            Some(e) => format!(" (not the state at the fault: {e})"),
            None => String::new(),
        };
        Some(format!(
            "{} holds step {} at t = {} s{why}; continue with `coordinator resume {}`",
            Checkpoint::path(&self.dir).display(),
            ck.planner.steps,
            super::drive::seconds(ck.planner.t, step),
            self.dir.display()
        ))
    }

    /// Write a checkpoint of the state now.
    pub fn save(
        &mut self,
        planner: &Planner,
        rows: u64,
        e0: Option<f64>,
        engine: &mut dyn Engine,
        sinks: &dyn Outputs,
    ) -> anyhow::Result<()> {
        let Some(state) = sinks.state() else {
            return Ok(());
        };
        let units = engine.snapshot()?;
        let ck = Checkpoint {
            program: PROGRAM.into(),
            scenario: self.scenario.clone(),
            name: self.name.clone(),
            planner: planner.saved(),
            units,
            rows,
            e0,
            csv_bytes: state.csv_bytes,
            summary: state.summary.clone(),
            plots: state.plots.cloned(),
            restarts: self.restarts.clone(),
            resumes: self.resumes,
        };
        ck.write(&self.dir)?;
        self.latest = Some(ck);
        Ok(())
    }
}
