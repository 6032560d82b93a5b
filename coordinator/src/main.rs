//! `coordinator`: run an agritrain scenario.

use clap::{Args, Parser, Subcommand};
use scenario::Limits;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "coordinator",
    version,
    about = "Run an agritrain scenario and write its outputs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario file (TOML).
    Run {
        /// The scenario file, e.g. scenarios/harmonic-steer.toml.
        scenario: PathBuf,
        /// Output folder (default: a new folder under runs/ named after the scenario and time).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the run that --out holds (its timeseries.csv, checkpoint.bin,
        /// summary.json and scenario.toml); without it such a folder is refused.
        #[arg(long, requires = "out")]
        force: bool,
        /// The coupling of the units, over the scenario's `[run] coupling`: `exact` (every
        /// stage solved across the chain) or `macro` (one exchange per macro step).
        #[arg(long, value_name = "exact|macro")]
        coupling: Option<String>,
        /// The macro step H [s], over the scenario's `[run] macro_step`.
        #[arg(long, value_name = "SECONDS")]
        macro_step: Option<f64>,
        #[command(flatten)]
        how: RunArgs,
    },
    /// Continue a run from the checkpoint in its folder (checkpoint.bin), in either mode:
    /// the finished files are those of a run that never stopped.
    Resume {
        /// The run folder, e.g. runs/harmonic-steer-20261215-153000.
        dir: PathBuf,
        #[command(flatten)]
        how: RunArgs,
    },
    /// Run a base scenario many times with parameters varied (a sweep file, TOML), in
    /// process on every core; one row per run in sweep.csv, a figure per merit.
    Sweep {
        /// The sweep file, e.g. scenarios/sweep-hopper-load.toml.
        sweep: PathBuf,
        /// Output folder (default: a new folder under runs/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Keep each run's timeseries.csv, summary.json and scenario.toml (runs/<k>/).
        #[arg(long)]
        keep_runs: bool,
        /// Runs at a time (default: one per core).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1024))]
        jobs: Option<u64>,
        /// Print nothing but errors.
        #[arg(long)]
        quiet: bool,
        /// Most integrator steps a run may take.
        #[arg(long, value_name = "N", default_value_t = Limits::default().max_steps,
              value_parser = clap::value_parser!(u64).range(1..))]
        max_steps: u64,
    },
    /// The modes of a scenario's train about its steady straight run at each speed:
    /// modes.csv (frequency, damping ratio, name), critical_speeds.json (where a damping
    /// ratio crosses zero), the root locus and damping ratios (PNG and modes.rrd).
    Modes {
        /// The scenario file, e.g. scenarios/modes-harmonic-train.toml.
        scenario: PathBuf,
        /// Output folder (default: a new folder under runs/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the analysis that --out holds.
        #[arg(long, requires = "out")]
        force: bool,
        /// The speeds [m/s] as FROM:TO:STEP (default: 30 from a tenth of the scenario's
        /// start speed to twice it).
        #[arg(long, value_name = "FROM:TO:STEP")]
        speeds: Option<String>,
        /// The steady motion: `straight` (the leader steered straight) or `turn`.
        #[arg(long, value_name = "straight|turn", default_value = "straight")]
        about: String,
        /// The bisection's tolerance on a critical speed [m/s].
        #[arg(long, value_name = "M/S", default_value_t = modes::TOLERANCE)]
        tolerance: f64,
        /// Write only modes.csv and critical_speeds.json (no figures, no recording).
        #[arg(long)]
        no_figures: bool,
        /// Print nothing but errors.
        #[arg(long)]
        quiet: bool,
    },
    /// Make a run's private CA and one identity folder per participant (for --secure).
    Certs {
        /// Where: DIR/coordinator, DIR/unit-0 … DIR/unit-{N-1}, DIR/ca (the CA's key,
        /// needed by no participant), DIR/README.txt.
        dir: PathBuf,
        /// Number of units in the train (N, at most 4096).
        #[arg(long, value_name = "N", default_value_t = 3,
              value_parser = clap::value_parser!(u32).range(1..=proto::MAX_UNITS as i64))]
        units: u32,
        /// Replace the certificates already in DIR.
        #[arg(long)]
        force: bool,
    },
}

