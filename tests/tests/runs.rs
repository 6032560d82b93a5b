//! End-to-end runs: scenario file in, output files out.

// In a folder of its own: a file directly in tests/ would be a test binary of its own.
#[path = "bad_input/table.rs"]
mod bad_input;

use agritrain_tests::*;
use coordinator::{Columns, RerunTarget, RunConfig, RunOptions, Scenario};
use std::path::PathBuf;

/// Resuming the summary and the figures from their accumulators' state (one test binary
/// for all runs of the coordinator's library: each links a large executable).
#[path = "runs/resume.rs"]
mod resume;

/// Checkpoints, `resume` and their refusals, in process.
#[path = "runs/checkpoints.rs"]
mod checkpoints;

/// Sweeps of a base scenario.
#[path = "runs/sweeps.rs"]
mod sweeps;

/// `coordinator modes`: the files of an analysis, its refusals.
#[path = "runs/modes.rs"]
mod modes;

/// Pacing, live input and its faults, in process.
#[path = "runs/live.rs"]
mod live;

/// A quiet in-process run of a scenario file into `out`, without a recording.
fn in_process(scenario: PathBuf, out: PathBuf) -> RunOptions {
    RunOptions {
        scenario,
        out: Some(out),
        force: false,
        config: RunConfig {
            in_process: true,
            quiet: true,
            rerun: RerunTarget::Off,
            ..Default::default()
        },
        set_run: Vec::new(),
    }
}

#[test]
fn in_process_run_writes_complete_outputs() {
    let dir = scratch("in-process");
    let path = scenario("harmonic-steer");
    let out = coordinator::run(&in_process(path.clone(), dir.join("run"))).unwrap();
    let s = Scenario::load(&path).unwrap();
    let (header, rows) = read_csv(&out.dir.join("timeseries.csv"));
    assert_eq!(header, Columns::new(&s).names());
    // 60 s every 0.05 s, both ends included.
    assert_eq!(rows.len(), 1201);
    assert!(rows
        .iter()
        .all(|r| r.len() == header.len() && r.iter().all(|v| v.is_finite())));
    assert_eq!(rows.last().unwrap()[0], 60.0);
    let balance = header.iter().position(|h| h == "energy.balance").unwrap();
    let kinetic = header.iter().position(|h| h == "energy.kinetic").unwrap();
    // The energy audit closes to the integration error (RK4, 10 ms, lift-off at the
    // start-up drop): well below 1e-4 of the kinetic energy.
    let k0 = rows[0][kinetic];
    assert!(rows.iter().all(|r| r[balance].abs() < 1e-4 * k0));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.dir.join("summary.json")).unwrap())
            .unwrap();
    let units = summary["units"].as_array().unwrap();
    assert_eq!(units.len(), 3);
    assert_eq!(units[0]["vy"]["paper_peak_to_peak"], 1.156);
    let period = units[0]["wheels"]["wheel21_rpm"]["period"]
        .as_f64()
        .unwrap();
    assert!(
        (period - 4.0 * std::f64::consts::PI).abs() < 0.25,
        "{period}"
    );
    assert!(
        std::fs::read_to_string(out.dir.join("scenario.toml")).unwrap()
            == std::fs::read_to_string(&path).unwrap()
    );
}

#[test]
fn bad_scenario_is_rejected_before_anything_runs() {
    let dir = scratch("bad");
    let text = std::fs::read_to_string(scenario("straight"))
        .unwrap()
        .replace("mass = 9000.0", "mass = -9000.0");
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let err = coordinator::run(&in_process(path.clone(), dir.join("run")))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("bad.toml") && err.contains("seeder") && err.contains("mass"),
        "{err}"
    );
    assert!(!dir.join("run").exists());
}

/// Regression guard: short runs of every shipped scenario kind (and an adaptive and a
/// five-unit train) reproduce the committed `tests/golden/*.csv` byte for byte. Only a
/// deliberate physics change may update them: `AGRITRAIN_BLESS=1 cargo test golden`,
/// in a commit of its own that says why.
#[test]
fn golden_outputs_are_byte_identical() {
    let golden = root().join("tests/golden");
    let bless = std::env::var_os("AGRITRAIN_BLESS").is_some();
    let dir = scratch("golden");
    let mut names: Vec<String> = std::fs::read_dir(&golden)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml").then(|| p.file_stem().unwrap().to_string_lossy().into())
        })
        .collect();
    names.sort();
    assert_eq!(names.len(), 5, "golden scenarios: {names:?}");
    let mut failures = Vec::new();
    for name in &names {
        let s = Scenario::load(&golden.join(format!("{name}.toml"))).unwrap();
        let out = dir.join(name);
        std::fs::create_dir_all(&out).unwrap();
        let mut engine = coordinator::InProcess::new(&s).unwrap();
        coordinator::run_with(&s, &out, &mut engine, coordinator::RunSetup::quiet()).unwrap();
        let got = out.join("timeseries.csv");
        let want = golden.join(format!("{name}.csv"));
        if bless {
            std::fs::copy(&got, &want).unwrap();
            continue;
        }
        if text(&got) != text(&want) {
            failures.push(format!(
                "{name}: timeseries.csv differs from {} (max difference {:e} of a column's range)",
                want.display(),
                max_relative_difference(&got, &want)
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
