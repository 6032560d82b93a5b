//! End-to-end runs: scenario file in, output files out.

use agritrain_tests::*;
use coordinator::{output, scenario::Scenario, RunOptions};

#[test]
fn in_process_run_writes_complete_outputs() {
    let dir = scratch("in-process");
    let path = scenario("harmonic-steer");
    let out = coordinator::run(&RunOptions {
        scenario: path.clone(),
        out: Some(dir.join("run")),
        in_process: true,
        quiet: true,
        distributed: Default::default(),
        rerun: coordinator::viewer::RerunTarget::Off,
    })
    .unwrap();
    let s = Scenario::load(&path).unwrap();
    let (header, rows) = read_csv(&out.dir.join("timeseries.csv"));
    assert_eq!(header, output::columns(&s));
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
    let err = coordinator::run(&RunOptions {
        scenario: path.clone(),
        out: Some(dir.join("run")),
        in_process: true,
        quiet: true,
        distributed: Default::default(),
        rerun: coordinator::viewer::RerunTarget::Off,
    })
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("bad.toml") && err.contains("seeder") && err.contains("mass"),
        "{err}"
    );
    assert!(!dir.join("run").exists());
}
