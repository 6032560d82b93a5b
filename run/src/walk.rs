//! A run's walk of its schedule: the engine steps, each output instant becomes a [`Row`]
//! (once) for every sink, and between steps the keeper writes the checkpoints due and
//! the clock holds the pace. The walk itself is [`dynamics::walk`]; this is its
//! [`Walker`] with the run's hooks. An engine is the in-process train or the
//! distributed lockstep; the walk neither knows nor cares which.

use crate::checkpoint::Checkpoint;
use crate::clock::Clock;
use crate::engine::Engine;
use crate::keeper::{Keeper, Standing};
use crate::report::{Failed, Report};
use crate::sinks::{Columns, Row, Rows, Sink, SinkSet};
use dynamics::{Decision, Planner, Schedule, Walker};
use std::sync::Arc;

/// Where a walk starts: the schedule's beginning, or a checkpoint of this run (whose
/// rows are on disk already, and whose state the engine was built from).
#[derive(Clone, Copy)]
pub enum Start<'a> {
    Fresh,
    From(&'a Checkpoint),
}

/// What a walk writes to and keeps: the sinks, the checkpoints (none for a plain list
/// of sinks), the clock at each step boundary, and how far it may go.
pub struct Hooks<'a> {
    pub sinks: &'a mut dyn SinkSet,
    pub keeper: Option<&'a mut Keeper>,
    pub clock: &'a mut Clock,
    /// Most attempted steps (the adaptive method's count is not known before).
    pub max_steps: u64,
    /// Told the committed time and accepted steps after each step.
    pub progress: &'a mut dyn FnMut(f64, u64),
}

/// Run the schedule into a plain list of sinks (no checkpoints), and finish them
/// whatever happens, so files stay well-formed.
pub fn drive(
    engine: &mut dyn Engine,
    schedule: Schedule,
    columns: &Arc<Columns>,
    mut sinks: &mut [&mut dyn Sink],
    max_steps: u64,
    clock: &mut Clock,
) -> Result<Report, Failed> {
    let result = walk(
        engine,
        schedule,
        columns,
        Start::Fresh,
        Hooks {
            sinks: &mut sinks,
            keeper: None,
            clock,
            max_steps,
            progress: &mut |_, _| {},
        },
    );
    finish(result, sinks.sinks(), schedule.step)
}

/// Finish every sink (all of them, whatever the result); a run that went well but whose
/// files could not be finished has failed.
pub fn finish(
    result: Result<Report, Failed>,
    sinks: Vec<&mut dyn Sink>,
    step: f64,
) -> Result<Report, Failed> {
    let mut error = None;
    for s in sinks {
        if let Err(e) = s.finish() {
            error.get_or_insert(e);
        }
    }
    match (result, error) {
        (Ok(r), Some(e)) => Err(Failed {
            error: e,
            resume: None,
            steps: r.steps,
            rows: r.rows,
            last_time: r.last_time,
            step,
        }),
        (r, _) => r,
    }
}

/// The walk's state: the engine, the hooks and the rows made.
struct RunWalker<'a, 'e> {
    engine: &'e mut dyn Engine,
    hooks: Hooks<'a>,
    make: Rows,
    /// The latest row, held back from the sinks until the engine's next exchange (or a
    /// settle) shows that every message it came from stands.
    pending: Option<Row>,
    rows: u64,
    attempts: u64,
    /// Whether the sinks hold exactly the rows counted (not so if a row failed half-way).
    consistent: bool,
}

impl RunWalker<'_, '_> {
    fn standing<'p>(&self, planner: &'p Planner) -> Standing<'p> {
        Standing {
            planner,
            rows: self.rows,
            e0: self.make.e0(),
            track: self.make.track().clone(),
        }
    }

    /// A row at the committed state or inside the last step (dense output). It waits
    /// for the next exchange; the one before it goes to every sink now.
    fn emit(&mut self, dense_at: Option<f64>) -> anyhow::Result<()> {
        let samples = match dense_at {
            Some(t) => self.engine.samples_at(t)?,
            None => self.engine.samples()?,
        };
        let row: Row = self.make.row(samples)?;
        self.flush()?;
        self.pending = Some(row);
        Ok(())
    }

    /// The row held back, to every sink.
    fn flush(&mut self) -> anyhow::Result<()> {
        let Some(row) = self.pending.take() else {
            return Ok(());
        };
        self.consistent = false;
        for s in self.hooks.sinks.sinks() {
            s.write(&row)?;
        }
        self.rows += 1;
        self.consistent = true;
        Ok(())
    }

    /// Every message so far stands, the row held back is written, and a checkpoint of
    /// the state now is saved.
    fn checkpoint(&mut self, planner: &Planner) -> anyhow::Result<()> {
        self.engine.settle()?;
        self.flush()?;
        let at = self.standing(planner);
        match self.hooks.keeper.as_deref_mut() {
            Some(k) => k.save(at, self.engine, self.hooks.sinks),
            None => Ok(()),
        }
    }
}

