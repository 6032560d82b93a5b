//! Distributed harmonic run against the messaging floor (numbers for BENCHMARKS.md), open
//! and with `--secure` (TLS with mutual authentication and access control).
//!
//! `cargo bench --workspace --bench distributed` (all three), `-- secure open macro` (those,
//! in that order); `macro` is the open transport in macro-step coupling (H = 50 ms), and
//! prints the in-process run of the same coupling beside it.
//!
//! 1. The zenoh round trip between two peers on loopback with the configuration the run
//!    uses (`net`), message size as a hitch message; one-way latency = RTT / 2. The keys
//!    are the control and `up` keys, which the access control lets the coordinator and
//!    unit 0 use.
//! 2. The 60 s harmonic scenario: the coordinator and three nodes, each node a thread
//!    with its own zenoh session linked over loopback (to zenoh exactly what separate
//!    processes are; the test suite runs the real binaries).
//! 3. Time per step against one-way latency × sequential hops per step.

use leader::{Lockstep, Options};
use net::secure::Who;
use net::{Event, Inbox, NetOptions};
use scenario::Scenario;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Open (plain TCP), or secure with the identities in a certificates folder.
#[derive(Clone)]
struct Variant {
    name: &'static str,
    certs: Option<PathBuf>,
}

impl Variant {
    /// Options of `who`'s session, listening on a fresh loopback port.
    fn options(&self, who: Who, connect: Vec<String>) -> NetOptions {
        let scheme = if self.certs.is_some() { "tls" } else { "tcp" };
        NetOptions {
            listen: vec![format!("{scheme}/127.0.0.1:0")],
            connect,
            secure: self.certs.as_ref().map(|c| c.join(who.folder())),
            ..Default::default()
        }
    }
}

