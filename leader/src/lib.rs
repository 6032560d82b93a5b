//! # leader
//!
//! The lockstep leader: the distributed [`Engine`](run::Engine) that starts or finds one
//! node per unit ([`launch`], [`discovery`]), claims and configures them, and drives
//! them step by step over zenoh ([`lockstep`]); [`secure`] gives it and the nodes their
//! identities; [`drive`] runs a scenario with it from end to end. The node's side of the protocol is the crate `node`.

pub mod discovery;
pub mod drive;
pub mod launch;
pub mod lockstep;
pub mod secure;

pub use lockstep::{Lockstep, Options};

/// Further clauses of an error message: "" for none, else "; a<sep>b…".
pub(crate) fn clauses(items: &[String], sep: &str) -> String {
    if items.is_empty() {
        String::new()
    } else {
        format!("; {}", items.join(sep))
    }
}
