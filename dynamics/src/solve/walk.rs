//! The one walk of a schedule: plan the next step, attempt it, commit it, and emit the
//! rows that fall due, in that order. Every driver of a train (the run library with its
//! checkpoints and pacing, [`Train::run`](crate::Train::run), the engine bench) walks
//! through here, each with its own [`Walker`].

use super::integrator::Decision;
use super::schedule::Planner;

/// What a walk does at each point of the schedule.
pub trait Walker {
    type Error;
    /// Between two steps: before the next is planned, and once more at the end.
    fn between(&mut self, planner: &Planner) -> Result<(), Self::Error> {
        let _ = planner;
        Ok(())
    }
    /// A step of `h` is about to be attempted from the committed state.
    fn attempt(&mut self, h: f64, planner: &Planner) -> Result<(), Self::Error> {
        let _ = (h, planner);
        Ok(())
    }
    /// Attempt it; the controller's decision (always accept for fixed-step methods).
    fn step(&mut self, h: f64, planner: &Planner) -> Result<Decision, Self::Error>;
    /// An accepted step, committed at `t` (it began at `before`).
    fn committed(&mut self, t: f64, before: f64, planner: &Planner) -> Result<(), Self::Error>;
    /// A row at output instant `t`: inside the last step from the dense output
    /// (`dense`), or at the committed state.
    fn row(&mut self, t: f64, dense: bool) -> Result<(), Self::Error>;
}

/// Walk `planner`'s schedule from where it stands to its end. The row at the start, if
/// one is due, is the caller's.
pub fn walk<W: Walker + ?Sized>(planner: &mut Planner, w: &mut W) -> Result<(), W::Error> {
    loop {
        w.between(planner)?;
        let Some(h) = planner.next_step() else {
            return Ok(());
        };
        w.attempt(h, planner)?;
        let before = planner.time();
        let decision = w.step(h, planner)?;
        let p = planner.record(decision);
        if decision.accept {
            w.committed(p.t, before, planner)?;
        }
        for k in p.passed.clone() {
            w.row(planner.output_time(k), true)?;
        }
        if p.output {
            w.row(p.t, false)?;
        }
    }
}