/// How to run, for `run` and `resume` alike.
#[derive(Args)]
struct RunArgs {
    /// Run the whole train in this process (the single-process reference).
    #[arg(long)]
    in_process: bool,
    /// Print nothing but errors (and the warning of an insecure --no-spawn run).
    #[arg(long)]
    quiet: bool,
    /// Zenoh endpoint to listen on (default: a unix socket in a private folder when
    /// starting the nodes here, tls/127.0.0.1:0 with --secure; tcp/0.0.0.0:7447 with
    /// --no-spawn, tls/ with --secure).
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// Zenoh endpoint to connect to (a router, or another peer).
    #[arg(long, value_name = "ENDPOINT")]
    connect: Vec<String>,
    /// Do not start the nodes: wait for nodes started elsewhere with --connect.
    #[arg(long)]
    no_spawn: bool,
    /// A zenoh config file (JSON5) for routers, TLS and authentication.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
    /// The coordinator's identity folder made by `coordinator certs` (DIR/coordinator):
    /// TLS with the run's CA and its access control, tls/ endpoints only. Nodes started
    /// here get the unit folders beside it (DIR/unit-0 …). See docs/security.md.
    #[arg(long, value_name = "DIR")]
    secure: Option<PathBuf>,
    /// How long to wait for every node to appear [s] (default 30, or 300 with --no-spawn).
    #[arg(long, value_name = "SECONDS")]
    node_timeout: Option<f64>,
    /// The transport lease [s]: a node silent this long is taken for dead (default
    /// 3 across hosts, 0.8 when starting the nodes here).
    #[arg(long, value_name = "SECONDS")]
    lease: Option<f64>,
    /// How long to poll for the next message before parking the thread [µs] (default
    /// 300; 0: park at once); spawned nodes get the same.
    #[arg(long, value_name = "MICROSECONDS")]
    spin_us: Option<u64>,
    /// Zenoh's low-latency transport (QoS off), `true` or `false`: give every node the
    /// same (start them with --lowlatency); a link where one side lacks it is an ordinary
    /// one. Default: on when the coordinator starts the nodes on unix sockets here, off
    /// otherwise.
    #[arg(long, value_name = "BOOL")]
    lowlatency: Option<bool>,
    /// How long to wait for every node's answer to one step [s].
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
    step_timeout: f64,
    /// With --no-spawn: a file holding the run token (64 hex digits) that the nodes
    /// were started with (`--token-file`); only nodes that prove they hold it are
    /// taken. Spawned nodes get a fresh token.
    #[arg(long, value_name = "FILE")]
    token_file: Option<PathBuf>,
    /// Rerun: `spawn` (start the viewer), `connect [URL]`, `save FILE.rrd`, `off`.
    /// By default the run saves recording.rrd in its output folder.
    #[arg(long, num_args = 1..=2, value_names = ["MODE", "ARG"])]
    rerun: Vec<String>,
    /// Most integrator steps a run may take (duration / step; the adaptive method's
    /// rejected steps count too).
    #[arg(long, value_name = "N", default_value_t = Limits::default().max_steps,
          value_parser = clap::value_parser!(u64).range(1..))]
    max_steps: u64,
    /// Most rows timeseries.csv may get (duration / output_interval + 1).
    #[arg(long, value_name = "N", default_value_t = Limits::default().max_rows,
          value_parser = clap::value_parser!(u64).range(1..))]
    max_rows: u64,
    /// Largest scenario file read [bytes].
    #[arg(long, value_name = "N", default_value_t = Limits::default().max_scenario_bytes,
          value_parser = clap::value_parser!(u64).range(1..))]
    max_scenario_bytes: u64,
    /// Most units in the train: a distributed run starts one node process per unit.
    #[arg(long, value_name = "N", default_value_t = Limits::default().max_units,
          value_parser = clap::value_parser!(u32).range(1..=scenario::MAX_UNITS as i64))]
    max_units: u32,
    /// Start a node that is lost (killed, exited, frozen, cut off) again, up to K times
    /// in the run, the train going back to the latest checkpoint; spawned nodes only.
    #[arg(long, value_name = "K", default_value_t = 0)]
    restart_nodes: u32,
    /// Hold the run to F × wall clock (1: real time; default: as fast as possible);
    /// every row then records its lateness.
    #[arg(long, value_name = "F")]
    pace: Option<f64>,
    /// Publish every row on agritrain/run/<name>/state (a `live` steering law does so
    /// by itself; docs/protocol.md, "Live input and state").
    #[arg(long)]
    live: bool,
    /// Endpoint of the live session, where clients reach the live keys (default
    /// tcp/127.0.0.1:7448).
    #[arg(long, value_name = "ENDPOINT")]
    live_listen: Vec<String>,
    /// Endpoint the live session connects to (a router, or a client that listens).
    #[arg(long, value_name = "ENDPOINT")]
    live_connect: Vec<String>,
    /// <name> in the live keys (default: the scenario's name).
    #[arg(long, value_name = "NAME")]
    live_name: Option<String>,
}

