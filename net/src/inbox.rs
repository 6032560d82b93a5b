//! One queue for everything a participant receives: messages from its subscriptions
//! and liveliness changes, so that a single wait with a deadline covers them all.
//! Messages that are not for this run or not of this protocol are dropped, counted and
//! warned about once.

use proto::{decode, DecodeError, Envelope, RunId};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::mpsc;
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

/// The queue and the subscriptions feeding it.
pub struct Inbox {
    tx: mpsc::Sender<Event>,
    rx: mpsc::Receiver<Event>,
    subscriptions: Vec<zenoh::pubsub::Subscriber<()>>,
    drops: Drops,
}

/// Counts of dropped messages by reason; each reason is warned about once.
#[derive(Debug, Default)]
pub struct Drops {
    counts: BTreeMap<String, u64>,
    warned: BTreeSet<String>,
    /// Who is counting, for the warnings.
    pub owner: String,
}

impl Drops {
    /// Count a dropped message, warning on the first of its kind.
    pub fn drop_message(&mut self, reason: String, key: &str) {
        *self.counts.entry(reason.clone()).or_default() += 1;
        if self.warned.insert(reason.clone()) {
            eprintln!("warning: {}: dropped a message on {key}: {reason} (further ones are counted silently)", self.owner);
        }
    }

    pub fn total(&self) -> u64 {
        self.counts.values().sum()
    }

    pub fn counts(&self) -> &BTreeMap<String, u64> {
        &self.counts
    }
}

impl Inbox {
    pub fn new(owner: &str) -> Self {
        let (tx, rx) = mpsc::channel();
        Self {
            tx,
            rx,
            subscriptions: Vec::new(),
            drops: Drops {
                owner: owner.to_string(),
                ..Drops::default()
            },
        }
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

    /// The next event, or `None` once the deadline has passed.
    pub fn next(&mut self, deadline: Instant) -> Option<Event> {
        let left = deadline.saturating_duration_since(Instant::now());
        self.rx.recv_timeout(left).ok()
    }

    pub fn drops(&mut self) -> &mut Drops {
        &mut self.drops
    }

    /// Decode a message for `run` (any run if `None`); drop and count anything else.
    pub fn accept(&mut self, key: &str, bytes: &[u8], run: Option<RunId>) -> Option<Envelope> {
        match decode(bytes) {
            Ok(env) if run.is_none_or(|r| r == env.run) => Some(env),
            Ok(env) => {
                self.drops
                    .drop_message(format!("message of another run ({})", env.run), key);
                None
            }
            Err(
                e @ (DecodeError::Foreign | DecodeError::Version(_) | DecodeError::Malformed(_)),
            ) => {
                let reason = match e {
                    DecodeError::Malformed(_) => "malformed message".to_string(),
                    other => other.to_string(),
                };
                self.drops.drop_message(reason, key);
                None
            }
        }
    }
}
