//! # net
//!
//! The zenoh plumbing that nodes and the coordinator share, in one place: session set-up
//! ([`open`]), the one receive queue ([`Inbox`]), ids ([`random_id`]), lockstep
//! publishers ([`publisher`], [`send`]), wire security ([`secure`]: TLS with the
//! run's own CA, access control), and the conversions between `dynamics` values
//! and their `proto` wire forms ([`Wire`], [`UnitConfig`]): converted at the edge, one
//! place each. See `docs/protocol.md`.

pub mod claim;
mod config;
mod drops;
mod edge;
mod id;
mod inbox;
pub mod live;
pub mod pass;
mod publish;
pub mod secure;
mod session;
mod stream;

pub use claim::RunToken;

/// How long a participant waits for an awaited message before it sends its own last
/// messages again (a link replaced under load can lose what was in flight on it; the
/// receivers drop the copies that did arrive as duplicates). Far above a step's time.
pub const RESEND: std::time::Duration = std::time::Duration::from_secs(1);
pub use config::UnitConfig;
pub use drops::{DropKind, Drops};
pub use edge::{Wire, WireError};
pub use id::{deadline, new_run_id, random_id, MAX_WAIT};
pub use inbox::{really_gone, set_spin, spin, still_alive, Event, Inbox, DEFAULT_SPIN_US};
pub use publish::{publisher, send, wait_matching};
pub use session::{
    close_within, exit_now, lease, locators, open, zenoh_config, NetOptions, CONNECT_TIMEOUT_MS,
    LEASE_MS, LOCAL_LEASE_MS,
};
pub use stream::{Judged, Stream, Verdict};
