//! The rerun recording and the PNG figures, checked from the outside: the rerun CLI
//! reads the `.rrd`, a PNG decoder reads the figures, and real or silent stand-in
//! viewers that vanish mid-run must not hold up the run nor cost the files anything.

use ::figures::plots;
use ::figures::PlotSink;
use agritrain_tests::*;
use coordinator::{Columns, InProcess, Report, RerunTarget, Row, Scenario, Sink};
use dynamics::Unit;
use run::sinks::csv::CsvSink;
use std::collections::BTreeMap;
use std::io::Read;
use std::net::{TcpListener, TcpStream};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use viewer::RerunSink;

/// The tests here time runs against each other: one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

const RERUN_VERSION: &str = "0.36.3";

/// The PNG figures.
#[path = "viewer/figures.rs"]
mod figures;

/// The live stream to viewers that listen, vanish or never read.
#[path = "viewer/stream.rs"]
mod stream;

/// The rerun CLI, which must be on PATH at the SDK's version.
fn rerun() -> Command {
    let out = Command::new("rerun").arg("--version").output();
    let version = out
        .as_ref()
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_default();
    assert!(
        version.contains(RERUN_VERSION),
        "the rerun CLI {RERUN_VERSION} is needed on PATH to check recordings \
         (`python3 -m pip install rerun-sdk=={RERUN_VERSION}`, as .ci/run does); \
         `rerun --version` gave {:?}",
        out.map(|_| version).map_err(|e| e.to_string())
    );
    Command::new("rerun")
}

/// Runs a scenario in process into the given sinks.
fn run(scenario: &Scenario, columns: &Arc<Columns>, sinks: &mut [&mut dyn Sink]) -> Report {
    let mut engine = InProcess::new(scenario).unwrap();
    let max_steps = scenario.limits.max_steps;
    run::drive(
        &mut engine,
        scenario.schedule,
        columns,
        sinks,
        max_steps,
        &mut run::Clock::default(),
    )
    .unwrap()
}

