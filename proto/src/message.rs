//! Messages and their envelope. Physical quantities are SI and travel as full-precision
//! f64 (bincode writes floats as their 8 bytes). Every type here belongs to the protocol:
//! changing one changes the wire, and `PROTOCOL_VERSION` with it.

use crate::hitch::{HitchLoad, HitchMotion, Knot};
use crate::report::{ErrorSum, Sample};
use crate::stage::Stage;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Identifies one run; key expressions are namespaced by it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct RunId(pub u64);

impl fmt::Display for RunId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}

/// Which binary runs a unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Role {
    Tractor,
    Hopper,
    Seeder,
}

impl Role {
    pub const ALL: [Role; 3] = [Role::Tractor, Role::Hopper, Role::Seeder];

    /// Name in key expressions and binaries: `tractor` → `tractor-node`.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Tractor => "tractor",
            Role::Hopper => "hopper",
            Role::Seeder => "seeder",
        }
    }

    pub fn parse(s: &str) -> Option<Role> {
        Role::ALL.into_iter().find(|r| r.as_str() == s)
    }

    /// The node binary's name.
    pub fn binary(self) -> String {
        format!("{}-node", self.as_str())
    }
}

/// Who sent a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Sender {
    Coordinator,
    /// A configured node: its unit's place in the train (0 = tractor).
    Unit(u32),
}

/// Every message travels in an envelope (the protocol version is in the codec's header).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    pub run: RunId,
    pub sender: Sender,
    /// Step number (0 for configuration messages).
    pub step: u64,
    pub body: Body,
}

/// Deadlines a node applies while running [ms].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Deadlines {
    /// Longest wait for a neighbour's hitch message within a step.
    pub neighbour_ms: u64,
    /// Longest wait for the coordinator's next command.
    pub command_ms: u64,
}

impl Deadlines {
    /// The longest wait a node takes from a `Configure` [ms]: one hour. A longer one
    /// (the coordinator's `--step-timeout` is at most half of it) is refused, so that no
    /// message can make a node wait for ever.
    pub const MAX_MS: u64 = 3_600_000;

    /// What is wrong with these deadlines, if anything.
    pub fn problem(&self) -> Option<String> {
        [
            ("neighbour", self.neighbour_ms),
            ("command", self.command_ms),
        ]
        .into_iter()
        .find(|&(_, ms)| ms == 0 || ms > Self::MAX_MS)
        .map(|(what, ms)| {
            format!(
                "a {what} deadline of {ms} ms: deadlines are 1 ms to {} ms (one hour)",
                Self::MAX_MS
            )
        })
    }
}

/// What a node needs to run its unit: sent once, to the node's lobby key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Configure {
    /// The node id this configuration is for (as in its lobby token).
    pub node: u64,
    /// Place in the train (0 = tractor) and length of the train.
    pub index: u32,
    pub units: u32,
    /// Unit name in outputs ("hopper", …).
    pub name: String,
    /// The unit's model, force switches, integration method and tolerance: a TOML
    /// document (`net::UnitConfig`), self-describing, checked field by field on decoding.
    /// Empty when it travelled in parts ahead of this message.
    pub unit: String,
    /// A document larger than one part travelled in `ConfigurePart`s: their count, and
    /// the document's length and SHA-256 ([`crate::parts`]).
    pub parts: Option<crate::parts::Parts>,
    /// Initial state of the unit (layout of `dynamics::Layout`) and time [s].
    pub state: Vec<f64>,
    /// The rate at that state, when the run continues from a checkpoint that had it
    /// (the next step uses it instead of evaluating it, as the uninterrupted run did).
    pub rate: Option<Vec<f64>>,
    pub t0: f64,
    /// Macro coupling's memory of the last exchanges, from a checkpoint (else empty).
    pub memory: Vec<f64>,
    pub deadlines: Deadlines,
    /// The coordinator's half of the claim: its proof that it holds the run token, over
    /// the node's nonce of its `Claimed` (`net::claim`).
    pub proof: [u8; 32],
}

/// A unit's committed state between steps, for a checkpoint: the state, the rate there
/// if known, and the committed time [s].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Saved {
    pub state: Vec<f64>,
    pub rate: Option<Vec<f64>>,
    pub t: f64,
    /// Macro coupling's memory of the last exchanges (empty in exact coupling).
    pub memory: Vec<f64>,
}

/// A count of dropped messages of one kind (`net::DropKind` names).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DropCount {
    pub kind: String,
    pub count: u64,
}

