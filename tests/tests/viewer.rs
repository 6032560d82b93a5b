//! The rerun recording and the PNG figures, checked from the outside: the rerun CLI
//! reads the `.rrd`, a PNG decoder reads the figures, and real or silent stand-in
//! viewers that vanish mid-run must not hold up the run nor cost the files anything.

use agritrain_tests::*;
use coordinator::{Columns, InProcess, Report, RerunTarget, Row, Scenario, Sink};
use dynamics::Unit;
use figures::plots;
use figures::PlotSink;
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
    for w in &units[0].1 {
        series.push(format!("/plots/fig6_wheel_speeds/omega{w}"));
    }
    assert_eq!(series.len(), 8, "four tractor wheels");
    for (u, ws) in &units {
        for q in ["vx", "vy", "vz"] {
            series.push(format!("/plots/fig7_{q}/{u}"));
        }
        for w in ws {
            series.push(format!("/plots/tyre_loads/{u}/wheel{w}"));
        }
        if u != "tractor" {
            for q in ["fx", "fy", "fz"] {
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
        assert_eq!(count(&rows, s, "SeriesLines:names"), 1, "{s} is named");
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
    assert_eq!(ranges.len(), 12, "{ranges:?}");
    for r in ranges {
        let k = count(&rows, r, "Scalars:scalars");
        assert!((1..=n).contains(&k), "{r}: {k}");
    }
    // The layout travels with the file: a viewport and a 3D view tracking the tractor.
    assert!(rows.contains_key("/viewport"));
    let eyes: Vec<_> = rows
        .iter()
        .filter(|(e, c)| {
            e.ends_with("/EyeControls3D")
                && c.keys()
                    .any(|c| c.contains("EyeControls3D:tracking_entity"))
        })
        .collect();
    assert_eq!(eyes.len(), 1, "one following camera");
    let views = rows
        .keys()
        .filter(|e| e.starts_with("/view/") && e.matches('/').count() == 2)
        .count();
    assert_eq!(
        views,
        2 + 1 + 12,
        "two 3D views, the status text and 12 plot panels"
    );
    // Every panel is named, short enough for its header.
    let mut names: Vec<(String, String)> = table(&file, "/view/")
        .into_iter()
        .filter_map(|row| {
            let class = row.get("ViewBlueprint:class_identifier")?.clone();
            Some((class, row.get("ViewBlueprint:display_name")?.clone()))
        })
        .collect();
    names.sort();
    let expected = [
        ("3D", "Field (from above)"),
        ("3D", "Train (camera follows the tractor)"),
        ("TextDocument", "Status"),
        ("TimeSeries", "Balance / E(0)"),
        ("TimeSeries", "Energy [kJ]"),
        ("TimeSeries", "Fig. 6: ω [rpm]"),
        ("TimeSeries", "Fig. 7: CM v_x [m/s]"),
        ("TimeSeries", "Fig. 7: CM v_y [m/s]"),
        ("TimeSeries", "Fig. 7: CM v_z [m/s]"),
        ("TimeSeries", "Hitch hopper [kN]"),
        ("TimeSeries", "Hitch seeder [kN]"),
        ("TimeSeries", "Steering ψ [rad]"),
        ("TimeSeries", "Tyres hopper [kN]"),
        ("TimeSeries", "Tyres seeder [kN]"),
        ("TimeSeries", "Tyres tractor [kN]"),
    ];
    let expected: Vec<(String, String)> = expected
        .iter()
        .map(|(c, n)| (c.to_string(), n.to_string()))
        .collect();
    assert_eq!(names, expected);
    for (_, name) in &names {
        assert!(
            name.chars().count() <= 34,
            "{name}: too long for a panel header"
        );
    }
    // A series is named by what it is; a file's time panel keeps the viewer's default
    // play state (it plays from the start).
    let omega: Vec<_> = table(&file, "/plots/fig6_wheel_speeds/omega11");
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

/// Pixels of exactly this colour.
fn pixels(image: &(u32, u32, Vec<u8>), colour: [u8; 3]) -> usize {
    image.2.chunks(3).filter(|p| *p == colour).count()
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

#[test]
fn figures_are_drawn_with_every_curve() {
    let _serial = serial();
    let dir = scratch("viewer-png");
    let scenario = Scenario::load(&shortened("harmonic-steer", 12.0, &dir)).unwrap();
    let columns = Arc::new(Columns::new(&scenario));
    let mut sink = PlotSink::new(&scenario, &columns, &dir);
    run(&scenario, &columns, &mut [&mut sink]);
    // Curves per figure: 4 tractor wheels, 3 units, 2 hitches.
    for (file, curves) in [(plots::FIG6, 4), (plots::FIG7, 3), (plots::HITCH, 2)] {
        let image = decode(&dir.join(file));
        assert_eq!((image.0, image.1), (plots::WIDTH, plots::HEIGHT), "{file}");
        for (i, colour) in plots::PALETTE.iter().enumerate() {
            let n = pixels(&image, *colour);
            if i < curves {
                // A legend swatch is about 50 pixels; a curve across a panel thousands.
                assert!(n > 1000, "{file}: curve {i} ({colour:?}) has {n} pixels");
            } else {
                assert!(
                    n < 50,
                    "{file}: colour {i} is not a curve here, has {n} pixels"
                );
            }
        }
        let white = pixels(&image, [255, 255, 255]);
        assert!(
            white > image.2.len() / 3 / 2,
            "{file}: mostly background ({white} white pixels)"
        );
        // Text and axes: dark grey to black pixels, anti-aliased glyphs included.
        let dark = image
            .2
            .chunks(3)
            .filter(|p| p.iter().all(|c| *c < 100))
            .count();
        assert!(dark > 5000, "{file}: {dark} dark pixels (text, axes)");
    }
}

/// A sink that runs an action when the run reaches a row, and times it.
struct AtRow {
    row: usize,
    seen: usize,
    action: Option<Box<dyn FnOnce() + Send>>,
    took: Duration,
}

impl Sink for AtRow {
    fn write(&mut self, _: &Row) -> anyhow::Result<()> {
        self.seen += 1;
        if self.seen == self.row {
            if let Some(a) = self.action.take() {
                let began = Instant::now();
                a();
                self.took = began.elapsed();
            }
        }
        Ok(())
    }
    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}

/// A port on the loopback that nothing listens on.
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn url(port: u16) -> String {
    format!("rerun+http://127.0.0.1:{port}/proxy")
}

/// A real rerun gRPC server that writes what it receives into `save`, in its own
/// process group so that killing it ends the Python launcher and the binary alike.
fn rerun_server(port: u16, save: &Path) -> Child {
    let child = rerun()
        .args(["--bind", "127.0.0.1", "--port", &port.to_string(), "--save"])
        .arg(save)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .process_group(0)
        .spawn()
        .unwrap();
    let began = Instant::now();
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            began.elapsed() < Duration::from_secs(30),
            "rerun server did not start"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    child
}

fn kill(child: &mut Child) {
    // SAFETY: signals the process group of a child this test started.
    unsafe {
        libc::kill(-(child.id() as i32), libc::SIGKILL);
    }
    let _ = child.wait();
}

/// A listener that accepts connections and reads them without ever answering, until
/// told to stop; then it closes everything.
fn silent_listener(port: u16, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<usize> {
    let listener = TcpListener::bind(("127.0.0.1", port)).unwrap();
    listener.set_nonblocking(true).unwrap();
    std::thread::spawn(move || {
        let mut conns: Vec<TcpStream> = Vec::new();
        let mut received = 0;
        let mut buf = [0u8; 65536];
        while !stop.load(Ordering::SeqCst) {
            if let Ok((s, _)) = listener.accept() {
                s.set_nonblocking(true).unwrap();
                conns.push(s);
            }
            for c in &mut conns {
                while let Ok(n) = c.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    received += n;
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        received
    })
}

/// One run with a CSV and a recording, and optionally an action at a row; the wall time
/// less the action's. A run that has not ended by the deadline fails the test (rather
/// than hanging it).
fn timed_run(
    scenario: &Scenario,
    dir: &Path,
    target: RerunTarget,
    at: Option<(usize, Box<dyn FnOnce() + Send>)>,
    deadline: Duration,
) -> (Duration, PathBuf) {
    std::fs::create_dir_all(dir).unwrap();
    let (scenario, dir) = (scenario.clone(), dir.to_path_buf());
    let what = format!("the run with {target:?}");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let began = Instant::now();
        let columns = Arc::new(Columns::new(&scenario));
        let mut csv = CsvSink::create(&dir.join("timeseries.csv"), &columns).unwrap();
        let mut rec = RerunSink::new(&target, &scenario, &columns, &dir)
            .unwrap()
            .unwrap();
        let (row, action) = at.map_or((0, None), |(r, a)| (r, Some(a)));
        let mut trigger = AtRow {
            row,
            seen: 0,
            action,
            took: Duration::ZERO,
        };
        run(&scenario, &columns, &mut [&mut trigger, &mut csv, &mut rec]);
        drop(rec);
        let _ = tx.send((began.elapsed() - trigger.took, dir.join("recording.rrd")));
    });
    match rx.recv_timeout(deadline) {
        Ok(r) => r,
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
            panic!("{what} has not ended after {deadline:?}")
        }
        Err(_) => panic!("{what} failed"),
    }
}

#[test]
fn a_missing_or_vanishing_viewer_neither_stops_nor_slows_the_run() {
    let _serial = serial();
    let dir = scratch("viewer-gone");
    // The whole manoeuvre: long enough that a stall of the run would show.
    let scenario = Scenario::load(&scenario("harmonic-steer")).unwrap();
    let minute = Duration::from_secs(60);
    let (base, base_rrd) = timed_run(
        &scenario,
        &dir.join("file"),
        RerunTarget::File,
        None,
        minute,
    );
    verify(&base_rrd);
    let csv = std::fs::read(dir.join("file/timeseries.csv")).unwrap();
    let n = read_csv(&dir.join("file/timeseries.csv")).1.len() as u64;
    let psi = "/plots/steering/psi";
    assert_eq!(count(&rows(&base_rrd), psi, "Scalars:scalars"), n);
    let limit = 3 * base + Duration::from_secs(2);
    let half = n as usize / 2;

    // Nobody listening.
    let nobody = RerunTarget::Connect(url(free_port()));
    let deadline = limit + Duration::from_secs(10);
    let (wall, rrd) = timed_run(&scenario, &dir.join("nobody"), nobody, None, deadline);
    // A real rerun server, killed half-way through the run once it has data.
    let port = free_port();
    let live = dir.join("live-killed.rrd");
    let server = Arc::new(Mutex::new(rerun_server(port, &live)));
    let s = Arc::clone(&server);
    let probe = live.clone();
    let kill_it: Box<dyn FnOnce() + Send> = Box::new(move || {
        let began = Instant::now();
        while count(&rows(&probe), psi, "Scalars:scalars") == 0 {
            assert!(began.elapsed().as_secs() < 20, "the server got nothing");
            std::thread::sleep(Duration::from_millis(50));
        }
        kill(&mut s.lock().unwrap())
    });
    let killed = timed_run(
        &scenario,
        &dir.join("killed"),
        RerunTarget::Connect(url(port)),
        Some((half, kill_it)),
        deadline,
    );
    kill(&mut server.lock().unwrap());
    // A listener that takes the connection and never answers, closed half-way through.
    let port = free_port();
    let stop = Arc::new(AtomicBool::new(false));
    let listener = silent_listener(port, Arc::clone(&stop));
    let st = Arc::clone(&stop);
    let close: Box<dyn FnOnce() + Send> = Box::new(move || st.store(true, Ordering::SeqCst));
    let silent = timed_run(
        &scenario,
        &dir.join("silent"),
        RerunTarget::Connect(url(port)),
        Some((half, close)),
        deadline,
    );
    stop.store(true, Ordering::SeqCst);
    let received = listener.join().unwrap();
    assert!(received > 0, "the silent listener was connected to");

    for (case, (wall, rrd)) in [
        ("nobody", (wall, rrd)),
        ("killed", killed),
        ("silent", silent),
    ] {
        eprintln!("{case}: {wall:?} (file only: {base:?})");
        assert!(
            wall < limit,
            "{case}: {wall:?} against {base:?} for the file alone"
        );
        verify(&rrd);
        assert_eq!(count(&rows(&rrd), psi, "Scalars:scalars"), n, "{case}");
        let case_csv = rrd.with_file_name("timeseries.csv");
        assert!(
            std::fs::read(&case_csv).unwrap() == csv,
            "{case}: CSV differs"
        );
    }
    // The killed server had been receiving the run before it went away.
    let got = count(&rows(&live), psi, "Scalars:scalars");
    assert!(got > 0 && got < n, "killed server got {got} of {n} rows");
}

#[test]
fn a_listening_viewer_receives_every_row() {
    let _serial = serial();
    let dir = scratch("viewer-live");
    let scenario = Scenario::load(&shortened("harmonic-steer", 2.0, &dir)).unwrap();
    let port = free_port();
    let live = dir.join("live.rrd");
    let mut server = rerun_server(port, &live);
    let (_, rrd) = timed_run(
        &scenario,
        &dir.join("run"),
        RerunTarget::Connect(url(port)),
        None,
        Duration::from_secs(60),
    );
    let n = read_csv(&dir.join("run/timeseries.csv")).1.len() as u64;
    // The server writes as it receives; give it a moment, then stop it.
    let psi = "/plots/steering/psi";
    let began = Instant::now();
    while count(&rows(&live), psi, "Scalars:scalars") < n && began.elapsed().as_secs() < 10 {
        std::thread::sleep(Duration::from_millis(200));
    }
    kill(&mut server);
    verify(&rrd);
    let got = rows(&live);
    let file = rows(&rrd);
    assert_eq!(count(&got, psi, "Scalars:scalars"), n);
    for entity in ["/world/train/tractor", "/world/train/seeder/wheel41"] {
        assert_eq!(
            count(&got, entity, "Transform3D:mat3x3"),
            count(&file, entity, "Transform3D:mat3x3"),
            "{entity}"
        );
    }
    assert!(got.contains_key("/viewport"), "the layout was streamed");
    // A live viewer's time cursor follows the newest row (the file's keeps the default):
    // rerun prints the enum as its value, PlayState::Following = 3.
    let time = table(&live, "/time_panel");
    assert_eq!(time.len(), 1, "{time:?}");
    assert_eq!(
        time[0]
            .get("TimePanelBlueprint:play_state")
            .map(String::as_str),
        Some("3"),
        "{time:?}"
    );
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

/// `scripts/screenshot` opens a short recording in a real viewer (Xvfb, software Vulkan)
/// and writes a picture at two times; each is checked by region: the 3D views on the
/// soil-coloured background of the layout, the plots dark with coloured curves, and the
/// pictures differ where the time shows. Skipped, with the reason printed, where the
/// script cannot install its tools (not root, no apt-get).
#[test]
fn screenshots_of_a_real_viewer_are_not_blank() {
    let _serial = serial();
    let dir = scratch("viewer-shots");
    let scenario = Scenario::load(&shortened("harmonic-steer", 2.0, &dir)).unwrap();
    let columns = Arc::new(Columns::new(&scenario));
    let mut rec = RerunSink::new(&RerunTarget::File, &scenario, &columns, &dir)
        .unwrap()
        .unwrap();
    run(&scenario, &columns, &mut [&mut rec]);
    drop(rec);
    let script = root().join("scripts/screenshot");
    let out = Command::new(&script)
        .arg(dir.join("recording.rrd"))
        .args(["--at", "0.5", "--at", "2", "--out"])
        .arg(&dir)
        .args(["--name", "shot", "--timeout", "300"])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(3) {
        eprintln!("skipped: scripts/screenshot cannot run here: {said}");
        return;
    }
    assert!(out.status.success(), "scripts/screenshot: {said}");
    let shots: Vec<_> = ["shot-t0.5.png", "shot-t2.png"]
        .iter()
        .map(|f| decode(&dir.join(f)))
        .collect();
    // The layout: 3D views on the left two fifths (the train above the field), the
    // status text below them, the plots on the right, the time panel at the bottom.
    let (train, field) = ([0.0, 0.06, 0.4, 0.4], [0.0, 0.47, 0.4, 0.72]);
    let plots = [0.41, 0.06, 1.0, 0.83];
    let soil = |p: &[u8]| p == [118, 92, 62];
    let dark = |p: &[u8]| p.iter().all(|c| *c < 40);
    // A curve: a saturated colour (one channel well above another).
    let curve = |p: &[u8]| {
        let (max, min) = (*p.iter().max().unwrap(), *p.iter().min().unwrap());
        max > 120 && max - min > 80
    };
    for (i, shot) in shots.iter().enumerate() {
        assert_eq!((shot.0, shot.1), (1600, 1000), "shot {i}");
        let s = share(shot, train, soil);
        assert!(s > 0.3, "shot {i}: the train view is {s:.2} soil");
        let s = share(shot, field, soil);
        assert!(s > 0.3, "shot {i}: the field view is {s:.2} soil");
        // Something besides the soil in the train view: the train.
        let s = share(shot, train, |p| {
            !soil(p) && !p.iter().all(|c| c.abs_diff(p[0]) < 3)
        });
        assert!(
            s > 0.01,
            "shot {i}: the train view shows {s:.3} of other colours"
        );
        let s = share(shot, plots, dark);
        assert!(s > 0.5, "shot {i}: the plots are {s:.2} dark background");
        let s = share(shot, plots, curve);
        assert!(s > 0.005, "shot {i}: the plots show {s:.4} of curves");
    }
    // The time moved between them: the status text and the plots' cursors differ.
    let differ = shots[0]
        .2
        .chunks(3)
        .zip(shots[1].2.chunks(3))
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        differ > 2000,
        "the two pictures differ in {differ} pixels only"
    );
}