impl RunArgs {
    /// The options, or what is wrong with a flag's value.
    fn options(self) -> Result<coordinator::RunConfig, String> {
        let RunArgs {
            in_process,
            quiet,
            listen,
            connect,
            no_spawn,
            zenoh_config,
            secure,
            node_timeout,
            step_timeout,
            token_file,
            lease,
            spin_us,
            lowlatency,
            rerun,
            max_steps,
            max_rows,
            max_scenario_bytes,
            max_units,
            restart_nodes,
            pace,
            live,
            live_listen,
            live_connect,
            live_name,
        } = self;
        if let Some(f) = pace {
            if !(f.is_finite() && f > 0.0 && f <= 1e6) {
                return Err(format!(
                    "--pace {f}: the pace must be a number above 0 and at most 1e6 (1 is real time)"
                ));
            }
        }
        if let Some(n) = &live_name {
            net::live::check_name(n).map_err(|e| format!("--live-name: {e}"))?;
        }
        let lease = lease
            .map(net::lease)
            .transpose()
            .map_err(|e| e.to_string())?;
        let rerun = match rerun.split_first() {
            None => coordinator::RerunTarget::default(),
            Some((mode, arg)) => {
                coordinator::RerunTarget::parse(mode, arg.first().map(String::as_str))
                    .map_err(|e| format!("{e:#}"))?
            }
        };
        let node_timeout = node_timeout.unwrap_or(if no_spawn { 300.0 } else { 30.0 });
        let node_timeout = seconds("--node-timeout", node_timeout)?;
        let step_timeout = seconds("--step-timeout", step_timeout)?;
        // The nodes wait twice the step for a command and refuse more than an hour.
        let most = Duration::from_millis(proto::Deadlines::MAX_MS / 2);
        if step_timeout > most {
            return Err(format!(
                "--step-timeout {} s is longer than the {} s a node accepts",
                step_timeout.as_secs_f64(),
                most.as_secs()
            ));
        }
        if restart_nodes > 0 && (no_spawn || in_process) {
            return Err(format!(
                "--restart-nodes {restart_nodes} needs nodes that the coordinator starts (not {})",
                if in_process {
                    "--in-process"
                } else {
                    "--no-spawn"
                }
            ));
        }
        let scheme = if secure.is_some() { "tls" } else { "tcp" };
        let listen = if listen.is_empty()
            && zenoh_config.is_none()
            && (secure.is_some() || no_spawn)
            && connect.is_empty()
        {
            vec![if no_spawn {
                format!("{scheme}/0.0.0.0:7447")
            } else {
                format!("{scheme}/127.0.0.1:0")
            }]
        } else {
            listen
        };
        let token = match &token_file {
            Some(f) => net::RunToken::load(f).map_err(|e| format!("{e:#}"))?,
            None => net::RunToken::none(),
        };
        if no_spawn && secure.is_none() && !in_process {
            eprintln!(
                "warning: this run is not secured: anyone who can reach its listening port can \
                 join the run, see every message and inject messages of their own{}. Make \
                 certificates with `coordinator certs DIR` and run with --secure \
                 DIR/coordinator (docs/security.md).",
                if zenoh_config.is_some() {
                    " (unless your --zenoh-config sets up TLS and access control)"
                } else {
                    ""
                }
            );
        }
        Ok(coordinator::RunConfig {
            in_process,
            quiet,
            distributed: leader::Options {
                net: coordinator::NetOptions {
                    listen,
                    connect,
                    config_file: zenoh_config,
                    secure,
                    lease,
                    spin: spin_us.map(std::time::Duration::from_micros),
                    lowlatency,
                },
                spawn: !no_spawn,
                node_timeout,
                step_timeout,
                token,
                node_logs: None,
                bin_dir: None,
            },
            rerun,
            figures: true,
            limits: Limits {
                max_steps,
                max_rows,
                max_scenario_bytes,
                max_units,
            },
            restart_nodes,
            live: coordinator::LiveOptions {
                pace,
                publish: live,
                listen: live_listen,
                connect: live_connect,
                name: live_name,
            },
        })
    }
}

