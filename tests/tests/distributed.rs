//! The distributed run over zenoh against the single-process reference, and its faults.

use agritrain_tests::*;
use leader::{Lockstep, Options};
use net::NetOptions;
use proto::Role;
use scenario::Scenario;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::Duration;
use zenoh::Wait;

/// A coordinator session listening on a fresh loopback port, and its endpoint.
fn coordinator_session() -> (zenoh::Session, String) {
    let s = net::open(&NetOptions {
        listen: vec!["tcp/127.0.0.1:0".into()],
        ..Default::default()
    })
    .unwrap();
    let ep = net::locators(&s)[0].clone();
    (s, ep)
}

#[path = "security/attacks.rs"]
mod attacks;

/// Resume and restarts with the real binaries.
#[path = "faults/restart.rs"]
mod restart;

/// The real binaries: results, kills, freezes, signals and bad arguments.
#[path = "faults/processes.rs"]
mod processes;

/// Outages of the network while a train runs.
#[path = "faults/outage.rs"]
mod outage;

/// A node configured by an outsider.
#[path = "security/configure.rs"]
mod configure;
/// `--secure` runs across network namespaces and on one machine.
#[path = "security/namespaces.rs"]
mod namespaces;

/// The ground over the wire.
#[path = "ground/modes.rs"]
mod ground_modes;

/// The macro-step coupling over the wire.
#[path = "coupling/macro_step.rs"]
mod macro_step;
/// Tyres that slip over the wire.
#[path = "ground/slip.rs"]
mod slip_modes;

/// Both couplings across network namespaces joined by a delayed link.
#[path = "coupling/delayed.rs"]
mod delayed;

/// A Python client steering a paced run through the live key.
#[path = "live/python.rs"]
mod live;

/// Node threads, each with its own session, serving the given roles.
fn start_nodes(endpoint: &str, roles: &[Role]) -> Vec<JoinHandle<anyhow::Result<()>>> {
    start_nodes_with(endpoint, roles, &net::RunToken::none())
}

/// Node threads holding `token`.
fn start_nodes_with(
    endpoint: &str,
    roles: &[Role],
    token: &net::RunToken,
) -> Vec<JoinHandle<anyhow::Result<()>>> {
    start_nodes_on(endpoint, roles, token, None)
}

/// Node threads holding `token`, their sessions on zenoh's low-latency transport if
/// `lowlatency` says so.
fn start_nodes_on(
    endpoint: &str,
    roles: &[Role],
    token: &net::RunToken,
    lowlatency: Option<bool>,
) -> Vec<JoinHandle<anyhow::Result<()>>> {
    roles
        .iter()
        .map(|&role| {
            let ep = endpoint.to_string();
            let token = token.clone();
            std::thread::spawn(move || {
                let s = net::open(&NetOptions {
                    listen: vec!["tcp/127.0.0.1:0".into()],
                    connect: vec![ep],
                    lowlatency,
                    ..Default::default()
                })?;
                let r = node::runtime::serve(
                    &s,
                    role,
                    net::random_id(),
                    Duration::from_secs(30),
                    &token,
                );
                let _ = s.close().wait();
                r
            })
        })
        .collect()
}

fn roles(s: &Scenario) -> Vec<Role> {
    s.units.iter().map(|u| u.role).collect()
}

fn options() -> Options {
    Options {
        spawn: false,
        node_timeout: Duration::from_secs(20),
        step_timeout: Duration::from_secs(10),
        ..Options::default()
    }
}

/// Run a scenario distributed with in-process nodes; returns the output folder.
fn run_distributed(path: &Path, out: PathBuf) -> PathBuf {
    run_distributed_on(path, out, None)
}

/// As [`run_distributed`], every session on zenoh's low-latency transport.
fn run_distributed_lowlatency(path: &Path, out: PathBuf) -> PathBuf {
    run_distributed_on(path, out, Some(true))
}

/// As [`run_distributed`], the sessions' transport as `lowlatency` says.
fn run_distributed_on(path: &Path, out: PathBuf, lowlatency: Option<bool>) -> PathBuf {
    let s = Scenario::load(path).unwrap();
    let session = net::open(&NetOptions {
        listen: vec!["tcp/127.0.0.1:0".into()],
        lowlatency,
        ..Default::default()
    })
    .unwrap();
    let ep = net::locators(&session)[0].clone();
    let nodes = start_nodes_on(&ep, &roles(&s), &net::RunToken::none(), lowlatency);
    let mut opts = options();
    opts.net.lowlatency = lowlatency;
    let mut engine = Lockstep::start(&s, &opts, Some(session)).unwrap();
    std::fs::create_dir_all(&out).unwrap();
    coordinator::run_with(&s, &out, &mut engine, coordinator::RunSetup::quiet()).unwrap();
    engine.stop("test done");
    for n in nodes {
        n.join().unwrap().unwrap();
    }
    out
}

