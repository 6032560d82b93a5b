//! `--secure` runs: across two network namespaces and on one machine, equal to the
//! reference; a node of another CA kept out; an open run without spawning warned about.

use super::*;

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

/// A golden scenario (a few seconds simulated) copied into `dir`.
fn golden_scenario(dir: &Path) -> PathBuf {
    let path = dir.join("straight.toml");
    std::fs::copy(root().join("tests/golden/straight.toml"), &path).unwrap();
    path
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
        let mut c = coordinator_cmd(&scenario, &dir.join(format!("run-{secure}")));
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
