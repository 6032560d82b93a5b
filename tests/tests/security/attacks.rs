//! An outsider on the run's network (a second zenoh session, linked like any peer)
//! replays, forges, floods and bit-flips the run's messages while it goes, as the
//! attacks of issue #13 did. Without `--secure` each attack must be dropped (the CSV is
//! byte-identical to the undisturbed run) or stop the run with an error that names it;
//! none may change a result silently or panic.

use super::*;
use proto::{Body, Envelope, Keys, RunId, Sender};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Messages of the run as the outsider saw them.
type Seen = Arc<Mutex<Vec<(String, Vec<u8>)>>>;

/// What an attack may use: its own session, the run's keys, what it saw so far, and a
/// flag that says the run is over.
struct Outsider {
    session: zenoh::Session,
    keys: Keys,
    run: RunId,
    seen: Seen,
    done: Arc<AtomicBool>,
}

impl Outsider {
    fn put(&self, key: &str, bytes: Vec<u8>) {
        self.session.put(key.to_string(), bytes).wait().unwrap();
    }

    fn forge(&self, key: &str, sender: Sender, step: u64, body: Body) {
        self.put(
            key,
            proto::encode(&Envelope::new(self.run, sender, step, body)),
        );
    }

    /// Wait until the run has gone `steps` steps (seen on the control key).
    fn wait_for_step(&self, steps: u64) -> Option<u64> {
        let began = std::time::Instant::now();
        while began.elapsed() < Duration::from_secs(60) && !self.done.load(Ordering::Relaxed) {
            let last = self.seen.lock().unwrap().iter().rev().find_map(|(k, b)| {
                (k == &self.keys.control())
                    .then(|| proto::decode(b).ok())
                    .flatten()
            });
            if let Some(env) = last {
                if env.step >= steps {
                    return Some(env.step);
                }
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        None
    }

    /// The last message seen on `key`, decoded, with its bytes.
    fn last_on(&self, key: &str) -> Option<(Envelope, Vec<u8>)> {
        let seen = self.seen.lock().unwrap();
        seen.iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, b)| (proto::decode(b).unwrap(), b.clone()))
    }
}

/// How an attacked run ended: its error, or its output folder.
fn attacked_run(
    path: &Path,
    out: PathBuf,
    token: &net::RunToken,
    attack: impl FnOnce(&Outsider) + Send + 'static,
) -> Result<PathBuf, String> {
    let s = Scenario::load(path).unwrap();
    let (session, ep) = coordinator_session();
    let nodes = start_nodes_with(&ep, &roles(&s), token);
    let opts = Options {
        token: token.clone(),
        ..options()
    };
    let mut engine = Lockstep::start(&s, &opts, Some(session)).map_err(|e| format!("{e:#}"))?;
    let outsider = Outsider {
        session: outsider_session(&ep),
        keys: Keys::new(engine.run_id()),
        run: engine.run_id(),
        seen: Arc::default(),
        done: Arc::default(),
    };
    let seen = outsider.seen.clone();
    let _spy = outsider
        .session
        .declare_subscriber(format!("agritrain/run/{}/**", engine.run_id()))
        .callback(move |m| {
            seen.lock().unwrap().push((
                m.key_expr().to_string(),
                m.payload().to_bytes().into_owned(),
            ));
        })
        .wait()
        .unwrap();
    let done = outsider.done.clone();
    let attacker = std::thread::spawn(move || {
        attack(&outsider);
        outsider
    });
    std::fs::create_dir_all(&out).unwrap();
    let result = coordinator::run_with(&s, &out, &mut engine, &coordinator::Extras::none());
    done.store(true, Ordering::Relaxed);
    engine.stop("test done");
    let outsider = attacker.join().expect("the attack itself panicked");
    let _ = outsider.session.close().wait();
    for n in nodes {
        // A node may end with an error (it saw a conflict), never with a panic.
        let _ = n.join().expect("a node panicked");
    }
    result.map(|_| out).map_err(|e| format!("{e:#}"))
}

fn outsider_session(ep: &str) -> zenoh::Session {
    net::open(&NetOptions {
        listen: vec!["tcp/127.0.0.1:0".into()],
        connect: vec![ep.to_string()],
        ..Default::default()
    })
    .unwrap()
}

/// Each attack: dropped (identical CSV) or stopped with an error containing `named`.
enum Expect {
    Unchanged,
    Stopped(&'static [&'static str]),
}

fn check(name: &str, reference: &Path, got: Result<PathBuf, String>, expect: Expect) {
    match &got {
        Ok(_) => println!("attack {name:?}: dropped, the run completed"),
        Err(e) => println!("attack {name:?}: the run stopped: {e}"),
    }
    match (got, expect) {
        (Ok(out), Expect::Unchanged) => assert_same(reference, &out),
        (Err(e), Expect::Stopped(words)) => {
            assert!(words.iter().any(|w| e.contains(w)), "{name}: {e}")
        }
        (Ok(out), Expect::Stopped(_)) => {
            // Stopping is allowed, not required, but the numbers must then be untouched.
            assert_same(reference, &out);
        }
        (Err(e), Expect::Unchanged) => panic!("{name}: the run stopped: {e}"),
    }
}

