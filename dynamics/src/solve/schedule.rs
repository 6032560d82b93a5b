//! When to step and when to write output: shared by the single-process run and the
//! distributed coordinator, so both take the same steps.

use super::integrator::{Controller, Decision, Method, Tolerance};
use crate::error::{shown, ParamError};
use serde::{Deserialize, Serialize};

/// The smallest step a run takes or a scenario may ask for [s]: the adaptive
/// controller's floor (a smaller step would soon be lost in the rounding of t).
pub const MIN_STEP: f64 = 1e-9;

/// The tightest tolerance (rtol, atol) a run may ask for: below it the error estimate
/// is rounding noise and the steps shrink to [`MIN_STEP`].
pub const MIN_TOLERANCE: f64 = 1e-12;
/// How far (relative) an adaptive step may be stretched to land on the end of the run.
const STRETCH: f64 = 1e-6;

/// How the units are coupled in time (docs/model.md §6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Coupling {
    /// Every stage of every step solved exactly across the chain (three passes a stage).
    Exact,
    /// One exchange per macro step of `step` seconds; between exchanges each unit
    /// integrates alone, its sub-steps as `method` and the schedule's step say.
    Macro { step: f64, load: LoadForecast },
}

impl std::fmt::Display for Coupling {
    /// As the viewer's status and `summary.json`'s `run.coupling` name it: `exact`, or
    /// `macro, H = 0.05 s, load linear`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Coupling::Exact => f.write_str("exact"),
            Coupling::Macro { step, load } => {
                let load = match load {
                    LoadForecast::Hold => "hold",
                    LoadForecast::Linear => "linear",
                };
                write!(f, "macro, H = {step} s, load {load}")
            }
        }
    }
}

/// What a unit assumes of the load from behind over a macro step, F_E = F0 − K a_E:
/// (F0, K) from the last exchange held, or extrapolated from the last two.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LoadForecast {
    /// Held constant: first order in the macro step.
    Hold,
    /// Extrapolated linearly from the last two exchanges: second order.
    Linear,
}

/// How one member is coupled in time (docs/model.md §6): what a node is told, explicitly,
/// rather than inferring it from what else it was given.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MemberCoupling {
    /// Every stage solved with the chain; an adaptive method's steps await the verdict.
    Exact,
    /// Alone between the exchanges of macro steps, sub-stepping as given.
    Macro(SubSteps),
}

impl MemberCoupling {
    /// The sub-steps of macro coupling; none in the exact one.
    pub fn sub_steps(&self) -> Option<&SubSteps> {
        match self {
            Self::Exact => None,
            Self::Macro(s) => Some(s),
        }
    }
}

/// What a member needs to integrate alone over one macro step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SubSteps {
    /// The macro step H [s].
    pub macro_step: f64,
    pub load: LoadForecast,
    /// Fixed (RK4) or first (Dormand–Prince) sub-step [s].
    pub step: f64,
    /// Largest adaptive sub-step [s].
    pub max_step: f64,
    pub tolerance: Tolerance,
}

/// Duration, step and output interval of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Schedule {
    pub method: Method,
    /// End time [s].
    pub duration: f64,
    /// Fixed step (RK4) or initial step (Dormand–Prince) [s].
    pub step: f64,
    /// Interval between output rows [s].
    pub output_interval: f64,
    /// Error tolerances (Dormand–Prince).
    pub tolerance: Tolerance,
    /// Largest step the adaptive method may take [s].
    pub max_step: f64,
    /// Exact coupling, or macro steps with each unit sub-stepping alone.
    pub coupling: Coupling,
}

