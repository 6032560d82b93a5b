//! The run loop shared by every mode: walk the schedule, step the engine, turn each
//! output instant into a [`Row`] (once) and hand it to the sinks. An engine is the
//! in-process train or the distributed lockstep; the loop neither knows nor cares which.

use crate::sinks::{Columns, Row, Rows, Sink};
use dynamics::{Decision, Planner, Schedule, UnitSample};
use std::sync::Arc;

/// What advances the train: one attempted step at a time.
pub trait Engine {
    /// Attempt a step of size h from the committed state; returns the controller's
    /// decision (always accept for fixed-step methods).
    fn step(&mut self, h: f64, planner: &Planner) -> anyhow::Result<Decision>;
    /// Fix the committed time after an accepted step (exact multiples of the step).
    fn set_time(&mut self, t: f64) -> anyhow::Result<()>;
    /// Every unit's observables at the committed state.
    fn samples(&mut self) -> anyhow::Result<Vec<UnitSample>>;
    /// End the run (a distributed engine stops its nodes) and report what its network
    /// dropped, by participant and kind, for `summary.json`.
    fn close(&mut self, completed: bool) -> serde_json::Value {
        let _ = completed;
        serde_json::Value::Null
    }
}

/// How a run went.
#[derive(Debug, Clone)]
pub struct Report {
    pub steps: u64,
    pub rows: u64,
    pub last_time: f64,
    pub wall: std::time::Duration,
}

/// A run that stopped early: the error, and what was completed and is on disk.
#[derive(Debug, thiserror::Error)]
#[error("{error:#} (last completed step {steps} at t = {} s; {rows} rows on disk)", seconds(*last_time, *step))]
pub struct Failed {
    pub error: anyhow::Error,
    pub steps: u64,
    pub rows: u64,
    pub last_time: f64,
    /// The schedule's step, which sets how many decimals a time is printed with.
    pub step: f64,
}

/// A time printed to the precision of the step (0.01 s → "1.90", not 1.9000000000000001).
pub fn seconds(t: f64, step: f64) -> String {
    let decimals = (0..=9)
        .find(|&d| {
            let scaled = step * 10f64.powi(d);
            (scaled - scaled.round()).abs() <= 1e-9 * scaled.abs().max(1.0)
        })
        .unwrap_or(9) as usize;
    format!("{t:.decimals$}")
}

/// Run the schedule, making the rows of `columns`, in at most `max_steps` attempted
/// steps (the adaptive method's count is not known before). Sinks are finished
/// whatever happens, so files stay well-formed.
pub fn drive(
    engine: &mut dyn Engine,
    schedule: Schedule,
    columns: &Arc<Columns>,
    sinks: &mut [&mut dyn Sink],
    max_steps: u64,
    mut progress: impl FnMut(f64, u64),
) -> Result<Report, Failed> {
    let began = std::time::Instant::now();
    let mut planner = Planner::new(schedule);
    let mut rows = 0u64;
    let mut make = Rows::new(Arc::clone(columns));
    let mut emit = |engine: &mut dyn Engine, sinks: &mut [&mut dyn Sink]| -> anyhow::Result<()> {
        let row: Row = make.row(engine.samples()?)?;
        for s in sinks.iter_mut() {
            s.write(&row)?;
        }
        rows += 1;
        Ok(())
    };
    let result = (|| -> anyhow::Result<()> {
        emit(engine, sinks)?;
        let mut attempts = 0u64;
        while let Some(h) = planner.next_step() {
            super::interrupt::check()?;
            attempts += 1;
            anyhow::ensure!(
                attempts <= max_steps,
                "the run needs more than {max_steps} steps (--max-steps) by t = {} s",
                planner.time()
            );
            let before = planner.time();
            let decision = engine.step(h, &planner)?;
            let p = planner.record(decision);
            if decision.accept {
                anyhow::ensure!(
                    p.t > before,
                    "a step of {h} s is lost in the rounding of t = {before} s"
                );
                engine.set_time(p.t)?;
                progress(p.t, planner.steps());
            }
            if p.output {
                emit(engine, sinks)?;
            }
        }
        Ok(())
    })();
    let mut finish_error = None;
    for s in sinks.iter_mut() {
        if let Err(e) = s.finish() {
            finish_error.get_or_insert(e);
        }
    }
    let failed = |error| Failed {
        error,
        steps: planner.steps(),
        rows,
        last_time: planner.time(),
        step: schedule.step,
    };
    match (result, finish_error) {
        (Err(e), _) | (Ok(()), Some(e)) => Err(failed(e)),
        (Ok(()), None) => Ok(Report {
            steps: planner.steps(),
            rows,
            last_time: planner.time(),
            wall: began.elapsed(),
        }),
    }
}
