//! Running a scenario: the drive loop ([`drive`]) steps an [`Engine`] — the whole train
//! in this process ([`inprocess`]) or one node per unit over zenoh in lockstep
//! ([`lockstep`], which starts the nodes with [`launch`], secured by the identities of
//! [`secure`]) — and hands every output instant to the sinks.

pub mod checkpoint;
pub mod discovery;
pub mod drive;
pub mod folder;
pub mod inprocess;
pub mod interrupt;
pub mod keeper;
pub mod launch;
pub mod live;
pub mod lockstep;
pub mod pace;
pub mod progress;
pub mod secure;

pub use drive::{Engine, Report};
pub use folder::run_dir;
pub use inprocess::InProcess;
pub use lockstep::Lockstep;
/// The zenoh session options of a distributed run.
pub use net::NetOptions;

use crate::scenario::{Limits, Scenario};
pub use crate::sinks::Extras;
use crate::sinks::{rerun, Columns, Sinks};
use anyhow::Context;
use checkpoint::{Checkpoint, Restart};
use drive::Start;
use keeper::Keeper;
use lockstep::NodeLost;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Further clauses of an error message: "" for none, else "; a<sep>b…".
pub(crate) fn clauses(items: &[String], sep: &str) -> String {
    if items.is_empty() {
        String::new()
    } else {
        format!("; {}", items.join(sep))
    }
}

/// How to run: the mode, the outputs and the limits (`coordinator run` and `resume`).
#[derive(Debug, Clone, Default)]
pub struct How {
    pub in_process: bool,
    pub quiet: bool,
    /// How to run distributed (ignored with `in_process`).
    pub distributed: lockstep::Options,
    /// Where the rerun recording goes (`recording.rrd` in the run folder by default).
    pub rerun: rerun::RerunTarget,
    /// How much the scenario may ask for (steps, rows, file size).
    pub limits: Limits,
    /// How many times a lost node may be started again, the train going back to the
    /// latest checkpoint (spawned nodes only).
    pub restart_nodes: u32,
    /// Pacing and the live keys (`--pace`, `--live…`).
    pub live: live::LiveOptions,
}

/// Options of `coordinator run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub scenario: PathBuf,
    pub out: Option<PathBuf>,
    pub how: How,
    /// `[run]` keys set from the command line over the file's (`--coupling`,
    /// `--macro-step`), TOML values.
    pub set_run: Vec<(&'static str, toml_edit::Value)>,
}

/// Outcome of a run: where the files are, and how it went.
#[derive(Debug)]
pub struct RunOutcome {
    pub dir: PathBuf,
    pub report: Report,
}

/// Run a scenario and write its outputs. A bad scenario is a
/// [`ScenarioError`](crate::ScenarioError); any other error is the run's, under the
/// file's name.
pub fn run(opts: &RunOptions) -> anyhow::Result<RunOutcome> {
    let scenario = Scenario::load_setting(&opts.scenario, &opts.how.limits, &opts.set_run)?;
    let dir = run_dir(&scenario, opts.out.as_deref());
    (|| {
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        std::fs::write(dir.join("scenario.toml"), &scenario.text)?;
        execute(&scenario, &dir, &opts.how, None)
    })()
    .with_context(|| opts.scenario.display().to_string())
}

/// Continue the run in folder `dir` from its checkpoint, in either mode: the finished
/// files are those of a run that never stopped (docs/checkpoints.md).
pub fn resume(dir: &Path, how: &How) -> anyhow::Result<RunOutcome> {
    let mut ck = Checkpoint::read(dir)?;
    let path = dir.join("scenario.toml");
    let mut scenario = Scenario::load_within(&path, &how.limits)?;
    ck.check_scenario(&scenario.text, dir, &path)?;
    // The name came from the file first run (or its key), not from the copy here.
    scenario.name = ck.name.clone();
    ck.resumes += 1;
    if !how.quiet {
        println!(
            "{}: resuming from step {} at t = {} s ({} rows on disk)",
            scenario.name,
            ck.planner.steps,
            drive::seconds(ck.planner.t, scenario.schedule.step),
            ck.rows
        );
    }
    execute(&scenario, dir, how, Some(ck)).with_context(|| dir.display().to_string())
}

