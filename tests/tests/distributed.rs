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

/// The macro-step coupling over the wire.
#[path = "coupling/macro_step.rs"]
mod macro_step;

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
    roles
        .iter()
        .map(|&role| {
            let ep = endpoint.to_string();
            let token = token.clone();
            std::thread::spawn(move || {
                let s = net::open(&NetOptions {
                    listen: vec!["tcp/127.0.0.1:0".into()],
                    connect: vec![ep],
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
    let s = Scenario::load(path).unwrap();
    let (session, ep) = coordinator_session();
    let nodes = start_nodes(&ep, &roles(&s));
    let mut engine = Lockstep::start(&s, &options(), Some(session)).unwrap();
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

#[test]
fn real_binaries_run_and_match_the_reference() {
    let dir = scratch("binaries");
    let path = shortened("harmonic-steer", 3.0, &dir);
    let reference = run_in_process(&path, dir.join("ref"));
    let out = dir.join("dist");
    let status = coordinator_cmd(&path, &out).status().unwrap();
    assert!(status.success(), "coordinator exited with {status}");
    assert_same(&reference, &out);
    // And the in-process flag of the same binary.
    let status = coordinator_cmd(&path, &dir.join("inproc"))
        .arg("--in-process")
        .status()
        .unwrap();
    assert!(status.success());
    assert_same(&reference, &dir.join("inproc"));
}

/// The real `tractor-node` binary runs an articulated tractor when the scenario names
/// one, and the run equals the in-process reference bit for bit.
#[test]
fn real_binaries_run_an_articulated_tractor() {
    let dir = scratch("binaries-articulated");
    let path = shortened("articulated-harmonic", 2.0, &dir);
    let reference = run_in_process(&path, dir.join("ref"));
    let out = dir.join("dist");
    let status = coordinator_cmd(&path, &out).status().unwrap();
    assert!(status.success(), "coordinator exited with {status}");
    assert_same(&reference, &out);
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

/// Start a long distributed run, wait until some rows are on disk, then do `fault` to the
/// hopper's node process. Returns (exit status, stderr, CSV path).
fn fault_run(
    name: &str,
    step_timeout: &str,
    fault: impl FnOnce(u32),
) -> (std::process::ExitStatus, String, PathBuf) {
    let dir = scratch(name);
    let path = shortened("harmonic-steer", 60.0, &dir);
    let out = dir.join("run");
    let mut child = coordinator_cmd(&path, &out)
        .args(["--step-timeout", step_timeout])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let csv = out.join("timeseries.csv");
    let began = std::time::Instant::now();
    loop {
        let rows = std::fs::read_to_string(&csv)
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if rows > 20 {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            let out = child.wait_with_output().unwrap();
            panic!(
                "the run ended early ({status}): {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        assert!(
            began.elapsed() < Duration::from_secs(120),
            "the run did not get going"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let hopper = children_of(child.id())
        .into_iter()
        .find(|(_, c)| c.contains("hopper-node"))
        .expect("hopper-node running");
    // A local run opens no TCP port: the node listens on a unix socket in a folder only
    // this user may enter, and gets its run token in its environment, not its arguments.
    let listen = hopper.1.split("--listen ").nth(1).unwrap_or("");
    let sock = listen
        .strip_prefix("unixsock-stream/")
        .unwrap_or_else(|| panic!("the node listens on {listen}"));
    let folder = Path::new(sock.split(' ').next().unwrap()).parent().unwrap();
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(folder).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o700, "{}", folder.display());
    assert!(
        !hopper.1.contains("TOKEN") && !hopper.1.contains("token"),
        "{}",
        hopper.1
    );
    fault(hopper.0);
    let out = child.wait_with_output().unwrap();
    let _ = std::process::Command::new("kill")
        .args(["-9", &hopper.0.to_string()])
        .stderr(std::process::Stdio::null())
        .status();
    (
        out.status,
        String::from_utf8_lossy(&out.stderr).into_owned(),
        csv,
    )
}

/// Every completed step is on disk: each line complete, and every output instant up to
/// the last completed step written (the one being observed when the node failed may be
/// missing).
fn check_files_hold_completed_steps(stderr: &str, csv: &Path) {
    let (header, rows) = read_csv(csv);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let number = |after: &str| -> u64 {
        stderr
            .split(after)
            .nth(1)
            .and_then(|s| s.split_whitespace().next())
            .and_then(|s| s.trim_end_matches(';').parse().ok())
            .unwrap_or_else(|| panic!("no '{after}' in: {stderr}"))
    };
    let last_step = number("last completed step ");
    let on_disk = number("s; ");
    assert_eq!(rows.len() as u64, on_disk, "{stderr}");
    // Output every 5 steps (0.05 s at 0.01 s): rows at steps 0, 5, 10, …
    assert!(
        (last_step / 5..=last_step / 5 + 1).contains(&on_disk),
        "{stderr}"
    );
    assert!(last_step > 50, "{stderr}");
}

/// Send `signal` to the hopper's node mid-run: the run must stop, naming the node and
/// the last completed step, with every completed output on disk.
fn fault_stops_the_run(name: &str, step_timeout: &str, signal: &str, blamed: &str) {
    let (status, stderr, csv) = fault_run(name, step_timeout, |pid| {
        std::process::Command::new("kill")
            .args([signal, &pid.to_string()])
            .status()
            .unwrap();
    });
    assert!(!status.success());
    assert!(
        stderr.contains(blamed) && stderr.contains("last completed step"),
        "{stderr}"
    );
    // The healthy nodes are not the first to speak: the coordinator's error is the
    // only error line.
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(
        errors[0].starts_with("error: ") && errors[0].contains(blamed),
        "{stderr}"
    );
    check_files_hold_completed_steps(&stderr, &csv);
}

#[test]
fn a_killed_node_stops_the_run_with_its_name() {
    fault_stops_the_run("killed", "10", "-9", "node of unit 1 (hopper, hopper-node)");
}

#[test]
fn a_frozen_node_is_caught_by_the_deadline() {
    // The first to miss a deadline is named; its neighbours are described as waiting on it.
    fault_stops_the_run(
        "frozen",
        "1",
        "-STOP",
        "the node of unit 1 (hopper, hopper-node) is frozen or unreachable",
    );
}

/// SIGINT or SIGTERM to the coordinator: it stops the nodes, writes summary.json
/// (completed = false, with the reason) and the figures, and exits 128 + the signal.
#[test]
fn a_signal_to_the_coordinator_ends_the_run_cleanly() {
    for (signal, code) in [("-TERM", 143), ("-INT", 130)] {
        let dir = scratch(&format!("signal{signal}"));
        let path = shortened("harmonic-steer", 60.0, &dir);
        let out = dir.join("run");
        let child = coordinator_cmd(&path, &out)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let csv = out.join("timeseries.csv");
        let began = std::time::Instant::now();
        while std::fs::read_to_string(&csv)
            .map(|t| t.lines().count())
            .unwrap_or(0)
            < 20
        {
            assert!(
                began.elapsed() < Duration::from_secs(120),
                "the run did not get going"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        let nodes = children_of(child.id());
        assert_eq!(nodes.len(), 3, "{nodes:?}");
        std::process::Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        let stopped = std::time::Instant::now();
        let result = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(code), "{stderr}");
        assert!(stopped.elapsed() < Duration::from_secs(5), "{stderr}");
        let summary: serde_json::Value =
            serde_json::from_str(&text(&out.join("summary.json"))).unwrap();
        assert_eq!(summary["run"]["completed"], false, "{summary}");
        let name = if signal == "-TERM" {
            "SIGTERM"
        } else {
            "SIGINT"
        };
        assert!(
            summary["run"]["stopped_by"]
                .as_str()
                .unwrap()
                .contains(name),
            "{summary}"
        );
        for figure in ["fig6-wheel-speeds.png", "fig7-cm-velocities.png"] {
            assert!(out.join(figure).exists(), "{figure} missing");
        }
        // The nodes were stopped, not orphaned.
        for (pid, _) in nodes {
            assert!(
                !Path::new(&format!("/proc/{pid}")).exists()
                    || std::fs::read_to_string(format!("/proc/{pid}/stat"))
                        .unwrap_or_default()
                        .contains(") Z"),
                "node {pid} outlived the coordinator"
            );
        }
        check_files_hold_completed_steps(&stderr, &csv);
    }
}

#[test]
fn binaries_answer_help_and_reject_bad_arguments() {
    let bin = binaries();
    for b in ["coordinator", "tractor-node", "hopper-node", "seeder-node"] {
        let out = std::process::Command::new(bin.join(b))
            .arg("--help")
            .output()
            .unwrap();
        assert!(out.status.success(), "{b} --help");
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("Usage"),
            "{b}"
        );
        let out = std::process::Command::new(bin.join(b))
            .arg("--bogus")
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{b} --bogus");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("Usage"),
            "{b}"
        );
    }
    // Values that parse but cannot be used: an error naming the option, never a panic.
    let scenario = scenario("straight");
    let scenario = scenario.to_str().unwrap();
    let cases: &[(&str, &[&str], &str)] = &[
        (
            "coordinator",
            &["run", scenario, "--step-timeout", "1e300"],
            "--step-timeout",
        ),
        (
            "coordinator",
            &["run", scenario, "--step-timeout", "1e19"],
            "--step-timeout",
        ),
        (
            "coordinator",
            &["run", scenario, "--node-timeout", "1e20"],
            "--node-timeout",
        ),
        (
            "coordinator",
            &["run", scenario, "--step-timeout", "NaN"],
            "--step-timeout",
        ),
        (
            "coordinator",
            &[
                "run",
                scenario,
                "--no-spawn",
                "--token-file",
                "/nonexistent",
            ],
            "/nonexistent",
        ),
        (
            "tractor-node",
            &["--connect", "tcp/127.0.0.1:1", "--wait", "1e300"],
            "--wait",
        ),
        (
            "hopper-node",
            &["--connect", "tcp/127.0.0.1:1", "--wait=-1"],
            "--wait",
        ),
        (
            "seeder-node",
            &[
                "--connect",
                "tcp/127.0.0.1:1",
                "--token-file",
                "/nonexistent",
            ],
            "/nonexistent",
        ),
    ];
    for (b, args, named) in cases {
        let out = std::process::Command::new(bin.join(b))
            .args(*args)
            .env_remove(net::claim::TOKEN_ENV)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{b} {args:?}: {err}");
        assert!(
            err.contains(named) && !err.contains("panicked"),
            "{b} {args:?}: {err}"
        );
    }
}

// ---- wire security (docs/security.md) -------------------------------------------------

/// `coordinator certs DIR --units 3` with the real binary.
fn make_certs(dir: &Path) {
    let out = std::process::Command::new(binaries().join("coordinator"))
        .arg("certs")
        .arg(dir)
        .args(["--units", "3"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "coordinator certs: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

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

/// A golden scenario (a few seconds simulated) copied into `dir`.
fn golden_scenario(dir: &Path) -> PathBuf {
    let path = dir.join("straight.toml");
    std::fs::copy(root().join("tests/golden/straight.toml"), &path).unwrap();
    path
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

/// A scratch folder for a secure test, a run's certificates in it and a golden
/// scenario: (folder, certificates, scenario).
fn secure_case(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = scratch(name);
    let certs = dir.join("certs");
    make_certs(&certs);
    let scenario = golden_scenario(&dir);
    (dir, certs, scenario)
}

const NODES: [&str; 3] = ["tractor-node", "hopper-node", "seeder-node"];

/// The secure coordinator in namespace side 0, waiting for nodes; returns its number in
/// the pair once it listens.
fn start_secure_coordinator(
    pair: &mut netns::Pair,
    scenario: &Path,
    out: &Path,
    identity: &Path,
    node_timeout: &str,
    dir: &Path,
) -> usize {
    let mut c = pair.command(0, &binaries().join("coordinator"));
    c.arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .arg("--secure")
        .arg(identity)
        .args([
            "--no-spawn",
            "--rerun",
            "off",
            "--node-timeout",
            node_timeout,
        ])
        .arg("--listen")
        .arg(format!("tls/{}:7447", netns::ADDRESSES[0]));
    adopt_listening_coordinator(pair, c, dir)
}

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

/// A node binary in namespace side 1 with the identity folder `identity`.
fn start_secure_node(pair: &mut netns::Pair, binary: &str, identity: &Path, dir: &Path) -> usize {
    let mut c = pair.command(1, &binaries().join(binary));
    c.arg("--secure")
        .arg(identity)
        .arg("--connect")
        .arg(format!("tls/{}:7447", netns::ADDRESSES[0]))
        .arg("--listen")
        .arg(format!("tls/{}:0", netns::ADDRESSES[1]))
        .args(["--wait", "60"]);
    pair.adopt(logged(c, &dir.join(binary)).spawn().unwrap())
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

#[test]
fn secure_run_across_two_network_namespaces_matches_the_reference() {
    let Some(mut pair) = namespaces() else {
        return;
    };
    let (dir, certs, scenario) = secure_case("netns-secure");
    let reference = reference_run(&scenario, dir.join("ref"));
    let out = dir.join("dist");
    let identity = certs.join("coordinator");
    let c = start_secure_coordinator(&mut pair, &scenario, &out, &identity, "60", &dir);
    let nodes: Vec<usize> = NODES
        .iter()
        .enumerate()
        .map(|(i, b)| start_secure_node(&mut pair, b, &certs.join(format!("unit-{i}")), &dir))
        .collect();
    let status = wait_exit(pair.child(c), Duration::from_secs(120), "the coordinator");
    assert!(status.success(), "coordinator: {status}\n{}", logs(&dir));
    for (n, name) in nodes.into_iter().zip(NODES) {
        let status = wait_exit(pair.child(n), Duration::from_secs(20), name);
        assert!(status.success(), "{name}: {status}\n{}", logs(&dir));
    }
    assert_same(&reference, &out);
    // Secure and not: the coordinator warned of nothing.
    assert!(!text(&dir.join("coordinator.err")).contains("not secured"));
}

#[test]
fn a_node_of_another_ca_cannot_join_across_network_namespaces() {
    let Some(mut pair) = namespaces() else {
        return;
    };
    let (dir, certs, scenario) = secure_case("netns-foreign");
    let foreign = dir.join("foreign");
    make_certs(&foreign);
    let identity = certs.join("coordinator");
    let out = dir.join("dist");
    let c = start_secure_coordinator(&mut pair, &scenario, &out, &identity, "5", &dir);
    // The tractor's identity comes from another run's CA; the others are this run's.
    let tractor = start_secure_node(&mut pair, NODES[0], &foreign.join("unit-0"), &dir);
    for (i, b) in NODES.iter().enumerate().skip(1) {
        start_secure_node(&mut pair, b, &certs.join(format!("unit-{i}")), &dir);
    }
    let status = wait_exit(pair.child(c), Duration::from_secs(60), "the coordinator");
    assert!(!status.success());
    let err = text(&dir.join("coordinator.err"));
    assert!(
        err.contains("no node appeared within 5 s for unit 0 (tractor, a tractor-node)")
            && !err.contains("unit 1"),
        "{}",
        logs(&dir)
    );
    let status = wait_exit(pair.child(tractor), Duration::from_secs(30), "the tractor");
    assert!(!status.success(), "the foreign tractor-node: {status}");
}

#[test]
fn secure_local_run_matches_the_reference() {
    let (dir, certs, scenario) = secure_case("secure-local");
    let reference = reference_run(&scenario, dir.join("ref"));
    // The coordinator starts the nodes with the unit folders beside its own.
    let out = dir.join("dist");
    let status = coordinator_cmd(&scenario, &out)
        .arg("--secure")
        .arg(certs.join("coordinator"))
        .args(["--rerun", "off"])
        .status()
        .unwrap();
    assert!(status.success(), "coordinator exited with {status}");
    assert_same(&reference, &out);
    // A unit's identity is not the coordinator's.
    let out = coordinator_cmd(&scenario, &dir.join("wrong"))
        .arg("--secure")
        .arg(certs.join("unit-0"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not the coordinator's"));
}

#[test]
fn an_open_no_spawn_run_warns_and_a_secure_one_does_not() {
    let (dir, certs, scenario) = secure_case("warning");
    for (secure, listen) in [(false, "tcp/127.0.0.1:0"), (true, "tls/127.0.0.1:0")] {
        let mut c = coordinator_cmd(&scenario, &dir.join("run"));
        c.args(["--no-spawn", "--node-timeout", "0.5", "--listen", listen]);
        if secure {
            c.arg("--secure").arg(certs.join("coordinator"));
        }
        let out = c.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains("no node appeared"),
            "{err}"
        );
        assert_eq!(
            err.contains("anyone who can reach its listening port can join the run"),
            !secure,
            "{err}"
        );
    }
}

/// An open run across the two namespaces (coordinator on side 0, nodes on side 1) with
/// the given lease, and an outage of the link of `outage` once it is going. Returns the
/// output folder, the coordinator's status, and how long after the link went down the
/// coordinator and the last node exited.
fn run_through_outage(
    pair: &mut netns::Pair,
    scenario: &Path,
    dir: &Path,
    lease: &str,
    outage: Duration,
) -> (PathBuf, std::process::ExitStatus, Duration, Duration) {
    std::fs::create_dir_all(dir).unwrap();
    let out = dir.join("run");
    let mut c = pair.command(0, &binaries().join("coordinator"));
    c.arg("run").arg(scenario).arg("--out").arg(&out);
    c.args([
        "--no-spawn",
        "--rerun",
        "off",
        "--lease",
        lease,
        "--step-timeout",
        "10",
    ]);
    c.arg("--listen")
        .arg(format!("tcp/{}:7447", netns::ADDRESSES[0]));
    let log = dir.join("coordinator");
    let coordinator = pair.adopt(logged(c, &log).spawn().unwrap());
    assert!(
        wait_for_text(
            &log.with_extension("out"),
            "waiting up to",
            Duration::from_secs(30)
        ),
        "{}",
        logs(dir)
    );
    let nodes: Vec<usize> = NODES
        .iter()
        .map(|b| {
            let mut c = pair.command(1, &binaries().join(b));
            c.arg("--connect")
                .arg(format!("tcp/{}:7447", netns::ADDRESSES[0]));
            c.arg("--listen")
                .arg(format!("tcp/{}:0", netns::ADDRESSES[1]));
            c.args(["--lease", lease]);
            pair.adopt(logged(c, &dir.join(b)).spawn().unwrap())
        })
        .collect();
    let csv = out.join("timeseries.csv");
    let began = std::time::Instant::now();
    while std::fs::read_to_string(&csv)
        .map(|t| t.lines().count())
        .unwrap_or(0)
        < 30
    {
        assert!(
            began.elapsed() < Duration::from_secs(60),
            "no rows\n{}",
            logs(dir)
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    pair.set_link(1, false).unwrap();
    let down = std::time::Instant::now();
    // Watch the coordinator while the link is down: when it exits is what counts.
    let mut exited = None;
    while down.elapsed() < outage {
        if exited.is_none() {
            if let Ok(Some(status)) = pair.child(coordinator).try_wait() {
                exited = Some((status, down.elapsed()));
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    pair.set_link(1, true).unwrap();
    let (status, coordinator_exit) = match exited {
        Some(e) => e,
        None => {
            let status = wait_exit(
                pair.child(coordinator),
                Duration::from_secs(120),
                "the coordinator",
            );
            (status, down.elapsed())
        }
    };
    for n in nodes {
        wait_exit(pair.child(n), Duration::from_secs(30), "a node");
    }
    (out, status, coordinator_exit, down.elapsed())
}

#[test]
fn outages_shorter_than_the_lease_are_survived_and_longer_ones_detected_within_it() {
    let Some(mut pair) = namespaces() else {
        return;
    };
    let dir = scratch("outage");
    let scenario = shortened("harmonic-steer", 10.0, &dir);
    let reference = reference_run(&scenario, dir.join("ref"));
    // A 0.6 s outage under a 2 s lease: the transport retransmits, the run goes on and
    // its numbers are those of an undisturbed run.
    let short = dir.join("short");
    let (out, status, _, _) = run_through_outage(
        &mut pair,
        &scenario,
        &short,
        "2",
        Duration::from_millis(600),
    );
    assert!(status.success(), "{status}\n{}", logs(&short));
    assert_same(&reference, &out);
    // A 4 s outage under a 1 s lease: noticed within the lease, confirmed by two
    // liveliness queries 0.5 s apart (about 1.1 s), and everyone exits within a second
    // of that; the bound leaves room for a loaded machine and still lies before the link
    // comes back.
    let long = dir.join("long");
    let (_, status, coordinator, last) =
        run_through_outage(&mut pair, &scenario, &long, "1", Duration::from_secs(4));
    let err = text(&long.join("coordinator.err"));
    assert!(!status.success(), "{}", logs(&long));
    assert!(
        err.contains("went away") || err.contains("frozen or unreachable"),
        "{err}"
    );
    assert!(
        coordinator < Duration::from_millis(3800),
        "the coordinator took {coordinator:?}\n{err}"
    );
    // Nodes notice the coordinator gone within their lease too; the link came back
    // after 4 s, so each exited before it or just after.
    assert!(
        last < Duration::from_secs(6),
        "the last node exited after {last:?}\n{}",
        logs(&long)
    );
}
