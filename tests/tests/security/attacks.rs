//! An outsider on the run's network (a second zenoh session, linked like any peer)
//! replays, forges, floods and bit-flips the run's messages while it goes, as the
//! attacks of issue #13 did. Without `--secure` each attack must be dropped (the CSV is
//! byte-identical to the undisturbed run) or stop the run with an error that names it;
//! none may change a result silently or panic.

use super::*;
use proto::keys::Seat;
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

/// The catalogue of attacks on an open run.
#[path = "catalogue.rs"]
mod catalogue;
use catalogue::attacks;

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
        .declare_token(proto::keys::lobby_token(Seat::Any, Role::Tractor, 1))
        .wait()
        .unwrap();
    let liar = outsider_session(&ep);
    let _liar_token = liar
        .liveliness()
        .declare_token(proto::keys::lobby_token(Seat::Any, Role::Tractor, 2))
        .wait()
        .unwrap();
    let liar2 = liar.clone();
    let configured = Arc::new(AtomicBool::new(false));
    let leaked = configured.clone();
    let _answers = liar
        .declare_subscriber(proto::keys::configure(Seat::Any, Role::Tractor, 2))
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
        liar.put(
            proto::keys::configure(Seat::Any, role, *id),
            proto::encode(&e),
        )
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

/// Issue #26 item 3, the back-off: a silent peer squats the lobby token of the tractor's
/// node id before that node comes. The claim it never answers must not keep that id out
/// for good: the real node appears a second later and is asked again after the back-off,
/// and the run completes as the undisturbed one (before, the id was passed over and no
/// node appeared for unit 0 within the node timeout).
#[test]
fn a_silent_squatter_does_not_keep_a_node_out() {
    let dir = scratch("lobby-squat");
    let path = shortened("straight", 1.0, &dir);
    let reference = run_in_process(&path, dir.join("ref"));
    let s = Scenario::load(&path).unwrap();
    let token = net::RunToken::random().unwrap();
    let (session, ep) = coordinator_session();
    let id = net::random_id();
    let squatter = outsider_session(&ep);
    let _squat = squatter
        .liveliness()
        .declare_token(proto::keys::lobby_token(Seat::Any, Role::Tractor, id))
        .wait()
        .unwrap();
    let _deaf = squatter
        .declare_subscriber(proto::keys::configure(Seat::Any, Role::Tractor, id))
        .callback(|_| {})
        .wait()
        .unwrap();
    let opts = Options {
        token: token.clone(),
        node_timeout: Duration::from_secs(12),
        ..options()
    };
    let (ep2, t2) = (ep.clone(), token.clone());
    let tractor = std::thread::spawn(move || {
        // After the coordinator's first claim went to the squatter alone.
        std::thread::sleep(Duration::from_millis(1500));
        let s = net::open(&NetOptions {
            listen: vec!["tcp/127.0.0.1:0".into()],
            connect: vec![ep2],
            ..Default::default()
        })?;
        let r = node::runtime::serve(&s, Role::Tractor, id, Duration::from_secs(30), &t2);
        let _ = s.close().wait();
        r
    });
    let others = start_nodes_with(&ep, &roles(&s)[1..], &token);
    let mut engine = Lockstep::start(&s, &opts, Some(session)).unwrap_or_else(|e| panic!("{e:#}"));
    let out = dir.join("dist");
    std::fs::create_dir_all(&out).unwrap();
    coordinator::run_with(&s, &out, &mut engine, coordinator::RunSetup::quiet()).unwrap();
    engine.stop("test done");
    for n in others.into_iter().chain([tractor]) {
        n.join().unwrap().unwrap();
    }
    assert_same(&reference, &out);
    let _ = squatter.close().wait();
}

/// Issue #26 item 3, `--secure`: the holder of a spare certificate of the run's CA
/// (certs for 4 units, a train of 3) declares the lobby tokens of every real node's id
/// under every seat and listens on their configure keys, before the nodes come, and
/// never answers. The access control lets its certificate sit only in unit 3's seat,
/// which no unit of the train takes: the run completes as the undisturbed one.
#[test]
fn a_spare_certificate_cannot_hold_the_lobby() {
    use net::secure::Who;
    let dir = scratch("lobby-spare");
    let path = shortened("straight", 1.0, &dir);
    let reference = run_in_process(&path, dir.join("ref"));
    let certs = dir.join("certs");
    net::secure::issue(&certs, 4, false).unwrap();
    let net = Net::Secure(certs);
    let s = Scenario::load(&path).unwrap();
    let opts = Options {
        net: net.options(Who::Coordinator, vec![]),
        token: net::RunToken::none(),
        ..options()
    };
    let session = net::open(&opts.net).unwrap();
    let ep = net::locators(&session)[0].clone();
    let spare = Who::Unit(s.units.len() as u32);
    let mut c = net::zenoh_config(&net.options(spare, vec![ep.clone()])).unwrap();
    c.insert_json5("access_control/enabled", "false").unwrap();
    let holder = zenoh::open(c).wait().unwrap();
    let claims = Arc::new(Mutex::new(Vec::new()));
    let mut held = Vec::new();
    let mut deaf = Vec::new();
    for (i, u) in s.units.iter().enumerate() {
        // The secure test nodes serve unit i with node id i (start_secure_nodes).
        for seat in [
            Seat::Any,
            Seat::Unit(i as u32),
            Seat::Unit(s.units.len() as u32),
        ] {
            let token = proto::keys::lobby_token(seat, u.role, i as u64);
            held.push(holder.liveliness().declare_token(token).wait().unwrap());
            let seen = claims.clone();
            let key = proto::keys::configure(seat, u.role, i as u64);
            deaf.push(
                holder
                    .declare_subscriber(key.clone())
                    .callback(move |_| seen.lock().unwrap().push(key.clone()))
                    .wait()
                    .unwrap(),
            );
        }
    }
    std::thread::sleep(Duration::from_millis(500));
    let nodes = start_secure_nodes(&net, &ep, &roles(&s));
    let mut engine = Lockstep::start(&s, &opts, Some(session)).unwrap_or_else(|e| panic!("{e:#}"));
    let out = dir.join("dist");
    std::fs::create_dir_all(&out).unwrap();
    coordinator::run_with(&s, &out, &mut engine, coordinator::RunSetup::quiet()).unwrap();
    engine.stop("test done");
    for n in nodes {
        n.join().unwrap().unwrap();
    }
    assert_same(&reference, &out);
    let claims = claims.lock().unwrap();
    assert!(
        claims.is_empty(),
        "the spare certificate received claims on {claims:?}"
    );
    let _ = holder.close().wait();
}
