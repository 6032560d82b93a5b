//! The security set-up checked for real: identity folders and their errors, the grant
//! table against the protocol's messages, and zenoh sessions on loopback showing that the
//! access control drops what a participant may not send and that a certificate of
//! another CA cannot connect.

use super::acl::{self, Message};
use super::{files, issue, Identity, Who};
use crate::{locators, zenoh_config, Event, Inbox, NetOptions};
use proto::{keys, Keys, Role, RunId};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use zenoh::key_expr::keyexpr;
use zenoh::{Session, Wait};

/// A fresh certificates folder for `units` units, unique to this test process and tag.
fn certs(tag: &str, units: u32) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("agritrain-net-secure-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    issue(&dir, units, false).unwrap();
    dir
}

#[test]
fn common_names_round_trip_and_reject_lookalikes() {
    for w in [Who::Coordinator, Who::Unit(0), Who::Unit(17)] {
        assert_eq!(Who::from_common_name(&w.common_name()), Some(w));
    }
    for bad in [
        "agritrain-unit-",
        "agritrain-unit-01",
        "agritrain-unit-+1",
        "agritrain-unit--1",
        "agritrain-unit-1x",
        "agritrain-Coordinator",
        "unit-1",
        "agritrain-unit-99999999999",
    ] {
        assert_eq!(Who::from_common_name(bad), None, "{bad}");
    }
}

/// Issue #26 item 7: a train of 2^32 − 1 units is refused at once, before any folder is
/// written (it wrote 36 208 folders in 60 s).
#[test]
fn certificates_for_too_many_units_are_refused_before_any_is_written() {
    let dir = std::env::temp_dir().join(format!("agritrain-certs-many-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for units in [0, proto::MAX_UNITS + 1, u32::MAX] {
        let e = format!("{:#}", issue(&dir, units, false).unwrap_err());
        assert!(e.contains("1 to 4096 units"), "{e}");
        assert!(!dir.exists(), "{} written for {units} units", dir.display());
    }
}

#[test]
fn issued_folders_load_with_their_identity_and_one_token() {
    let dir = certs("load", 3);
    let c = Identity::load(&dir.join("coordinator")).unwrap();
    assert_eq!((c.who(), c.units()), (Who::Coordinator, 3));
    for i in 0..3 {
        let u = Identity::load(&dir.join(format!("unit-{i}"))).unwrap();
        assert_eq!(u.who(), Who::Unit(i));
        assert_eq!(u.token(), c.token());
        assert!(u.same_run(&c));
    }
    assert_ne!(c.token(), [0; 32]);
    let text = std::fs::read_to_string(dir.join("unit-0").join(files::TOKEN)).unwrap();
    assert_eq!(text.trim().len(), 64);
    assert!(
        !format!("{c:?}").contains(text.trim()),
        "Debug shows the token"
    );
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&dir.join("ca/ca.key")), 0o600);
        assert_eq!(mode(&dir.join("unit-1")), 0o700);
        assert_eq!(mode(&dir.join("unit-1/key.pem")), 0o600);
        assert_eq!(mode(&dir.join("unit-1/token")), 0o600);
    }
    // A second run refuses to overwrite, and replaces everything with force.
    let err = issue(&dir, 2, false).unwrap_err().to_string();
    assert!(err.contains("--force"), "{err}");
    issue(&dir, 2, true).unwrap();
    assert!(!dir.join("unit-2").exists());
    let again = Identity::load(&dir.join("coordinator")).unwrap();
    assert!(!again.same_run(&c));
    assert_eq!(again.units(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_identity_folders_are_named_with_the_file() {
    let dir = certs("bad", 2);
    let other = certs("bad-other", 2);
    let unit = dir.join("unit-1");
    let err = |d: &Path| format!("{:#}", Identity::load(d).unwrap_err());

    assert!(err(&dir.join("nowhere")).contains("is not a folder"));
    std::fs::rename(unit.join("token"), unit.join("token.away")).unwrap();
    let e = err(&unit);
    assert!(e.contains("unit-1/token is missing"), "{e}");
    std::fs::rename(unit.join("token.away"), unit.join("token")).unwrap();

    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let key = unit.join("key.pem");
        std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o640)).unwrap();
        let e = err(&unit);
        assert!(
            e.contains("key.pem is open to its group") && e.contains("0640"),
            "{e}"
        );
        std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o600)).unwrap();
    }

    let token = unit.join("token");
    let good = std::fs::read(&token).unwrap();
    std::fs::write(&token, "+".repeat(64)).unwrap();
    assert!(err(&unit).contains("64 hex digits"));
    std::fs::write(&token, good).unwrap();

    // Another run's certificate and key in this folder: not issued by this CA.
    for f in ["cert.pem", "key.pem"] {
        std::fs::copy(other.join("unit-1").join(f), unit.join(f)).unwrap();
    }
    let e = err(&unit);
    assert!(e.contains("cert.pem was not issued by the CA"), "{e}");
    // Another identity's key beside this certificate.
    std::fs::copy(other.join("unit-1/ca.pem"), unit.join("ca.pem")).unwrap();
    std::fs::copy(other.join("unit-0/key.pem"), unit.join("key.pem")).unwrap();
    let e = err(&unit);
    assert!(e.contains("key.pem is not the key of"), "{e}");

    std::fs::write(dir.join("unit-0/units"), "0\n").unwrap();
    assert!(err(&dir.join("unit-0")).contains("is not a number of units"));
    std::fs::write(other.join("unit-1/units"), "1\n").unwrap();
    let e = err(&other.join("unit-1"));
    assert!(
        e.contains("is unit 1's, but") && e.contains("for 1 units"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&other);
}

