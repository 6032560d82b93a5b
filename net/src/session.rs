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
    /// The transport lease: a peer silent this long is taken for dead and its links
    /// and tokens are dropped ([`LEASE_MS`] if `None`; [`LOCAL_LEASE_MS`] for a local run).
    pub lease: Option<std::time::Duration>,
    /// How long a participant's inbox polls for the next message before it parks the
    /// thread ([`crate::DEFAULT_SPIN_US`] if `None`; zero: park at once).
    pub spin: Option<std::time::Duration>,
    /// Zenoh's low-latency unicast transport (`transport/unicast/lowlatency`, with QoS
    /// off, as it requires): a shorter path per message, no priorities, no
    /// fragmentation (every message must fit in one 64 KB batch), and gossip's
    /// greater-zid autoconnect. Set it the same on every peer of a run: zenoh negotiates
    /// it per link, and a link where one side has it off is an ordinary (universal) one.
    /// Off if `None` (a local run with spawned nodes turns it on).
    pub lowlatency: Option<bool>,
}

/// Transport lease across hosts [ms], the default: long enough for a congested link.
pub const LEASE_MS: u64 = 3000;
/// Transport lease of a local run [ms] (unix sockets, one machine): a frozen node or
/// coordinator is noticed within it.
pub const LOCAL_LEASE_MS: u64 = 800;
/// A lease of `v` seconds from the command line: between 0.1 s and 1 hour.
pub fn lease(v: f64) -> Result<std::time::Duration, String> {
    if v.is_finite() && (0.1..=3600.0).contains(&v) {
        Ok(std::time::Duration::from_secs_f64(v))
    } else {
        Err(format!(
            "--lease must be between 0.1 and 3600 seconds, not {v}"
        ))
    }
}

/// Keep-alive messages per lease (zenoh's default).
const KEEP_ALIVES: u32 = 4;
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
            c
        }
    };
    if opts.config_file.is_none() || opts.lease.is_some() {
        let lease = opts.lease.map_or(LEASE_MS, |l| l.as_millis().max(1) as u64);
        set(&mut c, "transport/link/tx/lease", &lease.to_string())?;
        set(
            &mut c,
            "transport/link/tx/keep_alive",
            &KEEP_ALIVES.to_string(),
        )?;
    }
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
    if opts.lowlatency == Some(true) {
        set(&mut c, "transport/unicast/lowlatency", "true")?;
        set(&mut c, "transport/unicast/qos/enabled", "false")?;
        // A low-latency transport has one link: when two peers that learnt of each other
        // by gossip open links to each other at once, each refuses the other's second
        // link and both transports close (seen in ~1 of 10 spawned runs: the nodes never
        // matched). Only the peer with the greater zid connects to another peer, so
        // every peer must be able to reach every other one it links to.
        set(
            &mut c,
            "scouting/gossip/autoconnect_strategy",
            r#"{ peer: { to_router: "always", to_peer: "greater-zid" } }"#,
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
    if let Some(spin) = opts.spin {
        crate::set_spin(spin);
    }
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

/// End the process now with `code`, after flushing stdout and stderr. Returning from
/// `main` would run zenoh's exit handlers, which wait for its tasks: with a peer cut off
/// that is until the link comes back. Everything of value is on disk by then.
pub fn exit_now(code: u8) -> ! {
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    // SAFETY: _exit only ends the process; no Rust state is observed afterwards.
    unsafe { libc::_exit(i32::from(code)) }
}

/// Close a session, but give up after `limit`: with a peer cut off, closing can wait
/// for the lease or longer, and a participant that has finished must exit promptly.
pub fn close_within(session: Session, limit: std::time::Duration) {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = session.close().wait();
        let _ = tx.send(());
    });
    let _ = rx.recv_timeout(limit);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(c: &Config, key: &str) -> String {
        c.get_json(key).unwrap()
    }

    #[test]
    fn lowlatency_turns_qos_off_and_links_one_way() {
        let off = zenoh_config(&NetOptions::default()).unwrap();
        assert_eq!(get(&off, "transport/unicast/lowlatency"), "false");
        assert_eq!(get(&off, "transport/unicast/qos/enabled"), "true");
        let on = zenoh_config(&NetOptions {
            lowlatency: Some(true),
            ..NetOptions::default()
        })
        .unwrap();
        assert_eq!(get(&on, "transport/unicast/lowlatency"), "true");
        assert_eq!(get(&on, "transport/unicast/qos/enabled"), "false");
        let strategy = get(&on, "scouting/gossip/autoconnect_strategy");
        assert!(strategy.contains("greater-zid"), "{strategy}");
    }
}
