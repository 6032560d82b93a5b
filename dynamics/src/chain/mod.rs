//! The train as a chain of units (docs/model.md §6): each unit's share of the equations
//! as three passes ([`link`]), a unit being integrated ([`member`]), the choreography
//! of the passes between neighbours ([`coupling`]) and the whole train in one process
//! ([`train`]).

mod coupling;
mod link;
mod member;
mod track;
mod train;

pub use coupling::{Exchange, Pass, PassStage, Side};
pub use link::Link;
pub use member::{Member, MemberState, MAX_SUB_STEPS};
pub use track::{Knot, Track};
pub(crate) use train::check_chain;
pub use train::{StepReport, Train};
