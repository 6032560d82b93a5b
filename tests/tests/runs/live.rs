//! Real time and live input in process: a paced run keeps the wall clock, and the live
//! steering key drops and counts bad input and falls back to the safe value.

use super::*;
use coordinator::LiveOptions;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// A free loopback port for a live session's endpoint.
pub(crate) fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The column `name` of a CSV's rows.
fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[i]).collect()
}

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&text(&dir.join("summary.json"))).unwrap()
}

/// A 5 s run at `--pace 1` takes 5 s ± 5 %, and its lateness stays below one step.
#[test]
fn a_paced_run_keeps_the_wall_clock() {
    let dir = scratch("paced");
    let path = shortened("straight", 5.0, &dir);
    let mut opts = in_process(path, dir.join("run"));
    opts.config.live = LiveOptions {
        pace: Some(1.0),
        ..Default::default()
    };
    let out = coordinator::run(&opts).unwrap();
    // The run loop's time, from the first row to the last (not the set-up before it,
    // the static equilibrium, nor the figures drawn after).
    let wall = out.report.wall.as_secs_f64();
    assert!(
        (wall - 5.0).abs() <= 0.25,
        "a 5 s run at pace 1 took {wall} s"
    );
    let (header, rows) = read_csv(&out.dir.join("timeseries.csv"));
    assert_eq!(header.last().map(String::as_str), Some("lateness"));
    let lateness = column(&header, &rows, "lateness");
    assert!(lateness.iter().all(|l| *l > -0.001), "{lateness:?}");
    // Below one step (0.01 s): about zero when the run keeps pace (the median within
    // 2 ms). A machine shared with other work (the tests beside this one, a sweep on
    // every core, on 2 cores) preempts the run now and then for a few ms more, which
    // the run reports: at most 10 % of the rows, none 10 steps late.
    let mut sorted = lateness.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    assert!(median < 0.002, "median lateness {median} s");
    let late: Vec<f64> = lateness.iter().copied().filter(|l| *l >= 0.01).collect();
    assert!(
        late.len() * 10 <= rows.len() && late.iter().all(|l| *l < 0.1),
        "late rows (more than one step, 0.01 s): {late:?} of {}",
        rows.len()
    );
    let pace = &summary(&out.dir)["run"]["pace"];
    assert_eq!(pace["factor"], 1.0);
    let worst = lateness.iter().copied().fold(f64::MIN, f64::max);
    assert!(
        pace["max_lateness_seconds"].as_f64().unwrap() >= worst,
        "{pace}"
    );
    assert_eq!(
        pace["kept_pace"],
        late.is_empty() && pace["late_steps"] == 0,
        "{pace}"
    );
}

