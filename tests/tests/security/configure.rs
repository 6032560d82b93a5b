//! Issue #26 item 12: a node without a run token takes any coordinator's claim, so
//! whoever reaches it can configure it. What it must not take is a deadline that makes it
//! wait for ever: a `Configure` asking for u64::MAX ms is refused by name, at once.

use super::*;
use net::claim::{Claim, Side};
use proto::keys::{configure, Seat};
use proto::{Body, Configure, Deadlines, Envelope, Keys, RunId, Sender};

#[test]
fn a_configure_with_endless_deadlines_is_refused() {
    let dir = scratch("endless-deadlines");
    let s = Scenario::load(&shortened("straight", 1.0, &dir)).unwrap();
    let (session, ep) = coordinator_session();
    let id = net::random_id();
    // The node's outcome comes over a channel, so that a node that took the deadlines
    // (and would wait for ever) fails the test at its own deadline instead of hanging it.
    let (done, outcome) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let s = net::open(&NetOptions {
            listen: vec!["tcp/127.0.0.1:0".into()],
            connect: vec![ep],
            ..Default::default()
        })?;
        let none = net::RunToken::none();
        let r = node::runtime::serve(&s, Role::Tractor, id, Duration::from_secs(20), &none);
        let _ = s.close().wait();
        let _ = done.send(r);
        anyhow::Ok(())
    });
    // The outsider's coordinator: claim the node, then configure it with deadlines of
    // u64::MAX ms and its proof over the node's nonce (the token is none: anyone can).
    let run = RunId(0x5eed);
    let keys = Keys::new(run);
    let answers = session.declare_subscriber(keys.up(0)).wait().unwrap();
    let lobby = net::publisher(&session, configure(Seat::Any, Role::Tractor, id)).unwrap();
    let until = std::time::Instant::now() + Duration::from_secs(20);
    assert!(
        net::wait_matching(&lobby, until).unwrap(),
        "the node never listened"
    );
    let mine = [7u8; 16];
    let claim = Body::Claim {
        node: id,
        index: 0,
        nonce: mine,
    };
    net::send(&lobby, &Envelope::new(run, Sender::Coordinator, 0, claim)).unwrap();
    let theirs = loop {
        let m = answers
            .recv_timeout(until.saturating_duration_since(std::time::Instant::now()))
            .unwrap()
            .expect("no answer to the claim");
        if let Ok(Envelope {
            body: Body::Claimed { nonce, .. },
            ..
        }) = proto::decode(&m.payload().to_bytes())
        {
            break nonce;
        }
    };
    let unit = leader::lockstep::unit_config(&s, s.models().remove(0));
    let state = s.start_members().unwrap().remove(0);
    let proof = net::RunToken::none().proof(
        Side::Coordinator,
        &Claim {
            run,
            node: id,
            index: 0,
        },
        &[&theirs],
    );
    let cfg = Configure {
        node: id,
        index: 0,
        units: 1,
        name: "tractor".into(),
        unit: unit.to_document().unwrap(),
        state: state.state,
        rate: state.rate,
        t0: state.t,
        memory: state.memory,
        parts: None,
        deadlines: Deadlines {
            neighbour_ms: u64::MAX,
            command_ms: u64::MAX,
        },
        proof,
    };
    let began = std::time::Instant::now();
    let body = Body::Configure(Box::new(cfg));
    net::send(&lobby, &Envelope::new(run, Sender::Coordinator, 0, body)).unwrap();
    let result = outcome
        .recv_timeout(Duration::from_secs(10))
        .expect("the node took deadlines of u64::MAX ms and waits on");
    let err = format!("{:#}", result.unwrap_err());
    assert!(
        err.contains("deadline") && err.contains("one hour"),
        "{err}"
    );
    assert!(
        began.elapsed() < Duration::from_secs(5),
        "{:?}",
        began.elapsed()
    );
    let _ = session.close().wait();
}