#[test]
fn outsiders_cannot_change_results_silently() {
    let dir = scratch("attacks");
    let path = shortened("harmonic-steer", 4.0, &dir);
    let reference = run_in_process(&path, dir.join("ref"));
    let none = net::RunToken::none();
    type Attack = Box<dyn FnOnce(&Outsider) + Send>;
    let forged_run: &[&str] = &["did not send", "outside the run"];
    let attacks: Vec<(&str, Attack, Expect)> = vec![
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
                            Body::Step { t: 0.0, h: 1.0 },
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
                let seen: Vec<_> = o.seen.lock().unwrap().clone();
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
                    Body::Observe { t: 7.3 },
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
                    Body::Step { t: 0.3, h: 0.02 },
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
    ];
    for (i, (name, attack, expect)) in attacks.into_iter().enumerate() {
        let got = attacked_run(&path, dir.join(format!("attack-{i}")), &none, attack);
        check(name, &reference, got, expect);
    }
}

#[test]
fn the_lobby_cannot_be_hijacked_with_a_token() {
    let dir = scratch("lobby");
    let path = shortened("straight", 2.0, &dir);
    let reference = run_in_process(&path, dir.join("ref"));
    let token = net::RunToken::random().unwrap();
    // Outsiders announce themselves as tractors before the real nodes: one never
    // answers, one answers every claim with a made-up proof.
    let (session, ep) = coordinator_session();
    let silent = outsider_session(&ep);
    let _silent_token = silent
        .liveliness()
        .declare_token(proto::keys::lobby_token(Role::Tractor, 1))
        .wait()
        .unwrap();
    let liar = outsider_session(&ep);
    let _liar_token = liar
        .liveliness()
        .declare_token(proto::keys::lobby_token(Role::Tractor, 2))
        .wait()
        .unwrap();
    let liar2 = liar.clone();
    let configured = Arc::new(AtomicBool::new(false));
    let leaked = configured.clone();
    let _answers = liar
        .declare_subscriber(proto::keys::configure(Role::Tractor, 2))
        .callback(move |m| {
            let Ok(env) = proto::decode(&m.payload().to_bytes()) else {
                return;
            };
            match env.body {
                Body::Claim { index, .. } => {
                    let body = Body::Claimed {
                        node: 2,
                        nonce: [1; 16],
                        proof: [2; 32],
                    };
                    let e = Envelope::new(env.run, Sender::Unit(index), 0, body);
                    let _ = liar2
                        .put(Keys::new(env.run).up(index), proto::encode(&e))
                        .wait();
                }
                Body::Configure(_) => leaked.store(true, Ordering::Relaxed),
                _ => {}
            }
        })
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let s = Scenario::load(&path).unwrap();
    let nodes = start_nodes_with(&ep, &roles(&s), &token);
    let opts = Options {
        token: token.clone(),
        ..options()
    };
    let mut engine = Lockstep::start(&s, &opts, Some(session)).unwrap();
    // A claim of another run reaches a node that serves this one: refused, with a reason.
    let other = RunId(0x0bad);
    let refusals = Arc::new(Mutex::new(Vec::new()));
    let r2 = refusals.clone();
    let _listen = liar
        .declare_subscriber(Keys::new(other).up_all())
        .callback(move |m| {
            if let Ok(Envelope {
                body: Body::Refused { reason, .. },
                ..
            }) = proto::decode(&m.payload().to_bytes())
            {
                r2.lock().unwrap().push(reason);
            }
        })
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let out = dir.join("dist");
    std::fs::create_dir_all(&out).unwrap();
    // The node ids are random: claim every tractor id the lobby ever showed.
    let ids: Vec<u64> = engine.node_ids();
    for id in &ids {
        let claim = Body::Claim {
            node: *id,
            index: 0,
            nonce: [5; 16],
        };
        let e = Envelope::new(other, Sender::Coordinator, 0, claim);
        let role = s.units[ids.iter().position(|x| x == id).unwrap()].role;
        liar.put(proto::keys::configure(role, *id), proto::encode(&e))
            .wait()
            .unwrap();
    }
    // A second coordinator on the same network takes none of the claimed nodes.
    let second = Lockstep::start(
        &s,
        &Options {
            node_timeout: Duration::from_secs(2),
            token: token.clone(),
            ..options()
        },
        Some(outsider_session(&ep)),
    );
    let err = format!(
        "{:#}",
        second.err().expect("the second coordinator found nodes")
    );
    assert!(
        err.contains("no node appeared within 2 s for unit 0"),
        "{err}"
    );
    coordinator::run_with(&s, &out, &mut engine, &coordinator::Extras::none()).unwrap();
    engine.stop("test done");
    for n in nodes {
        n.join().unwrap().unwrap();
    }
    assert_same(&reference, &out);
    assert!(
        !configured.load(Ordering::Relaxed),
        "an outsider received a configuration"
    );
    let refusals = refusals.lock().unwrap();
    assert_eq!(refusals.len(), ids.len(), "{refusals:?}");
    assert!(
        refusals.iter().all(|r| r.contains("serves run")),
        "{refusals:?}"
    );
}
