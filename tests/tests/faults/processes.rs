//! The real binaries as a user starts them: their results against the reference, a node
//! killed or frozen and a signal to the coordinator, each named and nothing computed lost,
//! and their answers to --help and to bad arguments.

use super::*;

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

/// Wait until `csv` holds `lines` lines (header included), for at most 120 s.
fn wait_for_rows(csv: &Path, lines: usize) {
    let began = std::time::Instant::now();
    while std::fs::read_to_string(csv).map_or(0, |t| t.lines().count()) < lines {
        assert!(
            began.elapsed() < Duration::from_secs(120),
            "the run did not get going"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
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
        wait_for_rows(&csv, 20);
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

/// Issue #26 item 4: a spawned run never outlives its coordinator, however it ends.
/// SIGKILL leaves it no time to stop its nodes: the kernel ends them
/// (`PR_SET_PDEATHSIG`), within a second. Before, they ran on until their own deadlines.
#[test]
fn nodes_die_with_a_killed_coordinator() {
    let dir = scratch("sigkill");
    let path = shortened("harmonic-steer", 60.0, &dir);
    let out = dir.join("run");
    let mut child = coordinator_cmd(&path, &out)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let csv = out.join("timeseries.csv");
    wait_for_rows(&csv, 20);
    let nodes = children_of(child.id());
    assert_eq!(nodes.len(), 3, "{nodes:?}");
    child.kill().unwrap();
    child.wait().unwrap();
    let killed = std::time::Instant::now();
    let alive = |pid: u32| {
        std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .is_ok_and(|stat| !stat.contains(") Z") && !stat.contains(") X"))
    };
    while nodes.iter().any(|&(pid, _)| alive(pid)) {
        assert!(
            killed.elapsed() < Duration::from_secs(1),
            "nodes outlived the killed coordinator: {:?}",
            nodes
                .iter()
                .filter(|&&(pid, _)| alive(pid))
                .collect::<Vec<_>>()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Issue #26 item 4: zenoh's low-latency transport can block for good in the mesh of a
/// long train, so a spawned run of 9 units or more does not use it by default and refuses
/// it when asked, at once and by name; 21 units without it start and run.
#[test]
fn long_trains_run_without_the_low_latency_transport() {
    let dir = scratch("long-train");
    let base = text(&shortened("harmonic-steer", 0.2, &dir));
    let mut long = base.replacen(
        "tool_height = 0.0 }\n",
        "tool_height = 0.0 }\nrear_hitch_behind_axle = 1.0\nrear_hitch_height = 0.6\n",
        1,
    );
    for k in 2..20 {
        long.push_str(&format!(
            "\n[[unit]]\nname = \"seeder{k}\"\npreset = \"jd-1840\"\n"
        ));
        if k < 19 {
            long.push_str("rear_hitch_behind_axle = 1.0\nrear_hitch_height = 0.6\n");
        }
    }
    let path = dir.join("long.toml");
    std::fs::write(&path, long).unwrap();
    let began = std::time::Instant::now();
    let out = coordinator_cmd(&path, &dir.join("asked"))
        .args([
            "--max-units",
            "21",
            "--lowlatency",
            "true",
            "--rerun",
            "off",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("at most 8 units") && err.contains("21"),
        "{err}"
    );
    assert!(
        began.elapsed() < Duration::from_secs(10),
        "{:?}",
        began.elapsed()
    );
    let out = coordinator_cmd(&path, &dir.join("run"))
        .args(["--max-units", "21", "--rerun", "off"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows = text(&dir.join("run").join("timeseries.csv"))
        .lines()
        .count();
    assert!(rows > 1, "{rows} lines");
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