/// Run a checked scenario in `dir`, from its start or from a checkpoint.
fn execute(
    scenario: &Scenario,
    dir: &Path,
    how: &How,
    from: Option<Checkpoint>,
) -> anyhow::Result<RunOutcome> {
    let extras = Extras {
        rerun: how.rerun.clone(),
        plots: true,
        quiet: how.quiet,
        live: how.live.clone(),
    };
    if how.in_process {
        let mut engine = match &from {
            Some(ck) => InProcess::resume(scenario, ck.units.clone())?,
            None => InProcess::new(scenario)?,
        };
        return run_from(scenario, dir, &mut engine, &extras, from, 0);
    }
    let live_session = how.live.publish
        || matches!(
            scenario.held,
            Some(crate::scenario::HeldSteering::Input { .. })
        );
    if how.distributed.net.secure.is_some() && live_session {
        eprintln!(
            "warning: the live keys travel on a session of their own that --secure does not cover: whoever reaches the live endpoint can read the state and steer (docs/security.md)"
        );
    }
    anyhow::ensure!(
        how.restart_nodes == 0 || how.distributed.spawn,
        "--restart-nodes needs nodes started by the coordinator (not --no-spawn)"
    );
    // Spawned nodes link over unix sockets in a private folder unless told otherwise.
    let mut net_opts = how.distributed.net.clone();
    let private =
        if how.distributed.spawn && net_opts.listen.is_empty() && net_opts.config_file.is_none() {
            let dir = launch::PrivateDir::new()?;
            net_opts.listen = vec![dir.endpoint("coordinator")];
            net_opts
                .lease
                .get_or_insert(std::time::Duration::from_millis(net::LOCAL_LEASE_MS));
            // The coordinator configures every node of a spawned run: they all agree.
            net_opts.lowlatency.get_or_insert(true);
            Some(dir)
        } else {
            None
        };
    let session = net::open(&net_opts)?;
    if !how.distributed.spawn && !how.quiet {
        println!(
            "waiting up to {:.0} s for nodes; start them with --connect {}",
            how.distributed.node_timeout.as_secs_f64(),
            net::locators(&session).join(" --connect ")
        );
    }
    let distributed = lockstep::Options {
        node_logs: Some(dir.join("nodes")),
        net: net_opts.clone(),
        ..how.distributed.clone()
    };
    let mut engine = match &from {
        Some(ck) => Lockstep::resume(scenario, &distributed, Some(session), &ck.units)?,
        None => Lockstep::start(scenario, &distributed, Some(session))?,
    };
    let outcome = run_from(scenario, dir, &mut engine, &extras, from, how.restart_nodes);
    engine.stop(if outcome.is_ok() {
        "run complete"
    } else {
        "run failed"
    });
    drop(engine);
    drop(private);
    outcome
}

/// Run an engine for a scenario from its start, writing the files of a run into `dir`.
pub fn run_with(
    scenario: &Scenario,
    dir: &Path,
    engine: &mut dyn Engine,
    extras: &Extras,
) -> anyhow::Result<RunOutcome> {
    run_from(scenario, dir, engine, extras, None, 0)
}