/// `rerun rrd verify FILE` succeeds.
fn verify(file: &Path) {
    let out = rerun().args(["rrd", "verify"]).arg(file).output().unwrap();
    assert!(
        out.status.success(),
        "rerun rrd verify {}: {}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Rows per entity and data columns, summed over chunks, from `rerun rrd print`.
fn rows(file: &Path) -> BTreeMap<String, BTreeMap<String, u64>> {
    let out = rerun().args(["rrd", "print"]).arg(file).output().unwrap();
    assert!(out.status.success(), "rerun rrd print {}", file.display());
    let mut rows: BTreeMap<String, BTreeMap<String, u64>> = BTreeMap::new();
    // Chunk(<id>) with <N> rows (<size>) - <entity> - data columns: [<columns>]
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Some(rest) = line.strip_prefix("Chunk(") else {
            continue;
        };
        let n: u64 = rest
            .split(" with ")
            .nth(1)
            .and_then(|r| r.split(" rows").next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("unexpected line {line:?}"));
        let (head, columns) = rest
            .split_once(" - data columns: [")
            .unwrap_or_else(|| panic!("unexpected line {line:?}"));
        let entity = head.rsplit(" - ").next().unwrap().to_string();
        *rows
            .entry(entity)
            .or_default()
            .entry(columns.trim_end_matches(']').to_string())
            .or_default() += n;
    }
    rows
}

/// Rows of an entity that carry a given column (e.g. `Scalars:scalars`).
fn count(rows: &BTreeMap<String, BTreeMap<String, u64>>, entity: &str, column: &str) -> u64 {
    rows.get(entity)
        .map(|c| {
            c.iter()
                .filter(|(cols, _)| cols.split(' ').any(|x| x == column))
                .map(|(_, n)| n)
                .sum()
        })
        .unwrap_or(0)
}

/// Wheel names of each unit, from the scenario.
fn wheels(scenario: &Scenario) -> Vec<(String, Vec<String>)> {
    scenario
        .units
        .iter()
        .map(|u| {
            let w = u.model.chassis().wheels.iter().map(|w| w.name.clone());
            (u.name.clone(), w.collect())
        })
        .collect()
}

/// A run of more rows than a recording file is indexed for writes its file without the
/// footer (memory stays bounded): the file still holds every row, and all that
/// `rerun rrd verify` misses is the footer.
#[test]
fn a_long_recording_holds_every_row_without_its_footer() {
    use viewer::INDEXED_ROWS;
    let _serial = serial();
    let dir = scratch("viewer-long");
    let mut scenario = Scenario::load(&shortened("straight", 1.0, &dir)).unwrap();
    // A row every step, a few rows past the indexed size.
    scenario.schedule.output_interval = scenario.schedule.step;
    scenario.schedule.duration = (INDEXED_ROWS + 20.0) * scenario.schedule.step;
    let columns = Arc::new(Columns::new(&scenario));
    let mut rec = RerunSink::new(&RerunTarget::File, &scenario, &columns, &dir)
        .unwrap()
        .expect("a file by default");
    let report = run(&scenario, &columns, &mut [&mut rec]);
    drop(rec);
    let file = dir.join("recording.rrd");
    assert!(report.rows as f64 > INDEXED_ROWS);
    assert_eq!(
        count(&rows(&file), "/plots/steering/psi", "Scalars:scalars"),
        report.rows
    );
    let out = rerun().args(["rrd", "verify"]).arg(&file).output().unwrap();
    let said = String::from_utf8_lossy(&out.stdout) + String::from_utf8_lossy(&out.stderr);
    let errors: Vec<&str> = said.lines().filter(|l| l.contains(".rrd\":")).collect();
    assert!(
        errors.len() == 1 && errors[0].contains("Missing RRD footer"),
        "{said}"
    );
}

#[test]
fn recording_verifies_and_holds_every_row_of_every_series() {
    let _serial = serial();
    let dir = scratch("viewer-rrd");
    let scenario = Scenario::load(&shortened("harmonic-steer", 2.0, &dir)).unwrap();
    let columns = Arc::new(Columns::new(&scenario));
    let mut csv = CsvSink::create(&dir.join("timeseries.csv"), &columns).unwrap();
    let mut rec = RerunSink::new(&RerunTarget::File, &scenario, &columns, &dir)
        .unwrap()
        .expect("a file by default");
    let file = dir.join("recording.rrd");
    assert_eq!(rec.path(), file);
    let report = run(&scenario, &columns, &mut [&mut csv, &mut rec]);
    drop(rec);
    let n = read_csv(&dir.join("timeseries.csv")).1.len() as u64;
    assert_eq!(n, report.rows);
    assert_eq!(n, 41, "2 s every 0.05 s, both ends");

    verify(&file);
    let rows = rows(&file);
    let units = wheels(&scenario);
    let names: Vec<&str> = units.iter().map(|(u, _)| u.as_str()).collect();
    assert_eq!(names, ["tractor", "hopper", "seeder"]);
    let mut series: Vec<String> = vec![
        "/plots/steering/psi".into(),
        "/plots/energy/change".into(),
        "/plots/energy/work".into(),
        "/plots/energy_balance/balance".into(),
    ];
    // Fig. 6 a panel per axle, front first.
    for (k, w) in units[0].1.iter().enumerate() {
        series.push(format!(
            "/plots/fig6_wheel_speeds/axle{}/omega{w}",
            k / 2 + 1
        ));
    }
    assert_eq!(series.len(), 8, "four tractor wheels");
    for (u, ws) in &units {
        for q in [
            "fig7_vx", "fig7_vy", "fig7_vz", "body_vx", "body_vy", "yaw_rate",
        ] {
            series.push(format!("/plots/{q}/{u}"));
        }
        for w in ws {
            series.push(format!("/plots/tyre_loads/{u}/wheel{w}"));
        }
        if u != "tractor" {
            for q in ["draft", "side", "fz"] {
                series.push(format!("/plots/hitch_forces/{u}/{q}"));
            }
        }
    }
    for s in &series {
        assert_eq!(
            count(&rows, s, "Scalars:scalars"),
            n,
            "{s}: {:?}",
            rows.get(s)
        );
        // Drawn as a line, or as markers where it may lie on another series.
        let named = count(&rows, s, "SeriesLines:names") + count(&rows, s, "SeriesPoints:names");
        assert_eq!(named, 1, "{s} is named");
    }
    for (u, ws) in &units {
        let body = format!("/world/train/{u}");
        assert_eq!(count(&rows, &body, "Transform3D:translation"), n, "{body}");
        assert_eq!(count(&rows, &body, "Transform3D:mat3x3"), n, "{body}");
        assert_eq!(
            count(&rows, &format!("{body}/body"), "Boxes3D:half_sizes"),
            1
        );
        for w in ws {
            let wheel = format!("{body}/wheel{w}");
            assert_eq!(count(&rows, &wheel, "Transform3D:mat3x3"), n, "{wheel}");
            let tyre = format!("{wheel}/tyre");
            assert_eq!(count(&rows, &tyre, "Cylinders3D:radii"), 1, "{tyre}");
        }
        let loads = format!("/world/forces/{u}/tyre_loads");
        assert_eq!(count(&rows, &loads, "Arrows3D:vectors"), n, "{loads}");
        if u != "tractor" {
            let hitch = format!("/world/forces/{u}/hitch");
            assert_eq!(count(&rows, &hitch, "Arrows3D:vectors"), n, "{hitch}");
        }
        // The CM moves about 6 m in 2 s: a handful of trail points, not one per row.
        let trail = format!("/world/trails/{u}/cm/0");
        let points = count(&rows, &trail, "LineStrips3D:strips");
        assert!((5..=20).contains(&points), "{trail}: {points}");
    }
    assert_eq!(count(&rows, "/world/ground", "LineStrips3D:strips"), 1);
    // The status text at every row; the recent tracks and the seed rows behind the tool.
    assert_eq!(count(&rows, "/status", "TextDocument:text"), n);
    let recent = count(&rows, "/world/recent/seeder", "LineStrips3D:strips");
    assert!((5..=n).contains(&recent), "recent tracks: {recent}");
    let seeds = count(
        &rows,
        "/world/trails/seeder/seed_row0/0",
        "LineStrips3D:strips",
    );
    assert!((5..=20).contains(&seeds), "seed row: {seeds}");
    assert_eq!(
        count(&rows, "/world/train/tractor/cab", "Boxes3D:half_sizes"),
        1
    );
    // Every plot panel holds its y-range open with a pair of points, logged at the first
    // row and again only as the range grows.
    let ranges: Vec<_> = rows
        .keys()
        .filter(|e| e.starts_with("/plots/") && e.ends_with("/range"))
        .collect();
    assert_eq!(ranges.len(), 16, "{ranges:?}");
    for r in ranges {
        let k = count(&rows, r, "Scalars:scalars");
        assert!((1..=n).contains(&k), "{r}: {k}");
    }
    // The layout travels with the file: a viewport, and the chase camera's view whose
    // origin is the frame that turns with the tractor's heading, its eye set in it.
    assert!(rows.contains_key("/viewport"));
    let chase = table(&file, "/view/")
        .into_iter()
        .filter(|r| r.get("ViewBlueprint:space_origin").map(String::as_str) == Some("/world/chase"))
        .count();
    assert_eq!(chase, 1, "one chase camera");
    assert_eq!(count(&rows, "/world/chase", "Transform3D:translation"), n);
    let views = rows
        .keys()
        .filter(|e| e.starts_with("/view/") && e.matches('/').count() == 2)
        .count();
    assert_eq!(
        views,
        2 + 2 + 16,
        "two 3D views, the status and the paper texts and 16 plot panels"
    );
    // Every panel is named, short enough for its header (two columns of the grid).
    let mut names: Vec<(String, String)> = table(&file, "/view/")
        .into_iter()
        .filter_map(|row| {
            let class = row.get("ViewBlueprint:class_identifier")?.clone();
            Some((class, row.get("ViewBlueprint:display_name")?.clone()))
        })
        .collect();
    names.sort();
    let key = "tractor blue, hopper orange, seeder green";
    let keyed = |t: &str| format!("{t}: {key}");
    let expected = [
        ("3D", "Field (from above)".to_string()),
        ("3D", "Train (chase camera on the tractor)".into()),
        ("TextDocument", "Against the paper".into()),
        ("TextDocument", "Status".into()),
        ("TimeSeries", "Balance / E(0)".into()),
        ("TimeSeries", "Energy [kJ]".into()),
        ("TimeSeries", keyed("Fig. 7 v_x [m/s]")),
        ("TimeSeries", keyed("Fig. 7 v_y [m/s]")),
        ("TimeSeries", keyed("Fig. 7 v_z [m/s]")),
        ("TimeSeries", "Fig. 6: ω, front axle [rpm]".into()),
        ("TimeSeries", "Fig. 6: ω, rear axle [rpm]".into()),
        (
            "TimeSeries",
            "Hitch force on the hopper, drawbar frame [kN]".into(),
        ),
        (
            "TimeSeries",
            "Hitch force on the seeder, drawbar frame [kN]".into(),
        ),
        ("TimeSeries", "Steering ψ [rad]".into()),
        ("TimeSeries", "Tyre loads, hopper [kN]".into()),
        ("TimeSeries", "Tyre loads, seeder [kN]".into()),
        ("TimeSeries", "Tyre loads, tractor [kN]".into()),
        ("TimeSeries", keyed("body v_x [m/s]")),
        ("TimeSeries", keyed("body v_y [m/s]")),
        ("TimeSeries", keyed("ω_z yaw [rad/s]")),
    ];
    let mut expected: Vec<(String, String)> = expected
        .iter()
        .map(|(c, n)| (c.to_string(), n.clone()))
        .collect();
    expected.sort();
    assert_eq!(names, expected);
    for (_, name) in &names {
        assert!(
            name.chars().count() <= 60,
            "{name}: too long for a panel header"
        );
    }
    // A series is named by what it is; a file's time panel keeps the viewer's default
    // play state (it plays from the start).
    let omega: Vec<_> = table(&file, "/plots/fig6_wheel_speeds/axle1/omega11");
    assert!(
        omega
            .iter()
            .any(|r| r.get("SeriesLines:names").map(String::as_str) == Some("ω11 front-left")),
        "{omega:?}"
    );
    let time = table(&file, "/time_panel");
    assert_eq!(time.len(), 1, "{time:?}");
    assert!(
        !time[0].contains_key("TimePanelBlueprint:play_state"),
        "{time:?}"
    );
    assert_eq!(time[0]["TimePanelBlueprint:timeline"], "sim_time");
}

/// The data rows of every chunk of the entities whose path starts with `prefix`, from
/// `rerun rrd print -vvv`: column name → value as printed, without the list's brackets.
fn table(file: &Path, prefix: &str) -> Vec<BTreeMap<String, String>> {
    let out = rerun()
        .args(["rrd", "print", "-vvv"])
        .arg(file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "rerun rrd print -vvv {}",
        file.display()
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let cells = |line: &str| -> Vec<String> {
        line.trim_matches(|c: char| c == '│' || c.is_whitespace())
            .split('┆')
            .map(|c| c.trim().trim_matches('│').trim().to_string())
            .collect()
    };
    let mut rows = Vec::new();
    let mut inside = false;
    let mut header: Vec<String> = Vec::new();
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("Chunk(") {
            let entity = rest.split(" - ").nth(1).unwrap_or("").trim();
            inside = entity.starts_with(prefix);
            header.clear();
        } else if inside && line.contains("RowId") && line.contains('┆') {
            header = cells(line);
        } else if inside && line.contains("row_") && line.contains('┆') && !header.is_empty() {
            let values = cells(line);
            let row = header
                .iter()
                .zip(values)
                .map(|(h, v)| {
                    // A list of one, `[value]`: its brackets only (a name may end in `]`).
                    let inner = v.strip_prefix('[').and_then(|v| v.strip_suffix(']'));
                    (h.clone(), inner.unwrap_or(&v).to_string())
                })
                .collect();
            rows.push(row);
        }
    }
    rows
}

fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Share of the pixels of a region (fractions of the image: x0, y0, x1, y1) that pass a test.
fn share(image: &(u32, u32, Vec<u8>), region: [f64; 4], test: impl Fn(&[u8]) -> bool) -> f64 {
    let (w, h, px) = image;
    let (w, h) = (*w as usize, *h as usize);
    let [x0, y0, x1, y1] = region.map(|f| f.clamp(0.0, 1.0));
    let (xa, xb) = ((x0 * w as f64) as usize, (x1 * w as f64) as usize);
    let (ya, yb) = ((y0 * h as f64) as usize, (y1 * h as f64) as usize);
    let mut n = 0usize;
    for y in ya..yb {
        for x in xa..xb {
            let i = 3 * (y * w + x);
            if test(&px[i..i + 3]) {
                n += 1;
            }
        }
    }
    n as f64 / ((xb - xa) * (yb - ya)).max(1) as f64
}

/// The regions of a picture of the layout (fractions of the screen: left, top, right,
/// bottom): the 3D views on the left two fifths (the chase camera above the field), the
/// status text below them, the plots' tabs on the right, the time panel at the bottom.
const TRAIN: [f64; 4] = [0.0, 0.06, 0.4, 0.36];
const FIELD: [f64; 4] = [0.0, 0.42, 0.4, 0.6];
const PLOTS: [f64; 4] = [0.41, 0.06, 1.0, 0.72];

/// A picture of the layout, checked by region: the 3D views on the soil-coloured
/// background with the train in the chase view, the plots dark with coloured curves.
fn check_layout(shot: &(u32, u32, Vec<u8>), name: &str) {
    let soil = |p: &[u8]| p == [118, 92, 62];
    let dark = |p: &[u8]| p.iter().all(|c| *c < 40);
    // A curve: a saturated colour (one channel well above another).
    let curve = |p: &[u8]| {
        let (max, min) = (*p.iter().max().unwrap(), *p.iter().min().unwrap());
        max > 120 && max - min > 80
    };
    assert_eq!((shot.0, shot.1), (1600, 1000), "{name}");
    let s = share(shot, TRAIN, soil);
    assert!(s > 0.3, "{name}: the train view is {s:.2} soil");
    let s = share(shot, FIELD, soil);
    assert!(s > 0.3, "{name}: the field view is {s:.2} soil");
    // Something besides the soil and grey in the chase view: the train's colours.
    let s = share(shot, TRAIN, |p| !soil(p) && curve(p));
    assert!(
        s > 0.01,
        "{name}: the train view shows {s:.3} of the units' colours"
    );
    let s = share(shot, PLOTS, dark);
    assert!(s > 0.4, "{name}: the plots are {s:.2} dark background");
    let s = share(shot, PLOTS, curve);
    assert!(s > 0.003, "{name}: the plots show {s:.4} of curves");
}

/// Runs `scripts/screenshot` with these arguments; `None` when it cannot run here (the
/// reason printed), else the pictures it wrote.
fn screenshot(args: &[&str], dir: &Path) -> Option<()> {
    let script = root().join("scripts/screenshot");
    // The script's own options before the arguments: with --live, what follows `--`
    // is the command.
    let out = Command::new(&script)
        .arg("--out")
        .arg(dir)
        .args(args)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(3) {
        eprintln!("skipped: scripts/screenshot cannot run here: {said}");
        return None;
    }
    assert!(out.status.success(), "scripts/screenshot {args:?}: {said}");
    Some(())
}

/// `scripts/screenshot` opens short recordings in a real viewer (Xvfb, software Vulkan)
/// and writes pictures, checked by region: the harmonic run at two times (which must
/// differ where the time shows), a turn with the hitch tab open, and an articulated
/// turn. Skipped, with the reason printed, where the script cannot install its tools
/// (not root, no apt-get).
#[test]
fn screenshots_of_a_real_viewer_are_not_blank() {
    let _serial = serial();
    let dir = scratch("viewer-shots");
    let mut files = Vec::new();
    for (name, duration) in [
        ("harmonic-steer", 2.0),
        ("constant-steer", 4.0),
        ("articulated-turn", 4.0),
    ] {
        let run_dir = dir.join(name);
        std::fs::create_dir_all(&run_dir).unwrap();
        let scenario = Scenario::load(&shortened(name, duration, &run_dir)).unwrap();
        let columns = Arc::new(Columns::new(&scenario));
        let mut rec = RerunSink::new(&RerunTarget::File, &scenario, &columns, &run_dir)
            .unwrap()
            .unwrap();
        run(&scenario, &columns, &mut [&mut rec]);
        drop(rec);
        files.push(run_dir.join("recording.rrd"));
    }
    let file = |k: usize| files[k].to_str().unwrap().to_string();
    let harmonic = [
        file(0),
        "--at".into(),
        "0.5".into(),
        "--at".into(),
        "2".into(),
    ];
    let harmonic: Vec<&str> = harmonic.iter().map(String::as_str).collect();
    if screenshot(&[&harmonic[..], &["--name", "harmonic"]].concat(), &dir).is_none() {
        return;
    }
    // The tabs' places on a 1600 × 1000 screen: "Hitches" is the fourth.
    let turn = file(1);
    screenshot(
        &[
            &turn,
            "--at",
            "4",
            "--name",
            "turn",
            "--click",
            "995,41:hitches",
        ],
        &dir,
    )
    .unwrap();
    let articulated = file(2);
    screenshot(&[&articulated, "--at", "4", "--name", "articulated"], &dir).unwrap();
    let shots: Vec<_> = [
        "harmonic-t0.5.png",
        "harmonic-t2.png",
        "turn-t4.png",
        "articulated-t4.png",
    ]
    .iter()
    .map(|f| (f, decode(&dir.join(f))))
    .collect();
    for (name, shot) in &shots {
        check_layout(shot, name);
    }
    // The hitch tab: its two panels' curves (draft, side force, F_z) fill the plots.
    let hitches = decode(&dir.join("turn-t4-hitches.png"));
    assert_ne!(hitches.2, shots[2].1 .2, "the click opened another tab");
    // The time moved between the first two: the status text and the plots' cursors differ.
    let differ = shots[0]
        .1
         .2
        .chunks(3)
        .zip(shots[1].1 .2.chunks(3))
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        differ > 2000,
        "the two pictures differ in {differ} pixels only"
    );
}

