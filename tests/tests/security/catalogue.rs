//! The attacks of issue #13 on an open run, each with what it may do: be dropped (the CSV
//! unchanged) or stop the run with an error that names it.

use super::*;

/// The attacks of issue #13, each with what it may do to an open run.
pub(super) fn attacks() -> Vec<(&'static str, Attack, Expect)> {
    let forged_run: &'static [&'static str] = &["did not send", "outside the run"];
    vec![
        (
            "random bytes and foreign runs on every key",
            Box::new(|o: &Outsider| {
                o.wait_for_step(20);
                let mut x = 0x9e37_79b9_7f4a_7c15u64;
                let mut keys = vec![o.keys.control()];
                for i in 0..4 {
                    keys.extend([o.keys.up(i), o.keys.forward(i), o.keys.backward(i)]);
                }
                for round in 0..200u64 {
                    for k in &keys {
                        x ^= x << 13;
                        x ^= x >> 7;
                        x ^= x << 17;
                        let mut b = b"AT".to_vec();
                        b.extend_from_slice(&proto::PROTOCOL_VERSION.to_le_bytes());
                        b.extend_from_slice(&x.to_le_bytes()[..(round % 8) as usize]);
                        o.put(k, b);
                        let other = Envelope::new(
                            RunId(round),
                            Sender::Coordinator,
                            1,
                            Body::Step {
                                t: 0.0,
                                h: 1.0,
                                steer: None,
                            },
                        );
                        o.put(k, proto::encode(&other));
                    }
                }
            }),
            Expect::Unchanged,
        ),
        (
            "replays of everything seen, identical",
            Box::new(|o: &Outsider| {
                o.wait_for_step(60);
                let mut seen: Vec<_> = o.seen.lock().unwrap().clone();
                if o.blind {
                    // Behind the access control nothing is seen: replay made-up passes,
                    // each twice, on every hitch key.
                    let keys = (1..3).flat_map(|i| [o.keys.forward(i), o.keys.backward(i)]);
                    seen = keys.map(|k| (k.clone(), o.guess(&k).1)).collect();
                    seen.extend(seen.clone());
                }
                assert!(!seen.is_empty(), "nothing to replay");
                for (k, b) in seen.iter().rev().take(400) {
                    o.put(k, b.clone());
                }
            }),
            Expect::Unchanged,
        ),
        (
            "a bit-flipped Backward for a future step",
            Box::new(|o: &Outsider| {
                o.wait_for_step(30);
                let (mut env, _) = o.last_on(&o.keys.backward(2)).unwrap();
                if let Body::Backward { load, .. } = &mut env.body {
                    load.f0[0] = f64::from_bits(load.f0[0].to_bits() ^ 1 << 40);
                }
                for ahead in [2, 5, 50, 280] {
                    env.step += ahead;
                    o.put(&o.keys.backward(2), proto::encode(&env));
                }
            }),
            Expect::Unchanged,
        ),
        (
            "far-future floods on the hitch keys",
            Box::new(|o: &Outsider| {
                o.wait_for_step(30);
                let (env, _) = o.last_on(&o.keys.forward(1)).unwrap();
                for k in 0..300 {
                    let mut e = env.clone();
                    e.step += 10 + k;
                    o.put(&o.keys.forward(1), proto::encode(&e));
                }
            }),
            Expect::Unchanged,
        ),
        (
            "a conflicting duplicate of a hitch message",
            Box::new(|o: &Outsider| {
                o.wait_for_step(30);
                let (mut env, _) = o.last_on(&o.keys.backward(1)).unwrap();
                if let Body::Backward { load, .. } = &mut env.body {
                    load.f0[0] += 8.0;
                }
                o.put(&o.keys.backward(1), proto::encode(&env));
            }),
            Expect::Stopped(&["two different", "outside the run"]),
        ),
        (
            "wrong senders on every key",
            Box::new(|o: &Outsider| {
                o.wait_for_step(30);
                let (env, _) = o.last_on(&o.keys.forward(1)).unwrap();
                for s in [Sender::Coordinator, Sender::Unit(2), Sender::Unit(7)] {
                    let mut e = env.clone();
                    e.sender = s;
                    o.put(&o.keys.forward(1), proto::encode(&e));
                    o.put(&o.keys.up(1), proto::encode(&e));
                }
            }),
            Expect::Unchanged,
        ),
        (
            "fake liveliness tokens, declared and withdrawn",
            Box::new(|o: &Outsider| {
                o.wait_for_step(30);
                for key in [
                    o.keys.alive(7),
                    o.keys.alive(1),
                    o.keys.alive(u32::MAX),
                    o.keys.coordinator_alive(),
                ] {
                    let t = o.session.liveliness().declare_token(key).wait().unwrap();
                    std::thread::sleep(Duration::from_millis(20));
                    drop(t);
                }
                std::thread::sleep(Duration::from_millis(400));
            }),
            Expect::Unchanged,
        ),
        (
            "a forged Stop",
            Box::new(|o: &Outsider| {
                o.wait_for_step(30).unwrap();
                o.forge(
                    &o.keys.control(),
                    Sender::Coordinator,
                    0,
                    Body::Stop {
                        reason: "forged".into(),
                    },
                );
            }),
            Expect::Stopped(forged_run),
        ),
        (
            "a forged Observe seven seconds ahead",
            Box::new(|o: &Outsider| {
                let n = o.wait_for_step(30).unwrap();
                o.forge(
                    &o.keys.control(),
                    Sender::Coordinator,
                    n,
                    Body::Observe {
                        t: 7.3,
                        dense: false,
                        steer: None,
                    },
                );
            }),
            Expect::Stopped(&["did not send", "two different", "outside the run"]),
        ),
        (
            "a forged Step for the next step",
            Box::new(|o: &Outsider| {
                let n = o.wait_for_step(30).unwrap();
                o.forge(
                    &o.keys.control(),
                    Sender::Coordinator,
                    n + 1,
                    Body::Step {
                        t: 0.3,
                        h: 0.02,
                        steer: None,
                    },
                );
            }),
            Expect::Stopped(&["did not send", "two different", "outside the run"]),
        ),
        (
            "a forged Failed",
            Box::new(|o: &Outsider| {
                let n = o.wait_for_step(30).unwrap();
                o.forge(
                    &o.keys.up(1),
                    Sender::Unit(1),
                    n,
                    Body::Failed {
                        reason: "forged".into(),
                        waiting_on: None,
                    },
                );
            }),
            Expect::Stopped(&["failed: forged"]),
        ),
        (
            "messages of 10 000 run ids",
            Box::new(|o: &Outsider| {
                o.wait_for_step(10);
                for r in 0..10_000u64 {
                    let e = Envelope::new(
                        RunId(r),
                        Sender::Coordinator,
                        1,
                        Body::Commit { accept: false },
                    );
                    o.put(&o.keys.control(), proto::encode(&e));
                }
            }),
            Expect::Unchanged,
        ),
    ]
}