/// Garbage, NaN, out-of-range values and another run's input on the live key are
/// dropped and counted, the last good value is kept, and when the input stops the safe
/// value takes over after the scenario's timeout.
#[test]
fn bad_live_input_is_dropped_and_silence_falls_back_to_the_safe_value() {
    let dir = scratch("live-input");
    let live_text = std::fs::read_to_string(scenario("live-steer"))
        .unwrap()
        .replace("duration = 60.0", "duration = 2.5")
        .replace("steady_from = 20.0", "steady_from = 1.0")
        .replace("safe = 0.0 ", "safe = 0.05")
        .replace("timeout = 0.5 ", "timeout = 0.3 ");
    assert!(live_text.contains("safe = 0.05") && live_text.contains("timeout = 0.3 "));
    let path = dir.join("live.toml");
    std::fs::write(&path, live_text).unwrap();
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let mut opts = in_process(path, dir.join("run"));
    opts.config.live = LiveOptions {
        pace: Some(1.0),
        listen: vec![endpoint.clone()],
        name: Some(format!("bad-input-{}", std::process::id())),
        ..Default::default()
    };
    let name = opts.config.live.name.clone().unwrap();
    let run = std::thread::spawn(move || coordinator::run(&opts));

    // A client: learn the run's id from its state, then send bad input and good.
    let session = net::open(&net::NetOptions {
        listen: vec!["tcp/127.0.0.1:0".into()],
        connect: vec![endpoint],
        ..Default::default()
    })
    .unwrap();
    let state = session
        .declare_subscriber(proto::keys::live_state(&name))
        .wait()
        .unwrap();
    let publisher = net::publisher(&session, proto::keys::live_input(&name)).unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    assert!(
        net::wait_matching(&publisher, deadline).unwrap(),
        "the run never subscribed"
    );
    let first = state
        .recv_timeout(deadline.saturating_duration_since(Instant::now()))
        .unwrap()
        .expect("a state row");
    let row: serde_json::Value = serde_json::from_slice(&first.payload().to_bytes()).unwrap();
    let id = row["run"].as_str().unwrap().to_string();
    // Issue #26 item 11 adds: ψ = π/3 exactly (refused as everywhere), "NaN" in a
    // string (malformed, not a bare NaN), a bare -Infinity, and an 8 MB document
    // (malformed, and counted).
    let huge = format!(
        r#"{{"run": "{id}", "angle": 0.1, "pad": "{}"}}"#,
        "x".repeat(8 << 20)
    );
    let bad: [Vec<u8>; 8] = [
        b"\x00\xffnot json".to_vec(),
        format!(r#"{{"run": "{id}", "angle": NaN}}"#).into_bytes(),
        net::live::encode_input(&id, 1.2),
        net::live::encode_input("0000000000000000", 0.1),
        net::live::encode_input(&id, std::f64::consts::PI / 3.0),
        format!(r#"{{"run": "{id}", "angle": "NaN"}}"#).into_bytes(),
        format!(r#"{{"run": "{id}", "angle": -Infinity}}"#).into_bytes(),
        huge.into_bytes(),
    ];
    let put = |bytes: Vec<u8>| publisher.put(bytes).wait().unwrap();
    put(net::live::encode_input(&id, 0.1));
    for b in bad {
        put(b);
        std::thread::sleep(Duration::from_millis(20));
    }
    // Good input for 0.5 s, then silence; the last simulated time heard then.
    let until = Instant::now() + Duration::from_millis(500);
    while Instant::now() < until {
        put(net::live::encode_input(&id, 0.1));
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut last_t = 0.0;
    while let Ok(Some(s)) = state.try_recv() {
        let row: serde_json::Value = serde_json::from_slice(&s.payload().to_bytes()).unwrap();
        last_t = row["values"]["time"].as_f64().unwrap();
    }
    let out = run.join().unwrap().unwrap();

    let (header, rows) = read_csv(&out.dir.join("timeseries.csv"));
    let (time, psi) = (
        column(&header, &rows, "time"),
        column(&header, &rows, "psi"),
    );
    // Only the safe and the good value were ever used: the bad ones were dropped.
    assert!(psi.iter().all(|p| *p == 0.05 || *p == 0.1), "{psi:?}");
    let last_good = psi
        .iter()
        .rposition(|p| *p == 0.1)
        .expect("the good input was used");
    let fallback = time[last_good + 1];
    // The safe value is back `timeout` (0.3 s) after the input stopped (pace 1: the
    // simulated time follows the wall clock), give or take the latency of the delivery.
    assert!(
        fallback >= last_t + 0.25 && fallback <= last_t + 0.3 + 0.2,
        "input stopped at t ≈ {last_t} s, the safe value came back at t = {fallback} s"
    );
    assert!(psi[last_good + 1..].iter().all(|p| *p == 0.05));
    let live = &summary(&out.dir)["run"]["live"];
    for (kind, n) in [
        ("malformed", 3),
        ("not-finite", 2),
        ("out-of-range", 2),
        ("other-run", 1),
    ] {
        assert_eq!(live["rejected"][kind], n, "{kind}: {live}");
    }
    assert!(live["accepted"].as_u64().unwrap() >= 10, "{live}");
    assert!(live["fallbacks"].as_u64().unwrap() >= 1, "{live}");
    assert_eq!(live["run_id"], id.as_str());
    let _ = session.close().wait();
}
