//! # proto
//!
//! The agritrain wire protocol: every message in a versioned [`Envelope`], the key
//! expressions of a run ([`keys`]), and the one codec that turns them into bytes
//! ([`codec`]). No physics and no I/O. See `docs/protocol.md`.

pub mod codec;
pub mod keys;
pub mod message;

pub use codec::{decode, encode, DecodeError};
pub use keys::Keys;
pub use message::*;

/// Version of the protocol; a message of another version is dropped.
pub const PROTOCOL_VERSION: u16 = 1;
