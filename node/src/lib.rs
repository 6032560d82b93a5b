//! # node
//!
//! What every unit node does, written once: wait in the lobby to be configured, then
//! integrate its unit in lockstep, exchanging hitch data with its neighbours
//! ([`runtime`]). The zenoh plumbing is the `net` crate's. The `tractor-node`,
//! `hopper-node` and `seeder-node` binaries are [`cli::main`] with their role.

pub mod cli;
pub mod lobby;
mod outbox;
pub mod runtime;
mod wait;

pub use proto::Role;
