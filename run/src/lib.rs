//! # run
//!
//! The headless run library of agritrain: a checked [`Scenario`] walked through its
//! schedule by an [`Engine`], every output instant written to the sinks, checkpoints
//! kept on the way. It links neither zenoh nor rerun: the distributed engine (crate
//! `leader`), the rerun sink (`viewer`) and the figures (`figures`) plug in from outside
//! through [`Engine`] and [`SinkEntry`].
//!
//! - [`engine`]: the [`Engine`] trait; [`inprocess`]: the whole train in this process.
//! - [`walk`]: the walk of the schedule with its hooks (checkpoints, pace, held steering).
//! - [`checkpoint`], [`keeper`]: `checkpoint.bin` and when it is written.
//! - [`sinks`]: the [`Sink`] trait, the column table, `timeseries.csv`, `summary.json`.
//! - [`stats`]: how the run went, typed as `summary.json` says it.

pub mod checkpoint;
pub mod clock;
pub mod codec;
pub mod engine;
pub mod folder;
pub mod inprocess;
pub mod interrupt;
pub mod keeper;
pub mod pace;
pub mod progress;
pub mod report;
pub mod sinks;
pub mod stats;
pub mod steering;
pub mod walk;

pub use checkpoint::{Checkpoint, Restart};
pub use clock::Clock;
pub use engine::{Engine, Forged, UnitLost};
pub use folder::run_dir;
pub use inprocess::InProcess;
pub use report::{seconds, Failed, Report};
pub use scenario::{Scenario, ScenarioError};
pub use sinks::summary::{Extreme, LiftOff, SlipSummary, Summary, SummaryFile, TractionSummary};
pub use sinks::{Col, Columns, Resumed, Row, Rows, Sink, SinkContext, SinkEntry, Sinks};
pub use stats::RunStats;
pub use steering::HeldSource;
pub use walk::{drive, Start};

use keeper::Keeper;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What a run writes besides `timeseries.csv` and `summary.json`, and how it meets the
/// wall clock and the outside world.
#[derive(Default)]
pub struct RunSetup {
    /// The sinks registered besides the CSV and the summary, in the order they get rows.
    pub sinks: Vec<SinkEntry>,
    /// No progress bar and no closing line.
    pub quiet: bool,
    /// Simulated time at this factor × wall clock (`--pace`); as fast as possible if
    /// `None`.
    pub pace: Option<f64>,
    /// Where a live steering law's value comes from (a scenario's held table needs none).
    pub steering: Option<Box<dyn HeldSource>>,
    /// How many times a lost unit ([`UnitLost`]) may be started again, the train going
    /// back to the latest checkpoint.
    pub restarts: u32,
    /// Adds to the statistics at the end (the live keys' counts).
    pub finishing: Option<Finishing>,
}

/// Adds to a run's statistics at its end.
pub type Finishing = Box<dyn FnOnce(&mut RunStats)>;

impl RunSetup {
    /// Only the CSV and the summary, silently (tests, sweeps).
    pub fn quiet() -> Self {
        RunSetup {
            quiet: true,
            ..Default::default()
        }
    }
}

/// Where the files of a run are, and how it went.
#[derive(Debug)]
pub struct RunOutcome {
    pub dir: PathBuf,
    pub report: Report,
}

/// Run an engine for a scenario from its start, writing the files of a run into `dir`.
pub fn run_with(
    scenario: &Scenario,
    dir: &Path,
    engine: &mut dyn Engine,
    setup: RunSetup,
) -> anyhow::Result<RunOutcome> {
    run_in(scenario, dir, engine, setup, None)
}

/// The whole train in this process from its start, into `dir`, with only the CSV and
/// the summary: the simplest run there is.
pub fn run_in_process(scenario: &Scenario, dir: &Path) -> anyhow::Result<RunOutcome> {
    let mut engine = InProcess::new(scenario)?;
    run_with(scenario, dir, &mut engine, RunSetup::quiet())
}

