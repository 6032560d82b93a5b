//! The keeper of a run's checkpoints: between steps it writes one when it is due (at the
//! start, then every `[run] checkpoint_every` accepted steps, and at the end), and at a
//! fault one of the state reached, if the engine can still give it. A restart
//! (`--restart-nodes`) reads the latest back from the file, which holds it whole.

use crate::checkpoint::{self, Checkpoint, Head, Part, Restart, PROGRAM};
use crate::engine::Engine;
use crate::report::seconds;
use crate::sinks::{Sink, SinkSet, Track};
use dynamics::{Planner, PlannerState};
use scenario::{Scenario, CHECKPOINT_EVERY, CHECKPOINT_PACE};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Where the walk stands between two steps: the planner, the rows written and E(0) of
/// the first.
#[derive(Clone)]
pub struct Standing<'a> {
    pub planner: &'a Planner,
    pub rows: u64,
    pub e0: Option<f64>,
    pub track: Track,
}

/// Writes a run's checkpoints into its folder.
pub struct Keeper {
    dir: PathBuf,
    every: u64,
    /// The least wall time between two periodic checkpoints, and when the last was written.
    pace: Duration,
    written: Instant,
    scenario: String,
    name: String,
    restarts: Vec<Restart>,
    resumes: u32,
    /// Where the latest checkpoint written stands, if any.
    latest: Option<PlannerState>,
    /// Why the state at a fault could not be saved.
    unsaved: Option<String>,
}

impl Keeper {
    /// The keeper of a new run.
    pub fn new(scenario: &Scenario, dir: &Path) -> Self {
        Keeper {
            dir: dir.to_path_buf(),
            every: scenario.checkpoint_every.unwrap_or(CHECKPOINT_EVERY),
            pace: match scenario.checkpoint_every {
                Some(_) => Duration::ZERO,
                None => CHECKPOINT_PACE,
            },
            written: Instant::now(),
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
            latest: Some(ck.planner),
            ..Self::new(scenario, dir)
        }
    }

    /// The latest checkpoint written, read back from its file.
    pub fn latest(&self) -> Option<anyhow::Result<Checkpoint>> {
        self.latest.map(|_| Checkpoint::read(&self.dir))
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

    /// Between two steps: whether a checkpoint is due.
    pub fn due(&self, planner: &Planner) -> bool {
        match &self.latest {
            None => true,
            Some(last) => {
                self.every > 0
                    && planner.steps() >= last.steps + self.every
                    && self.written.elapsed() >= self.pace
            }
        }
    }

    /// At a fault: a checkpoint of the state reached, if the engine still answers and
    /// the state is newer than the latest. A failure to write it is noted
    /// ([`Keeper::resumable`]), not raised: the fault is the run's error.
    pub fn at_fault(&mut self, at: Standing<'_>, engine: &mut dyn Engine, sinks: &dyn SinkSet) {
        if self.latest == Some(at.planner.saved()) {
            return;
        }
        if let Err(e) = self.save(at, engine, sinks) {
            self.unsaved = Some(format!("{e:#}"));
        }
    }

    /// After a run that failed: where it can be continued from, for the user.
    pub fn resumable(&self, step: f64) -> Option<String> {
        let at = self.latest?;
        let why = match &self.unsaved {
            Some(e) => format!(" (not the state at the fault: {e})"),
            None => String::new(),
        };
        Some(format!(
            "{} holds step {} at t = {} s{why}; continue with `coordinator resume {}`",
            Checkpoint::path(&self.dir).display(),
            at.steps,
            seconds(at.t, step),
            self.dir.display()
        ))
    }

    /// Write a checkpoint of the state now. The caller has settled the engine: every
    /// message the state came from stands.
    pub fn save(
        &mut self,
        at: Standing<'_>,
        engine: &mut dyn Engine,
        sinks: &dyn SinkSet,
    ) -> anyhow::Result<()> {
        let Some(parts) = sinks.parts() else {
            return Ok(());
        };
        let units = engine.snapshot()?;
        let planner = at.planner.saved();
        let head = Head {
            program: PROGRAM.to_string(),
            scenario: self.scenario.clone(),
            name: self.name.clone(),
            planner,
            units,
            rows: at.rows,
            e0: at.e0,
            track: at.track,
            restarts: self.restarts.clone(),
            resumes: self.resumes,
        };
        let sinks: Vec<(&str, OfSink)> = parts.iter().map(|(n, s)| (*n, OfSink(*s))).collect();
        let parts: Vec<(&str, &dyn Part)> =
            sinks.iter().map(|(n, s)| (*n, s as &dyn Part)).collect();
        checkpoint::write(&self.dir, &head, &parts)?;
        self.latest = Some(planner);
        self.written = Instant::now();
        release_free_memory();
        Ok(())
    }
}

/// Give freed memory back to the system. The recording's encoder and the checkpoint
/// itself allocate and free a great deal; glibc keeps what is freed in its arenas, and a
/// long run's resident size grew with it although its heap did not (docs/checkpoints.md).
fn release_free_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns free pages of the allocator's arenas to the kernel.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// A sink's part of a checkpoint, written by the sink.
struct OfSink<'a>(&'a dyn Sink);

impl Part for OfSink<'_> {
    fn save(&self, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
        self.0.save(out)
    }
}
