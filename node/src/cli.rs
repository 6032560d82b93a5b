//! The command line shared by the node binaries.

use clap::Parser;
use net::{NetOptions, RunToken};
use proto::Role;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser, Debug)]
#[command(
    version,
    about = "An agritrain unit node: integrates one unit of the train in lockstep with the others"
)]
struct Args {
    /// Zenoh endpoint of the coordinator (or a router) to connect to, e.g. tcp/10.0.0.5:7447
    /// (tls/10.0.0.5:7447 with --secure).
    #[arg(
        long,
        value_name = "ENDPOINT",
        required_unless_present = "zenoh_config"
    )]
    connect: Vec<String>,
    /// Endpoint this node listens on, so that its neighbours link to it directly
    /// (default tcp/127.0.0.1:0, tls/127.0.0.1:0 with --secure).
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// A zenoh config file (JSON5): routers, TLS, authentication.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
    /// This unit's identity folder made by `coordinator certs` (e.g. certs/unit-1): TLS
    /// with the run's CA and its access control; endpoints must be tls/ (docs/security.md).
    #[arg(long, value_name = "DIR")]
    secure: Option<PathBuf>,
    /// Node id (hex) announced in the lobby; random by default.
    #[arg(long, value_name = "HEX", value_parser = parse_hex)]
    id: Option<u64>,
    /// A file holding the run token (64 hex digits) that the coordinator must prove it
    /// holds; spawned nodes get it in AGRITRAIN_RUN_TOKEN instead.
    #[arg(long, value_name = "FILE")]
    token_file: Option<PathBuf>,
    /// The transport lease [s]: a coordinator or neighbour silent this long is taken
    /// for dead (default 3; spawned nodes get the coordinator's local 0.8).
    #[arg(long, value_name = "SECONDS")]
    lease: Option<f64>,
    /// How long to poll for the next message before parking the thread [µs]
    /// (default 300; 0: park at once, which costs less CPU on a crowded machine).
    #[arg(long, value_name = "MICROSECONDS")]
    spin_us: Option<u64>,
    /// Zenoh's low-latency transport (QoS off): give it to every node of a run whose
    /// coordinator has it (`--lowlatency true`); a link where one side lacks it is an
    /// ordinary one (spawned nodes get the coordinator's).
    #[arg(long)]
    lowlatency: bool,
    /// How long to wait for a coordinator to configure this node [s].
    #[arg(long, value_name = "SECONDS", default_value_t = 120.0)]
    wait: f64,
}

/// A node's identity must be a unit's (which unit it may serve is the claim's business).
fn check_identity(dir: &std::path::Path) -> anyhow::Result<net::secure::Identity> {
    let identity = net::secure::Identity::load(dir)?;
    anyhow::ensure!(
        matches!(identity.who(), net::secure::Who::Unit(_)),
        "--secure {}: this is {}'s identity; a node needs a unit's (unit-<i>)",
        dir.display(),
        identity.who()
    );
    Ok(identity)
}

fn parse_hex(s: &str) -> Result<u64, String> {
    u64::from_str_radix(s, 16).map_err(|e| format!("{s:?} is not a hex node id: {e}"))
}

/// `main` of a node binary.
pub fn main(role: Role) -> ExitCode {
    let args = Args::parse();
    let Some(wait) = (args.wait.is_finite() && args.wait > 0.0)
        .then(|| Duration::try_from_secs_f64(args.wait).ok())
        .flatten()
        .filter(|d| *d <= net::MAX_WAIT)
    else {
        eprintln!(
            "error: --wait must be a positive number of seconds, not {}",
            args.wait
        );
        return ExitCode::from(2);
    };
    let identity = match args.secure.as_deref().map(check_identity).transpose() {
        Ok(i) => i,
        Err(e) => {
            eprintln!("error: {}-node: {e:#}", role.as_str());
            return ExitCode::from(2);
        }
    };
    // The run token: a token file, else the one a spawning coordinator handed over,
    // else the --secure identity's.
    let token = match (&args.token_file, RunToken::from_env()) {
        (Some(f), _) => RunToken::load(f),
        (None, Ok(Some(t))) => Ok(t),
        (None, Ok(None)) => Ok(identity
            .as_ref()
            .map_or_else(RunToken::none, |i| RunToken::from_bytes(i.token()))),
        (None, Err(e)) => Err(e),
    };
    let token = match token {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e:#}");
            return ExitCode::from(2);
        }
    };
    // A secure node announces itself by its unit: the coordinator asks unit i of the
    // node whose certificate is unit i's.
    let id = args
        .id
        .unwrap_or_else(|| match identity.as_ref().map(|i| i.who()) {
            Some(net::secure::Who::Unit(i)) => u64::from(i),
            _ => net::random_id(),
        });
    let listen = if args.listen.is_empty() {
        let scheme = if args.secure.is_some() { "tls" } else { "tcp" };
        vec![format!("{scheme}/127.0.0.1:0")]
    } else {
        args.listen
    };
    let lease = match args.lease.map(net::lease).transpose() {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let opts = NetOptions {
        listen,
        connect: args.connect,
        config_file: args.zenoh_config,
        secure: args.secure,
        lease,
        spin: args.spin_us.map(Duration::from_micros),
        lowlatency: Some(args.lowlatency),
    };
    let result = net::open(&opts).and_then(|session| {
        let unit = match identity.as_ref().map(|i| i.who()) {
            Some(net::secure::Who::Unit(i)) => Some(i),
            _ => None,
        };
        let r = crate::runtime::serve_as(&session, role, id, wait, &token, unit);
        net::close_within(session, Duration::from_millis(500));
        r
    });
    match result {
        Ok(()) => net::exit_now(0),
        Err(e) => {
            eprintln!("error: {}-node {id:016x}: {e:#}", role.as_str());
            net::exit_now(1)
        }
    }
}
