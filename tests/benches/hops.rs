//! What one hop costs on this machine (issue #9, numbers for BENCHMARKS.md): the round
//! trip of a 120-byte message (a hitch message is about this size) between two
//! processes' worth of sockets on loopback, raw and through zenoh.
//!
//! `cargo bench --workspace --bench hops` (every variant), `-- tcp zenoh-unix-ll-spin`
//! (those, in that order). The variants:
//!
//! - `tcp`: a raw TCP ping-pong (TCP_NODELAY), the echo a thread blocking in `read`: the
//!   floor of any messaging over loopback.
//! - `zenoh-<tcp|unix>[-ll][-spin|-block]`: two zenoh sessions with the configuration
//!   the run uses (`net::open`: peers, express, real-time priority) over a TCP or unix
//!   socket link, with zenoh's low-latency transport (`-ll`) or not, each end waiting in
//!   its [`Inbox`] with the default spin budget (`-spin`) or parking at once (`-block`).
//!
//! The two zenoh sessions live in one process (threads), which to zenoh is exactly two
//! processes linked over the socket; the echo thread is a node, the pinging one the
//! coordinator.

use net::{Event, Inbox, NetOptions};
use std::io::{Read, Write};
use std::time::{Duration, Instant};
use zenoh::Wait;

const SIZE: usize = 120;
const WARM: usize = 300;
const COUNT: usize = 5000;

/// Median and p99 of round trips [s].
fn stats(mut rtts: Vec<f64>) -> (f64, f64) {
    rtts.sort_by(f64::total_cmp);
    (rtts[rtts.len() / 2], rtts[rtts.len() * 99 / 100])
}

fn raw_tcp() -> (f64, f64) {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let echo = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        s.set_nodelay(true).unwrap();
        let mut buf = [0u8; SIZE];
        while s.read_exact(&mut buf).is_ok() {
            s.write_all(&buf).unwrap();
        }
    });
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.set_nodelay(true).unwrap();
    let msg = [7u8; SIZE];
    let mut buf = [0u8; SIZE];
    let mut rtts = Vec::with_capacity(COUNT);
    for i in 0..WARM + COUNT {
        let t0 = Instant::now();
        s.write_all(&msg).unwrap();
        s.read_exact(&mut buf).unwrap();
        if i >= WARM {
            rtts.push(t0.elapsed().as_secs_f64());
        }
    }
    drop(s);
    echo.join().unwrap();
    stats(rtts)
}

struct Zenoh {
    unix: bool,
    lowlatency: bool,
    spin: bool,
}

fn zenoh_rtt(v: &Zenoh, n: usize) -> (f64, f64) {
    let dir = std::env::temp_dir().join(format!("agritrain-hops-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let listen = |who: &str| {
        if v.unix {
            format!("unixsock-stream/{}", dir.join(who).display())
        } else {
            "tcp/127.0.0.1:0".to_string()
        }
    };
    let opts = |who: &str, connect: Vec<String>| NetOptions {
        listen: vec![listen(who)],
        connect,
        lease: Some(Duration::from_millis(net::LOCAL_LEASE_MS)),
        lowlatency: Some(v.lowlatency),
        spin: Some(if v.spin {
            Duration::from_micros(net::DEFAULT_SPIN_US)
        } else {
            Duration::ZERO
        }),
        ..Default::default()
    };
    let a = net::open(&opts("a.sock", vec![])).unwrap();
    let ep = net::locators(&a)[0].clone();
    let b = net::open(&opts("b.sock", vec![ep])).unwrap();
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
            inbox_b.next(Instant::now() + Duration::from_secs(1))
        {
            pub_b.put(bytes).wait().unwrap();
        }
        let _ = b.close().wait();
    });
    assert!(net::wait_matching(&pub_a, Instant::now() + Duration::from_secs(10)).unwrap());
    std::thread::sleep(Duration::from_millis(300));
    let payload = vec![7u8; SIZE];
    let mut rtts = Vec::with_capacity(COUNT);
    for i in 0..WARM + COUNT {
        let t0 = Instant::now();
        pub_a.put(payload.clone()).wait().unwrap();
        match inbox_a.next(Instant::now() + Duration::from_secs(2)) {
            Some(Event::Message { .. }) => {}
            _ => panic!("no echo"),
        }
        if i >= WARM {
            rtts.push(t0.elapsed().as_secs_f64());
        }
    }
    drop(pub_a);
    echo.join().unwrap();
    let _ = a.close().wait();
    let _ = std::fs::remove_dir_all(&dir);
    stats(rtts)
}

fn main() {
    let mut variants = vec!["tcp".to_string()];
    for link in ["tcp", "unix"] {
        for ll in ["", "-ll"] {
            for wait in ["-block", "-spin"] {
                variants.push(format!("zenoh-{link}{ll}{wait}"));
            }
        }
    }
    let only: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let chosen = if only.is_empty() {
        variants.clone()
    } else {
        only
    };
    for (n, name) in chosen.iter().enumerate() {
        let (median, p99) = if name == "tcp" {
            raw_tcp()
        } else {
            assert!(
                variants.contains(name),
                "{name:?}: the variants are {variants:?}"
            );
            let v = Zenoh {
                unix: name.contains("-unix"),
                lowlatency: name.contains("-ll"),
                spin: name.ends_with("-spin"),
            };
            zenoh_rtt(&v, n)
        };
        println!(
            "{name:<22} RTT median {:6.1} µs, p99 {:7.1} µs; one way {:5.1} µs",
            median * 1e6,
            p99 * 1e6,
            median * 0.5e6
        );
    }
}