/// Run an engine from the scenario's start or from a checkpoint (the engine is built
/// from its states), writing into `dir`. A lost unit is started again up to
/// `setup.restarts` times, the train and the files going back to the latest checkpoint.
pub fn run_in(
    scenario: &Scenario,
    dir: &Path,
    engine: &mut dyn Engine,
    setup: RunSetup,
    from: Option<Checkpoint>,
) -> anyhow::Result<RunOutcome> {
    let RunSetup {
        sinks: entries,
        quiet,
        pace,
        steering,
        restarts,
        finishing,
    } = setup;
    let clock = clock(scenario, pace, steering)?;
    let columns = Arc::new(match clock.pacer {
        Some(_) => Columns::paced(scenario),
        None => Columns::new(scenario),
    });
    let ctx = SinkContext {
        scenario,
        columns: &columns,
        dir,
        quiet,
    };
    let sinks = Sinks::open(&ctx, entries, from.as_ref())?;
    let keeper = match &from {
        None => Keeper::new(scenario, dir),
        Some(ck) => Keeper::resumed(scenario, dir, ck),
    };
    let mut w = Walker {
        scenario,
        engine,
        columns: columns.clone(),
        sinks,
        keeper,
        clock,
        progress: progress::Progress::new(scenario.schedule.duration, quiet),
    };
    let began = std::time::Instant::now();
    let result = w.walk_restarting(from, restarts);
    w.progress.finish();
    // Sinks are finished whatever happened, so files stay well-formed.
    let result = walk::finish(result, w.sinks.all(), scenario.schedule.step);
    let wall = began.elapsed().as_secs_f64();
    let mut stats = w.stats(&result, wall);
    if !quiet {
        warn_if_late(&stats);
    }
    if let Some(f) = finishing {
        f(&mut stats);
    }
    w.sinks.summary.stats = stats;
    w.sinks.summary.save_file()?;
    let report = result.map_err(|f| advise(f, &w.keeper, dir, scenario))?;
    if !quiet {
        announce(scenario, &report, wall, dir);
    }
    Ok(RunOutcome {
        dir: dir.to_path_buf(),
        report,
    })
}

/// The run's clock: the pacer of `--pace` and where held steering comes from.
fn clock(
    scenario: &Scenario,
    pace: Option<f64>,
    steering: Option<Box<dyn HeldSource>>,
) -> anyhow::Result<Clock> {
    let pacer = pace
        .map(|f| pace::Pacer::new(f, scenario.schedule.step))
        .transpose()?;
    let steering = match steering {
        Some(s) => Some(s),
        None => steering::held_table(scenario).map(|t| Box::new(t) as Box<dyn HeldSource>),
    };
    anyhow::ensure!(
        steering.is_some() || scenario.held.is_none(),
        "steering law `live` takes its input on the live session, which this run has not (a held table, law = \"table\" with hold = true, can replay a live run)"
    );
    Ok(Clock { steering, pacer })
}

/// A warning when a paced run fell behind the wall clock.
fn warn_if_late(stats: &RunStats) {
    if let Some(p) = stats.pace.as_ref().filter(|p| !p.kept_pace) {
        eprintln!(
            "warning: the run did not keep pace: {} of {} step boundaries more than one step late, at worst {:.3} s",
            p.late_steps, p.steps, p.max_lateness_seconds
        );
    }
}

/// What a failed run tells the user about resuming: the latest checkpoint, or, after a
/// forgery, that it is not to be trusted.
fn advise(f: Failed, keeper: &Keeper, dir: &Path, scenario: &Scenario) -> Failed {
    let forged = f.error.chain().any(|e| e.is::<Forged>());
    let resume = if forged {
        Some(format!(
            "someone outside the run published on its keys, so {} is not to be trusted and is not offered for resuming: run the scenario again, with --secure (docs/security.md)",
            checkpoint::Checkpoint::path(dir).display()
        ))
    } else {
        keeper.resumable(scenario.schedule.step)
    };
    Failed { resume, ..f }
}