fn run_in_process(path: &Path, out: PathBuf) -> PathBuf {
    let s = Scenario::load(path).unwrap();
    let mut engine = coordinator::InProcess::new(&s).unwrap();
    std::fs::create_dir_all(&out).unwrap();
    coordinator::run_with(&s, &out, &mut engine, coordinator::RunSetup::quiet()).unwrap();
    out
}

/// Bitwise-equal CSVs (the floats are printed losslessly).
fn assert_same(a: &Path, b: &Path) {
    let (ta, tb) = (
        text(&a.join("timeseries.csv")),
        text(&b.join("timeseries.csv")),
    );
    if ta != tb {
        panic!(
            "time series differ: max difference {:e} of the column range",
            max_relative_difference(&a.join("timeseries.csv"), &b.join("timeseries.csv"))
        );
    }
    assert!(ta.lines().count() > 10);
}

#[test]
fn distributed_equals_single_process_for_the_three_scenarios() {
    let dir = scratch("three");
    for (name, duration) in [
        ("straight", 2.0),
        ("constant-steer", 3.0),
        ("harmonic-steer", 4.0),
    ] {
        let path = shortened(name, duration, &dir);
        let a = run_in_process(&path, dir.join(format!("{name}-ref")));
        let b = run_distributed(&path, dir.join(format!("{name}-dist")));
        assert_same(&a, &b);
    }
}

#[test]
fn adaptive_distributed_equals_single_process() {
    let dir = scratch("adaptive");
    let path = shortened("harmonic-steer", 2.0, &dir);
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "integrator = \"rk4\"",
        "integrator = \"dopri5\"\nrtol = 1e-7\natol = 1e-9",
    );
    std::fs::write(&path, &text).unwrap();
    let a = run_in_process(&path, dir.join("ref"));
    let b = run_distributed(&path, dir.join("dist"));
    assert_same(&a, &b);
    // Several rows inside one step (steps up to 0.2 s, a row every 0.01 s), each from
    // the dense output in an observation of its own step number.
    let dense = text
        .replace("rtol = 1e-7", "rtol = 1e-5\nmax_step = 0.2")
        .replace("output_interval = 0.05", "output_interval = 0.01");
    let path = dir.join("dense.toml");
    std::fs::write(&path, dense).unwrap();
    let a = run_in_process(&path, dir.join("dense-ref"));
    let b = run_distributed(&path, dir.join("dense-dist"));
    assert_same(&a, &b);
    assert_eq!(
        std::fs::read_to_string(a.join("timeseries.csv"))
            .unwrap()
            .lines()
            .count(),
        202
    );
    // RK4 with rows between step ends (every 15 ms, steps of 10 ms): the cubic extension.
    let rk4 = std::fs::read_to_string(shortened("harmonic-steer", 2.0, &dir))
        .unwrap()
        .replace("output_interval = 0.05", "output_interval = 0.015");
    let path = dir.join("rk4-between.toml");
    std::fs::write(&path, rk4).unwrap();
    let a = run_in_process(&path, dir.join("rk4-ref"));
    let b = run_distributed(&path, dir.join("rk4-dist"));
    assert_same(&a, &b);
}

/// The articulated tractor over the wire: the tractor-node runs whichever kind the
/// scenario names (its model travels in the Configure message), under RK4 (harmonic θ,
/// undeformed start) and DOPRI5 (constant θ, equilibrium start), bit for bit.
#[test]
fn articulated_distributed_equals_single_process() {
    let dir = scratch("articulated");
    for (name, duration) in [("articulated-harmonic", 3.0), ("articulated-turn", 2.0)] {
        let path = shortened(name, duration, &dir);
        let s = Scenario::load(&path).unwrap();
        assert!(s.units[0].model.as_articulated().is_some(), "{name}");
        let a = run_in_process(&path, dir.join(format!("{name}-ref")));
        let b = run_distributed(&path, dir.join(format!("{name}-dist")));
        assert_same(&a, &b);
        assert!(text(&a.join("timeseries.csv")).starts_with("time,theta,"));
    }
}