/// What a command does, once its options are checked.
type Job = Box<dyn FnOnce(&coordinator::RunConfig) -> anyhow::Result<()>>;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let (how, job): (RunArgs, Job) = match cli.command {
        Command::Certs { dir, units, force } => return certs(&dir, units, force),
        Command::Sweep {
            sweep,
            out,
            keep_runs,
            jobs,
            quiet,
            max_steps,
        } => {
            let opts = sweep::SweepOptions {
                sweep,
                out,
                keep_runs,
                jobs: jobs.map(|j| j as usize),
                quiet,
                limits: Limits {
                    max_steps,
                    ..Limits::default()
                },
            };
            return match sweep::sweep(&opts) {
                Ok(_) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::from(exit_code(&e).max(2))
                }
            };
        }
        Command::Modes {
            scenario,
            out,
            force,
            speeds,
            about,
            tolerance,
            no_figures,
            quiet,
        } => {
            let opts = (|| -> anyhow::Result<modes::ModesOptions> {
                Ok(modes::ModesOptions {
                    scenario,
                    out,
                    force,
                    speeds: speeds.as_deref().map(modes::speeds::parse).transpose()?,
                    about: modes::about(&about)?,
                    tolerance,
                    quiet,
                    figures: !no_figures,
                    limits: Limits::default(),
                })
            })();
            return match opts.and_then(|o| modes::modes(&o)) {
                Ok(_) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::from(exit_code(&e).max(2))
                }
            };
        }
        Command::Run {
            scenario,
            out,
            force,
            coupling,
            macro_step,
            how,
        } => (
            how,
            Box::new(move |how| {
                let mut set_run: Vec<(&'static str, toml_edit::Value)> = Vec::new();
                if let Some(c) = &coupling {
                    set_run.push(("coupling", c.as_str().into()));
                }
                if let Some(h) = macro_step {
                    set_run.push(("macro_step", h.into()));
                }
                let opts = coordinator::RunOptions {
                    scenario,
                    out,
                    force,
                    config: how.clone(),
                    set_run,
                };
                coordinator::run(&opts).map(drop)
            }),
        ),
        Command::Resume { dir, how } => (
            how,
            Box::new(move |how| coordinator::resume(&dir, how).map(drop)),
        ),
    };
    let how = match how.options() {
        Ok(h) => h,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    run::interrupt::install();
    match job(&how) {
        Ok(()) => net::exit_now(0),
        Err(e) => {
            eprintln!("error: {e:#}");
            match run::interrupt::received() {
                Some(s) => net::exit_now(run::interrupt::exit_code(s)),
                None => net::exit_now(exit_code(&e)),
            }
        }
    }
}

/// 2 for bad input (the scenario), as for a bad flag; 1 for a run that failed.
fn exit_code(e: &anyhow::Error) -> u8 {
    if e.downcast_ref::<coordinator::ScenarioError>().is_some() {
        2
    } else {
        1
    }
}

/// `coordinator certs`: make the folders and say what they are for.
fn certs(dir: &std::path::Path, units: u32, force: bool) -> ExitCode {
    match net::secure::issue(dir, units, force) {
        Ok(issued) => {
            for (who, folder) in &issued.folders {
                println!("{}: {}", folder.display(), who.common_name());
            }
            println!(
                "{}: the CA's private key, needed by no participant (see {})",
                issued.ca_key.display(),
                dir.join("README.txt").display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// A positive, finite number of seconds that fits a [`Duration`]; the error names the
/// option.
fn seconds(option: &str, v: f64) -> Result<Duration, String> {
    if !(v.is_finite() && v > 0.0) {
        return Err(format!(
            "{option} must be a positive number of seconds, not {v}"
        ));
    }
    match Duration::try_from_secs_f64(v) {
        Ok(d) if d <= net::MAX_WAIT => Ok(d),
        _ => Err(format!(
            "{option} {v} s is too long a time (at most {} s)",
            net::MAX_WAIT.as_secs()
        )),
    }
}
