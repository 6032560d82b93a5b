//! The run loop shared by every mode: walk the schedule, step the engine, turn each
//! output instant into a [`Row`] (once) and hand it to the sinks. An engine is the
//! in-process train or the distributed lockstep; the loop neither knows nor cares which.

use super::checkpoint::Checkpoint;
use super::keeper::{At, Keeper};
use super::pace::Clock;
use crate::sinks::{Columns, Outputs, Row, Rows, Sink};
use dynamics::{Decision, MemberState, Planner, Schedule, UnitSample};
use std::sync::Arc;

/// What advances the train: one attempted step at a time.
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
    /// Start again from saved states after a node was lost (`--restart-nodes`): only an
    /// engine that starts its own nodes can.
    fn restart(&mut self, saved: &[MemberState]) -> anyhow::Result<()> {
        let _ = saved;
        anyhow::bail!("this run cannot restart its nodes")
    }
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
#[error("{error:#} (last completed step {steps} at t = {} s; {rows} rows on disk){}", seconds(*last_time, *step), resume.as_deref().map(|r| format!("; {r}")).unwrap_or_default())]
pub struct Failed {
    pub error: anyhow::Error,
    /// Where the run can be continued from, if a checkpoint was written.
    pub resume: Option<String>,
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

/// Where a drive starts: the schedule's beginning, or a checkpoint of this run (whose
/// rows are on disk already, and whose state the engine was built from).
#[derive(Clone, Copy)]
pub enum Start<'a> {
    Fresh,
    From(&'a Checkpoint),
}

/// Run the schedule from its start into a plain list of sinks (no checkpoints), and
/// finish them whatever happens, so files stay well-formed.
pub fn drive(
    engine: &mut dyn Engine,
    schedule: Schedule,
    columns: &Arc<Columns>,
    sinks: &mut [&mut dyn Sink],
    max_steps: u64,
    progress: impl FnMut(f64, u64),
) -> Result<Report, Failed> {
    let mut clock = Clock::default();
    drive_clocked(
        engine, schedule, columns, sinks, max_steps, &mut clock, progress,
    )
}

/// [`drive`] with a clock at every step boundary (a held steering table, a pace).
pub fn drive_clocked(
    engine: &mut dyn Engine,
    schedule: Schedule,
    columns: &Arc<Columns>,
    mut sinks: &mut [&mut dyn Sink],
    max_steps: u64,
    clock: &mut Clock,
    progress: impl FnMut(f64, u64),
) -> Result<Report, Failed> {
    let result = drive_from(
        engine,
        schedule,
        columns,
        &mut sinks,
        max_steps,
        Start::Fresh,
        None,
        clock,
        progress,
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

/// Run the schedule, making the rows of `columns`, in at most `max_steps` attempted
/// steps (the adaptive method's count is not known before). Between steps the keeper
/// writes the checkpoints that are due, and at a fault one of the state reached if the
/// engine can still give it. At every step boundary the clock holds the run to its pace
/// and sets the held steering value. The caller finishes the sinks.
#[allow(clippy::too_many_arguments)]
pub fn drive_from(
    engine: &mut dyn Engine,
    schedule: Schedule,
    columns: &Arc<Columns>,
    sinks: &mut dyn Outputs,
    max_steps: u64,
    start: Start<'_>,
    mut keeper: Option<&mut Keeper>,
    clock: &mut Clock,
    mut progress: impl FnMut(f64, u64),
) -> Result<Report, Failed> {
    let began = std::time::Instant::now();
    let (planner, mut rows) = match start {
        Start::Fresh => (Ok(Planner::new(schedule)), 0),
        Start::From(ck) => (Planner::resume(schedule, ck.planner), ck.rows),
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
    let mut make = match start {
        Start::Fresh => Rows::new(Arc::clone(columns)),
        Start::From(ck) => Rows::continuing(Arc::clone(columns), ck.e0),
    };
    // Whether the sinks hold exactly the rows counted (not so if a row failed half-way).
    let mut consistent = true;
    // A row at the committed state (`at` none) or inside the last step (dense output).
    let mut emit = |engine: &mut dyn Engine,
                    sinks: &mut dyn Outputs,
                    make: &mut Rows,
                    rows: &mut u64,
                    at: Option<f64>| {
        consistent = false;
        let samples = match at {
            Some(t) => engine.samples_at(t)?,
            None => engine.samples()?,
        };
        let row: Row = make.row(samples)?;
        for s in sinks.sinks() {
            s.write(&row)?;
        }
        *rows += 1;
        consistent = true;
        anyhow::Ok(())
    };
    let result = (|| -> anyhow::Result<()> {
        make.set_lateness(clock.boundary(planner.time(), engine)?);
        if matches!(start, Start::Fresh) {
            emit(engine, sinks, &mut make, &mut rows, None)?;
        }
        let mut attempts = 0u64;
        loop {
            if let Some(k) = keeper.as_deref_mut() {
                k.between(at(&planner, rows, &make), engine, sinks)?;
            }
            let Some(h) = planner.next_step() else {
                break;
            };
            super::interrupt::check()?;
            attempts += 1;
            anyhow::ensure!(
                attempts <= max_steps,
                "the run needs more than {max_steps} steps (--max-steps) by t = {} s",
                planner.time()
            );
            let before = planner.time();
            if attempts == 1 {
                clock.first_step(before);
            }
            let decision = engine.step(h, &planner)?;
            let p = planner.record(decision);
            if decision.accept {
                anyhow::ensure!(
                    p.t > before,
                    "a step of {h} s is lost in the rounding of t = {before} s"
                );
                engine.set_time(p.t)?;
                progress(p.t, planner.steps());
                make.set_lateness(clock.boundary(p.t, engine)?);
            }
            for k in p.passed.clone() {
                let t = planner.output_time(k);
                emit(engine, sinks, &mut make, &mut rows, Some(t))?;
            }
            if p.output {
                emit(engine, sinks, &mut make, &mut rows, None)?;
            }
        }
        match keeper.as_deref_mut() {
            Some(k) => k.save(at(&planner, rows, &make), engine, sinks),
            None => Ok(()),
        }
    })();
    match result {
        Ok(()) => Ok(Report {
            steps: planner.steps(),
            rows,
            last_time: planner.time(),
            wall: began.elapsed(),
        }),
        Err(e) => {
            if let (true, Some(k)) = (consistent, keeper) {
                k.at_fault(at(&planner, rows, &make), engine, sinks);
            }
            Err(failed(e, &planner, rows))
        }
    }
}

/// Where the loop stands, for the keeper.
fn at<'a>(planner: &'a Planner, rows: u64, make: &Rows) -> At<'a> {
    At {
        planner,
        rows,
        e0: make.e0(),
    }
}
