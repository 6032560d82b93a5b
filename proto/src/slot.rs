//! Where a message stands in its sender's stream. Every stream (one sender, one key, one
//! publisher) delivers in order, and each message of a run has one place in it, so a
//! receiver can tell the message it awaits from a duplicate, a stale one or one that is
//! early (docs/protocol.md, "Acceptance").

use crate::message::{Body, Envelope};
use crate::stage::Stage;

/// The kind of message at a place in a stream, in the order a stream carries them
/// within one step number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Place {
    Claim,
    Claimed,
    ConfigurePart,
    Configure,
    Ready,
    Step,
    /// A hitch pass of a step or an observation (the stage orders them).
    Pass(Stage),
    Done,
    Commit,
    Observe,
    Sample,
    Snapshot,
    Saved,
    /// Terminal messages (Stop, Failed, Refused, Bye): taken whenever they come.
    End,
}

/// A message's place in its sender's stream: step number, then kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Slot {
    pub step: u64,
    pub place: Place,
}

impl Slot {
    pub fn new(step: u64, place: Place) -> Self {
        Self { step, place }
    }
}

impl Body {
    /// The kind of place this message takes in its stream.
    pub fn place(&self) -> Place {
        match self {
            Body::Claim { .. } => Place::Claim,
            Body::Claimed { .. } => Place::Claimed,
            Body::ConfigurePart { .. } => Place::ConfigurePart,
            Body::Configure(_) => Place::Configure,
            Body::Ready => Place::Ready,
            Body::Step { .. } => Place::Step,
            Body::Forward { stage, .. }
            | Body::Backward { stage, .. }
            | Body::Track { stage, .. } => Place::Pass(*stage),
            Body::Done { .. } => Place::Done,
            Body::Commit { .. } => Place::Commit,
            Body::Observe { .. } => Place::Observe,
            Body::Sample(_) => Place::Sample,
            Body::Snapshot => Place::Snapshot,
            Body::Saved(_) => Place::Saved,
            Body::Stop { .. } | Body::Failed { .. } | Body::Refused { .. } | Body::Bye { .. } => {
                Place::End
            }
        }
    }
}

impl Envelope {
    /// This message's place in its sender's stream.
    pub fn slot(&self) -> Slot {
        Slot::new(self.step, self.body.place())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stage::{Evaluation, Phase};

    #[test]
    fn a_stream_orders_its_messages_as_they_are_sent() {
        let pass = |e, p| Place::Pass(Stage::new(e, p));
        let sent = [
            Slot::new(0, Place::Claim),
            Slot::new(0, Place::Configure),
            Slot::new(1, Place::Step),
            Slot::new(1, pass(Evaluation::Step, Phase::Stage(0))),
            Slot::new(1, pass(Evaluation::Step, Phase::Stage(3))),
            Slot::new(1, pass(Evaluation::Step, Phase::Closing)),
            Slot::new(1, pass(Evaluation::Observe, Phase::Stage(0))),
            Slot::new(1, pass(Evaluation::Observe, Phase::Closing)),
            Slot::new(1, Place::Commit),
            Slot::new(1, Place::Observe),
            Slot::new(1, Place::Snapshot),
            Slot::new(2, Place::Step),
        ];
        assert!(sent.windows(2).all(|w| w[0] < w[1]), "{sent:?}");
        // Node → coordinator.
        let up = [
            Slot::new(0, Place::Claimed),
            Slot::new(0, Place::Ready),
            Slot::new(1, Place::Done),
            Slot::new(1, Place::Sample),
            Slot::new(1, Place::Saved),
            Slot::new(2, Place::Done),
        ];
        assert!(up.windows(2).all(|w| w[0] < w[1]));
    }
}
