//! What a node sends: its three publishers (`up` to the coordinator, `forward` to the
//! unit behind, `backward` to the unit ahead), each with its latest messages kept to
//! send again when a wait goes unanswered, and the fault injection of a lost message.

use proto::{Body, Envelope, RunId, Sender};
use std::cell::{Cell, RefCell};
use std::collections::VecDeque;
use zenoh::pubsub::Publisher;
use zenoh::Wait;

/// Fault injection for tests: a node started with this variable set to n does not send
/// its n-th message (counting from Ready), as if the network had lost it.
pub const LOSE_ENV: &str = "AGRITRAIN_FAULT_LOSE_SEND";

/// How many of its latest messages per publisher a node sends again when it waits in
/// vain: a node may send two on one key before it waits (a macro step's track, then its
/// pass), and the lost one need not be the last. The receivers drop the copies they have.
const RESEND_DEPTH: usize = 4;

/// Where a message goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum To {
    Coordinator = 0,
    Behind = 1,
    Ahead = 2,
}

/// A configured node's publishers and what it sent on them.
pub struct Outbox {
    run: RunId,
    index: u32,
    publishers: [Option<Publisher<'static>>; 3],
    /// The latest messages sent on each publisher, by [`To`], to send again.
    last_sent: RefCell<[VecDeque<Vec<u8>>; 3]>,
    /// Whether this node has had to send again (warned once).
    resent: Cell<bool>,
    /// Messages sent so far, and the one to lose (fault injection: [`LOSE_ENV`]).
    sends: Cell<u64>,
    lose: Option<u64>,
}

impl Outbox {
    /// The publishers of unit `index` of run `run`: up, and to the neighbours it has.
    pub fn new(
        run: RunId,
        index: u32,
        up: Publisher<'static>,
        to_behind: Option<Publisher<'static>>,
        to_ahead: Option<Publisher<'static>>,
    ) -> Self {
        Self {
            run,
            index,
            publishers: [Some(up), to_behind, to_ahead],
            last_sent: Default::default(),
            resent: Cell::new(false),
            sends: Cell::new(0),
            lose: std::env::var(LOSE_ENV).ok().and_then(|v| v.parse().ok()),
        }
    }

    /// The publisher towards `to`, if the unit has that neighbour.
    pub fn publisher(&self, to: To) -> Option<&Publisher<'static>> {
        self.publishers[to as usize].as_ref()
    }

    /// Send `body` of step `step` towards `to`, keeping a copy to send again.
    pub fn send(&self, to: To, step: u64, body: Body) -> anyhow::Result<()> {
        let Some(publisher) = self.publisher(to) else {
            anyhow::bail!("unit {} has no neighbour {to:?}", self.index);
        };
        let env = Envelope::new(self.run, Sender::Unit(self.index), step, body);
        let bytes = proto::encode(&env);
        {
            let mut last = self.last_sent.borrow_mut();
            let kept = &mut last[to as usize];
            if kept.len() == RESEND_DEPTH {
                kept.pop_front();
            }
            kept.push_back(bytes.clone());
        }
        let sent = self.sends.get() + 1;
        self.sends.set(sent);
        if self.lose == Some(sent) {
            // Fault injection (tests): this message is lost on its way.
            return Ok(());
        }
        publisher
            .put(bytes)
            .wait()
            .map_err(|e| anyhow::anyhow!("sending on {}: {e}", publisher.key_expr()))
    }

    /// Send again the latest messages on each publisher: after [`net::RESEND`] without
    /// the awaited message, one of ours may have been lost with a link that was
    /// replaced; a copy that did arrive is dropped by its receiver as a duplicate.
    /// `owner` names the node in the one warning.
    pub fn resend(&self, owner: &str) {
        if !self.resent.replace(true) {
            eprintln!(
                "warning: {owner} waited {} ms in vain; sending its last messages again (once per {} ms of waiting)",
                net::RESEND.as_millis(),
                net::RESEND.as_millis()
            );
        }
        let last = self.last_sent.borrow().clone();
        for (publisher, sent) in self.publishers.iter().zip(last) {
            if let Some(p) = publisher {
                for b in sent {
                    let _ = p.put(b).wait();
                }
            }
        }
    }
}
