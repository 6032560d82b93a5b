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
        let e = Envelope::new(RunId(1), Sender::Coordinator, n, Body::Step { t: 0.0, h });
        let b = proto::encode(&e);
        (e, b)
    }

    fn at(n: u64) -> Slot {
        Slot::new(n, Place::Step)
    }

    #[test]
    fn takes_the_awaited_and_judges_copies() {
        let mut s = Stream::default();
        let (e, b) = step(1, 0.01);
        assert!(matches!(
            s.judge(e.clone(), &b, &[at(1)], &[]),
            Verdict::Take(_)
        ));
        assert!(matches!(
            s.judge(e, &b, &[at(2)], &[]),
            Verdict::Dropped(DropKind::Duplicate)
        ));
        let (forged, fb) = step(1, 0.02);
        assert!(matches!(
            s.judge(forged, &fb, &[at(2)], &[]),
            Verdict::Conflict { .. }
        ));
        // Far ahead: not held, not taken.
        let (e, b) = step(9, 0.01);
        assert!(matches!(
            s.judge(e, &b, &[at(2)], &[at(3)]),
            Verdict::Dropped(DropKind::Unexpected)
        ));
    }

    #[test]
    fn holds_at_most_two_early_messages_for_the_next_places() {
        let mut s = Stream::default();
        let mut d = Drops::new("t");
        d.verbose = false;
        let (e2, b2) = step(2, 0.01);
        assert!(matches!(
            s.judge(e2, &b2, &[at(1)], &[at(2), at(3)]),
            Verdict::Held
        ));
        // A different message for the held place is a conflict, an identical one a duplicate.
        let (f2, fb2) = step(2, 0.5);
        assert!(matches!(
            s.judge(f2, &fb2, &[at(1)], &[at(2)]),
            Verdict::Conflict { .. }
        ));
        let (e2b, b2b) = step(2, 0.01);
        assert!(matches!(
            s.judge(e2b, &b2b, &[at(1)], &[at(2)]),
            Verdict::Dropped(DropKind::Duplicate)
        ));
        let (e3, b3) = step(3, 0.01);
        assert!(matches!(
            s.judge(e3, &b3, &[at(1)], &[at(2), at(3)]),
            Verdict::Held
        ));
        let (e4, b4) = step(4, 0.01);
        assert!(matches!(
            s.judge(e4, &b4, &[at(1)], &[at(4)]),
            Verdict::Dropped(DropKind::Unexpected)
        ));
        // Awaiting step 3 drops the held step 2 (never awaited) and takes 3.
        let got = s.take_held(&[at(3)], &mut d, "k").unwrap();
        assert_eq!(got.step, 3);
        assert_eq!(d.count(DropKind::Unexpected), 1);
        assert!(s.take_held(&[at(3)], &mut d, "k").is_none());
        // Older than anything taken, and forgotten: stale.
        for n in 4..30 {
            let (e, b) = step(n, 0.01);
            assert!(matches!(s.judge(e, &b, &[at(n)], &[]), Verdict::Take(_)));
        }
        let (old, ob) = step(5, 0.3);
        assert!(matches!(
            s.judge(old, &ob, &[at(30)], &[]),
            Verdict::Dropped(DropKind::Stale)
        ));
    }
}
