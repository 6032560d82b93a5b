//! Running a scenario: the drive loop ([`drive`]) steps an [`Engine`] — the whole train
//! in this process ([`inprocess`]) or one node per unit over zenoh in lockstep
//! ([`lockstep`], which starts the nodes with [`launch`], secured by the identities of
//! [`secure`]) — and hands every output instant to the sinks.

pub mod discovery;
pub mod drive;
pub mod folder;
pub mod inprocess;
pub mod interrupt;
pub mod launch;
pub mod lockstep;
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

/// Options of `coordinator run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub scenario: PathBuf,
    pub out: Option<PathBuf>,
    pub in_process: bool,
    pub quiet: bool,
    /// How to run distributed (ignored with `in_process`).
    pub distributed: lockstep::Options,
    /// Where the rerun recording goes (`recording.rrd` in the run folder by default).
    pub rerun: rerun::RerunTarget,
    /// How much the scenario may ask for (steps, rows, file size).
    pub limits: Limits,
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
    let scenario = Scenario::load_within(&opts.scenario, &opts.limits)?;
    run_checked(opts, &scenario).with_context(|| opts.scenario.display().to_string())
}

/// Run a checked scenario.
fn run_checked(opts: &RunOptions, scenario: &Scenario) -> anyhow::Result<RunOutcome> {
    let dir = run_dir(scenario, opts.out.as_deref());
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    std::fs::write(dir.join("scenario.toml"), &scenario.text)?;
    let extras = Extras {
        rerun: opts.rerun.clone(),
        plots: true,
        quiet: opts.quiet,
    };
    if opts.in_process {
        let mut engine = InProcess::new(scenario)?;
        return run_with(scenario, &dir, &mut engine, &extras);
    }
    // Spawned nodes link over unix sockets in a private folder unless told otherwise.
    let mut net_opts = opts.distributed.net.clone();
    let private =
        if opts.distributed.spawn && net_opts.listen.is_empty() && net_opts.config_file.is_none() {
            let dir = launch::PrivateDir::new()?;
            net_opts.listen = vec![dir.endpoint("coordinator")];
            net_opts
                .lease
                .get_or_insert(std::time::Duration::from_millis(net::LOCAL_LEASE_MS));
            Some(dir)
        } else {
            None
        };
    let session = net::open(&net_opts)?;
    if !opts.distributed.spawn && !opts.quiet {
        println!(
            "waiting up to {:.0} s for nodes; start them with --connect {}",
            opts.distributed.node_timeout.as_secs_f64(),
            net::locators(&session).join(" --connect ")
        );
    }
    let distributed = lockstep::Options {
        node_logs: Some(dir.join("nodes")),
        net: net_opts.clone(),
        ..opts.distributed.clone()
    };
    let mut engine = Lockstep::start(scenario, &distributed, Some(session))?;
    let outcome = run_with(scenario, &dir, &mut engine, &extras);
    engine.stop(if outcome.is_ok() {
        "run complete"
    } else {
        "run failed"
    });
    drop(engine);
    drop(private);
    outcome
}

/// Run an engine for a scenario, writing the files of a run into `dir`.
pub fn run_with(
    scenario: &Scenario,
    dir: &Path,
    engine: &mut dyn Engine,
    extras: &Extras,
) -> anyhow::Result<RunOutcome> {
    let quiet = extras.quiet;
    let columns = Arc::new(Columns::new(scenario));
    let mut sinks = Sinks::open(scenario, &columns, dir, extras)?;
    let mut progress = progress::Progress::new(scenario.schedule.duration, quiet);
    let began = std::time::Instant::now();
    let result = {
        drive::drive(
            engine,
            scenario.schedule,
            &columns,
            &mut sinks.all(),
            scenario.limits.max_steps,
            |t, steps| progress.update(t, steps),
        )
    };
    progress.finish();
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
    });
    sinks.summary.save()?;
    let report = result?;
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
