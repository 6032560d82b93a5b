//! # proto
//!
//! The agritrain wire protocol: every message in an [`Envelope`], the key expressions of
//! a run ([`keys`]), and the one codec that turns them into bytes ([`codec`]). The types
//! are the protocol's own (plain arrays and numbers, no `dynamics` types): `net` converts
//! at the edge. No physics and no I/O. See `docs/protocol.md`.

pub mod codec;
pub mod hitch;
pub mod keys;
pub mod message;
pub mod parts;
pub mod report;
pub mod slot;
pub mod stage;

pub use codec::{decode, encode, DecodeError};
pub use hitch::{HitchLoad, HitchMotion, Knot};
pub use keys::Keys;
pub use message::*;
pub use report::{ErrorSum, Sample, TractionSample, TyreSample, WheelSample, POWER_CHANNELS};
pub use slot::{Place, Slot};
pub use stage::{Evaluation, Phase, Stage};

/// Version of the protocol; a message of another version is dropped.
/// 2: wire types of proto's own, the stage an enum in hitch messages, `Done` without state.
/// 3: the claim step (`Claim`, `Claimed`, `Refused`, `Configure.proof`) and `Bye`.
/// 4: checkpoints (`Snapshot`, `Saved`, `Configure.rate`).
/// 5: macro coupling (`Track`, `Configure.memory`, `Saved.memory`).
/// 6: the live steering value in `Step` and `Observe` (`steer`).
/// 7: the lobby keys carry the seat (`any`, or the one unit a `--secure` node serves).
/// 8: the world (ground and gravity) in the unit's configuration.
/// 9: a configuration larger than one part travels in parts (`ConfigurePart`,
///    `Configure.parts`).
/// 10: tyres that slip: a sixth power channel (slip), each wheel's tyre sample, a unit's
///     crab angle and traction.
pub const PROTOCOL_VERSION: u16 = 10;

/// The most units a train may have anywhere: a scenario (`--max-units` stops here), the
/// certificates of a secure run, a node's configuration.
pub const MAX_UNITS: u32 = 4096;