/// A five-unit train: tractor, hopper and three seeders (the first two with rear hitches).
fn five_units(dir: &Path) -> PathBuf {
    let mut text = std::fs::read_to_string(shortened("harmonic-steer", 2.0, dir)).unwrap();
    let more = "\n[[unit]]\nname = \"seeder2\"\npreset = \"jd-1840\"\nrear_hitch_behind_axle = 1.0\nrear_hitch_height = 0.6\n\n[[unit]]\nname = \"seeder3\"\npreset = \"jd-1840\"\n";
    text = text.replace(
        "tool_height = 0.0 }\n",
        "tool_height = 0.0 }\nrear_hitch_behind_axle = 1.0\nrear_hitch_height = 0.6\n",
    );
    text.push_str(more);
    let path = dir.join("five.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn five_unit_train_runs_distributed() {
    let dir = scratch("five");
    let path = five_units(&dir);
    assert_eq!(Scenario::load(&path).unwrap().units.len(), 5);
    let a = run_in_process(&path, dir.join("ref"));
    let b = run_distributed(&path, dir.join("dist"));
    assert_same(&a, &b);
}

#[test]
fn two_distributed_runs_are_bitwise_identical() {
    let dir = scratch("twice");
    let path = shortened("harmonic-steer", 2.0, &dir);
    let a = run_distributed(&path, dir.join("a"));
    let b = run_distributed(&path, dir.join("b"));
    assert_same(&a, &b);
}

#[test]
fn a_node_that_never_starts_is_named() {
    let dir = scratch("missing");
    let s = Scenario::load(&shortened("straight", 1.0, &dir)).unwrap();
    let (session, ep) = coordinator_session();
    // Only the tractor and the hopper are started.
    let nodes = start_nodes(&ep, &[Role::Tractor, Role::Hopper]);
    let began = std::time::Instant::now();
    let err = Lockstep::start(
        &s,
        &Options {
            node_timeout: Duration::from_secs(2),
            ..options()
        },
        Some(session),
    )
    .err()
    .expect("the run cannot start")
    .to_string();
    assert!(
        err.contains("unit 2 (seeder, a seeder-node)") && err.contains("within 2 s"),
        "{err}"
    );
    assert!(began.elapsed() < Duration::from_secs(10));
    drop(nodes); // they give up by themselves once nobody configures them
}

#[test]
fn garbage_and_foreign_messages_change_nothing() {
    let dir = scratch("garbage");
    let path = shortened("harmonic-steer", 2.0, &dir);
    jammed_run_changes_nothing(&path, &dir);
}

/// Run `path` distributed while a peer publishes garbage, messages of another protocol
/// version and a foreign run's well-formed messages (a step, and a hitch track of
/// non-finite knots) on every key of the run: the CSV must equal the in-process run's
/// and the drops be counted.
fn jammed_run_changes_nothing(path: &Path, dir: &Path) {
    let reference = run_in_process(path, dir.join("ref"));
    let s = Scenario::load(path).unwrap();
    let (session, ep) = coordinator_session();
    let nodes = start_nodes(&ep, &roles(&s));
    let mut engine = Lockstep::start(&s, &options(), Some(session)).unwrap();
    let keys = proto::Keys::new(engine.run_id());
    // A peer that publishes garbage, messages of another version, and a foreign run's
    // well-formed messages on every key of this run while it goes.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop.clone();
    let ep2 = ep.clone();
    let jammer = std::thread::spawn(move || {
        let s = net::open(&NetOptions {
            listen: vec!["tcp/127.0.0.1:0".into()],
            connect: vec![ep2],
            ..Default::default()
        })
        .unwrap();
        let foreign = proto::RunId(engine_run_other());
        let mut targets = vec![keys.control()];
        for i in 0..3 {
            targets.extend([keys.up(i), keys.forward(i), keys.backward(i)]);
        }
        let mut sent = 0u64;
        while !flag.load(std::sync::atomic::Ordering::Relaxed) {
            for k in &targets {
                let env = proto::Envelope::new(
                    foreign,
                    proto::Sender::Coordinator,
                    1,
                    proto::Body::Step {
                        t: 0.0,
                        h: 1.0,
                        steer: None,
                    },
                );
                let mut other_version = proto::encode(&env);
                other_version[2] = 99;
                let knot = proto::Knot {
                    t: f64::NAN,
                    position: [f64::INFINITY; 3],
                    velocity: [0.0; 3],
                    accel: [f64::NAN; 3],
                };
                let track = proto::Envelope::new(
                    foreign,
                    proto::Sender::Unit(0),
                    1,
                    proto::Body::Track {
                        stage: proto::Stage::new(proto::Evaluation::Step, proto::Phase::Stage(1)),
                        accel: None,
                        knots: vec![knot; 3],
                    },
                );
                for bytes in [
                    b"\x00garbage\xff".to_vec(),
                    proto::encode(&env),
                    other_version,
                    proto::encode(&track),
                ] {
                    s.put(k.clone(), bytes).wait().unwrap();
                    sent += 1;
                }
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let _ = s.close().wait();
        sent
    });
    std::thread::sleep(Duration::from_millis(200));
    let out = dir.join("dist");
    std::fs::create_dir_all(&out).unwrap();
    coordinator::run_with(&s, &out, &mut engine, coordinator::RunSetup::quiet()).unwrap();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let drops = engine.drops();
    engine.stop("test done");
    let sent = jammer.join().unwrap();
    for n in nodes {
        n.join().unwrap().unwrap();
    }
    assert!(sent > 100, "jammer sent {sent}");
    let summary: serde_json::Value =
        serde_json::from_str(&text(&out.join("summary.json"))).unwrap();
    let counted = &summary["run"]["dropped_messages"]["coordinator"];
    assert!(
        counted["foreign"].as_u64() > Some(0) && counted["other-run"].as_u64() > Some(0),
        "summary.json: {counted}"
    );
    let dropped: u64 = drops.values().sum();
    assert!(
        dropped > 0,
        "the coordinator saw none of the garbage: {drops:?}"
    );
    assert_same(&reference, &out);
}

fn engine_run_other() -> u64 {
    0xdead_beef_dead_beef
}

// ---- real processes -----------------------------------------------------------------

fn coordinator_cmd(scenario: &Path, out: &Path) -> std::process::Command {
    let bin = binaries();
    let mut c = std::process::Command::new(bin.join("coordinator"));
    c.arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .arg("--quiet");
    c.env("AGRITRAIN_BIN_DIR", &bin);
    c
}

/// Children of a process, by their command line.
fn children_of(pid: u32) -> Vec<(u32, String)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(p) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{p}/stat")) else {
            continue;
        };
        let after = stat.rsplit_once(')').map(|x| x.1).unwrap_or("");
        let ppid: u32 = after
            .split_whitespace()
            .nth(1)
            .and_then(|x| x.parse().ok())
            .unwrap_or(0);
        if ppid == pid {
            let cmd = std::fs::read_to_string(format!("/proc/{p}/cmdline"))
                .unwrap_or_default()
                .replace('\0', " ");
            out.push((p, cmd));
        }
    }
    out
}

