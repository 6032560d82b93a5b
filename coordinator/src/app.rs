//! Running a scenario as `coordinator run` and `resume` do: the engine chosen (the
//! train in this process, or the lockstep leader with one node per unit), the sinks
//! registered (figures, the rerun recording, the live state), the run folder, and the
//! headless run library (`run`) walking it all.

use crate::live::{Live, LiveOptions};
use anyhow::Context;
use leader::lockstep;
use run::{Checkpoint, InProcess, RunOutcome, RunSetup, SinkEntry};
use scenario::{HeldSteering, Limits, Scenario};
use std::path::{Path, PathBuf};
use viewer::RerunTarget;

/// The zenoh session options of a distributed run.
pub use net::NetOptions;

/// How to run: the mode, the outputs and the limits (`coordinator run` and `resume`).
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub in_process: bool,
    pub quiet: bool,
    /// How to run distributed (ignored with `in_process`).
    pub distributed: lockstep::Options,
    /// Where the rerun recording goes (`recording.rrd` in the run folder by default).
    pub rerun: RerunTarget,
    /// Draw the PNG figures.
    pub figures: bool,
    /// How much the scenario may ask for (steps, rows, file size).
    pub limits: Limits,
    /// How many times a lost node may be started again, the train going back to the
    /// latest checkpoint (spawned nodes only).
    pub restart_nodes: u32,
    /// Pacing and the live keys (`--pace`, `--live…`).
    pub live: LiveOptions,
}

impl Default for RunConfig {
    /// Distributed, with every output: the figures and `recording.rrd`.
    fn default() -> Self {
        RunConfig {
            in_process: false,
            quiet: false,
            distributed: Default::default(),
            rerun: RerunTarget::default(),
            figures: true,
            limits: Limits::default(),
            restart_nodes: 0,
            live: LiveOptions::default(),
        }
    }
}

impl RunConfig {
    /// Only the CSV and the summary, silently, with the live keys of `live`: what a
    /// caller that builds its own engine asks for.
    pub fn quiet() -> Self {
        RunConfig {
            quiet: true,
            rerun: RerunTarget::Off,
            figures: false,
            ..Default::default()
        }
    }
}

/// Options of `coordinator run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub scenario: PathBuf,
    pub out: Option<PathBuf>,
    /// Replace the run in `out` if it holds one (`--force`).
    pub force: bool,
    pub config: RunConfig,
    /// `[run]` keys set from the command line over the file's (`--coupling`,
    /// `--macro-step`), TOML values.
    pub set_run: Vec<(&'static str, toml_edit::Value)>,
}

/// Run a scenario and write its outputs. A bad scenario is a
/// [`ScenarioError`](scenario::ScenarioError); any other error is the run's, under the
/// file's name.
pub fn run(opts: &RunOptions) -> anyhow::Result<RunOutcome> {
    let cfg = &opts.config;
    let scenario = Scenario::load_setting(&opts.scenario, &cfg.limits, &opts.set_run)?;
    (|| {
        let dir = run::folder::create(&scenario.name, opts.out.as_deref(), opts.force)?;
        run::folder::write_file(&dir.join("scenario.toml"), scenario.text.as_bytes())?;
        execute(&scenario, &dir, cfg, None)
    })()
    .with_context(|| opts.scenario.display().to_string())
}

/// Continue the run in folder `dir` from its checkpoint, in either mode: the finished
/// files are those of a run that never stopped (docs/checkpoints.md).
pub fn resume(dir: &Path, cfg: &RunConfig) -> anyhow::Result<RunOutcome> {
    let mut ck = Checkpoint::read(dir)?;
    let path = dir.join("scenario.toml");
    let mut scenario = Scenario::load_within(&path, &cfg.limits)?;
    ck.check_scenario(&scenario.text, dir, &path)?;
    // The name came from the file first run (or its key), not from the copy here.
    scenario.name = ck.name.clone();
    ck.resumes += 1;
    if !cfg.quiet {
        println!(
            "{}: resuming from step {} at t = {} s ({} rows on disk)",
            scenario.name,
            ck.planner.steps,
            run::seconds(ck.planner.t, scenario.schedule.step),
            ck.rows
        );
    }
    execute(&scenario, dir, cfg, Some(ck)).with_context(|| dir.display().to_string())
}

/// The sinks a run of `cfg` registers besides the CSV and the summary, and its live
/// session if it needs one.
fn setup(scenario: &Scenario, cfg: &RunConfig) -> anyhow::Result<(RunSetup, Option<Live>)> {
    let mut sinks: Vec<SinkEntry> = Vec::new();
    if cfg.figures {
        sinks.push(figures::PlotSink::entry());
    }
    sinks.extend(viewer::RerunSink::entry(cfg.rerun.clone()));
    let live = Live::open(scenario, &cfg.live, cfg.quiet)?;
    let mut steering = None;
    if let Some(l) = &live {
        sinks.push(l.state_entry());
        steering = l.steering(scenario);
    }
    let finishing = live.as_ref().map(|l| {
        let stats = l.stats_source();
        Box::new(move |s: &mut run::RunStats| s.live = Some(stats())) as run::Finishing
    });
    let setup = RunSetup {
        sinks,
        quiet: cfg.quiet,
        pace: cfg.live.pace,
        steering,
        restarts: cfg.restart_nodes,
        finishing,
    };
    Ok((setup, live))
}

/// Run an engine built by the caller for a scenario from its start, with the sinks,
/// pace and live keys of `cfg`, into `dir`.
pub fn run_engine(
    scenario: &Scenario,
    dir: &Path,
    engine: &mut dyn run::Engine,
    cfg: &RunConfig,
) -> anyhow::Result<RunOutcome> {
    let (setup, _live) = setup(scenario, cfg)?;
    run::run_in(scenario, dir, engine, setup, None)
}

/// Run a checked scenario in `dir`, from its start or from a checkpoint.
fn execute(
    scenario: &Scenario,
    dir: &Path,
    cfg: &RunConfig,
    from: Option<Checkpoint>,
) -> anyhow::Result<RunOutcome> {
    if cfg.in_process {
        let mut engine = match &from {
            Some(ck) => InProcess::resume(scenario, ck.units.clone())?,
            None => InProcess::new(scenario)?,
        };
        let (setup, _live) = setup(scenario, cfg)?;
        return run::run_in(scenario, dir, &mut engine, setup, from);
    }
    let live_session =
        cfg.live.publish || matches!(scenario.held, Some(HeldSteering::Input { .. }));
    if cfg.distributed.net.secure.is_some() && live_session {
        eprintln!(
            "warning: the live keys travel on a session of their own that --secure does not cover: whoever reaches the live endpoint can read the state and steer (docs/security.md)"
        );
    }
    anyhow::ensure!(
        cfg.restart_nodes == 0 || cfg.distributed.spawn,
        "--restart-nodes needs nodes started by the coordinator (not --no-spawn)"
    );
    leader::drive::distributed(scenario, dir, &cfg.distributed, from, cfg.quiet, || {
        setup(scenario, cfg)
    })
}