/// Message bodies.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Body {
    // coordinator → node (lobby key)
    /// Ask a free node to serve unit `index` of this run; `nonce` is the coordinator's
    /// challenge (docs/protocol.md, "Claim").
    Claim {
        node: u64,
        index: u32,
        nonce: [u8; 16],
    },
    /// Part `part` of `count` of the unit's configuration document, ahead of its
    /// `Configure` ([`crate::parts`]).
    ConfigurePart {
        node: u64,
        part: u32,
        count: u32,
        bytes: Vec<u8>,
    },
    /// The unit's configuration, once the node has answered the claim.
    Configure(Box<Configure>),
    // coordinator → all nodes (control key)
    /// Take one step of size h [s] from the committed state at time t [s]. `steer`:
    /// the live steering value in force [rad] (law `live`), held over the step.
    Step {
        t: f64,
        h: f64,
        steer: Option<f64>,
    },
    /// Evaluate and report a sample: at the committed state at time t [s], or, if
    /// `dense`, at t inside the last accepted step from the dense output (then the
    /// observation takes the next step number of its own); `steer` as in `Step`.
    Observe {
        t: f64,
        dense: bool,
        steer: Option<f64>,
    },
    /// Adaptive methods: accept or reject the step just computed.
    Commit {
        accept: bool,
    },
    /// Report the committed state (between steps), for a checkpoint.
    Snapshot,
    /// End of the run; the node exits.
    Stop {
        reason: String,
    },
    // node → coordinator (up key)
    /// The node takes the claim: its nonce, and its proof that it holds the run token
    /// (over the coordinator's nonce and its own).
    Claimed {
        node: u64,
        nonce: [u8; 16],
        proof: [u8; 32],
    },
    /// The node does not take the claim (it serves another run already).
    Refused {
        node: u64,
        reason: String,
    },
    /// Configured, subscribed, and matched with its neighbours.
    Ready,
    /// The step is computed. Adaptive methods send the unit's part of the error norm;
    /// fixed-step methods have committed already and send none.
    Done {
        error: Option<ErrorSum>,
    },
    Sample(Box<Sample>),
    /// The committed state, answering `Snapshot`.
    Saved(Box<Saved>),
    /// The node cannot go on. `waiting_on`: the unit whose message it waited for in
    /// vain, if that is why, so that the coordinator can blame the first to go silent.
    Failed {
        reason: String,
        waiting_on: Option<u32>,
    },
    /// The node stops on the coordinator's `Stop`: what it dropped, by kind.
    Bye {
        drops: Vec<DropCount>,
    },
    // node → node (hitch keys)
    /// Forward pass: the previous stage's rear-hitch acceleration [m/s²] (pass 3) and
    /// this stage's rear-hitch motion (pass 1); the closing pass has no motion.
    Forward {
        stage: Stage,
        accel: Option<[f64; 3]>,
        motion: Option<HitchMotion>,
    },
    /// Backward pass: the rear subtrain's load on the front hitch (pass 2).
    Backward {
        stage: Stage,
        load: HitchLoad,
    },
    /// Macro coupling, in place of the forward pass: the previous stage's rear-hitch
    /// acceleration [m/s²] if any, and the rear hitch's track over the macro step.
    Track {
        stage: Stage,
        accel: Option<[f64; 3]>,
        knots: Vec<Knot>,
    },
}

impl Body {
    /// Short name for logs and drop counters.
    pub fn kind(&self) -> &'static str {
        match self {
            Body::Claim { .. } => "claim",
            Body::Claimed { .. } => "claimed",
            Body::Refused { .. } => "refused",
            Body::Bye { .. } => "bye",
            Body::ConfigurePart { .. } => "configure_part",
            Body::Configure(_) => "configure",
            Body::Step { .. } => "step",
            Body::Observe { .. } => "observe",
            Body::Commit { .. } => "commit",
            Body::Snapshot => "snapshot",
            Body::Saved(_) => "saved",
            Body::Stop { .. } => "stop",
            Body::Ready => "ready",
            Body::Done { .. } => "done",
            Body::Sample(_) => "sample",
            Body::Failed { .. } => "failed",
            Body::Forward { .. } => "forward",
            Body::Backward { .. } => "backward",
            Body::Track { .. } => "track",
        }
    }

    /// The stage of a hitch message; other messages have none.
    pub fn stage(&self) -> Option<Stage> {
        match self {
            Body::Forward { stage, .. }
            | Body::Backward { stage, .. }
            | Body::Track { stage, .. } => Some(*stage),
            _ => None,
        }
    }
}

impl Envelope {
    pub fn new(run: RunId, sender: Sender, step: u64, body: Body) -> Self {
        Self {
            run,
            sender,
            step,
            body,
        }
    }
}