// ---- wire security (docs/security.md) -------------------------------------------------

/// Stdout and stderr of a process into `log`.out and `log`.err.
fn logged(mut c: std::process::Command, log: &Path) -> std::process::Command {
    let file = |ext: &str| std::fs::File::create(log.with_extension(ext)).unwrap();
    c.stdin(std::process::Stdio::null())
        .stdout(file("out"))
        .stderr(file("err"));
    c
}

/// Everything the processes of a test wrote, for a failure message.
fn logs(dir: &Path) -> String {
    let mut all = String::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if matches!(p.extension().and_then(|x| x.to_str()), Some("out" | "err")) {
            all.push_str(&format!("--- {}\n{}\n", p.display(), text(&p)));
        }
    }
    all
}

/// Wait up to `limit` for a process to exit; kill it and fail past that.
fn wait_exit(
    child: &mut std::process::Child,
    limit: Duration,
    what: &str,
) -> std::process::ExitStatus {
    let deadline = std::time::Instant::now() + limit;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if std::time::Instant::now() >= deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not exit within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Wait up to `limit` until the file `path` contains `needle`.
fn wait_for_text(path: &Path, needle: &str, limit: Duration) -> bool {
    let deadline = std::time::Instant::now() + limit;
    while std::time::Instant::now() < deadline {
        if std::fs::read_to_string(path).is_ok_and(|t| t.contains(needle)) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

/// `coordinator run --in-process` with the real binary; returns `out`.
fn reference_run(scenario: &Path, out: PathBuf) -> PathBuf {
    let status = coordinator_cmd(scenario, &out)
        .args(["--in-process", "--rerun", "off"])
        .status()
        .unwrap();
    assert!(status.success());
    out
}

const NODES: [&str; 3] = ["tractor-node", "hopper-node", "seeder-node"];

/// Start a `--no-spawn` coordinator command in a namespace pair, logging into
/// `dir`/coordinator.{out,err}; returns its number in the pair once it listens.
fn adopt_listening_coordinator(
    pair: &mut netns::Pair,
    c: std::process::Command,
    dir: &Path,
) -> usize {
    let log = dir.join("coordinator");
    let n = pair.adopt(logged(c, &log).spawn().unwrap());
    assert!(
        wait_for_text(
            &log.with_extension("out"),
            "waiting up to",
            Duration::from_secs(30)
        ),
        "the coordinator did not start listening:\n{}",
        logs(dir)
    );
    n
}

/// A pair of network namespaces, or `None` (with the reason printed) where they cannot
/// be made.
fn namespaces() -> Option<netns::Pair> {
    match netns::Pair::new() {
        Ok(p) => Some(p),
        Err(why) => {
            eprintln!("skipped: {why}");
            None
        }
    }
}
