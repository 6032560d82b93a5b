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
    /// Behind the access control the outsider sees nothing of the run: it guesses.
    blind: bool,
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
        if self.blind {
            std::thread::sleep(Duration::from_millis(300));
            return Some(steps);
        }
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

    /// The last message seen on `key`, decoded, with its bytes; a blind outsider makes
    /// up a plausible one.
    fn last_on(&self, key: &str) -> Option<(Envelope, Vec<u8>)> {
        let seen = self.seen.lock().unwrap();
        let found = seen
            .iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, b)| (proto::decode(b).unwrap(), b.clone()));
        found.or_else(|| self.blind.then(|| self.guess(key)))
    }

    /// A well-formed message for `key` at step 30.
    fn guess(&self, key: &str) -> (Envelope, Vec<u8>) {
        let stage = proto::Stage::new(proto::Evaluation::Step, proto::Phase::Stage(1));
        let unit = |k: &str| -> u32 {
            k.split('/')
                .nth(4)
                .and_then(|x| x.parse().ok())
                .unwrap_or(1)
        };
        let (sender, body) = if key.ends_with("/forward") {
            let motion = proto::HitchMotion {
                position: [1.0; 3],
                velocity: [2.0; 3],
            };
            let body = Body::Forward {
                stage,
                accel: Some([0.1; 3]),
                motion: Some(motion),
            };
            (Sender::Unit(unit(key) - 1), body)
        } else {
            let load = proto::HitchLoad {
                f0: [38804.0, 1.0, 2.0],
                k: [[100.0; 3]; 3],
            };
            (Sender::Unit(unit(key)), Body::Backward { stage, load })
        };
        let env = Envelope::new(self.run, sender, 30, body);
        let bytes = proto::encode(&env);
        (env, bytes)
    }
}

/// How the run's peers link: in the open, or `--secure` with a certificates folder
/// made for one unit more than the train has (the outsider holds that extra unit's
/// valid certificate of the run's CA, with its own access control switched off).
#[derive(Clone)]
enum Net {
    Open,
    Secure(PathBuf),
}

impl Net {
    fn options(&self, who: net::secure::Who, connect: Vec<String>) -> NetOptions {
        match self {
            Net::Open => NetOptions {
                listen: vec!["tcp/127.0.0.1:0".into()],
                connect,
                ..Default::default()
            },
            Net::Secure(certs) => NetOptions {
                listen: vec!["tls/127.0.0.1:0".into()],
                connect,
                secure: Some(certs.join(who.folder())),
                ..Default::default()
            },
        }
    }
}

/// Node threads of a secure run, each with its unit's identity.
fn start_secure_nodes(net: &Net, ep: &str, roles: &[Role]) -> Vec<JoinHandle<anyhow::Result<()>>> {
    roles
        .iter()
        .enumerate()
        .map(|(i, &role)| {
            let o = net.options(net::secure::Who::Unit(i as u32), vec![ep.to_string()]);
            std::thread::spawn(move || {
                let me = net::secure::Identity::load(o.secure.as_ref().unwrap())?;
                let token = net::RunToken::from_bytes(me.token());
                let s = net::open(&o)?;
                let r = node::runtime::serve_as(
                    &s,
                    role,
                    i as u64,
                    Duration::from_secs(30),
                    &token,
                    Some(i as u32),
                );
                let _ = s.close().wait();
                r
            })
        })
        .collect()
}

/// How an attacked run ended: its error, or its output folder.
fn attacked_run(
    path: &Path,
    out: PathBuf,
    token: &net::RunToken,
    attack: impl FnOnce(&Outsider) + Send + 'static,
) -> Result<PathBuf, String> {
    attacked_run_on(&Net::Open, path, out, token, attack)
}

fn attacked_run_on(
    net: &Net,
    path: &Path,
    out: PathBuf,
    token: &net::RunToken,
    attack: impl FnOnce(&Outsider) + Send + 'static,
) -> Result<PathBuf, String> {
    use net::secure::Who;
    let s = Scenario::load(path).unwrap();
    let opts = Options {
        net: net.options(Who::Coordinator, vec![]),
        token: token.clone(),
        ..options()
    };
    let session = net::open(&opts.net).unwrap();
    let ep = net::locators(&session)[0].clone();
    let nodes = match net {
        Net::Open => start_nodes_with(&ep, &roles(&s), token),
        Net::Secure(_) => start_secure_nodes(net, &ep, &roles(&s)),
    };
    let mut engine = Lockstep::start(&s, &opts, Some(session)).map_err(|e| format!("{e:#}"))?;
    let outsider_session = match net {
        Net::Open => outsider_session(&ep),
        Net::Secure(_) => {
            let extra = Who::Unit(s.units.len() as u32);
            let mut c = net::zenoh_config(&net.options(extra, vec![ep.clone()])).unwrap();
            c.insert_json5("access_control/enabled", "false").unwrap();
            zenoh::open(c).wait().unwrap()
        }
    };
    let outsider = Outsider {
        blind: matches!(net, Net::Secure(_)),
        session: outsider_session,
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
    let result = coordinator::run_with(&s, &out, &mut engine, coordinator::RunSetup::quiet());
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

type Attack = Box<dyn FnOnce(&Outsider) + Send>;

#[test]
fn outsiders_cannot_change_results_silently() {
    let dir = scratch("attacks");
    let path = shortened("harmonic-steer", 4.0, &dir);
    let reference = run_in_process(&path, dir.join("ref"));
    let none = net::RunToken::none();
    for (i, (name, attack, expect)) in attacks().into_iter().enumerate() {
        let got = attacked_run(&path, dir.join(format!("attack-{i}")), &none, attack);
        check(name, &reference, got, expect);
    }
}

/// With --secure, none of the attacks reaches the run: every CSV is the undisturbed one.
#[test]
fn with_secure_no_attack_reaches_the_run() {
    let dir = scratch("attacks-secure");
    let path = shortened("harmonic-steer", 4.0, &dir);
    let reference = run_in_process(&path, dir.join("ref"));
    let certs = dir.join("certs");
    net::secure::issue(&certs, 4, false).unwrap();
    let net = Net::Secure(certs);
    let none = net::RunToken::none();
    for (i, (name, attack, _)) in attacks().into_iter().enumerate() {
        let got = attacked_run_on(&net, &path, dir.join(format!("attack-{i}")), &none, attack);
        check(name, &reference, got, Expect::Unchanged);
    }
}

/// The attacks of issue #13, each with what it may do to an open run.
fn attacks() -> Vec<(&'static str, Attack, Expect)> {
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
    coordinator::run_with(&s, &out, &mut engine, coordinator::RunSetup::quiet()).unwrap();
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
