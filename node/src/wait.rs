//! What a node waits on: the sources of its messages, and why a wait ended without the
//! message awaited.

use proto::{Place, Slot};

/// Who a message comes from: one stream each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Source {
    Coordinator = 0,
    Ahead = 1,
    Behind = 2,
}

/// Why waiting ended without the message awaited.
#[derive(Debug, thiserror::Error)]
pub(crate) enum Interrupt {
    /// The coordinator stopped the run: a normal end.
    #[error("stopped by the coordinator: {0}")]
    Stopped(String),
    /// A neighbour stayed silent past the deadline.
    #[error("{what}")]
    Silent { unit: u32, what: String },
}

/// The unit a failed node waited for in vain, if that is why it failed.
pub(crate) fn waiting_on(e: &anyhow::Error) -> Option<u32> {
    match e.downcast_ref::<Interrupt>() {
        Some(Interrupt::Silent { unit, .. }) => Some(*unit),
        _ => None,
    }
}

/// The awaited places, for an error message.
pub(crate) fn describe_places(awaited: &[Slot]) -> String {
    let v: Vec<String> = awaited
        .iter()
        .map(|s| match s.place {
            Place::Pass(st) => format!("step {} {:?} {:?}", s.step, st.evaluation, st.phase),
            p => format!("{p:?} of step {}", s.step),
        })
        .collect();
    v.join(" or ")
}
