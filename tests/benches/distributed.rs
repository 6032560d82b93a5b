//! Distributed harmonic run against the messaging floor (numbers for BENCHMARKS.md).
//!
//! `cargo bench --workspace --bench distributed`
//!
//! 1. The zenoh round trip between two peers on loopback with the configuration the run
//!    uses (`net`), message size as a hitch message; one-way latency = RTT / 2.
//! 2. The 60 s harmonic scenario: the coordinator and three nodes, each node a thread
//!    with its own zenoh session linked over loopback TCP (to zenoh exactly what separate
//!    processes are; the test suite runs the real binaries).
//! 3. Time per step against one-way latency × sequential hops per step.

use coordinator::lockstep::{Lockstep, Options};
use coordinator::scenario::Scenario;
use net::{Event, Inbox, NetOptions};
use std::time::{Duration, Instant};
use zenoh::Wait;

fn round_trip() -> (f64, f64) {
    let a = net::open(&NetOptions {
        listen: vec!["tcp/127.0.0.1:0".into()],
        ..Default::default()
    })
    .unwrap();
    let ep = net::locators(&a)[0].clone();
    let b = net::open(&NetOptions {
        listen: vec!["tcp/127.0.0.1:0".into()],
        connect: vec![ep],
        ..Default::default()
    })
    .unwrap();
    let (ping, pong) = ("bench/ping", "bench/pong");
    let mut inbox_a = Inbox::new("a");
    inbox_a.subscribe(&a, pong).unwrap();
    let pub_a = net::publisher(&a, ping.into()).unwrap();
    let echo = std::thread::spawn(move || {
        let mut inbox_b = Inbox::new("b");
        inbox_b.subscribe(&b, ping).unwrap();
        let pub_b = net::publisher(&b, pong.into()).unwrap();
        net::wait_matching(&pub_b, Instant::now() + Duration::from_secs(10)).unwrap();
        while let Some(Event::Message { bytes, .. }) =
            inbox_b.next(Instant::now() + Duration::from_secs(2))
        {
            pub_b.put(bytes).wait().unwrap();
        }
    });
    net::wait_matching(&pub_a, Instant::now() + Duration::from_secs(10)).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let payload = vec![7u8; 120]; // a Forward message is about this size
    let mut rtts = Vec::new();
    for i in 0..3000 {
        let t0 = Instant::now();
        pub_a.put(payload.clone()).wait().unwrap();
        match inbox_a.next(Instant::now() + Duration::from_secs(2)) {
            Some(Event::Message { .. }) => {}
            _ => panic!("no echo"),
        }
        if i >= 200 {
            rtts.push(t0.elapsed().as_secs_f64());
        }
    }
    drop(pub_a);
    echo.join().unwrap();
    rtts.sort_by(f64::total_cmp);
    (rtts[rtts.len() / 2], rtts[rtts.len() * 99 / 100])
}

fn main() {
    let (median, p99) = round_trip();
    println!(
        "zenoh round trip on loopback: median {:.1} µs, p99 {:.1} µs",
        median * 1e6,
        p99 * 1e6
    );
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let path = root.join("scenarios/harmonic-steer.toml");
    let s = Scenario::load(&path).unwrap();
    let n = s.units.len() as f64;
    let stages = s.schedule.method.tableau().stages() as f64;
    let stride = (s.schedule.output_interval / s.schedule.step).round();
    // Hops per step: Step + s·2(n−1) + (n−1) + Done; an output every `stride` steps adds
    // an Observe round 1 + 2(n−1) + (n−1) + 1 and saves stage 0 of the next step, 2(n−1).
    let per_step = 1.0 + stages * 2.0 * (n - 1.0) + (n - 1.0) + 1.0;
    let per_output = (1.0 + 2.0 * (n - 1.0) + (n - 1.0) + 1.0) - 2.0 * (n - 1.0);
    let hops = per_step + per_output / stride;
    let dir = std::env::temp_dir().join("agritrain-bench-distributed");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let opts = Options {
        spawn: false,
        ..Options::default()
    };
    let session = net::open(&opts.net).unwrap();
    let ep = net::locators(&session)[0].clone();
    let nodes: Vec<_> = s
        .units
        .iter()
        .map(|u| {
            let role = u.role;
            let ep = ep.clone();
            std::thread::spawn(move || {
                let s = net::open(&NetOptions {
                    listen: vec!["tcp/127.0.0.1:0".into()],
                    connect: vec![ep],
                    ..Default::default()
                })
                .unwrap();
                node::runtime::serve(&s, role, net::random_id(), Duration::from_secs(30)).unwrap();
                let _ = s.close().wait();
            })
        })
        .collect();
    let began = Instant::now();
    let mut engine = Lockstep::start(&s, &opts, Some(session)).unwrap();
    let setup = began.elapsed();
    let outcome =
        coordinator::run_with(&s, &dir, &mut engine, &coordinator::Extras::none()).unwrap();
    engine.stop("bench done");
    for n in nodes {
        n.join().unwrap();
    }
    let wall = outcome.report.wall.as_secs_f64();
    let steps = outcome.report.steps as f64;
    let per = wall / steps;
    let floor = median / 2.0 * hops;
    println!("setup (discovery, configure): {:.2} s", setup.as_secs_f64());
    println!("distributed harmonic 60 s, RK4 h = {} s: {} steps in {:.2} s: {:.0} steps/s, {:.1}× real time", s.schedule.step, steps, wall, steps / wall, 60.0 / wall);
    println!(
        "time per step {:.1} µs; hops per step {:.1}; floor (RTT/2 × hops) {:.1} µs; ratio {:.2}",
        per * 1e6,
        hops,
        floor * 1e6,
        per / floor
    );
}
