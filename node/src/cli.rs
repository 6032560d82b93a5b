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
    /// Zenoh endpoint of the coordinator (or a router) to connect to, e.g. tcp/10.0.0.5:7447.
    #[arg(
        long,
        value_name = "ENDPOINT",
        required_unless_present = "zenoh_config"
    )]
    connect: Vec<String>,
    /// Endpoint this node listens on, so that its neighbours link to it directly.
    #[arg(long, value_name = "ENDPOINT", default_value = "tcp/127.0.0.1:0")]
    listen: Vec<String>,
    /// A zenoh config file (JSON5): routers, TLS, authentication.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
    /// Node id (hex) announced in the lobby; random by default.
    #[arg(long, value_name = "HEX", value_parser = parse_hex)]
    id: Option<u64>,
    /// A file holding the run token (64 hex digits) that the coordinator must prove it
    /// holds; spawned nodes get it in AGRITRAIN_RUN_TOKEN instead.
    #[arg(long, value_name = "FILE")]
    token_file: Option<PathBuf>,
    /// How long to wait for a coordinator to configure this node [s].
    #[arg(long, value_name = "SECONDS", default_value_t = 120.0)]
    wait: f64,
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
    let token = match (&args.token_file, RunToken::from_env()) {
        (Some(f), _) => RunToken::load(f),
        (None, Ok(t)) => Ok(t.unwrap_or_else(RunToken::none)),
        (None, Err(e)) => Err(e),
    };
    let token = match token {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e:#}");
            return ExitCode::from(2);
        }
    };
    let opts = NetOptions {
        listen: args.listen,
        connect: args.connect,
        config_file: args.zenoh_config,
    };
    let id = args.id.unwrap_or_else(net::random_id);
    let result = net::open(&opts).and_then(|session| {
        let r = crate::runtime::serve(&session, role, id, wait, &token);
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
