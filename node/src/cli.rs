//! The command line shared by the node binaries.

use clap::Parser;
use net::NetOptions;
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
    /// How long to wait for a coordinator to configure this node [s].
    #[arg(long, value_name = "SECONDS", default_value_t = 120.0)]
    wait: f64,
}

/// A node's identity must be a unit's (which unit it may serve is the claim's business).
fn check_identity(dir: &std::path::Path) -> anyhow::Result<()> {
    let identity = net::secure::Identity::load(dir)?;
    anyhow::ensure!(
        matches!(identity.who(), net::secure::Who::Unit(_)),
        "--secure {}: this is {}'s identity; a node needs a unit's (unit-<i>)",
        dir.display(),
        identity.who()
    );
    Ok(())
}

fn parse_hex(s: &str) -> Result<u64, String> {
    u64::from_str_radix(s, 16).map_err(|e| format!("{s:?} is not a hex node id: {e}"))
}

/// `main` of a node binary.
pub fn main(role: Role) -> ExitCode {
    let args = Args::parse();
    if !(args.wait.is_finite() && args.wait > 0.0) {
        eprintln!("error: --wait must be a positive number of seconds");
        return ExitCode::from(2);
    }
    let id = args.id.unwrap_or_else(net::random_id);
    if let Some(dir) = &args.secure {
        if let Err(e) = check_identity(dir) {
            eprintln!("error: {}-node {id:016x}: {e:#}", role.as_str());
            return ExitCode::from(2);
        }
    }
    let listen = if args.listen.is_empty() {
        let scheme = if args.secure.is_some() { "tls" } else { "tcp" };
        vec![format!("{scheme}/127.0.0.1:0")]
    } else {
        args.listen
    };
    let opts = NetOptions {
        listen,
        connect: args.connect,
        config_file: args.zenoh_config,
        secure: args.secure,
    };
    let result = net::open(&opts).and_then(|session| {
        let r = crate::runtime::serve(&session, role, id, Duration::from_secs_f64(args.wait));
        let _ = zenoh::Wait::wait(session.close());
        r
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}-node {id:016x}: {e:#}", role.as_str());
            ExitCode::FAILURE
        }
    }
}
