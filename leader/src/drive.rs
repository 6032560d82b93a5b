//! A whole distributed run, as `coordinator run` and the Python package do it: the
//! coordinator's session (spawned nodes link over unix sockets in a private folder),
//! the lockstep engine started or resumed from a checkpoint, the run library's walk,
//! and the nodes stopped whatever ended it.

use crate::{launch, lockstep, Lockstep};
use net::NetOptions;
use run::{Checkpoint, RunOutcome, RunSetup};
use scenario::Scenario;
use std::path::Path;

/// Run `scenario` over nodes into `dir`, from its start or from `from`. `setup` gives
/// the sinks and the pace once the engine is up, with whatever must live as long as the
/// run (a live session); `quiet` keeps the waiting line of a `--no-spawn` run off.
pub fn distributed<G>(
    scenario: &Scenario,
    dir: &Path,
    opts: &lockstep::Options,
    from: Option<Checkpoint>,
    quiet: bool,
    setup: impl FnOnce() -> anyhow::Result<(RunSetup, G)>,
) -> anyhow::Result<RunOutcome> {
    let (net_opts, private) = spawned_net(opts, lowlatency_fits(scenario))?;
    let session = net::open(&net_opts)?;
    if !opts.spawn && !quiet {
        println!(
            "waiting up to {:.0} s for nodes; start them with --connect {}",
            opts.node_timeout.as_secs_f64(),
            net::locators(&session).join(" --connect ")
        );
    }
    let distributed = lockstep::Options {
        node_logs: Some(dir.join("nodes")),
        net: net_opts,
        ..opts.clone()
    };
    let mut engine = match &from {
        Some(ck) => Lockstep::resume(scenario, &distributed, Some(session), &ck.units)?,
        None => Lockstep::start(scenario, &distributed, Some(session))?,
    };
    let (setup, guard) = setup()?;
    let outcome = run::run_in(scenario, dir, &mut engine, setup, from);
    engine.stop(if outcome.is_ok() {
        "run complete"
    } else {
        "run failed"
    });
    drop(engine);
    drop(guard);
    drop(private);
    outcome
}

/// Whether zenoh's low-latency transport carries this run: a train of at most
/// [`lockstep::LOWLATENCY_MAX_UNITS`] units (a grid's samples travel in parts that fit
/// its batch, docs/protocol.md).
fn lowlatency_fits(scenario: &Scenario) -> bool {
    scenario.units.len() <= lockstep::LOWLATENCY_MAX_UNITS
}

/// The session options of a distributed run: spawned nodes link over unix sockets in a
/// private folder (kept while the run goes) unless told otherwise.
fn spawned_net(
    opts: &lockstep::Options,
    lowlatency: bool,
) -> anyhow::Result<(NetOptions, Option<launch::PrivateDir>)> {
    let mut net_opts = opts.net.clone();
    if !(opts.spawn && net_opts.listen.is_empty() && net_opts.config_file.is_none()) {
        return Ok((net_opts, None));
    }
    let dir = launch::PrivateDir::new()?;
    net_opts.listen = vec![dir.endpoint("coordinator")];
    net_opts
        .lease
        .get_or_insert(std::time::Duration::from_millis(net::LOCAL_LEASE_MS));
    // The coordinator configures every node of a spawned run: they all agree. The
    // low-latency transport only for the runs it carries.
    net_opts.lowlatency.get_or_insert(lowlatency);
    Ok((net_opts, Some(dir)))
}
