//! Zenoh sessions as agritrain uses them: peers on explicit endpoints, no multicast
//! scouting, gossip so that peers link directly, and a short lease so a frozen peer is
//! noticed; with an identity, TLS and access control (`net::secure`).

use anyhow::Context;
use std::path::PathBuf;
use zenoh::{Config, Session, Wait};

/// Where a session listens and connects, and an optional zenoh config file.
#[derive(Clone, Debug, Default)]
pub struct NetOptions {
    pub listen: Vec<String>,
    pub connect: Vec<String>,
    /// A zenoh config file (JSON5) for routers, TLS, authentication; the options above
    /// are applied on top of it.
    pub config_file: Option<PathBuf>,
    /// An identity folder made by `coordinator certs`: TLS with mutual authentication
    /// against the run's CA and the run's access control (`net::secure`); every
    /// endpoint must then be `tls/`.
    pub secure: Option<PathBuf>,
}

/// Transport lease [ms]: a peer silent this long is taken for dead.
pub const LEASE_MS: u64 = 3000;
/// How long opening a session waits for its connect endpoints [ms].
pub const CONNECT_TIMEOUT_MS: u64 = 10_000;

fn list(v: &[String]) -> String {
    let quoted: Vec<String> = v.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", quoted.join(","))
}

/// The zenoh configuration for these options.
pub fn zenoh_config(opts: &NetOptions) -> anyhow::Result<Config> {
    let set = |c: &mut Config, k: &str, v: &str| {
        c.insert_json5(k, v)
            .map_err(|e| anyhow::anyhow!("zenoh config {k} = {v}: {e}"))
    };
    let mut c = match &opts.config_file {
        Some(f) => Config::from_file(f)
            .map_err(|e| anyhow::anyhow!("{}: not a usable zenoh config: {e}", f.display()))?,
        None => {
            let mut c = Config::default();
            set(&mut c, "mode", r#""peer""#)?;
            set(&mut c, "scouting/multicast/enabled", "false")?;
            set(&mut c, "scouting/delay", "0")?;
            set(&mut c, "transport/link/tx/lease", &LEASE_MS.to_string())?;
            c
        }
    };
    if !opts.listen.is_empty() {
        set(&mut c, "listen/endpoints", &list(&opts.listen))?;
    }
    if !opts.connect.is_empty() {
        set(&mut c, "connect/endpoints", &list(&opts.connect))?;
        set(&mut c, "connect/exit_on_failure", "true")?;
        set(
            &mut c,
            "connect/timeout_ms",
            &CONNECT_TIMEOUT_MS.to_string(),
        )?;
    }
    if let Some(dir) = &opts.secure {
        crate::secure::apply(&mut c, dir)?;
    }
    Ok(c)
}

/// Open a session.
pub fn open(opts: &NetOptions) -> anyhow::Result<Session> {
    let c = zenoh_config(opts)?;
    zenoh::open(c)
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))
        .with_context(|| {
            format!(
                "opening a zenoh session (listen {:?}, connect {:?})",
                opts.listen, opts.connect
            )
        })
}

/// The endpoints this session actually listens on (ports resolved).
pub fn locators(session: &Session) -> Vec<String> {
    session
        .info()
        .locators()
        .wait()
        .iter()
        .map(|l| l.to_string())
        .collect()
}
