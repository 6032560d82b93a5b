//! Continuing distributed runs with the real binaries: `coordinator resume` after the
//! coordinator was killed (SIGKILL: no chance to write anything at the fault), in either
//! mode, and `--restart-nodes` after a node was killed. Each finished CSV must equal the
//! in-process run's byte for byte.

use super::{assert_same, children_of, coordinator_cmd, run_in_process};
use agritrain_tests::*;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A 20 s harmonic scenario with a checkpoint every 300 steps (2000 steps in all).
fn scenario_with_checkpoints(dir: &Path) -> PathBuf {
    let path = shortened("harmonic-steer", 20.0, dir);
    let text = text(&path).replacen("[run]\n", "[run]\ncheckpoint_every = 300\n", 1);
    assert!(text.contains("checkpoint_every = 300"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Wait until the run's CSV has `rows` lines; the run must not end before.
fn wait_for_rows(child: &mut Child, csv: &Path, rows: usize) {
    let began = Instant::now();
    while std::fs::read_to_string(csv).map_or(0, |t| t.lines().count()) < rows {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before {rows} rows");
        }
        assert!(
            began.elapsed() < Duration::from_secs(120),
            "the run did not get going"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&text(&dir.join("summary.json"))).unwrap()
}

/// Run `coordinator` with these arguments; it must succeed within `limit`.
fn coordinator(args: &[&str], limit: Duration) -> String {
    let bin = binaries();
    let mut child = Command::new(bin.join("coordinator"))
        .args(args)
        .env("AGRITRAIN_BIN_DIR", &bin)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let began = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if began.elapsed() > limit {
            let _ = child.kill();
            panic!("coordinator {args:?} did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "coordinator {args:?}: {stderr}");
    stderr
}

#[test]
fn a_run_resumes_after_its_coordinator_is_killed_in_either_mode() {
    let dir = scratch("resume-killed");
    let path = scenario_with_checkpoints(&dir);
    let reference = run_in_process(&path, dir.join("reference"));
    let out = dir.join("run");
    let mut child = coordinator_cmd(&path, &out)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Past the second checkpoint (step 600 = row 120), and some rows beyond it that the
    // resumed run must write again.
    wait_for_rows(&mut child, &out.join("timeseries.csv"), 160);
    Command::new("kill")
        .args(["-9", &child.id().to_string()])
        .status()
        .unwrap();
    child.wait().unwrap();
    let ck = coordinator::Checkpoint::read(&out).unwrap();
    assert!(ck.planner.steps >= 600, "{:?}", ck.planner);
    assert!(
        (std::fs::metadata(out.join("timeseries.csv")).unwrap().len())
            > run::sinks::csv::CsvPart::decode(ck.part(run::sinks::CSV).unwrap())
                .unwrap()
                .bytes,
        "the killed run had written rows past its checkpoint"
    );
    let copy = dir.join("copy");
    std::fs::create_dir_all(&copy).unwrap();
    for f in ["checkpoint.bin", "scenario.toml", "timeseries.csv"] {
        std::fs::copy(out.join(f), copy.join(f)).unwrap();
    }
    let limit = Duration::from_secs(120);
    coordinator(&["resume", out.to_str().unwrap(), "--quiet"], limit);
    assert_same(&reference, &out);
    coordinator(
        &["resume", copy.to_str().unwrap(), "--quiet", "--in-process"],
        limit,
    );
    assert_same(&reference, &copy);
    for d in [&out, &copy] {
        let s = summary(d);
        assert_eq!(s["run"]["completed"], true, "{s}");
        assert_eq!(s["run"]["resumes"], 1, "{s}");
    }
    // The recording goes on in a file of its own beside the first.
    assert!(out.join("recording.rrd").exists() && out.join("recording.1.rrd").exists());
}

#[test]
fn a_killed_node_is_restarted_and_the_run_completes_unchanged() {
    let dir = scratch("restart-node");
    let path = scenario_with_checkpoints(&dir);
    killed_node_restarts(&dir, &path, 300);
}

/// Kill the hopper's node of a run of `path` (checkpoints every `every` steps) after 140
/// rows; with `--restart-nodes 1` the run must complete equal to the in-process run.
pub(super) fn killed_node_restarts(dir: &Path, path: &Path, every: u64) {
    let reference = run_in_process(path, dir.join("reference"));
    let out = dir.join("run");
    let mut child = coordinator_cmd(path, &out)
        .args(["--restart-nodes", "1", "--rerun", "off"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_rows(&mut child, &out.join("timeseries.csv"), 140);
    let hopper = children_of(child.id())
        .into_iter()
        .find(|(_, c)| c.contains("hopper-node"))
        .expect("hopper-node running");
    Command::new("kill")
        .args(["-9", &hopper.0.to_string()])
        .status()
        .unwrap();
    let began = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(
            began.elapsed() < Duration::from_secs(120),
            "the restarted run did not finish"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let result = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "{stderr}");
    assert!(
        stderr.contains("hopper") && stderr.contains("restarting the train from the checkpoint"),
        "{stderr}"
    );
    assert_same(&reference, &out);
    let s = summary(&out);
    let restarts = s["run"]["restarts"].as_array().unwrap();
    assert_eq!(restarts.len(), 1, "{s}");
    assert!(
        restarts[0]["reason"].as_str().unwrap().contains("hopper"),
        "{s}"
    );
    let (failed, from) = (
        restarts[0]["failed_at_step"].as_u64().unwrap(),
        restarts[0]["resumed_from_step"].as_u64().unwrap(),
    );
    assert!(from <= failed && from % every == 0, "{s}");
}

#[test]
fn restarts_are_refused_where_nodes_cannot_be_restarted() {
    let bin = binaries();
    let path = scenario("straight");
    for extra in ["--no-spawn", "--in-process"] {
        let out = Command::new(bin.join("coordinator"))
            .arg("run")
            .arg(&path)
            .args(["--restart-nodes", "2", extra])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("--restart-nodes") && stderr.contains(extra),
            "{stderr}"
        );
    }
}

/// A message lost on its way (each node drops one of its own sends, `LOSE_ENV`): after
/// `net::RESEND` without an answer the senders send their last messages again, and the
/// run goes on to the reference's bytes.
#[test]
fn a_lost_message_is_sent_again_and_changes_nothing() {
    let dir = scratch("lost-message");
    let path = shortened("harmonic-steer", 3.0, &dir);
    let reference = run_in_process(&path, dir.join("reference"));
    let out = dir.join("run");
    let began = Instant::now();
    let result = coordinator_cmd(&path, &out)
        .args(["--rerun", "off"])
        .env(node::runtime::LOSE_ENV, "120")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "{stderr}");
    assert_same(&reference, &out);
    let logs: String = ["tractor", "hopper", "seeder"]
        .iter()
        .map(|u| std::fs::read_to_string(out.join(format!("nodes/{u}.log"))).unwrap_or_default())
        .collect();
    assert!(logs.contains("sending its last messages again"), "{logs}");
    // Each loss costs about one RESEND, not a deadline.
    assert!(
        began.elapsed() < Duration::from_secs(60),
        "{:?}",
        began.elapsed()
    );
}