impl Schedule {
    /// What is wrong with this schedule, if anything (keys as in a scenario's `[run]`).
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = [
            ("duration", self.duration),
            ("step", self.step),
            ("output_interval", self.output_interval),
            ("max_step", self.max_step),
            ("rtol", self.tolerance.rtol),
            ("atol", self.tolerance.atol),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(ParamError::new(
                    k,
                    format!("{} must be a positive number", shown(v)),
                ));
            }
        }
        // (key, value, floor, what falling below it means)
        let floors = [
            (
                "rtol",
                self.tolerance.rtol,
                MIN_TOLERANCE,
                "tighter than the arithmetic holds to",
            ),
            (
                "atol",
                self.tolerance.atol,
                MIN_TOLERANCE,
                "tighter than the arithmetic holds to",
            ),
            ("step", self.step, MIN_STEP, "below the smallest step [s]"),
            (
                "max_step",
                self.max_step,
                MIN_STEP,
                "below the smallest step [s]",
            ),
        ];
        for (k, v, floor, why) in floors {
            if v < floor {
                let reason = format!("{} is {why} (at least {})", shown(v), shown(floor));
                return Err(ParamError::new(k, reason));
            }
        }
        if self.output_interval < self.step {
            return Err(ParamError::new(
                "output_interval",
                format!(
                    "{} s is shorter than the step, {} s",
                    shown(self.output_interval),
                    shown(self.step)
                ),
            ));
        }
        // (key, value, the step it must be a whole number of, that step's name)
        let mut multiples = Vec::new();
        if self.method == Method::Rk4 {
            // (An output instant between steps is a row from the dense output.)
            multiples.push(("duration", self.duration, self.step, "steps"));
        }
        if let Coupling::Macro { step: big, .. } = self.coupling {
            if !(big.is_finite() && big > 0.0) {
                return Err(ParamError::new(
                    "macro_step",
                    format!("{} must be a positive number", shown(big)),
                ));
            }
            if big < self.step {
                return Err(ParamError::new(
                    "macro_step",
                    format!(
                        "{} s is shorter than the step, {} s",
                        shown(big),
                        shown(self.step)
                    ),
                ));
            }
            if self.method == Method::Rk4 {
                multiples.push(("macro_step", big, self.step, "steps"));
                let subs = (big / self.step).round();
                if subs > crate::chain::MAX_SUB_STEPS as f64 {
                    return Err(ParamError::new(
                        "macro_step",
                        format!(
                            "{} s is {subs} steps of {} s, more than the {} a unit takes in one macro step",
                            shown(big),
                            shown(self.step),
                            crate::chain::MAX_SUB_STEPS
                        ),
                    ));
                }
            }
            multiples.push(("duration", self.duration, big, "macro steps"));
            multiples.push(("output_interval", self.output_interval, big, "macro steps"));
        }
        for (k, v, step, name) in multiples {
            if !whole(v, step) {
                return Err(ParamError::new(
                    k,
                    format!(
                        "{} s is not a whole number of {name} of {} s",
                        shown(v),
                        shown(step)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The step the planner takes when it is fixed: RK4's, or the macro step.
    fn fixed_step(&self) -> Option<f64> {
        match (self.coupling, self.method) {
            (Coupling::Macro { step, .. }, _) => Some(step),
            (Coupling::Exact, Method::Rk4) => Some(self.step),
            (Coupling::Exact, Method::Dopri5) => None,
        }
    }

    /// How each member is coupled: with the chain at every stage, or alone with these
    /// sub-steps between macro exchanges. The one place a member's coupling is decided.
    pub fn member_coupling(&self) -> MemberCoupling {
        match self.coupling {
            Coupling::Exact => MemberCoupling::Exact,
            Coupling::Macro { step, load } => MemberCoupling::Macro(SubSteps {
                macro_step: step,
                load,
                step: self.step,
                max_step: self.max_step,
                tolerance: self.tolerance,
            }),
        }
    }

    /// The fewest steps the run takes: all of them for RK4, at `max_step` each for the
    /// adaptive method (which may take more; the run loop caps those).
    pub fn min_steps(&self) -> f64 {
        match self.fixed_step() {
            Some(step) => (self.duration / step).round(),
            None => (self.duration / self.max_step).ceil(),
        }
    }

    /// The number of output rows: one at the start, one per output interval and one at
    /// the end if it falls between.
    pub fn rows(&self) -> f64 {
        let n = self.duration / self.output_interval;
        let whole = (n - n.round()).abs() <= 1e-9 * n.max(1.0);
        let intervals = if whole { n.round() } else { n.ceil() };
        intervals + 1.0
    }

    pub fn controller(&self) -> Controller {
        Controller {
            h_min: MIN_STEP,
            h_max: self.max_step,
        }
    }
}

/// Whether `v` is a whole number of `step`s (to rounding).
fn whole(v: f64, step: f64) -> bool {
    let n = v / step;
    (n - n.round()).abs() <= 1e-9 * n.max(1.0)
}

/// Walks a schedule: the next step to attempt, and what an attempt's outcome means.
#[derive(Clone, Debug)]
pub struct Planner {
    schedule: Schedule,
    /// The fixed step (RK4, or the macro step), or none for adaptive steps.
    fixed: Option<f64>,
    /// Fixed steps whose output instants fall between step ends: rows from the dense
    /// output (an output interval that is not a whole number of RK4 steps).
    between: bool,
    controller: Controller,
    t: f64,
    steps: u64,
    total_steps: u64,
    stride: u64,
    h: f64,
    outputs: u64,
    attempt: f64,
}

/// Where a planner stands between steps: what a checkpoint holds of it (floats as
/// their bits). The rest follows from the schedule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannerState {
    #[serde(with = "crate::exact")]
    pub t: f64,
    pub steps: u64,
    /// The adaptive controller's next step [s].
    #[serde(with = "crate::exact")]
    pub h: f64,
    /// Output instants reached (adaptive method).
    pub outputs: u64,
}

/// Where the run stands after an attempted step.
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// Committed time [s].
    pub t: f64,
    /// Whether an output row is due at this time.
    pub output: bool,
    /// Output instants the step passed over (adaptive steps), by number: their rows come
    /// from the dense output at [`Planner::output_time`].
    pub passed: std::ops::Range<u64>,
}

impl Planner {
    pub fn new(schedule: Schedule) -> Self {
        let fixed = schedule.fixed_step();
        let step = fixed.unwrap_or(schedule.step);
        let total_steps = (schedule.duration / step).round() as u64;
        let stride = ((schedule.output_interval / step).round() as u64).max(1);
        Self {
            fixed,
            between: fixed.is_some() && !whole(schedule.output_interval, step),
            controller: schedule.controller(),
            schedule,
            t: 0.0,
            steps: 0,
            total_steps,
            stride,
            h: schedule.step,
            outputs: 0,
            attempt: 0.0,
        }
    }

    /// A planner continued from `saved`, which must lie within this schedule.
    pub fn resume(schedule: Schedule, saved: PlannerState) -> Result<Self, String> {
        let mut me = Self::new(schedule);
        let fits = saved.t.is_finite()
            && (0.0..=schedule.duration).contains(&saved.t)
            && saved.h.is_finite()
            && saved.h > 0.0
            && match me.fixed {
                Some(_) => saved.steps <= me.total_steps,
                None => saved.outputs <= (schedule.rows() as u64),
            };
        if !fits {
            return Err(format!(
                "a saved position (t = {} s, step {}, next step {} s) outside this schedule ({} s in steps of {} s)",
                saved.t, saved.steps, saved.h, schedule.duration, schedule.step
            ));
        }
        me.t = saved.t;
        me.steps = saved.steps;
        me.h = saved.h;
        me.outputs = saved.outputs;
        Ok(me)
    }

    /// Where the planner stands (between steps).
    pub fn saved(&self) -> PlannerState {
        PlannerState {
            t: self.t,
            steps: self.steps,
            h: self.h,
            outputs: self.outputs,
        }
    }

    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    pub fn method(&self) -> Method {
        self.schedule.method
    }

    pub fn coupling(&self) -> Coupling {
        self.schedule.coupling
    }

    /// Whether a step's outcome waits for the controller's verdict: adaptive steps of
    /// the exact coupling (macro steps are fixed; each unit controls its sub-steps).
    pub fn adaptive(&self) -> bool {
        self.fixed.is_none()
    }

    pub fn tolerance(&self) -> &Tolerance {
        &self.schedule.tolerance
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    /// Accepted steps so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The size of the next step to attempt, or `None` when the run is complete.
    pub fn next_step(&mut self) -> Option<f64> {
        let s = &self.schedule;
        self.attempt = match self.fixed {
            Some(step) => {
                if self.steps >= self.total_steps {
                    return None;
                }
                step
            }
            None => {
                let left = s.duration - self.t;
                if left <= 0.0 {
                    return None;
                }
                // Output instants do not cut the step (dense output); the end does. A
                // step that would end within a millionth of itself before the end is
                // stretched onto it: the sum of many steps pinned at `max_step` falls
                // short of the end by rounding, and the last row is always at the end.
                if left <= self.h * (1.0 + STRETCH) {
                    left
                } else {
                    self.h
                }
            }
        };
        Some(self.attempt)
    }

    /// Count the output instants up to the committed time: those strictly inside the
    /// last step, by number, and whether one falls on its end.
    /// On the run's last step the last instant (the end) is on the step's end whatever
    /// the rounding of the committed time.
    fn pass_outputs(&mut self, last_step: bool) -> (std::ops::Range<u64>, bool) {
        let last = self.schedule.rows() as u64 - 1;
        let first = self.outputs + 1;
        let at_end = |k: u64| last_step && k == last;
        let mut k = first;
        while k <= last && self.output_time(k) < self.t && !at_end(k) {
            k += 1;
        }
        let on_end = k <= last && (self.output_time(k) == self.t || at_end(k));
        self.outputs = if on_end { k } else { k - 1 };
        (first..k, on_end)
    }

    /// The time of output instant `k` (1, 2, …; the last is the end of the run) [s].
    pub fn output_time(&self, k: u64) -> f64 {
        (k as f64 * self.schedule.output_interval).min(self.schedule.duration)
    }

    /// Record the outcome of the attempted step.
    pub fn record(&mut self, decision: Decision) -> Progress {
        match self.fixed {
            Some(step) if self.between => {
                self.steps += 1;
                self.t = self.steps as f64 * step;
                let (passed, on_end) = self.pass_outputs(self.steps == self.total_steps);
                Progress {
                    t: self.t,
                    output: on_end || self.steps == self.total_steps,
                    passed,
                }
            }
            Some(step) => {
                self.steps += 1;
                self.t = self.steps as f64 * step;
                Progress {
                    t: self.t,
                    output: self.steps.is_multiple_of(self.stride)
                        || self.steps == self.total_steps,
                    passed: 0..0,
                }
            }
            None => {
                if !decision.accept {
                    self.h = decision.h_next;
                    return Progress {
                        t: self.t,
                        output: false,
                        passed: 0..0,
                    };
                }
                self.steps += 1;
                let end = self.schedule.duration;
                // Landed also when the sum rounds onto (or past) the end, so the next
                // attempt is never a step of zero or less.
                let landed = self.attempt >= end - self.t || self.t + self.attempt >= end;
                self.t = if landed { end } else { self.t + self.attempt };
                self.h = decision.h_next;
                let (passed, output) = self.pass_outputs(landed);
                Progress {
                    t: self.t,
                    output,
                    passed,
                }
            }
        }
    }
}
