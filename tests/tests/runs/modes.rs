//! `coordinator modes`: an analysis writes modes.csv (the library's modes, row for row),
//! critical_speeds.json, the figures and a recording the rerun CLI reads; a folder that
//! holds one is refused without --force; what the analysis cannot take is named.

use agritrain_tests::*;
use modes::{About, ModesOptions};
use std::path::PathBuf;
use std::process::Command;

fn options(scenario: PathBuf, out: PathBuf, speeds: Vec<f64>) -> ModesOptions {
    ModesOptions {
        scenario,
        out: Some(out),
        speeds: Some(speeds),
        quiet: true,
        ..ModesOptions::default()
    }
}

#[test]
fn an_analysis_writes_its_modes_critical_speeds_figures_and_recording() {
    let dir = scratch("modes-files");
    let speeds = vec![1.0, 2.0, 3.0];
    let opts = options(
        scenario("modes-harmonic-train"),
        dir.clone(),
        speeds.clone(),
    );
    let outcome = modes::modes(&opts).unwrap();
    // modes.csv: the library call's modes, every number to the bit.
    let sc = coordinator::Scenario::load(&opts.scenario).unwrap();
    let lib = modes::analyse(&sc, &speeds, About::Straight, modes::TOLERANCE).unwrap();
    let csv = text(&dir.join("modes.csv"));
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "speed,mode,name,frequency_hz,natural_hz,damping_ratio,real,imag,unit,dof,neutral"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let want: Vec<_> = (lib.analyses.iter())
        .flat_map(|a| a.modes.iter().map(move |m| (a.speed, m)))
        .collect();
    assert_eq!(rows.len(), want.len());
    assert!(rows.len() >= 3 * 10, "{} rows", rows.len());
    for (row, (speed, m)) in rows.iter().zip(&want) {
        let n = |k: usize| row[k].parse::<f64>().unwrap();
        assert_eq!(n(0), *speed);
        assert_eq!(row[2], format!("\"{}\"", m.name));
        assert_eq!(
            [n(3), n(5), n(6), n(7)],
            [m.frequency, m.damping, m.re, m.im]
        );
    }
    assert_eq!(outcome.sweep.analyses.len(), 3);
    // The paper's train is stable at these speeds: no critical speed, none skipped.
    let json: serde_json::Value =
        serde_json::from_str(&text(&dir.join("critical_speeds.json"))).unwrap();
    assert_eq!(json["tolerance"], modes::TOLERANCE);
    assert_eq!(json["critical_speeds"].as_array().unwrap().len(), 0);
    assert_eq!(json["skipped"].as_array().unwrap().len(), 0);
    for f in ["figures/root_locus.png", "figures/damping_ratio.png"] {
        let bytes = std::fs::read(dir.join(f)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000, "{f}");
    }
    match Command::new("rerun").arg("--version").output() {
        Ok(o) if o.status.success() => {
            let out = Command::new("rerun")
                .args(["rrd", "verify"])
                .arg(dir.join("modes.rrd"))
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        _ => eprintln!("no rerun CLI on PATH: modes.rrd not verified"),
    }
    // Again into the same folder: refused, then replaced with --force.
    let e = modes::modes(&opts).unwrap_err().to_string();
    assert!(
        e.contains("holds an analysis already") && e.contains("--force"),
        "{e}"
    );
    modes::modes(&ModesOptions {
        force: true,
        ..opts
    })
    .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_tail_heavy_hopper_has_its_critical_speed_and_the_drive_s_limit_is_named() {
    let dir = scratch("modes-sway");
    let speeds: Vec<f64> = (0..=16).map(|k| 4.0 + 0.5 * k as f64).collect();
    let outcome = modes::modes(&options(
        scenario("modes-trailer-sway"),
        dir.clone(),
        speeds,
    ))
    .unwrap();
    let c = &outcome.sweep.critical;
    assert_eq!(c.len(), 1, "{c:?}");
    assert!(c[0].onset && c[0].speed > 6.0 && c[0].speed < 8.0, "{c:?}");
    assert_eq!(c[0].mode, "yaw of hopper");
    assert!(c[0].tolerance <= modes::TOLERANCE);
    // 11.5 and 12 m/s are beyond the 8345R's power: skipped, the speed it holds named.
    let skipped = &outcome.sweep.skipped;
    assert_eq!(
        skipped.iter().map(|s| s.speed).collect::<Vec<_>>(),
        [11.5, 12.0]
    );
    assert!(
        skipped[0].reason.contains("the drive is at its limit"),
        "{skipped:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// About the steady turn at the scenario's constant steering: every mode moves (the
/// relative headings leave no neutral one), and each speed's turn has its yaw rate.
#[test]
fn a_turn_is_analysed_at_the_scenario_s_steering() {
    let dir = scratch("modes-turn");
    let opts = ModesOptions {
        about: About::Turn,
        ..options(scenario("constant-steer"), dir.clone(), vec![2.0, 3.0])
    };
    let outcome = modes::modes(&opts).unwrap();
    for a in &outcome.sweep.analyses {
        assert!(a.steady.yaw_rate > 0.0, "{} m/s", a.speed);
        assert!(
            a.modes.iter().all(|m| !m.neutral && m.re < 0.0),
            "{} m/s",
            a.speed
        );
    }
    assert!(text(&dir.join("modes.csv")).lines().count() > 20);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn what_the_analysis_cannot_take_is_named() {
    let dir = scratch("modes-refused");
    let cases = [
        (
            scenario("harmonic-steer"),
            About::Turn,
            1e-3,
            "needs the leader's steering constant",
        ),
        (
            scenario("modes-harmonic-train"),
            About::Straight,
            0.0,
            "tolerance",
        ),
        (
            scenario("rough-field"),
            About::Straight,
            1e-3,
            "level ground",
        ),
    ];
    for (path, about, tolerance, says) in cases {
        let opts = ModesOptions {
            about,
            tolerance,
            ..options(path, dir.join("out"), vec![2.0])
        };
        let e = format!("{:#}", modes::modes(&opts).unwrap_err());
        assert!(e.contains(says), "{says}: {e}");
    }
    // A run's folder is not an analysis's, --force or not.
    let held = dir.join("a-run");
    std::fs::create_dir_all(&held).unwrap();
    std::fs::write(held.join("timeseries.csv"), "t\n").unwrap();
    let opts = ModesOptions {
        force: true,
        ..options(scenario("modes-harmonic-train"), held.clone(), vec![2.0])
    };
    let e = format!("{:#}", modes::modes(&opts).unwrap_err());
    assert!(e.contains("holds a run (timeseries.csv)"), "{e}");
    assert_eq!(text(&held.join("timeseries.csv")), "t\n");
    // Through the command line: a bad --speeds exits 2 naming it, before any work.
    let out = Command::new(binaries().join("coordinator"))
        .args(["modes", "--speeds", "3:1:1"])
        .arg(scenario("modes-harmonic-train"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("TO (1) is below FROM (3)"));
    let _ = std::fs::remove_dir_all(&dir);
}