fn round_trip(v: &Variant) -> (f64, f64) {
    let a = net::open(&v.options(Who::Coordinator, vec![])).unwrap();
    let ep = net::locators(&a)[0].clone();
    let b = net::open(&v.options(Who::Unit(0), vec![ep])).unwrap();
    let keys = proto::Keys::new(proto::RunId(0xbe));
    let (ping, pong) = (keys.control(), keys.up(0));
    let mut inbox_a = Inbox::new("a");
    inbox_a.subscribe(&a, &pong).unwrap();
    let pub_a = net::publisher(&a, ping.clone()).unwrap();
    let echo = std::thread::spawn(move || {
        let mut inbox_b = Inbox::new("b");
        inbox_b.subscribe(&b, &ping).unwrap();
        let pub_b = net::publisher(&b, pong).unwrap();
        assert!(net::wait_matching(&pub_b, Instant::now() + Duration::from_secs(10)).unwrap());
        while let Some(Event::Message { bytes, .. }) =
            inbox_b.next(Instant::now() + Duration::from_secs(2))
        {
            pub_b.put(bytes).wait().unwrap();
        }
    });
    assert!(net::wait_matching(&pub_a, Instant::now() + Duration::from_secs(10)).unwrap());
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

/// The harmonic run distributed: (set-up time, the run's report).
fn distributed(v: &Variant, s: &Scenario, dir: &Path) -> (Duration, coordinator::Report) {
    let opts = Options {
        net: v.options(Who::Coordinator, vec![]),
        spawn: false,
        ..Options::default()
    };
    let session = net::open(&opts.net).unwrap();
    let ep = net::locators(&session)[0].clone();
    let nodes: Vec<_> = s
        .units
        .iter()
        .enumerate()
        .map(|(i, u)| {
            let role = u.role;
            let o = v.options(Who::Unit(i as u32), vec![ep.clone()]);
            std::thread::spawn(move || {
                let s = net::open(&o).unwrap();
                // A secure node holds its identity's token and announces itself by its
                // unit (as the node binaries do).
                let (token, id, unit) = match &o.secure {
                    Some(dir) => {
                        let me = net::secure::Identity::load(dir).unwrap();
                        (
                            net::RunToken::from_bytes(me.token()),
                            i as u64,
                            Some(i as u32),
                        )
                    }
                    None => (net::RunToken::none(), net::random_id(), None),
                };
                node::runtime::serve_as(&s, role, id, Duration::from_secs(30), &token, unit)
                    .unwrap();
                let _ = s.close().wait();
            })
        })
        .collect();
    let began = Instant::now();
    let mut engine = Lockstep::start(s, &opts, Some(session)).unwrap();
    let setup = began.elapsed();
    let outcome =
        coordinator::run_with(s, dir, &mut engine, coordinator::RunSetup::quiet()).unwrap();
    engine.stop("bench done");
    for n in nodes {
        n.join().unwrap();
    }
    (setup, outcome.report)
}

fn main() {
    let only: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let dir = std::env::temp_dir().join(format!(
        "agritrain-bench-distributed-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let certs = dir.join("certs");
    net::secure::issue(&certs, 3, false).unwrap();
    let variants = [
        Variant {
            name: "open",
            certs: None,
        },
        Variant {
            name: "secure",
            certs: Some(certs),
        },
        Variant {
            name: "macro",
            certs: None,
        },
    ];

    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let exact = Scenario::load(&root.join("scenarios/harmonic-steer.toml")).unwrap();
    let mut macro_steps = exact.clone();
    macro_steps.schedule.coupling = dynamics::Coupling::Macro {
        step: 0.05,
        load: dynamics::LoadForecast::Linear,
    };
    let s = &exact;
    let n = s.units.len() as f64;
    let stages = s.schedule.method.tableau().stages() as f64;
    let stride = (s.schedule.output_interval / s.schedule.step).round();
    // Hops per step: Step + s·2(n−1) + (n−1) + Done; an output every `stride` steps adds
    // an Observe round 1 + 2(n−1) + (n−1) + 1 and saves stage 0 of the next step, 2(n−1).
    let per_step = 1.0 + stages * 2.0 * (n - 1.0) + (n - 1.0) + 1.0;
    let per_output = (1.0 + 2.0 * (n - 1.0) + (n - 1.0) + 1.0) - 2.0 * (n - 1.0);
    let hops = per_step + per_output / stride;
    // The variants named on the command line, in that order (to alternate), or both.
    let chosen: Vec<&Variant> = if only.is_empty() {
        variants.iter().collect()
    } else {
        only.iter()
            .map(|o| {
                variants.iter().find(|v| v.name == o).unwrap_or_else(|| {
                    panic!("{o:?}: the variants are `open`, `secure` and `macro`")
                })
            })
            .collect()
    };
    for v in chosen {
        let (median, p99) = round_trip(v);
        println!(
            "[{}] zenoh round trip on loopback: median {:.1} µs, p99 {:.1} µs",
            v.name,
            median * 1e6,
            p99 * 1e6
        );
        let out = dir.join(v.name);
        std::fs::create_dir_all(&out).unwrap();
        let alone = v.name == "macro";
        let s = if alone { &macro_steps } else { &exact };
        // Macro steps: Step + a track, a backward and a closing pass per hitch + Done, and
        // an Observe round (Observe + Sample) at every output.
        let hops = if alone {
            let stride = (s.schedule.output_interval / 0.05).round();
            1.0 + 3.0 * (n - 1.0) + 1.0 + 2.0 / stride
        } else {
            hops
        };
        if alone {
            let began = Instant::now();
            let mut engine = coordinator::InProcess::new(s).unwrap();
            let inproc = dir.join("macro-in-process");
            std::fs::create_dir_all(&inproc).unwrap();
            coordinator::run_with(s, &inproc, &mut engine, coordinator::RunSetup::quiet()).unwrap();
            let wall = began.elapsed().as_secs_f64();
            println!(
                "[macro] in process: {:.2} s, {:.1}× real time",
                wall,
                s.schedule.duration / wall
            );
        }
        let (setup, report) = distributed(v, s, &out);
        let wall = report.wall.as_secs_f64();
        let steps = report.steps as f64;
        let per = wall / steps;
        let floor = median / 2.0 * hops;
        println!(
            "[{}] setup (discovery, configure): {:.2} s",
            v.name,
            setup.as_secs_f64()
        );
        println!(
            "[{}] distributed harmonic {} s, RK4 h = {} s: {} (macro) steps in {:.2} s: {:.0} steps/s, {:.1}× real time",
            v.name, s.schedule.duration, s.schedule.step, steps, wall, steps / wall, s.schedule.duration / wall
        );
        println!(
            "[{}] time per step {:.1} µs; hops per step {:.1}; floor (RTT/2 × hops) {:.1} µs; ratio {:.2}",
            v.name,
            per * 1e6,
            hops,
            floor * 1e6,
            per / floor
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