/// Whether the table lets `by` send `message` on the concrete `key` to `to`.
fn allowed(units: u32, by: Who, to: Who, message: Message, key: &str) -> bool {
    let key = keyexpr::new(key).unwrap();
    acl::grants(units).iter().any(|g| {
        g.by == by
            && g.to.contains(&to)
            && g.message == message
            && keyexpr::new(&g.key).unwrap().includes(key)
    })
}

#[test]
fn the_table_allows_the_protocol_and_nothing_across_it() {
    use Message::*;
    let n = 3;
    let k = Keys::new(RunId(0x1234));
    let c = Who::Coordinator;
    let u = Who::Unit;
    let lobby = keys::lobby_token(keys::Seat::Unit(1), Role::Hopper, 0xab);
    let configure = keys::configure(keys::Seat::Unit(1), Role::Hopper, 0xab);
    // Another unit's seat, and the open seat: no certificate takes a place not its own.
    let lobby_of_0 = keys::lobby_token(keys::Seat::Unit(0), Role::Tractor, 0xab);
    let configure_of_0 = keys::configure(keys::Seat::Unit(0), Role::Tractor, 0xab);
    let lobby_any = keys::lobby_token(keys::Seat::Any, Role::Hopper, 0xab);
    let configure_any = keys::configure(keys::Seat::Any, Role::Hopper, 0xab);
    // Every message and declaration of docs/protocol.md, sender → receiver.
    let protocol = [
        (c, u(1), Put, configure.clone()),
        (c, u(2), Put, k.control()),
        (c, u(0), DeclareSubscriber, k.up_all()),
        (c, u(1), LivelinessToken, k.coordinator_alive()),
        (c, u(1), DeclareLivelinessSubscriber, k.alive_all()),
        (c, u(2), DeclareLivelinessSubscriber, keys::lobby_all()),
        (u(1), c, Put, k.up(1)),
        (u(1), c, DeclareSubscriber, configure.clone()),
        (u(1), c, DeclareSubscriber, k.control()),
        (u(1), c, LivelinessToken, lobby.clone()),
        (u(1), c, LivelinessToken, k.alive(1)),
        (u(1), c, DeclareLivelinessSubscriber, k.coordinator_alive()),
        (u(0), u(1), Put, k.forward(1)),
        (u(1), u(0), Put, k.backward(1)),
        (u(1), u(0), DeclareSubscriber, k.forward(1)),
        (u(0), u(1), DeclareSubscriber, k.backward(1)),
        (u(2), u(1), Put, k.backward(2)),
    ];
    for (by, to, m, key) in &protocol {
        assert!(allowed(n, *by, *to, *m, key), "{by} → {to}: {m:?} {key}");
    }
    let forbidden = [
        (u(1), u(0), Put, k.control()),
        (u(1), c, Put, k.control()),
        (u(1), c, Put, k.up(0)),
        (u(1), u(2), Put, configure.clone()),
        (u(0), u(2), Put, k.forward(1)),
        (u(2), u(0), DeclareSubscriber, k.forward(1)),
        (u(1), c, LivelinessToken, k.alive(0)),
        (u(1), c, LivelinessToken, k.coordinator_alive()),
        (c, u(1), Put, k.up(1)),
        (u(3), c, Put, k.up(3)), // beyond the train
        (u(1), c, LivelinessToken, lobby_of_0.clone()),
        (u(1), c, DeclareSubscriber, configure_of_0.clone()),
        (u(1), c, LivelinessToken, lobby_any.clone()),
        (u(1), c, DeclareSubscriber, configure_any.clone()),
        (c, u(1), Put, configure_of_0.clone()),
        (c, u(1), Put, configure_any.clone()),
    ];
    for (by, to, m, key) in &forbidden {
        assert!(!allowed(n, *by, *to, *m, key), "{by} → {to}: {m:?} {key}");
    }
}

