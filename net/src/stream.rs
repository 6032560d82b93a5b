//! Strict acceptance of one sender's stream (docs/protocol.md, "Acceptance"). A sender
//! publishes on its key in order, so a receiver takes exactly the message it awaits
//! next; an identical copy of a message already seen is a duplicate and is dropped; a
//! different message for a place already filled is a conflict, which stops the run; at
//! most [`HOLD`] messages may wait, and only for the places that can legitimately come
//! first (the next evaluation's first pass, overtaking its command).

use crate::drops::{DropKind, Drops};
use proto::{Envelope, Slot};
use std::collections::VecDeque;

/// How many messages may wait for their turn, per stream.
pub const HOLD: usize = 2;
/// How many taken messages are remembered, per stream, to judge later copies.
pub const MEMORY: usize = 16;

/// What to do with a message.
#[derive(Debug)]
pub enum Verdict {
    /// The message awaited: act on it.
    Take(Envelope),
    /// Early, for a place that comes next: kept until it is awaited.
    Held,
    /// Dropped and counted.
    Dropped(DropKind),
    /// A second, different message for a place already filled: the stream cannot be
    /// trusted (`what` describes the place).
    Conflict { what: String },
}

/// What became of a message, its drop counted: taken, kept for later (held or
/// dropped), or a conflict (`what` describes it).
#[derive(Debug)]
pub enum Judged {
    Taken(Envelope),
    Later,
    Conflict(String),
}

/// One sender's stream as a receiver sees it.
#[derive(Debug, Default)]
pub struct Stream {
    /// The last messages taken, by place, with their bytes.
    taken: VecDeque<(Slot, Vec<u8>)>,
    /// Early messages.
    held: Vec<(Slot, Vec<u8>, Envelope)>,
}

impl Stream {
    /// Judge a message of this stream (`bytes` as it came, `env` decoded from them):
    /// take it if its place is in `awaited`, hold it if in `early`.
    pub fn judge(
        &mut self,
        env: Envelope,
        bytes: &[u8],
        awaited: &[Slot],
        early: &[Slot],
    ) -> Verdict {
        let slot = env.slot();
        let seen = self
            .taken
            .iter()
            .map(|(s, b)| (s, b))
            .chain(self.held.iter().map(|(s, b, _)| (s, b)))
            .find(|(s, _)| **s == slot);
        if let Some((_, b)) = seen {
            return if b.as_slice() == bytes {
                Verdict::Dropped(DropKind::Duplicate)
            } else {
                Verdict::Conflict {
                    what: format!(
                        "two different {} messages for step {}",
                        env.body.kind(),
                        env.step
                    ),
                }
            };
        }
        if awaited.contains(&slot) {
            self.remember(slot, bytes.to_vec());
            return Verdict::Take(env);
        }
        if early.contains(&slot) && self.held.len() < HOLD {
            self.held.push((slot, bytes.to_vec(), env));
            return Verdict::Held;
        }
        if self.taken.back().is_some_and(|(last, _)| slot <= *last) {
            Verdict::Dropped(DropKind::Stale)
        } else {
            Verdict::Dropped(DropKind::Unexpected)
        }
    }

    /// [`Stream::judge`], counting a drop in `drops` under `key`.
    pub fn judge_counted(
        &mut self,
        env: Envelope,
        bytes: &[u8],
        (awaited, early): (&[Slot], &[Slot]),
        drops: &mut Drops,
        key: &str,
    ) -> Judged {
        let (kind, step) = (env.body.kind(), env.step);
        match self.judge(env, bytes, awaited, early) {
            Verdict::Take(env) => Judged::Taken(env),
            Verdict::Held => Judged::Later,
            Verdict::Dropped(why) => {
                drops.drop(why, key, &format!("{kind} for step {step}"));
                Judged::Later
            }
            Verdict::Conflict { what } => Judged::Conflict(what),
        }
    }

