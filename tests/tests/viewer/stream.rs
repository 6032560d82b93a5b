//! The live stream to a viewer: one that is missing, vanishes mid-run or never reads
//! neither stops nor slows the run, and one that listens receives every row.

use super::*;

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

/// A live viewer gets frames (at most `viewer::FRAME_RATE` a second): every row of every
/// plot series, and the scene of each frame's newest row, the last row's among them.
#[test]
fn a_listening_viewer_receives_every_row() {
    let _serial = serial();
    let dir = scratch("viewer-live");
    let scenario = Scenario::load(&shortened("harmonic-steer", 2.0, &dir)).unwrap();
    let port = free_port();
    let live = dir.join("live.rrd");
    let mut server = rerun_server(port, &live);
    let began_run = Instant::now();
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
    assert_eq!(
        count(
            &got,
            "/plots/fig6_wheel_speeds/axle1/omega11",
            "Scalars:scalars"
        ),
        n
    );
    // The scene: at most FRAME_RATE frames a second of the run's wall time, at
    // least one (the last row's), never more than the file's one per row.
    let wall = began_run.elapsed().as_secs_f64();
    for entity in ["/world/train/tractor", "/world/train/seeder/wheel41"] {
        let frames = count(&got, entity, "Transform3D:mat3x3");
        assert_eq!(count(&file, entity, "Transform3D:mat3x3"), n, "{entity}");
        assert!(
            frames >= 1 && frames <= n && frames as f64 <= viewer::FRAME_RATE * wall + 2.0,
            "{entity}: {frames} frames of {n} rows in {wall:.1} s"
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