#[test]
fn secure_configs_take_tls_endpoints_only() {
    let dir = certs("endpoints", 1);
    let secure = Some(dir.join("unit-0"));
    let opts = |listen: &str, connect: &[&str]| NetOptions {
        listen: vec![listen.into()],
        connect: connect.iter().map(|c| c.to_string()).collect(),
        secure: secure.clone(),
        ..NetOptions::default()
    };
    assert!(zenoh_config(&opts("tls/127.0.0.1:0", &["tls/10.0.0.1:7447"])).is_ok());
    let err = zenoh_config(&opts("tls/127.0.0.1:0", &["tcp/10.0.0.1:7447"]))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("\"tcp/10.0.0.1:7447\"") && err.contains("tls/10.0.0.1:7447"),
        "{err}"
    );
    // Endpoints from a config file count too.
    let file = dir.join("zenoh.json5");
    std::fs::write(
        &file,
        r#"{ mode: "peer", listen: { endpoints: ["tcp/127.0.0.1:0"] } }"#,
    )
    .unwrap();
    let from_file = NetOptions {
        config_file: Some(file),
        secure: secure.clone(),
        ..NetOptions::default()
    };
    let err = zenoh_config(&from_file).unwrap_err().to_string();
    assert!(
        err.contains("tcp/127.0.0.1:0") && err.contains("listen/endpoints"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

// ---- zenoh sessions on loopback -------------------------------------------------------

const RUN: &str = "agritrain/run/00000000000000ab";

/// Options of a session with the identity `who` of `certs`.
fn options(certs: &Path, who: Who, connect: &[String]) -> NetOptions {
    NetOptions {
        listen: vec!["tls/127.0.0.1:0".into()],
        connect: connect.to_vec(),
        secure: Some(certs.join(who.folder())),
        ..NetOptions::default()
    }
}

/// A session with `who`'s identity; `acl: false` leaves out the access control, as a
/// participant who rewrote its own configuration would.
fn session(certs: &Path, who: Who, connect: &[String], acl: bool) -> Session {
    let mut c = zenoh_config(&options(certs, who, connect)).unwrap();
    if !acl {
        c.insert_json5("access_control/enabled", "false").unwrap();
    }
    zenoh::open(c).wait().unwrap()
}

/// Collect the payloads that arrive in `inbox` until `until`.
fn drain(inbox: &mut Inbox, until: Instant) -> Vec<(String, Vec<u8>)> {
    let mut got = Vec::new();
    while let Some(e) = inbox.next(until) {
        if let Event::Message { key, bytes } = e {
            got.push((key, bytes));
        }
    }
    got
}

/// Put `payload` on `key` from `from` every 20 ms until `inbox` has it (the links and
/// declarations are then in place) or 10 s have passed.
fn until_heard(from: &Session, key: &str, payload: &[u8], inbox: &mut Inbox) -> bool {
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        from.put(key, payload.to_vec()).wait().unwrap();
        let step = Instant::now() + Duration::from_millis(20);
        while let Some(e) = inbox.next(step) {
            if matches!(&e, Event::Message { key: k, bytes } if k == key && bytes == payload) {
                return true;
            }
        }
    }
    false
}

#[test]
fn access_control_confines_each_party_to_its_keys() {
    let dir = certs("acl", 3);
    let c = session(&dir, Who::Coordinator, &[], true);
    let ep = locators(&c);
    assert!(ep[0].starts_with("tls/127.0.0.1:"), "{ep:?}");
    let u0 = session(&dir, Who::Unit(0), &ep, true);
    let u1 = session(&dir, Who::Unit(1), &ep, true);
    // Unit 1's and unit 2's identities in sessions without access control of their own:
    // only the others' rules stand in their way.
    let rogue1 = session(&dir, Who::Unit(1), &ep, false);
    let rogue2 = session(&dir, Who::Unit(2), &ep, false);

    let control = format!("{RUN}/control");
    let mut at_c = Inbox::new("coordinator");
    at_c.subscribe(&c, &control).unwrap();
    at_c.subscribe(&c, &format!("{RUN}/node/*/up")).unwrap();
    let mut at_u0 = Inbox::new("unit 0");
    at_u0.subscribe(&u0, &control).unwrap();
    // Unit 1 listens for unit 0's forward pass; rogue unit 2 tries to overhear it.
    let forward = format!("{RUN}/hitch/1/forward");
    let mut at_u1 = Inbox::new("unit 1");
    at_u1.subscribe(&u1, &forward).unwrap();
    let mut at_rogue2 = Inbox::new("rogue unit 2");
    at_rogue2.subscribe(&rogue2, &forward).unwrap();

    // What is allowed arrives: this also shows that every session is linked.
    assert!(until_heard(&c, &control, b"coordinator", &mut at_u0));
    assert!(until_heard(&u0, &forward, b"pass", &mut at_u1));
    let up = |i: u32| format!("{RUN}/node/{i}/up");
    assert!(until_heard(&u1, &up(1), b"unit 1", &mut at_c));
    assert!(until_heard(&rogue1, &up(1), b"rogue 1", &mut at_c));
    assert!(until_heard(&rogue2, &up(2), b"rogue 2", &mut at_c));

    // What is not allowed never arrives, while the allowed traffic goes on.
    for _ in 0..50 {
        for s in [&u1, &rogue1, &rogue2] {
            s.put(&control, b"forged".to_vec()).wait().unwrap();
        }
        rogue1.put(up(0), b"forged".to_vec()).wait().unwrap();
        rogue2.put(up(1), b"forged".to_vec()).wait().unwrap();
        c.put(&control, b"coordinator".to_vec()).wait().unwrap();
        u0.put(&forward, b"pass".to_vec()).wait().unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    let until = Instant::now() + Duration::from_millis(500);
    let (got_c, got_u0) = (drain(&mut at_c, until), drain(&mut at_u0, until));
    let (got_u1, got_r2) = (drain(&mut at_u1, until), drain(&mut at_rogue2, until));
    let forged = |got: &[(String, Vec<u8>)]| got.iter().filter(|(_, b)| b == b"forged").count();
    assert_eq!(
        forged(&got_c),
        0,
        "the coordinator received forged messages: {:?}",
        got_c
            .iter()
            .filter(|(_, b)| b == b"forged")
            .map(|(k, _)| k)
            .collect::<std::collections::BTreeSet<_>>()
    );
    assert_eq!(forged(&got_u0), 0, "unit 0 received a forged command");
    assert!(got_u0.iter().filter(|(_, b)| b == b"coordinator").count() > 40);
    assert!(got_u1.iter().filter(|(_, b)| b == b"pass").count() > 40);
    assert!(
        got_r2.is_empty(),
        "unit 2 overheard unit 0's passes to unit 1"
    );
    for s in [c, u0, u1, rogue1, rogue2] {
        let _ = s.close().wait();
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_certificate_of_another_ca_cannot_connect() {
    let dir = certs("ca-a", 3);
    let other = certs("ca-b", 3);
    let c = session(&dir, Who::Coordinator, &[], true);
    let ep = locators(&c);
    let mut cfg = zenoh_config(&options(&other, Who::Unit(0), &ep)).unwrap();
    cfg.insert_json5("connect/timeout_ms", "2000").unwrap();
    let began = Instant::now();
    let opened = zenoh::open(cfg).wait();
    assert!(opened.is_err(), "a session of another CA connected");
    assert!(began.elapsed() < Duration::from_secs(10));
    // The same with this run's identity connects at once.
    let mut cfg = zenoh_config(&options(&dir, Who::Unit(0), &ep)).unwrap();
    cfg.insert_json5("connect/timeout_ms", "2000").unwrap();
    let s = zenoh::open(cfg)
        .wait()
        .expect("this run's identity connects");
    let _ = s.close().wait();
    let _ = c.close().wait();
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&other);
}
