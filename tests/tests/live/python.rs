//! A Python eclipse-zenoh client (examples/python/keep_line.py) steers a paced
//! distributed run through the live key onto the line Y = 2 m, and a held table written
//! from the recorded ψ replays the run bit for bit in process.

use super::*;
use std::io::{BufRead, Write};
use std::process::{Command, Stdio};

/// Why the Python client cannot run here, if it cannot.
fn python_missing() -> Option<String> {
    match Command::new("python3")
        .args(["-c", "import zenoh"])
        .output()
    {
        Err(e) => Some(format!("python3 cannot be started: {e}")),
        Ok(o) if !o.status.success() => Some(format!(
            "python3 cannot import zenoh (pip install eclipse-zenoh==1.10.2; .ci/run does): {}",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or_default()
        )),
        Ok(_) => None,
    }
}

/// The live run's scenario turned into its replay: `[steering]` a held table of the
/// (time, ψ) of every row, as the CSV prints them (losslessly).
fn replay_scenario(live: &str, csv: &str) -> String {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (t, psi) = (
        header.iter().position(|h| *h == "time").unwrap(),
        header.iter().position(|h| *h == "psi").unwrap(),
    );
    let points: Vec<String> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            format!("[{}, {}]", f[t], f[psi])
        })
        .collect();
    let start = live.find("[steering]").unwrap();
    let end = start + live[start..].find("\n\n").unwrap();
    format!(
        "{}[steering]\nlaw = \"table\"\nhold = true\npoints = [{}]{}",
        &live[..start],
        points.join(", "),
        &live[end..]
    )
}

#[test]
fn a_python_client_steers_a_paced_run_and_the_recorded_table_replays_it() {
    if let Some(why) = python_missing() {
        // Straight to stderr, past the test harness's capture: a skip is never silent.
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED a_python_client_steers_a_paced_run…: {why}"
        );
        return;
    }
    let dir = scratch("live-python");
    let live_text = std::fs::read_to_string(scenario("live-steer"))
        .unwrap()
        .replace("duration = 60.0", "duration = 8.0")
        .replace("steady_from = 20.0", "steady_from = 4.0");
    let path = dir.join("live.toml");
    std::fs::write(&path, &live_text).unwrap();
    let s = Scenario::load(&path).unwrap();
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let client_at = format!("tcp/127.0.0.1:{port}");
    let name = format!("python-{}", std::process::id());
    let mut client = Command::new("python3")
        .arg(root().join("examples/python/keep_line.py"))
        .args(["--listen", &client_at, "--name", &name, "--idle-exit", "3"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    // Its first line says it listens and subscribes.
    let mut said = String::new();
    std::io::BufReader::new(client.stdout.take().unwrap())
        .read_line(&mut said)
        .unwrap();
    assert!(said.starts_with("keep_line:"), "{said:?}");

    let (session, ep) = coordinator_session();
    let nodes = start_nodes(&ep, &roles(&s));
    let mut engine = Lockstep::start(&s, &options(), Some(session)).unwrap();
    let out = dir.join("live");
    std::fs::create_dir_all(&out).unwrap();
    let cfg = coordinator::RunConfig {
        live: coordinator::LiveOptions {
            pace: Some(2.0),
            connect: vec![client_at],
            name: Some(name),
            ..Default::default()
        },
        ..coordinator::RunConfig::quiet()
    };
    let began = std::time::Instant::now();
    coordinator::run_engine(&s, &out, &mut engine, &cfg).unwrap();
    let wall = began.elapsed().as_secs_f64();
    engine.stop("test done");
    for n in nodes {
        n.join().unwrap().unwrap();
    }
    let _ = client.kill();
    let _ = client.wait();
    assert!(wall >= 3.9, "8 s at pace 2 took {wall} s");

    // The controller brought the tractor onto Y = 2 m.
    let (header, rows) = read_csv(&out.join("timeseries.csv"));
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let (y, psi) = (col("tractor.y"), col("psi"));
    let last = rows.last().unwrap();
    assert!((last[y] - 2.0).abs() < 0.05, "Y = {} m at the end", last[y]);
    let half = &rows[rows.len() / 2];
    assert!((half[y] - 2.0).abs() < 0.3, "Y = {} m half-way", half[y]);
    assert!(
        rows.iter().any(|r| r[psi] > 0.1),
        "the client never steered"
    );
    let live: serde_json::Value = serde_json::from_str(&text(&out.join("summary.json"))).unwrap();
    assert!(
        live["run"]["live"]["accepted"].as_u64().unwrap() > 100,
        "{live}"
    );

    // The recorded ψ, replayed as a held table in process, gives the same CSV to the
    // bit (but for the wall clock's lateness).
    let csv = text(&out.join("timeseries.csv"));
    let replay_path = dir.join("replay.toml");
    std::fs::write(&replay_path, replay_scenario(&live_text, &csv)).unwrap();
    let replay = run_in_process(&replay_path, dir.join("replay"));
    let replayed = text(&replay.join("timeseries.csv"));
    let without_lateness: Vec<&str> = csv.lines().map(|l| l.rsplit_once(',').unwrap().0).collect();
    assert_eq!(header.last().map(String::as_str), Some("lateness"));
    let replayed: Vec<&str> = replayed.lines().collect();
    assert_eq!(without_lateness.len(), replayed.len());
    if let Some(i) = (0..replayed.len()).find(|&i| without_lateness[i] != replayed[i]) {
        panic!(
            "the replay differs at line {}:\n{}\n{}",
            i + 1,
            without_lateness[i],
            replayed[i]
        );
    }
}

/// Without Python too: a held table (the replay of a live run) distributed, its values
/// sent in `Step` and `Observe`, equals the run in process to the bit.
#[test]
fn a_held_table_runs_distributed_as_in_process() {
    let dir = scratch("held-table");
    let live = std::fs::read_to_string(scenario("live-steer"))
        .unwrap()
        .replace("duration = 60.0", "duration = 1.0")
        .replace("steady_from = 20.0", "steady_from = 0.5");
    // A value held from 0.2 s, another from 0.53 s (between rows: held from the next
    // step boundary on), back to straight at 0.8 s.
    let csv = "time,psi\n0.0,0.0\n0.2,0.15\n0.53,-0.1\n0.8,0.0\n";
    let path = dir.join("held.toml");
    std::fs::write(&path, replay_scenario(&live, csv)).unwrap();
    let a = run_distributed(&path, dir.join("distributed"));
    let b = run_in_process(&path, dir.join("in-process"));
    assert_same(&a, &b);
    let (header, rows) = read_csv(&b.join("timeseries.csv"));
    let psi = header.iter().position(|h| h == "psi").unwrap();
    let at = |t: f64| rows.iter().find(|r| (r[0] - t).abs() < 1e-9).unwrap()[psi];
    assert_eq!(
        [at(0.1), at(0.2), at(0.5), at(0.54), at(0.9)],
        [0.0, 0.15, 0.15, -0.1, 0.0]
    );
}