/// A live viewer (`--rerun connect` to a real viewer under Xvfb) pictured at 4 s and at
/// 10 s of wall time while a run paced at real time streams to it: both show the whole
/// layout, and at 10 s the plots hold curves and the 3D view the train (the view keeps
/// up: at most `viewer::FRAME_RATE` frames a second, each of every row since the last). The
/// run keeps its pace with the viewer drawing.
#[test]
fn a_live_viewer_keeps_up_with_a_paced_run() {
    let _serial = serial();
    let dir = scratch("viewer-live");
    let scenario = shortened("harmonic-steer", 14.0, &dir);
    let coordinator = binaries().join("coordinator");
    let out_dir = dir.join("run");
    let command = [
        coordinator.to_str().unwrap(),
        "run",
        scenario.to_str().unwrap(),
        "--in-process",
        "--pace",
        "1",
        "--quiet",
        "--out",
        out_dir.to_str().unwrap(),
        "--rerun",
        "connect",
        "{url}",
    ];
    let args = [
        &[
            // Not sooner than 4 s: a viewer that has never drawn on this machine (Mesa's
            // shader cache empty, as on a fresh CI machine) with other tests running beside
            // it still showed its default layout (side panels, no blueprint) at 2 s, and a
            // second later the run's.
            "--live", "--wall", "4", "--wall", "10", "--name", "live", "--",
        ][..],
        &command[..],
    ]
    .concat();
    if screenshot(&args, &dir).is_none() {
        return;
    }
    for name in ["live-wall4.png", "live-wall10.png"] {
        let shot = decode(&dir.join(name));
        let soil = |p: &[u8]| p == [118, 92, 62];
        let s = share(&shot, TRAIN, soil);
        assert!(s > 0.3, "{name}: the train view is {s:.2} soil");
    }
    check_layout(&decode(&dir.join("live-wall10.png")), "live-wall10.png");
    let summary: serde_json::Value =
        serde_json::from_str(&text(&out_dir.join("summary.json"))).unwrap();
    let pace = &summary["run"]["pace"];
    assert_eq!(summary["run"]["completed"], true, "{summary}");
    // The viewer's software renderer shares the two cores with the run: it may cost a
    // few step boundaries (issue #27 holds the run to 99 % with every core busy), never
    // the seconds of lag that a viewer fed every row cost (a third of the boundaries, by
    // up to 2.7 s).
    assert!(
        pace["late_steps"].as_u64().unwrap() * 20 <= pace["steps"].as_u64().unwrap()
            && pace["max_lateness_seconds"].as_f64().unwrap() < 0.25,
        "the paced run missed more than 5 % of its step boundaries, or one by 0.25 s, with a live viewer: {pace}"
    );
}
