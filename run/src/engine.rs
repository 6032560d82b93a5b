//! What advances the train: the engine a run walks through its schedule, the whole
//! train in this process ([`InProcess`](crate::InProcess)) or one node per unit over the
//! network (the lockstep leader, in a crate of its own).

use crate::stats::Dropped;
use dynamics::{Decision, MemberState, Planner, UnitSample};

/// One attempted step at a time, and the observables between them.
pub trait Engine {
    /// Attempt a step of size h from the committed state; returns the controller's
    /// decision (always accept for fixed-step methods).
    fn step(&mut self, h: f64, planner: &Planner) -> anyhow::Result<Decision>;
    /// Fix the committed time after an accepted step (exact multiples of the step).
    fn set_time(&mut self, t: f64) -> anyhow::Result<()>;
    /// The live steering value in force from the committed state on (law `live`).
    fn steer(&mut self, angle: f64) -> anyhow::Result<()> {
        let _ = angle;
        anyhow::bail!("this engine takes no live steering")
    }
    /// Every unit's observables at the committed state.
    fn samples(&mut self) -> anyhow::Result<Vec<UnitSample>>;
    /// Every unit's observables at time `t` inside the last accepted step, from the
    /// method's dense output.
    fn samples_at(&mut self, t: f64) -> anyhow::Result<Vec<UnitSample>>;
    /// Every unit's saved state between steps, for a checkpoint.
    fn snapshot(&mut self) -> anyhow::Result<Vec<MemberState>>;
    /// Wait until every message taken so far stands: a second, different copy of one
    /// (a forgery, or the real one after a forgery) is a [`Forged`] error. Called before
    /// a checkpoint is written and before the last rows go to the sinks; an engine
    /// without a network has nothing to wait for.
    fn settle(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
    /// Start again from saved states after a unit was lost ([`UnitLost`]): only an
    /// engine that starts its own nodes can.
    fn restart(&mut self, saved: &[MemberState]) -> anyhow::Result<()> {
        let _ = saved;
        anyhow::bail!("this run cannot restart its nodes")
    }
    /// End the run (a distributed engine stops its nodes) and report what its network
    /// dropped, for `summary.json`.
    fn close(&mut self, completed: bool) -> Option<Dropped> {
        let _ = completed;
        None
    }
}

/// Two different messages came for one place: someone outside the run publishes on its
/// keys. Nothing taken from that exchange may reach a file or a checkpoint.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Forged(pub String);

/// A unit's process was lost (killed, exited, frozen, unreachable): the run may go back
/// to its latest checkpoint and start it again (`--restart-nodes`).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UnitLost(pub String);
