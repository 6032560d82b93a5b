//! `coordinator sweep`: a 2×2 grid gives the figures of the four scenarios run one by
//! one; a run that fails is a row with its error; bad sweep files are refused before
//! anything runs.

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
        // Figures of merit from its own CSV: the peak-to-peak lateral velocities over
        // the steady part (from half the duration, as `shortened` sets it), the largest
        // hitch force and the smallest tyre load.
        let (h, data) = read_csv(&single.dir.join("timeseries.csv"));
        let at = |n: &str| h.iter().position(|x| x == n).unwrap();
        for unit in ["tractor", "hopper", "seeder"] {
            let vy = at(&format!("{unit}.vy"));
            let steady = data.iter().filter(|r| r[0] >= 4.0).map(|r| r[vy]);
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
    for figure in ["hopper.vy_peak_to_peak.png", "tyre_load_min.png"] {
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
