//! The macro-step coupling (`[run] coupling = "macro"`) over the wire: each distributed
//! run equals the in-process run of the same mode byte for byte, with fixed and
//! adaptive sub-steps, five units, the real binaries with the command-line flags, and a
//! node killed and restarted from a checkpoint (which carries the coupling's memory).

use super::restart::killed_node_restarts;
use super::{assert_same, coordinator_cmd, run_distributed, run_in_process};
use agritrain_tests::*;
use std::path::{Path, PathBuf};

/// The harmonic scenario shortened to `duration`, in macro steps of 50 ms, with `extra`
/// lines in its `[run]` table.
fn macro_scenario(dir: &Path, duration: f64, extra: &str) -> PathBuf {
    let path = shortened("harmonic-steer", duration, dir);
    let text = text(&path).replacen(
        "[run]\n",
        &format!("[run]\ncoupling = \"macro\"\nmacro_step = 0.05\n{extra}"),
        1,
    );
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn macro_distributed_equals_single_process() {
    let dir = scratch("macro");
    let cases = [
        ("rk4", ""),
        (
            "dopri5",
            "integrator = \"dopri5\"\nrtol = 1e-7\natol = 1e-9\n",
        ),
        ("hold", "macro_load = \"hold\"\n"),
    ];
    for (name, extra) in cases {
        let case = dir.join(name);
        std::fs::create_dir_all(&case).unwrap();
        let mut text = text(&macro_scenario(&case, 3.0, ""));
        if extra.contains("integrator") {
            text = text.replace("integrator = \"rk4\"", "");
        }
        let text = text.replacen("[run]\n", &format!("[run]\n{extra}"), 1);
        let path = case.join("scenario.toml");
        std::fs::write(&path, text).unwrap();
        let a = run_in_process(&path, case.join("ref"));
        let b = run_distributed(&path, case.join("dist"));
        assert_same(&a, &b);
    }
}

#[test]
fn macro_five_unit_train_runs_distributed() {
    let dir = scratch("macro-five");
    let path = super::five_units(&dir);
    let text = text(&path).replacen(
        "[run]\n",
        "[run]\ncoupling = \"macro\"\nmacro_step = 0.05\n",
        1,
    );
    std::fs::write(&path, text).unwrap();
    let a = run_in_process(&path, dir.join("ref"));
    let b = run_distributed(&path, dir.join("dist"));
    assert_same(&a, &b);
}

/// `--coupling macro --macro-step H` on the real binaries: the run folder's
/// scenario.toml says what ran, and running that file in process gives the same bytes.
#[test]
fn real_binaries_take_the_coupling_from_the_command_line() {
    let dir = scratch("macro-binaries");
    let path = shortened("harmonic-steer", 3.0, &dir);
    let out = dir.join("dist");
    let status = coordinator_cmd(&path, &out)
        .args([
            "--coupling",
            "macro",
            "--macro-step",
            "0.05",
            "--rerun",
            "off",
        ])
        .status()
        .unwrap();
    assert!(status.success(), "coordinator exited with {status}");
    let ran = text(&out.join("scenario.toml"));
    assert!(
        ran.contains("coupling = \"macro\"") && ran.contains("macro_step = 0.05"),
        "{ran}"
    );
    let reference = run_in_process(&out.join("scenario.toml"), dir.join("ref"));
    assert_same(&reference, &out);
    // And it is not the exact coupling's run.
    let exact = run_in_process(&path, dir.join("exact"));
    assert_ne!(
        text(&exact.join("timeseries.csv")),
        text(&out.join("timeseries.csv"))
    );
}

/// A node killed mid-run is started again from the latest checkpoint (every 60 macro
/// steps), configured with the coupling's memory, and the run ends on the bytes of the
/// uninterrupted in-process run.
#[test]
fn macro_run_restarts_a_killed_node_unchanged() {
    let dir = scratch("macro-restart");
    let path = macro_scenario(&dir, 60.0, "checkpoint_every = 60\n");
    killed_node_restarts(&dir, &path, 60);
}

/// Garbage, another version's and a foreign run's messages on every key of a macro run
/// change nothing (as in the exact coupling).
#[test]
fn garbage_and_foreign_messages_change_no_macro_run() {
    let dir = scratch("macro-garbage");
    let path = macro_scenario(&dir, 2.0, "");
    super::jammed_run_changes_nothing(&path, &dir);
}
