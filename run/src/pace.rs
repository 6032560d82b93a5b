//! Real-time pacing (`--pace F`): the run is held back so that simulated time t is
//! reached no sooner than F × the wall time since the start, and each row records its
//! lateness (wall time minus paced time). A run that falls behind says so.

use crate::stats::PaceStats;
use std::time::{Duration, Instant};

/// Holds a run to F × wall clock and keeps account of its lateness.
#[derive(Debug)]
pub struct Pacer {
    factor: f64,
    /// Wall time of one step at this pace [s]: later than this is falling behind.
    step_wall: f64,
    /// When simulated time `t0` was due (the first boundary), once seen.
    origin: Option<(Instant, f64)>,
    last_t: f64,
    max_lateness: f64,
    late_steps: u64,
    steps: u64,
    warned: Option<Instant>,
}

/// At most one warning of lateness per this wall time.
const WARN_EVERY: Duration = Duration::from_secs(5);

impl Pacer {
    /// Simulated time at `factor` × wall clock, for a schedule of steps `step` [s].
    pub fn new(factor: f64, step: f64) -> anyhow::Result<Pacer> {
        anyhow::ensure!(
            factor.is_finite() && factor > 0.0 && factor <= 1e6,
            "--pace {factor}: the pace must be a number above 0 and at most 1e6 (1 is real time)"
        );
        Ok(Pacer {
            factor,
            step_wall: step / factor,
            origin: None,
            last_t: f64::NEG_INFINITY,
            max_lateness: 0.0,
            late_steps: 0,
            steps: 0,
            warned: None,
        })
    }

    /// Wait until simulated time t is due, and return the lateness there [s]: wall time
    /// minus paced time (about zero when the run keeps pace). A time earlier than the
    /// last (a restart from a checkpoint) starts the clock again there.
    pub fn hold(&mut self, t: f64) -> f64 {
        let now = Instant::now();
        let (start, t0) = match self.origin {
            Some(o) if t >= self.last_t => o,
            _ => *self.origin.insert((now, t)),
        };
        self.last_t = t;
        let due = start + Duration::from_secs_f64(((t - t0) / self.factor).max(0.0));
        if let Some(wait) = due.checked_duration_since(now) {
            std::thread::sleep(wait);
        }
        let now = Instant::now();
        let lateness = match now.checked_duration_since(due) {
            Some(d) => d.as_secs_f64(),
            None => -due.duration_since(now).as_secs_f64(),
        };
        self.steps += 1;
        self.max_lateness = self.max_lateness.max(lateness);
        if lateness > self.step_wall {
            self.late_steps += 1;
            if self
                .warned
                .is_none_or(|w| now.duration_since(w) >= WARN_EVERY)
            {
                self.warned = Some(now);
                eprintln!(
                    "warning: the run cannot keep pace {}: {:.3} s late at t = {t} s (more than one step, {:.3} s; {} late steps so far)",
                    self.factor, lateness, self.step_wall, self.late_steps
                );
            }
        }
        lateness
    }

    /// Start the clock at simulated time t now (before the first step: the first row
    /// and checkpoint are written before it, and the run is not late for them).
    pub fn start(&mut self, t: f64) {
        self.origin = Some((Instant::now(), t));
        self.last_t = t;
    }

    /// For summary.json: the pace, the worst lateness and how many step boundaries
    /// came more than one step late.
    pub fn summary(&self) -> PaceStats {
        PaceStats {
            factor: self.factor,
            max_lateness_seconds: self.max_lateness,
            late_steps: self.late_steps,
            steps: self.steps,
            kept_pace: self.late_steps == 0,
        }
    }
}
