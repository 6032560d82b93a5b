//! Messages and their envelope. Physical quantities are SI and travel as full-precision
//! f64 (bincode writes floats as their 8 bytes).

use dynamics::{ErrorSum, Method, Tolerance};
use dynamics::{ForceSwitches, HitchLoad, HitchMotion, UnitModel, UnitSample};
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
    /// A node not yet configured: its random node id.
    Free(u64),
}

/// Every message travels in an envelope.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    pub version: u16,
    pub run: RunId,
    pub sender: Sender,
    /// Step number (0 for configuration messages).
    pub step: u64,
    /// Integrator stage, [`FINAL_STAGE`] for the last pass of a step.
    pub stage: u8,
    pub body: Body,
}

/// Stage tag of the last forward pass of a step (accelerations only).
pub const FINAL_STAGE: u8 = u8::MAX;
/// Stage tags of the evaluation at the committed state that an `Observe` asks for: its
/// passes are told apart from the step's own (same step number) by these tags.
pub const OBSERVE_STAGE: u8 = 128;
pub const OBSERVE_FINAL: u8 = 254;

/// Deadlines a node applies while running [ms].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Deadlines {
    /// Longest wait for a neighbour's hitch message within a step.
    pub neighbour_ms: u64,
    /// Longest wait for the coordinator's next command.
    pub command_ms: u64,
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
    pub unit: UnitModel,
    pub forces: ForceSwitches,
    pub method: Method,
    /// Error tolerances of adaptive methods.
    pub tolerance: Tolerance,
    /// Initial state of the unit (layout of `dynamics::Layout`) and time [s].
    pub state: Vec<f64>,
    pub t0: f64,
    pub deadlines: Deadlines,
}

/// Message bodies.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Body {
    // coordinator → node (lobby key)
    Configure(Box<Configure>),
    // coordinator → all nodes (control key)
    /// Take one step of size h [s] from the committed state at time t [s].
    Step {
        t: f64,
        h: f64,
    },
    /// Evaluate at the committed state at time t [s] and report a sample.
    Observe {
        t: f64,
    },
    /// Adaptive methods: accept or reject the step just computed.
    Commit {
        accept: bool,
    },
    /// End of the run; the node exits.
    Stop {
        reason: String,
    },
    // node → coordinator (up key)
    /// Configured, subscribed, and matched with its neighbours.
    Ready,
    /// The step is computed: its error contribution (adaptive methods) and the
    /// resulting state of the unit.
    Done {
        error: ErrorSum,
        state: Vec<f64>,
    },
    Sample(Box<UnitSample>),
    /// The node cannot go on.
    Failed {
        reason: String,
    },
    // node → node (hitch keys)
    /// Forward pass: the previous stage's rear-hitch acceleration [m/s²] (pass 3) and
    /// this stage's rear-hitch motion (pass 1).
    Forward {
        accel: Option<[f64; 3]>,
        motion: Option<HitchMotion>,
    },
    /// Backward pass: the rear subtrain's load on the front hitch (pass 2).
    Backward {
        load: HitchLoad,
    },
}

impl Body {
    /// Short name for logs and drop counters.
    pub fn kind(&self) -> &'static str {
        match self {
            Body::Configure(_) => "configure",
            Body::Step { .. } => "step",
            Body::Observe { .. } => "observe",
            Body::Commit { .. } => "commit",
            Body::Stop { .. } => "stop",
            Body::Ready => "ready",
            Body::Done { .. } => "done",
            Body::Sample(_) => "sample",
            Body::Failed { .. } => "failed",
            Body::Forward { .. } => "forward",
            Body::Backward { .. } => "backward",
        }
    }
}

impl Envelope {
    pub fn new(run: RunId, sender: Sender, step: u64, stage: u8, body: Body) -> Self {
        Self {
            version: crate::PROTOCOL_VERSION,
            run,
            sender,
            step,
            stage,
            body,
        }
    }
}