impl Walker for RunWalker<'_, '_> {
    type Error = anyhow::Error;

    fn between(&mut self, planner: &Planner) -> anyhow::Result<()> {
        match self.hooks.keeper.as_deref() {
            Some(k) if k.due(planner) => self.checkpoint(planner),
            _ => Ok(()),
        }
    }

    fn attempt(&mut self, _h: f64, planner: &Planner) -> anyhow::Result<()> {
        crate::interrupt::check()?;
        self.attempts += 1;
        let max = self.hooks.max_steps;
        anyhow::ensure!(
            self.attempts <= max,
            "the run needs more than {max} steps (--max-steps) by t = {} s",
            planner.time()
        );
        if self.attempts == 1 {
            self.hooks.clock.first_step(planner.time());
        }
        Ok(())
    }

    fn step(&mut self, h: f64, planner: &Planner) -> anyhow::Result<Decision> {
        self.engine.step(h, planner)
    }

    fn committed(&mut self, t: f64, before: f64, planner: &Planner) -> anyhow::Result<()> {
        anyhow::ensure!(
            t > before,
            "a step from t = {before} s is lost in its rounding: the committed time did not advance"
        );
        self.engine.set_time(t)?;
        (self.hooks.progress)(t, planner.steps());
        let lateness = self.hooks.clock.boundary(t, self.engine)?;
        self.make.set_lateness(lateness);
        Ok(())
    }

    fn row(&mut self, t: f64, dense: bool) -> anyhow::Result<()> {
        self.emit(dense.then_some(t))
    }
}

/// Walk the schedule from `start`, making the rows of `columns`. Between steps the
/// keeper writes the checkpoints that are due, and at a fault one of the state reached
/// if the engine can still give it and every sink holds the rows counted. The caller
/// finishes the sinks.
pub fn walk(
    engine: &mut dyn Engine,
    schedule: Schedule,
    columns: &Arc<Columns>,
    start: Start<'_>,
    hooks: Hooks<'_>,
) -> Result<Report, Failed> {
    let began = std::time::Instant::now();
    let (planner, rows, make) = match start {
        Start::Fresh => (
            Ok(Planner::new(schedule)),
            0,
            Rows::new(Arc::clone(columns)),
        ),
        Start::From(ck) => (
            Planner::resume(schedule, ck.planner),
            ck.rows,
            Rows::continuing(Arc::clone(columns), ck.e0, ck.track.clone()),
        ),
    };
    let failed = |error, planner: &Planner, rows| Failed {
        error,
        resume: None,
        steps: planner.steps(),
        rows,
        last_time: planner.time(),
        step: schedule.step,
    };
    let mut planner = match planner {
        Ok(p) => p,
        Err(e) => return Err(failed(anyhow::anyhow!(e), &Planner::new(schedule), rows)),
    };
    let mut w = RunWalker {
        engine,
        hooks,
        make,
        pending: None,
        rows,
        attempts: 0,
        consistent: true,
    };
    let result = (|| -> anyhow::Result<()> {
        let lateness = w.hooks.clock.boundary(planner.time(), w.engine)?;
        w.make.set_lateness(lateness);
        if matches!(start, Start::Fresh) {
            w.emit(None)?;
        }
        dynamics::walk(&mut planner, &mut w)?;
        w.checkpoint(&planner)
    })();
    match result {
        Ok(()) => Ok(Report {
            steps: planner.steps(),
            rows: w.rows,
            last_time: planner.time(),
            wall: began.elapsed(),
        }),
        Err(e) => {
            // A forgery taints what came with it: neither the row held back nor the
            // state reached goes to disk; the latest checkpoint was settled before it.
            let forged = e.chain().any(|c| c.is::<crate::engine::Forged>());
            if !forged && w.flush().is_ok() {
                let at = w.standing(&planner);
                if let (true, Some(k)) = (w.consistent, w.hooks.keeper.as_deref_mut()) {
                    k.at_fault(at, w.engine, w.hooks.sinks);
                }
            }
            Err(failed(e, &planner, w.rows))
        }
    }
}