    /// A held message for one of the `awaited` places, now taken. Held messages for
    /// places before the awaited ones will never be awaited: they are dropped and counted.
    pub fn take_held(
        &mut self,
        awaited: &[Slot],
        drops: &mut Drops,
        key: &str,
    ) -> Option<Envelope> {
        let &first = awaited.iter().min()?;
        let mut i = 0;
        while i < self.held.len() {
            let slot = self.held[i].0;
            if awaited.contains(&slot) {
                let (slot, bytes, env) = self.held.remove(i);
                self.remember(slot, bytes);
                return Some(env);
            }
            if slot < first {
                let (_, _, env) = self.held.remove(i);
                drops.drop(
                    DropKind::Unexpected,
                    key,
                    &format!(
                        "an early {} for step {} that was never awaited",
                        env.body.kind(),
                        env.step
                    ),
                );
            } else {
                i += 1;
            }
        }
        None
    }

    /// Note a message of this stream as taken without judging it (a sender's record of
    /// what it sent).
    pub fn record(&mut self, slot: Slot, bytes: Vec<u8>) {
        self.remember(slot, bytes);
    }

    /// Whether exactly this message was taken (or recorded) at `slot`.
    pub fn contains(&self, slot: Slot, bytes: &[u8]) -> bool {
        self.taken
            .iter()
            .any(|(s, b)| *s == slot && b.as_slice() == bytes)
    }

    fn remember(&mut self, slot: Slot, bytes: Vec<u8>) {
        if self.taken.len() == MEMORY {
            self.taken.pop_front();
        }
        self.taken.push_back((slot, bytes));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proto::{Body, Envelope, Place, RunId, Sender};

    fn step(n: u64, h: f64) -> (Envelope, Vec<u8>) {
        let e = Envelope::new(
            RunId(1),
            Sender::Coordinator,
            n,
            Body::Step {
                t: 0.0,
                h,
                steer: None,
            },
        );
        let b = proto::encode(&e);
        (e, b)
    }

    fn at(n: u64) -> Slot {
        Slot::new(n, Place::Step)
    }

    /// Judge `Step` n of size h and name the verdict.
    fn judged(s: &mut Stream, n: u64, h: f64, awaited: &[Slot], early: &[Slot]) -> &'static str {
        let (e, b) = step(n, h);
        match s.judge(e, &b, awaited, early) {
            Verdict::Take(_) => "take",
            Verdict::Held => "held",
            Verdict::Dropped(DropKind::Duplicate) => "duplicate",
            Verdict::Dropped(DropKind::Stale) => "stale",
            Verdict::Dropped(DropKind::Unexpected) => "unexpected",
            Verdict::Dropped(_) => "dropped",
            Verdict::Conflict { .. } => "conflict",
        }
    }

    #[test]
    fn takes_the_awaited_and_judges_copies() {
        let mut s = Stream::default();
        assert_eq!(judged(&mut s, 1, 0.01, &[at(1)], &[]), "take");
        assert_eq!(judged(&mut s, 1, 0.01, &[at(2)], &[]), "duplicate");
        assert_eq!(judged(&mut s, 1, 0.02, &[at(2)], &[]), "conflict");
        // Far ahead: not held, not taken.
        assert_eq!(judged(&mut s, 9, 0.01, &[at(2)], &[at(3)]), "unexpected");
    }

    #[test]
    fn holds_early_messages_for_the_next_places_only() {
        let mut s = Stream::default();
        let mut d = Drops::new("t");
        d.verbose = false;
        let next = [at(2), at(3)];
        assert_eq!(judged(&mut s, 2, 0.01, &[at(1)], &next), "held");
        // A different message for the held place is a conflict, an identical one a duplicate.
        assert_eq!(judged(&mut s, 2, 0.5, &[at(1)], &next), "conflict");
        assert_eq!(judged(&mut s, 2, 0.01, &[at(1)], &next), "duplicate");
        assert_eq!(judged(&mut s, 3, 0.01, &[at(1)], &next), "held");
        assert_eq!(judged(&mut s, 4, 0.01, &[at(1)], &next), "unexpected");
        // Awaiting step 3 drops the held step 2 (never awaited) and takes 3.
        let got = s.take_held(&[at(3)], &mut d, "k").unwrap();
        assert_eq!(got.step, 3);
        assert_eq!(d.count(DropKind::Unexpected), 1);
        assert!(s.take_held(&[at(3)], &mut d, "k").is_none());
        // Older than anything taken, and forgotten: stale.
        for n in 4..30 {
            assert_eq!(judged(&mut s, n, 0.01, &[at(n)], &[]), "take");
        }
        assert_eq!(judged(&mut s, 5, 0.3, &[at(30)], &[]), "stale");
    }
}
