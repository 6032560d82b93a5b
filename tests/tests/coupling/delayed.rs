//! Both couplings across a delayed link between two hosts: network namespaces A and B
//! joined by a veth pair, the coordinator, the tractor and the seeder on A, the hopper on
//! B, so that every hitch message of the chain and the hopper's control messages cross
//! the link. This kernel has no `netem` qdisc, so the delay comes from TCP relays on A
//! ([`agritrain_tests::relay`], 0.25 ms each way): the processes on A listen on A's
//! loopback, which B cannot reach, the relays on A's link address forward to them, and
//! the hopper connects to the relays and listens on B's loopback, which A cannot reach.
//! So no direct link can form past the relays (a gossiped locator leads nowhere). Each run must equal the in-process run of its coupling byte for
//! byte, and the exact run must have paid the delay on every crossing it made.

use super::{assert_same, logged, logs, namespaces, wait_exit};
use agritrain_tests::relay::Relay;
use agritrain_tests::*;
use std::net::SocketAddr;
use std::path::Path;
use std::time::{Duration, Instant};

/// One-way delay of the link.
const DELAY: Duration = Duration::from_micros(250);

/// Ports on A's loopback: coordinator, tractor, seeder; their relays on A's link address
/// use the same numbers + 10000.
const PORTS: [u16; 3] = [7447, 7448, 7449];

/// Run `scenario` across the delayed link; returns the coordinator's wall time.
fn delayed_run(scenario: &Path, out: &Path, dir: &Path) -> Option<Duration> {
    let mut pair = namespaces()?;
    let a = netns::ADDRESSES[0];
    let _relays: Vec<Relay> = PORTS
        .iter()
        .map(|&p| {
            let listen: SocketAddr = format!("{a}:{}", p + 10000).parse().unwrap();
            let target: SocketAddr = format!("127.0.0.1:{p}").parse().unwrap();
            Relay::start(Some(pair.name(0)), listen, target, DELAY).unwrap()
        })
        .collect();
    let token = dir.join("token");
    std::fs::write(&token, "5a".repeat(32)).unwrap();
    let bin = binaries();
    let mut c = pair.command(0, &bin.join("coordinator"));
    c.arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .args(["--no-spawn", "--rerun", "off", "--node-timeout", "60"])
        .arg("--token-file")
        .arg(&token)
        .arg("--listen")
        .arg(format!("tcp/127.0.0.1:{}", PORTS[0]));
    let began = Instant::now();
    let coordinator = super::adopt_listening_coordinator(&mut pair, c, dir);
    let node = |pair: &mut netns::Pair, side: usize, binary: &str, args: Vec<String>| {
        let mut c = pair.command(side, &bin.join(binary));
        c.args(&args)
            .arg("--token-file")
            .arg(&token)
            .args(["--wait", "60"]);
        pair.adopt(logged(c, &dir.join(binary)).spawn().unwrap())
    };
    let on_a = |port: u16| {
        vec![
            "--connect".into(),
            format!("tcp/127.0.0.1:{}", PORTS[0]),
            "--listen".into(),
            format!("tcp/127.0.0.1:{port}"),
        ]
    };
    let mut via_relays: Vec<String> = PORTS
        .iter()
        .flat_map(|p| ["--connect".into(), format!("tcp/{a}:{}", p + 10000)])
        .collect();
    via_relays.extend(["--listen".into(), "tcp/127.0.0.1:0".into()]);
    let nodes = [
        (
            "tractor-node",
            node(&mut pair, 0, "tractor-node", on_a(PORTS[1])),
        ),
        (
            "seeder-node",
            node(&mut pair, 0, "seeder-node", on_a(PORTS[2])),
        ),
        ("hopper-node", node(&mut pair, 1, "hopper-node", via_relays)),
    ];
    let status = wait_exit(
        pair.child(coordinator),
        Duration::from_secs(300),
        "the coordinator",
    );
    let wall = began.elapsed();
    assert!(status.success(), "coordinator: {status}\n{}", logs(dir));
    for (name, n) in nodes {
        let status = wait_exit(pair.child(n), Duration::from_secs(20), name);
        assert!(status.success(), "{name}: {status}\n{}", logs(dir));
    }
    Some(wall)
}

#[test]
fn both_couplings_across_a_delayed_link_match_their_reference() {
    let dir = scratch("delayed");
    let duration = 4.0;
    let exact = shortened("harmonic-steer", duration, &dir);
    let macro_path = dir.join("macro.toml");
    let text = text(&exact).replacen(
        "[run]\n",
        "[run]\ncoupling = \"macro\"\nmacro_step = 0.05\n",
        1,
    );
    std::fs::write(&macro_path, text).unwrap();
    let mut walls = Vec::new();
    for (name, path) in [("exact", &exact), ("macro", &macro_path)] {
        let case = dir.join(name);
        std::fs::create_dir_all(&case).unwrap();
        let reference = super::run_in_process(path, case.join("ref"));
        let Some(wall) = delayed_run(path, &case.join("dist"), &case) else {
            return;
        };
        assert_same(&reference, &case.join("dist"));
        println!(
            "{name} coupling across the delayed link: {:.2} s for {duration} s ({:.1}× real time)",
            wall.as_secs_f64(),
            duration / wall.as_secs_f64()
        );
        walls.push(wall);
    }
    // The delay is on the path: an exact RK4 step crosses the link at least 16 times
    // (tractor → hopper → seeder and back, in each of 4 stages), 400 steps.
    let floor = DELAY * 16 * 400;
    assert!(walls[0] > floor, "exact run {:?} under {floor:?}", walls[0]);
}
