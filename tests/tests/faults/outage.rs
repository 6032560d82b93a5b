//! Network outages of a running train: shorter than the lease survived, longer ones
//! detected within it.

use super::*;

/// How long after the link went down each party exited.
struct Exits {
    coordinator: Duration,
    /// The last node to exit.
    last: Duration,
    /// Each node beside the coordinator (on its side of the outage).
    beside: Vec<Duration>,
}

/// An open run across the two namespaces (coordinator on side 0, the nodes on side 1
/// but the first `beside` of them, which are on side 0 with it) with the given lease, and
/// an outage of the link of `outage` once it is going. Returns the output folder, the
/// coordinator's status, and when everyone exited.
fn run_through_outage(
    pair: &mut netns::Pair,
    scenario: &Path,
    dir: &Path,
    lease: &str,
    outage: Duration,
    beside: usize,
) -> (PathBuf, std::process::ExitStatus, Exits) {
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
        .enumerate()
        .map(|(i, b)| {
            let side = usize::from(i >= beside);
            let mut c = pair.command(side, &binaries().join(b));
            c.arg("--connect")
                .arg(format!("tcp/{}:7447", netns::ADDRESSES[0]));
            c.arg("--listen")
                .arg(format!("tcp/{}:0", netns::ADDRESSES[side]));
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
    // Watch the coordinator and the nodes beside it while the link is down: when they
    // exit is what counts.
    let mut exited = None;
    let mut beside_exits: Vec<Option<Duration>> = vec![None; beside];
    while down.elapsed() < outage {
        if exited.is_none() {
            if let Ok(Some(status)) = pair.child(coordinator).try_wait() {
                exited = Some((status, down.elapsed()));
            }
        }
        for (k, e) in beside_exits.iter_mut().enumerate() {
            if e.is_none() && matches!(pair.child(nodes[k]).try_wait(), Ok(Some(_))) {
                *e = Some(down.elapsed());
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
    for (k, &n) in nodes.iter().enumerate() {
        wait_exit(pair.child(n), Duration::from_secs(30), "a node");
        if k < beside && beside_exits[k].is_none() {
            beside_exits[k] = Some(down.elapsed());
        }
    }
    let exits = Exits {
        coordinator: coordinator_exit,
        last: down.elapsed(),
        beside: beside_exits.into_iter().flatten().collect(),
    };
    (out, status, exits)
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
    let (out, status, _) = run_through_outage(
        &mut pair,
        &scenario,
        &short,
        "2",
        Duration::from_millis(600),
        0,
    );
    assert!(status.success(), "{status}\n{}", logs(&short));
    assert_same(&reference, &out);
    // A 4 s outage under a 1 s lease: noticed within the lease, confirmed by two
    // liveliness queries 0.5 s apart (about 1.1 s), and everyone exits within a second
    // of that; the bound leaves room for a loaded machine and still lies before the link
    // comes back.
    let long = dir.join("long");
    let (_, status, exits) =
        run_through_outage(&mut pair, &scenario, &long, "1", Duration::from_secs(4), 0);
    let (coordinator, last) = (exits.coordinator, exits.last);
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

/// Issue #26 item 12: a partition that leaves the tractor beside the coordinator and the
/// trailers across. The coordinator names the lost units within the lease; the tractor,
/// which waits for the hopper, must exit right after the coordinator (its Stop, or its
/// token gone), not at its own 10 s neighbour deadline.
#[test]
fn nodes_beside_the_coordinator_exit_right_after_it() {
    let Some(mut pair) = namespaces() else {
        return;
    };
    let dir = scratch("partition");
    let scenario = shortened("harmonic-steer", 10.0, &dir);
    let run = dir.join("beside");
    let (_, status, exits) =
        run_through_outage(&mut pair, &scenario, &run, "1", Duration::from_secs(6), 1);
    assert!(!status.success(), "{}", logs(&run));
    assert!(
        exits.coordinator < Duration::from_millis(3800),
        "the coordinator took {:?}\n{}",
        exits.coordinator,
        logs(&run)
    );
    let tractor = exits.beside[0];
    // Within 1.5 s of the coordinator: its Stop goes out before it exits, and the token
    // it held goes with its session.
    assert!(
        tractor < exits.coordinator + Duration::from_millis(1500),
        "the tractor exited {tractor:?} after the link went down, the coordinator {:?}\n{}",
        exits.coordinator,
        logs(&run)
    );
}
