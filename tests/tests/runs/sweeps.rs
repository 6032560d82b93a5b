//! `coordinator sweep`: a 2×2 grid gives the figures of the four scenarios run one by
//! one; a merit is its steady rows' own, the start-up's apart; a run that fails is a row
//! with its error; bad sweep files are refused before anything runs.

use super::in_process;
use agritrain_tests::*;
use std::path::{Path, PathBuf};
use sweep::{sweep, SweepOptions};

/// A sweep file in `dir` over `base` (a path relative to `dir`).
fn sweep_file(dir: &Path, base: &str, body: &str) -> PathBuf {
    let path = dir.join("sweep.toml");
    std::fs::write(&path, format!("base = {base:?}\n{body}")).unwrap();
    path
}

fn options(path: PathBuf, out: PathBuf) -> SweepOptions {
    SweepOptions {
        sweep: path,
        out: Some(out),
        keep_runs: true,
        jobs: Some(2),
        quiet: true,
        limits: Default::default(),
    }
}

/// The rows of sweep.csv by column name (status kept as text).
fn rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = text(path);
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn a_grid_sweep_gives_the_figures_of_its_runs_one_by_one() {
    let dir = scratch("sweep-grid");
    shortened("harmonic-steer", 8.0, &dir);
    let path = sweep_file(
        &dir,
        "harmonic-steer.toml",
        "[[vary]]\nkey = \"unit.hopper.mass\"\nvalues = [4536.0, 15604.0]\n\
         [[vary]]\nkey = \"steering.amplitude\"\nrange = { from = 0.05, to = 0.1, count = 2 }\n",
    );
    let out = sweep(&options(path, dir.join("out"))).unwrap();
    let (header, table) = rows(&out.dir.join("sweep.csv"));
    assert_eq!(table.len(), 4);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let base = text(&dir.join("harmonic-steer.toml"));
    for (k, (mass, amplitude)) in [
        (4536.0, 0.05),
        (4536.0, 0.1),
        (15604.0, 0.05),
        (15604.0, 0.1),
    ]
    .into_iter()
    .enumerate()
    {
        let row = &table[k];
        assert_eq!(row[col("status")], "ok", "{row:?}");
        assert_eq!(row[col("unit.hopper.mass")].parse::<f64>().unwrap(), mass);
        assert_eq!(
            row[col("steering.amplitude")].parse::<f64>().unwrap(),
            amplitude
        );
        // The same scenario written by hand and run on its own.
        let one = base
            .replacen("mass = 15604.0", &format!("mass = {mass:?}"), 1)
            .replacen("amplitude = 0.1", &format!("amplitude = {amplitude:?}"), 1);
        let file = dir.join(format!("one-{k}.toml"));
        std::fs::write(&file, one).unwrap();
        let single = coordinator::run(&in_process(file, dir.join(format!("one-{k}")))).unwrap();
        // Its time series is the kept run's, byte for byte.
        assert!(
            text(&single.dir.join("timeseries.csv"))
                == text(&out.dir.join(format!("runs/{k}/timeseries.csv"))),
            "run {k}"
        );
        // Figures of merit from its own CSV, over the steady part (from half the
        // duration, as `shortened` sets it): the peak-to-peak lateral velocities, the
        // largest hitch force and the smallest tyre load.
        let (h, data) = read_csv(&single.dir.join("timeseries.csv"));
        let at = |n: &str| h.iter().position(|x| x == n).unwrap();
        let data: Vec<Vec<f64>> = data.into_iter().filter(|r| r[0] >= 4.0).collect();
        for unit in ["tractor", "hopper", "seeder"] {
            let vy = at(&format!("{unit}.vy"));
            let steady = data.iter().map(|r| r[vy]);
            let (lo, hi) = steady.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            let got: f64 = row[col(&format!("{unit}.vy_peak_to_peak"))]
                .parse()
                .unwrap();
            assert_eq!(got, hi - lo, "run {k} {unit}");
        }
        let (fx, fy, fz) = (
            at("hopper.hitch.fx"),
            at("hopper.hitch.fy"),
            at("hopper.hitch.fz"),
        );
        let hitch = data
            .iter()
            .map(|r| (r[fx].powi(2) + r[fy].powi(2) + r[fz].powi(2)).sqrt())
            .fold(0.0, f64::max);
        let got: f64 = row[col("hopper.hitch_force_max")].parse().unwrap();
        assert_eq!(got, hitch, "run {k}");
        let loads: Vec<usize> = (0..h.len()).filter(|&i| h[i].ends_with(".load")).collect();
        assert!(loads.len() >= 10, "{h:?}");
        let least = data
            .iter()
            .flat_map(|r| loads.iter().map(|&i| r[i]))
            .fold(f64::INFINITY, f64::min);
        let got: f64 = row[col("tyre_load_min")].parse().unwrap();
        assert_eq!(got, least, "run {k}");
    }
    for figure in [
        "hopper.vy_peak_to_peak.png",
        "tyre_load_min.png",
        "startup/tyre_load_min.png",
    ] {
        assert!(out.dir.join("figures").join(figure).exists(), "{figure}");
    }
}

