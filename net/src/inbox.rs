//! One queue for everything a participant receives: messages from its subscriptions
//! and liveliness changes, so that a single wait with a deadline covers them all.
//! Messages that are not for this run or not of this protocol are dropped and counted
//! ([`Drops`]).

use crate::drops::{DropKind, Drops};
use proto::{decode, DecodeError, Envelope, RunId};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::Duration;
use std::time::Instant;
use zenoh::sample::SampleKind;
use zenoh::{Session, Wait};

/// Something that arrived.
#[derive(Debug)]
pub enum Event {
    /// Raw bytes on a key.
    Message { key: String, bytes: Vec<u8> },
    /// A liveliness token appeared (true) or went away (false).
    Liveliness { key: String, alive: bool },
}

/// How long [`Inbox::next`] polls for a message before it parks the thread, by default
/// [µs]. Parking and waking a thread costs ~45 µs per hop on a small VM, more than a
/// zenoh hop itself; most lockstep answers come within this budget, so the waiting
/// thread is still running when they do (docs/protocol.md, "Waiting").
pub const DEFAULT_SPIN_US: u64 = 300;

/// The spin budget of this process's inboxes [µs] ([`set_spin`]).
static SPIN_US: AtomicU64 = AtomicU64::new(DEFAULT_SPIN_US);

/// Set how long the inboxes made from now on in this process poll before parking
/// (zero: park at once). [`crate::open`] sets it from [`crate::NetOptions::spin`].
pub fn set_spin(spin: Duration) {
    SPIN_US.store(spin.as_micros() as u64, Ordering::Relaxed);
}

/// The spin budget new inboxes get.
pub fn spin() -> Duration {
    Duration::from_micros(SPIN_US.load(Ordering::Relaxed))
}

/// The queue and the subscriptions feeding it.
pub struct Inbox {
    tx: mpsc::Sender<Event>,
    rx: mpsc::Receiver<Event>,
    subscriptions: Vec<zenoh::pubsub::Subscriber<()>>,
    drops: Drops,
    /// How long [`Inbox::next`] polls before it blocks.
    spin: Duration,
}

impl Inbox {
    pub fn new(owner: &str) -> Self {
        let (tx, rx) = mpsc::channel();
        Self {
            tx,
            rx,
            subscriptions: Vec::new(),
            drops: Drops::new(owner),
            spin: spin(),
        }
    }

    /// Poll for `spin` before blocking in [`Inbox::next`] (zero: block at once).
    pub fn set_spin(&mut self, spin: Duration) {
        self.spin = spin;
    }

    /// Deliver messages published on `key` (may contain wildcards) into this inbox.
    pub fn subscribe(&mut self, session: &Session, key: &str) -> anyhow::Result<()> {
        let tx = self.tx.clone();
        let sub = session
            .declare_subscriber(key.to_string())
            .callback(move |s| {
                let _ = tx.send(Event::Message {
                    key: s.key_expr().to_string(),
                    bytes: s.payload().to_bytes().into_owned(),
                });
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))?;
        self.subscriptions.push(sub);
        Ok(())
    }