/// The closing line of a completed run.
fn announce(scenario: &Scenario, report: &Report, wall: f64, dir: &Path) {
    println!(
        "{}: {} steps, {} rows, t = {} s in {:.2} s ({:.0}× real time) → {}",
        scenario.name,
        report.steps,
        report.rows,
        seconds(report.last_time, scenario.schedule.step),
        wall,
        scenario.schedule.duration / wall,
        dir.display()
    );
}

/// The SHA-256 of a ground that is not flat, in hex.
fn ground_sha256(ground: &dynamics::Ground) -> Option<String> {
    use sha2::{Digest, Sha256};
    (!ground.is_flat()).then(|| {
        Sha256::digest(ground.canonical_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    })
}

/// The parts of one run between its setup and its summary.
struct Walker<'a> {
    scenario: &'a Scenario,
    engine: &'a mut dyn Engine,
    columns: Arc<Columns>,
    sinks: Sinks,
    keeper: Keeper,
    clock: Clock,
    progress: progress::Progress,
}

impl Walker<'_> {
    /// How the run went, for `summary.json`; closes the engine.
    fn stats(&mut self, result: &Result<Report, Failed>, wall: f64) -> RunStats {
        let schedule = &self.scenario.schedule;
        RunStats {
            scenario: self.scenario.name.clone(),
            integrator: Some(schedule.method),
            step: schedule.step,
            coupling: schedule.coupling.to_string(),
            wall_seconds: wall,
            real_time_factor: schedule.duration / wall,
            completed: result.is_ok(),
            stopped_by: result.as_ref().err().map(|e| format!("{:#}", e.error)),
            dropped_messages: self.engine.close(result.is_ok()),
            restarts: self.keeper.restarts().to_vec(),
            resumes: self.keeper.resumes(),
            pace: self.clock.pacer.as_ref().map(pace::Pacer::summary),
            live: None,
            ground_sha256: ground_sha256(&self.scenario.world.ground),
        }
    }

    /// Walk the schedule; a lost unit makes the train go back to the latest checkpoint
    /// and walk on from there, up to `restarts` times.
    fn walk_restarting(
        &mut self,
        from: Option<Checkpoint>,
        mut restarts: u32,
    ) -> Result<Report, Failed> {
        let mut start = from;
        loop {
            let at = start.as_ref().map_or(Start::Fresh, Start::From);
            let progress = &mut self.progress;
            let result = walk::walk(
                &mut *self.engine,
                self.scenario.schedule,
                &self.columns,
                at,
                walk::Hooks {
                    sinks: &mut self.sinks,
                    keeper: Some(&mut self.keeper),
                    clock: &mut self.clock,
                    max_steps: self.scenario.limits.max_steps,
                    progress: &mut |t, steps| progress.update(t, steps),
                },
            );
            let failed = match result {
                Err(f) if restarts > 0 && f.error.chain().any(|e| e.is::<UnitLost>()) => f,
                other => return other,
            };
            restarts -= 1;
            start = Some(self.restart(failed)?);
        }
    }

    /// Take the train and the files back to the latest checkpoint after a lost unit.
    fn restart(&mut self, failed: Failed) -> Result<Checkpoint, Failed> {
        let restarting = |e: anyhow::Error, failed: Failed| Failed {
            error: e.context(format!("restarting after: {:#}", failed.error)),
            ..failed
        };
        let ck = match self.keeper.latest() {
            Some(Ok(ck)) => ck,
            Some(Err(e)) => return Err(restarting(e, failed)),
            None => return Err(failed),
        };
        self.progress.finish();
        eprintln!(
            "{:#}; restarting the train from the checkpoint of step {} (t = {} s)",
            failed.error,
            ck.planner.steps,
            seconds(ck.planner.t, self.scenario.schedule.step)
        );
        let back = self
            .engine
            .restart(&ck.units)
            .and_then(|()| self.sinks.rewind(&ck));
        if let Err(e) = back {
            return Err(restarting(e, failed));
        }
        self.keeper.restarted(Restart {
            reason: format!("{:#}", failed.error),
            failed_at_step: failed.steps,
            resumed_from_step: ck.planner.steps,
        });
        Ok(ck)
    }
}