/// Run an engine from the scenario's start or from a checkpoint (the engine is built
/// from its states), writing into `dir`. A lost node is started again up to `restarts`
/// times, the train and the files going back to the latest checkpoint.
pub fn run_from(
    scenario: &Scenario,
    dir: &Path,
    engine: &mut dyn Engine,
    extras: &Extras,
    from: Option<Checkpoint>,
    restarts: u32,
) -> anyhow::Result<RunOutcome> {
    let quiet = extras.quiet;
    let pacer = extras
        .live
        .pace
        .map(|f| pace::Pacer::new(f, scenario.schedule.step))
        .transpose()?;
    let columns = Arc::new(match pacer {
        Some(_) => Columns::paced(scenario),
        None => Columns::new(scenario),
    });
    let live = live::Live::open(scenario, &extras.live, quiet)?;
    let mut clock = pace::Clock {
        steering: live::Steerer::of(scenario, live.as_ref())?,
        pacer,
    };
    let (mut sinks, mut keeper) = match &from {
        None => (
            Sinks::open(scenario, &columns, dir, extras)?,
            Keeper::new(scenario, dir),
        ),
        Some(ck) => (
            Sinks::resume(scenario, &columns, dir, extras, ck)?,
            Keeper::resumed(scenario, dir, ck),
        ),
    };
    if let Some(l) = &live {
        sinks.add(Box::new(l.state_sink(&columns)?));
    }
    let mut progress = progress::Progress::new(scenario.schedule.duration, quiet);
    let began = std::time::Instant::now();
    let mut start = from;
    let mut restarts_left = restarts;
    let result = loop {
        let at = start.as_ref().map_or(Start::Fresh, Start::From);
        let result = drive::drive_from(
            engine,
            scenario.schedule,
            &columns,
            &mut sinks,
            scenario.limits.max_steps,
            at,
            Some(&mut keeper),
            &mut clock,
            |t, steps| progress.update(t, steps),
        );
        let failed = match result {
            Err(f) if restarts_left > 0 && f.error.chain().any(|e| e.is::<NodeLost>()) => f,
            other => break other,
        };
        let ck = match keeper.latest() {
            Some(Ok(ck)) => ck,
            Some(Err(e)) => {
                break Err(drive::Failed {
                    error: e.context(format!("restarting after: {:#}", failed.error)),
                    ..failed
                })
            }
            None => break Err(failed),
        };
        restarts_left -= 1;
        progress.finish();
        eprintln!(
            "{:#}; restarting the train from the checkpoint of step {} (t = {} s)",
            failed.error,
            ck.planner.steps,
            drive::seconds(ck.planner.t, scenario.schedule.step)
        );
        if let Err(e) = engine.restart(&ck.units).and_then(|()| sinks.rewind(&ck)) {
            break Err(drive::Failed {
                error: e.context(format!("restarting after: {:#}", failed.error)),
                ..failed
            });
        }
        keeper.restarted(Restart {
            reason: format!("{:#}", failed.error),
            failed_at_step: failed.steps,
            resumed_from_step: ck.planner.steps,
        });
        start = Some(ck);
    };
    progress.finish();
    // Sinks are finished whatever happened, so files stay well-formed.
    let result = drive::finish(result, sinks.all(), scenario.schedule.step);
    let wall = began.elapsed().as_secs_f64();
    let dropped = engine.close(result.is_ok());
    sinks.summary.stats = serde_json::json!({
        "scenario": scenario.name,
        "integrator": scenario.schedule.method,
        "step": scenario.schedule.step,
        "wall_seconds": wall,
        "real_time_factor": scenario.schedule.duration / wall,
        "completed": result.is_ok(),
        "stopped_by": result.as_ref().err().map(|e| format!("{:#}", e.error)),
        "dropped_messages": dropped,
        "restarts": keeper.restarts(),
        "resumes": keeper.resumes(),
    });
    // Only a paced or live run has these: the summary of any other stays as it was.
    if let Some(p) = &clock.pacer {
        let s = p.summary();
        if s["kept_pace"] == false && !quiet {
            eprintln!(
                "warning: the run did not keep pace: {} of {} step boundaries more than one step late, at worst {:.3} s",
                s["late_steps"], s["steps"], s["max_lateness_seconds"].as_f64().unwrap_or(0.0)
            );
        }
        sinks.summary.stats["pace"] = s;
    }
    if let Some(l) = &live {
        sinks.summary.stats["live"] = l.summary();
    }
    sinks.summary.save()?;
    let report = result.map_err(|f| drive::Failed {
        resume: keeper.resumable(scenario.schedule.step),
        ..f
    })?;
    if !quiet {
        println!(
            "{}: {} steps, {} rows, t = {} s in {:.2} s ({:.0}× real time) → {}",
            scenario.name,
            report.steps,
            report.rows,
            drive::seconds(report.last_time, scenario.schedule.step),
            wall,
            scenario.schedule.duration / wall,
            dir.display()
        );
    }
    Ok(RunOutcome {
        dir: dir.to_path_buf(),
        report,
    })
}