    /// Deliver liveliness changes of tokens matching `key`, including those alive now.
    pub fn watch(&mut self, session: &Session, key: &str) -> anyhow::Result<()> {
        let tx = self.tx.clone();
        let sub = session
            .liveliness()
            .declare_subscriber(key.to_string())
            .history(true)
            .callback(move |s| {
                let _ = tx.send(Event::Liveliness {
                    key: s.key_expr().to_string(),
                    alive: s.kind() == SampleKind::Put,
                });
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("watching liveliness of {key}: {e}"))?;
        self.subscriptions.push(sub);
        Ok(())
    }

    /// The next event, or `None` once the deadline has passed. Polls for the spin
    /// budget first (yielding the core between polls, so that a process with work on
    /// the same core runs), then blocks.
    pub fn next(&mut self, deadline: Instant) -> Option<Event> {
        if let Ok(e) = self.rx.try_recv() {
            return Some(e);
        }
        if !self.spin.is_zero() {
            let until = (Instant::now() + self.spin).min(deadline);
            loop {
                std::thread::yield_now();
                if let Ok(e) = self.rx.try_recv() {
                    return Some(e);
                }
                if Instant::now() >= until {
                    break;
                }
            }
        }
        let left = deadline.saturating_duration_since(Instant::now());
        self.rx.recv_timeout(left).ok()
    }

    pub fn drops(&mut self) -> &mut Drops {
        &mut self.drops
    }

    /// Decode a message for `run` (any run if `None`); drop and count anything else.
    pub fn accept(&mut self, key: &str, bytes: &[u8], run: Option<RunId>) -> Option<Envelope> {
        let (kind, detail) = match decode(bytes) {
            Ok(env) if run.is_none_or(|r| r == env.run) => return Some(env),
            Ok(env) => (
                DropKind::OtherRun,
                format!("{} of run {}", env.body.kind(), env.run),
            ),
            Err(e) => {
                let kind = match e {
                    DecodeError::Foreign => DropKind::Foreign,
                    DecodeError::Version(_) => DropKind::Version,
                    DecodeError::Malformed(_) => DropKind::Malformed,
                };
                (kind, e.to_string())
            }
        };
        self.drops.drop(kind, key, &detail);
        None
    }
}

/// How long one liveliness query waits for an answer.
const LIVELINESS_QUERY: Duration = Duration::from_millis(300);

/// Whether the participant whose token on `key` just went away is really gone: asked
/// of the network twice, [`LIVELINESS_QUERY`] each, half a second apart. A token that an outsider
/// declared and withdrew on a participant's key, or a link between two peers replaced
/// by another, must not be taken for the participant's departure.
pub fn really_gone(session: &Session, key: &str) -> bool {
    if still_alive(session, key, LIVELINESS_QUERY) {
        return false;
    }
    std::thread::sleep(Duration::from_millis(500));
    !still_alive(session, key, LIVELINESS_QUERY)
}

/// Whether a liveliness token on `key` is alive now: asked of the network, with an
/// answer within `within`.
pub fn still_alive(session: &Session, key: &str, within: Duration) -> bool {
    let Ok(replies) = session.liveliness().get(key).timeout(within).wait() else {
        return false;
    };
    let deadline = std::time::Instant::now() + within + Duration::from_millis(50);
    loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        match replies.recv_timeout(left) {
            Ok(Some(r)) if r.result().is_ok_and(|s| s.key_expr().as_str() == key) => return true,
            Ok(Some(_)) => {}
            Ok(None) | Err(_) => return false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(i: u8) -> Event {
        Event::Message {
            key: "k".into(),
            bytes: vec![i],
        }
    }

    /// Whatever the budget, `next` returns what arrives (during the spin or after it)
    /// in order, and `None` at the deadline, also when the deadline comes first.
    #[test]
    fn next_takes_messages_in_order_and_keeps_the_deadline() {
        for spin in [0, 50, 300, 100_000] {
            let mut inbox = Inbox::new("test");
            inbox.set_spin(Duration::from_micros(spin));
            let tx = inbox.tx.clone();
            let sender = std::thread::spawn(move || {
                for i in 0..3 {
                    std::thread::sleep(Duration::from_micros(200 * u64::from(i)));
                    tx.send(message(i)).unwrap();
                }
            });
            for i in 0..3 {
                match inbox.next(Instant::now() + Duration::from_secs(5)) {
                    Some(Event::Message { bytes, .. }) => assert_eq!(bytes, [i]),
                    other => panic!("spin {spin} µs: {other:?}"),
                }
            }
            sender.join().unwrap();
            assert!(inbox
                .next(Instant::now() + Duration::from_millis(1))
                .is_none());
            assert!(inbox.next(Instant::now()).is_none());
        }
    }
}