/// The extremes of `f` over the rows, (∞, −∞) for none.
fn extremes<'a>(rows: impl Iterator<Item = &'a Vec<f64>>, f: impl Fn(&[f64]) -> f64) -> (f64, f64) {
    rows.map(|r| f(r))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        })
}

/// Issue #25: the merits of a run that starts on undeformed tyres (every tyre at zero
/// load at t = 0, the hitch jerked) are its steady rows' own, those of its start-up
/// apart. Computed here from the kept timeseries.csv, they equal sweep.csv's exactly:
/// both print f64 losslessly (`{:?}`) and both sides take the same operations on the
/// same doubles (max, min, √(fx² + fy² + fz²) with `powi(2)`), so the tolerance is zero.
/// The steady lift-off, smallest tyre load and hopper's largest hitch force differ from
/// those over every row, so merits taken over every row (or the start-up) fail here.
#[test]
fn a_merit_is_its_steady_rows_own_and_the_start_up_apart() {
    let dir = scratch("sweep-steady");
    let base = shortened("harmonic-steer", 8.0, &dir);
    assert!(
        text(&base).contains("equilibrium = false"),
        "a start-up transient"
    );
    let path = sweep_file(
        &dir,
        "harmonic-steer.toml",
        "[[vary]]\nkey = \"unit.hopper.mass\"\nvalues = [4536.0, 15604.0]\n",
    );
    let out = sweep(&options(path, dir.join("out"))).unwrap();
    let (header, table) = rows(&out.dir.join("sweep.csv"));
    let col = |name: &str| {
        let i = header.iter().position(|h| h == name);
        i.unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    let steady_from = 4.0; // half the duration, as `shortened` sets it
    for (k, row) in table.iter().enumerate() {
        assert_eq!(row[col("status")], "ok", "{row:?}");
        let got = |name: &str| row[col(name)].parse::<f64>().unwrap();
        let (h, data) = read_csv(&out.dir.join(format!("runs/{k}/timeseries.csv")));
        let at = |n: &str| h.iter().position(|x| x == n).unwrap();
        let loads: Vec<usize> = (0..h.len()).filter(|&i| h[i].ends_with(".load")).collect();
        assert_eq!(loads.len(), 10, "{h:?}");
        let steady = || data.iter().filter(|r| r[0] >= steady_from);
        let startup = || data.iter().filter(|r| r[0] < steady_from);
        assert!(steady().count() > 50 && startup().count() > 50);
        let least_load = |r: &[f64]| loads.iter().map(|&i| r[i]).fold(f64::INFINITY, f64::min);
        let lift_off = |r: &[f64]| f64::from(u8::from(loads.iter().any(|&i| r[i] == 0.0)));
        for (prefix, part) in [
            ("", steady().collect::<Vec<_>>()),
            ("startup.", startup().collect()),
        ] {
            let part = || part.iter().copied();
            let (least, _) = extremes(part(), least_load);
            assert_eq!(
                got(&format!("{prefix}tyre_load_min")),
                least,
                "run {k} {prefix}"
            );
            let (_, off) = extremes(part(), lift_off);
            assert_eq!(got(&format!("{prefix}lift_off")), off, "run {k} {prefix}");
            for unit in ["hopper", "seeder"] {
                let f = ["fx", "fy", "fz"].map(|q| at(&format!("{unit}.hitch.{q}")));
                let magnitude =
                    |r: &[f64]| (r[f[0]].powi(2) + r[f[1]].powi(2) + r[f[2]].powi(2)).sqrt();
                let (_, most) = extremes(part(), magnitude);
                let name = format!("{prefix}{unit}.hitch_force_max");
                assert_eq!(got(&name), most, "run {k} {name}");
                let draft = at(&format!("{unit}.hitch.draft"));
                let (_, most) = extremes(part(), |r| r[draft]);
                let name = format!("{prefix}{unit}.hitch_draft_max");
                assert_eq!(got(&name), most, "run {k} {name}");
            }
        }
        // The transient is the start-up's: every tyre starts unloaded, and the hitch's
        // first jerk is its largest force; the steady part has neither.
        assert_eq!(got("startup.lift_off"), 1.0, "run {k}");
        assert_eq!(got("startup.tyre_load_min"), 0.0, "run {k}");
        assert_eq!(got("startup.first_lift_off_time"), 0.0, "run {k}");
        assert_eq!(got("lift_off"), 0.0, "run {k}");
        assert!(got("first_lift_off_time").is_nan(), "run {k}");
        assert!(got("tyre_load_min") > 1e3, "run {k}");
        let (_, whole) = extremes(data.iter(), |r| {
            let f = ["fx", "fy", "fz"].map(|q| r[at(&format!("hopper.hitch.{q}"))]);
            (f[0].powi(2) + f[1].powi(2) + f[2].powi(2)).sqrt()
        });
        assert!(got("hopper.hitch_force_max") < whole, "run {k}");
        assert_eq!(got("startup.hopper.hitch_force_max"), whole, "run {k}");
    }
    for figure in [
        "hopper.hitch_force_max.png",
        "startup/hopper.hitch_force_max.png",
    ] {
        assert!(out.dir.join("figures").join(figure).exists(), "{figure}");
    }
}

#[test]
fn a_failing_run_is_a_row_with_its_error() {
    let dir = scratch("sweep-failing");
    std::fs::copy(
        root().join("tests/golden/harmonic-dopri5.toml"),
        dir.join("adaptive.toml"),
    )
    .unwrap();
    let path = sweep_file(
        &dir,
        "adaptive.toml",
        "[[vary]]\nkey = \"run.rtol\"\nvalues = [1e-3, 1e-10]\n",
    );
    // The tight tolerance needs more steps than allowed; the loose one does not.
    let mut opts = options(path, dir.join("out"));
    opts.limits.max_steps = 80;
    let out = sweep(&opts).unwrap();
    let (header, table) = rows(&out.dir.join("sweep.csv"));
    let status = header.iter().position(|h| h == "status").unwrap();
    assert_eq!(table[0][status], "ok");
    assert!(
        table[1][status].contains("error") && table[1][status].contains("--max-steps"),
        "{:?}",
        table[1]
    );
    assert!(out.outcomes[1].merits.is_err() && out.outcomes[0].merits.is_ok());
}

#[test]
fn bad_sweep_files_are_refused_before_any_run() {
    let dir = scratch("sweep-bad");
    shortened("straight", 1.0, &dir);
    let cases = [
        (
            "[[vary]]\nkey = \"unit.hopper.mas\"\nvalues = [1.0]\n",
            "unit.hopper.mas",
        ),
        (
            "[[vary]]\nkey = \"unit.sprayer.mass\"\nvalues = [1.0]\n",
            "sprayer",
        ),
        (
            "[[vary]]\nkey = \"start.speed\"\nvalues = []\n",
            "no values",
        ),
        (
            "[[vary]]\nkey = \"start.speed\"\nrange = { from = 1.0, to = 2.0, count = 0 }\n",
            "range.count",
        ),
        ("[[vary]]\nkey = \"start.speed\"\n", "either values"),
        (
            "[[vary]]\nkey = \"unit.hopper.mass\"\nvalues = [1000.0, -5.0]\n",
            "mass",
        ),
        (
            "[[vary]]\nkey = \"start.speed\"\nvalues = [1.0]\nstep = 3\n",
            "unknown field",
        ),
        ("", "vary"),
    ];
    for (i, (body, needle)) in cases.into_iter().enumerate() {
        let path = sweep_file(&dir, "straight.toml", body);
        let out = dir.join(format!("out{i}"));
        let err = format!("{:#}", sweep(&options(path, out.clone())).unwrap_err());
        assert!(
            err.contains("sweep.toml") && err.contains(needle),
            "case {i}: {err}"
        );
        assert!(!out.exists(), "case {i}: an output folder was made");
    }
}
