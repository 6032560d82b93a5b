//! The shipped scenarios on real ground (issue #21), run in process: each loads, starts
//! standing on its ground and completes; on the plane scenarios the train follows the
//! plane, checked against the plane's own height.

use std::path::{Path, PathBuf};

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(format!("{name}.toml"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("agritrain-run-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The scenario at `name`, cut to `duration` seconds (the ground and train as shipped).
fn shortened(name: &str, duration: f64) -> scenario::Scenario {
    let mut s = scenario::Scenario::load(&scenario(name)).unwrap_or_else(|e| panic!("{e}"));
    s.schedule.duration = duration;
    s.steady_from = duration / 2.0;
    s
}

fn rows(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no {name}"));
    rows.iter().map(|r| r[i]).collect()
}

/// Each runs to its end, and summary.json names its ground by a SHA-256 of 64 hex
/// digits, a different one for each ground; a flat run's summary has none.
#[test]
fn every_ground_scenario_runs_in_process() {
    let sha = |dir: &Path| -> Option<String> {
        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["run"]["ground_sha256"].as_str().map(String::from)
    };
    let mut seen = Vec::new();
    for name in ["side-slope", "uphill", "rough-field", "field-dem"] {
        let s = shortened(name, 2.0);
        assert!(!s.world.ground.is_flat(), "{name}");
        let dir = scratch(name);
        std::fs::create_dir_all(&dir).unwrap();
        let outcome = run::run_in_process(&s, &dir).unwrap_or_else(|e| panic!("{name}: {e:#}"));
        assert_eq!(outcome.report.last_time, 2.0, "{name}");
        let h = sha(&dir).unwrap_or_else(|| panic!("{name}: no ground_sha256"));
        assert!(
            h.len() == 64 && h.chars().all(|c| c.is_ascii_hexdigit()),
            "{h}"
        );
        assert!(!seen.contains(&h), "{name} has the hash of another ground");
        seen.push(h);
    }
    let flat = shortened("harmonic-steer", 0.5);
    let dir = scratch("flat");
    std::fs::create_dir_all(&dir).unwrap();
    run::run_in_process(&flat, &dir).unwrap();
    assert_eq!(sha(&dir), None);
}

/// Up an 8° grade the tractor's CM rises as the plane does under it: its height above
/// the plane at its plan position stays that of the start to within the tyres' change of
/// deflection (a few mm), while it climbs tan 8° per metre.
#[test]
fn the_train_climbs_the_grade_with_the_plane() {
    let s = shortened("uphill", 6.0);
    let dir = scratch("uphill-climb");
    std::fs::create_dir_all(&dir).unwrap();
    run::run_in_process(&s, &dir).unwrap();
    let (h, r) = rows(&dir);
    let (x, z) = (column(&h, &r, "tractor.x"), column(&h, &r, "tractor.z"));
    let tan = 8f64.to_radians().tan();
    let above = |k: usize| z[k] - x[k] * tan;
    let last = x.len() - 1;
    assert!(
        x[last] - x[0] > 10.0,
        "the tractor moved {} m",
        x[last] - x[0]
    );
    assert!(
        (above(last) - above(0)).abs() < 0.02,
        "height above the plane {} m at the start, {} m at the end",
        above(0),
        above(last)
    );
}

/// A tractor alone at rest on the 10° cross slope: its load transfer ratio (column
/// `tractor.ltr`) against the rigid body's statics. The lateral no-slip reactions act at
/// the wheel centres (the model's constraint is on the hub's velocity, docs/model.md §3),
/// shared between the axles as the yaw balance says (front l_r/L, rear l_f/L of
/// m g sin σ), each at its arm h − z_axle below the CM; the tyre loads' roll moment
/// balances theirs: LTR = −2 tan σ [(l_r/L)(h − z_f) + (l_f/L)(h − z_r)] / t, with each
/// axle's centre and the CM lowered by the static deflection N/(2c) of its tyres. The
/// tyres' compliance also lets the body roll a little downhill, which this leaves out:
/// the tolerance, 3 %, holds that. Its ground height column is the plane's height at the
/// CM's plan point.
#[test]
fn a_tractor_at_rest_on_a_cross_slope_transfers_its_load_as_statics_says() {
    let text = std::fs::read_to_string(scenario("side-slope")).unwrap();
    let second = text.match_indices("[[unit]]").nth(1).unwrap().0;
    let alone = text[..second]
        .replacen("speed = 3.0 ", "speed = 0.0 ", 1)
        .replacen("duration = 60.0 ", "duration = 0.1 ", 1)
        .replacen("steady_from = 20.0", "steady_from = 0.05", 1);
    let dir = scratch("slope-alone");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("alone.toml");
    std::fs::write(&path, alone).unwrap();
    let s = scenario::Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.units.len(), 1);
    run::run_in_process(&s, &dir).unwrap();
    let (h, r) = rows(&dir);
    let ltr = column(&h, &r, "tractor.ltr")[0];
    // The tractor as scenarios/side-slope.toml gives it.
    let (m, g, sigma) = (13500.0, 9.81, 10f64.to_radians());
    let (wheelbase, l_r, cm_height, track) = (3.05, 1.24, 1.25, 1.93);
    let l_f = wheelbase - l_r;
    let (r_f, c_f, r_r, c_r) = (0.80, 600e3, 1.00, 800e3);
    let weight = m * g * sigma.cos();
    let (n_f, n_r) = (weight * l_r / wheelbase, weight * l_f / wheelbase);
    let (d_f, d_r) = (n_f / 2.0 / c_f, n_r / 2.0 / c_r);
    let z_f = r_f - d_f;
    let z_r = r_r - d_r;
    let h_cm = cm_height - (d_f * l_r + d_r * l_f) / wheelbase;
    let arm = (l_r * (h_cm - z_f) + l_f * (h_cm - z_r)) / wheelbase;
    let statics = -2.0 * sigma.tan() * arm / track;
    assert!(
        ((ltr - statics) / statics).abs() < 0.03,
        "LTR {ltr:.5}, rigid statics {statics:.5}"
    );
    let (y, z) = (
        column(&h, &r, "tractor.y")[0],
        column(&h, &r, "tractor.ground_z")[0],
    );
    assert!((z - y * sigma.tan()).abs() < 1e-9, "{z} at y = {y}");
}

/// The centre and radius of the circle through points, by the algebraic least-squares
/// fit x² + y² = 2ax + 2by + c.
fn circle(xs: &[f64], ys: &[f64]) -> (f64, f64, f64) {
    let mut m = nalgebra::Matrix3::zeros();
    let mut v = nalgebra::Vector3::zeros();
    for (&x, &y) in xs.iter().zip(ys) {
        let row = nalgebra::Vector3::new(2.0 * x, 2.0 * y, 1.0);
        m += row * row.transpose();
        v += row * (x * x + y * y);
    }
    let p = m.lu().solve(&v).unwrap();
    (p.x, p.y, (p.z + p.x * p.x + p.y * p.y).sqrt())
}

/// In the steady left turn of `constant-steer` (on a level plane, so that the ground's
/// columns are written) each trailer runs inside the tractor's path: its lateral offset,
/// positive to the left, is the difference of the radii of the two CMs' circles, fitted
/// here to their positions over the steady part. The tolerance, 1 mm, holds the circle
/// fit over a small remaining sway and the path's chords (s²/8R, 0.06 mm). The summary's
/// extreme offset and load transfer ratio are those of the columns.
#[test]
fn in_a_steady_turn_a_trailers_lateral_offset_is_its_offtracking() {
    let mut s = shortened("constant-steer", 40.0);
    s.world.ground = dynamics::Ground::plane(0.0, 0.0).unwrap();
    let dir = scratch("offtracking");
    std::fs::create_dir_all(&dir).unwrap();
    run::run_in_process(&s, &dir).unwrap();
    let (h, r) = rows(&dir);
    let t = column(&h, &r, "time");
    let steady: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= 25.0).collect();
    let at = |name: &str| -> Vec<f64> {
        let c = column(&h, &r, name);
        steady.iter().map(|&k| c[k]).collect()
    };
    let (cx, cy, r0) = circle(&at("tractor.x"), &at("tractor.y"));
    assert!(r0 > 10.0 && r0 < 100.0, "tractor radius {r0}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for (k, unit) in ["hopper", "seeder"].iter().enumerate() {
        let (x, y) = (at(&format!("{unit}.x")), at(&format!("{unit}.y")));
        let radius: f64 = (x.iter().zip(&y))
            .map(|(x, y)| (x - cx).hypot(y - cy))
            .sum::<f64>()
            / x.len() as f64;
        let offset = at(&format!("{unit}.lateral_offset"));
        let mean = offset.iter().sum::<f64>() / offset.len() as f64;
        assert!(
            r0 - radius > 0.1,
            "{unit} runs inside: radii {r0} and {radius}"
        );
        assert!(
            (mean - (r0 - radius)).abs() < 1e-3,
            "{unit}: lateral offset {mean} m, offtracking {} m",
            r0 - radius
        );
        let whole = column(&h, &r, &format!("{unit}.lateral_offset"));
        let largest = whole.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let extreme = &summary["units"][k + 1]["lateral_offset_extreme"];
        assert_eq!(extreme["value"].as_f64().unwrap().abs(), largest, "{unit}");
        let ltr = column(&h, &r, &format!("{unit}.ltr"));
        let largest = ltr.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let extreme = &summary["units"][k + 1]["ltr_extreme"]["value"];
        assert_eq!(extreme.as_f64().unwrap().abs(), largest, "{unit}");
    }
}
