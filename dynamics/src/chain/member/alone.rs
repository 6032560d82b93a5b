//! Macro-step coupling (docs/model.md §6, "Macro-step coupling"): a member integrates
//! its own body over a macro step H with its own sub-steps, its front hitch following
//! the track of the unit ahead (sequential, Gauss–Seidel) and the load from behind,
//! F_E = F0 − K a_E, forecast from the last exchanges. It returns the track of its own
//! rear hitch for the unit behind.

use super::Member;
use crate::chain::track::{Knot, Track};
use crate::error::DynamicsError;
use crate::solve::{Controller, ErrorSum, LoadForecast, Method, MIN_STEP};
use crate::unit::{HitchLoad, HitchMotion};
use nalgebra::{Matrix3, Vector3};

/// The most sub-steps a member attempts in one macro step before giving up: a bound on
/// the work of one step, so an adaptive integrator that cannot meet its tolerance fails
/// by name instead of running on, and on the knots of a track (80 bytes each on the
/// wire, within a message's 1 MiB).
pub const MAX_SUB_STEPS: usize = 10_000;

/// What a member keeps between macro steps: the load from behind at the last two
/// evaluations at a committed state, the rear hitch at the last one, and the next
/// adaptive sub-step.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Memory {
    /// (time, load) of the last two exchanges, the newest last.
    loads: Vec<(f64, HitchLoad)>,
    pub(super) knot: Option<Knot>,
    /// Next adaptive sub-step [s]; 0 before the first.
    sub_h: f64,
}

/// Values per load in [`Memory::to_vec`]: t, F0 (3), K (9, column-major).
const LOAD_LEN: usize = 13;

impl Memory {
    /// Note the load from behind at an evaluation at the committed state at `t` (again
    /// at the same time replaces it).
    pub(super) fn record(&mut self, t: f64, load: HitchLoad) {
        match self.loads.last_mut() {
            Some(last) if last.0 == t => *last = (t, load),
            _ => {
                self.loads.push((t, load));
                if self.loads.len() > 2 {
                    self.loads.remove(0);
                }
            }
        }
    }

    /// The load assumed at time `t` of the macro step (none without a unit behind).
    fn forecast(&self, t: f64, how: LoadForecast) -> Option<HitchLoad> {
        let &(t1, l1) = self.loads.last()?;
        match (how, self.loads.first()) {
            (LoadForecast::Linear, Some(&(t0, l0))) if t1 > t0 => {
                let s = (t - t1) / (t1 - t0);
                Some(HitchLoad {
                    f0: l1.f0 + (l1.f0 - l0.f0) * s,
                    k: l1.k + (l1.k - l0.k) * s,
                })
            }
            _ => Some(l1),
        }
    }

    /// The memory as plain numbers, for a checkpoint: [sub-step, (t, F0, K) per load].
    pub(super) fn to_vec(&self) -> Vec<f64> {
        let mut v = vec![self.sub_h];
        for (t, l) in &self.loads {
            v.push(*t);
            v.extend(l.f0.iter());
            v.extend(l.k.iter());
        }
        v
    }

    /// Read [`Memory::to_vec`] back (an empty slice is an empty memory).
    pub(super) fn from_slice(v: &[f64]) -> Result<Self, DynamicsError> {
        let Some((&sub_h, loads)) = v.split_first() else {
            return Ok(Self::default());
        };
        if loads.len() % LOAD_LEN != 0 || loads.len() > 2 * LOAD_LEN {
            return Err(DynamicsError::Chain(format!(
                "a saved coupling memory of {} values",
                v.len()
            )));
        }
        let loads = loads
            .chunks(LOAD_LEN)
            .map(|c| {
                let load = HitchLoad {
                    f0: Vector3::from_column_slice(&c[1..4]),
                    k: Matrix3::from_column_slice(&c[4..13]),
                };
                (c[0], load)
            })
            .collect();
        Ok(Self {
            loads,
            knot: None,
            sub_h,
        })
    }
}

/// A knot of the rear hitch's track.
pub(super) fn knot(t: f64, m: &HitchMotion, accel: Vector3<f64>) -> Knot {
    Knot {
        t,
        position: m.position,
        velocity: m.velocity,
        accel,
    }
}

impl Member {
    /// The stages of a macro step's exchange: 0, the evaluation at the committed state
    /// (skipped when the link holds one), and 1, integrating alone.
    pub fn macro_stages(&self) -> std::ops::Range<usize> {
        usize::from(self.at_committed)..2
    }

    /// Integrate alone from the committed state over the macro step `big_h`: the front
    /// hitch follows `front` (none for the leader), the load from behind is forecast
    /// from the last exchanges. Returns the rear hitch's track if `behind` (a unit
    /// follows). Starts from an evaluation at the committed state, which this needs.
    pub fn integrate_alone(
        &mut self,
        big_h: f64,
        front: Option<&Track>,
        behind: bool,
    ) -> Result<Option<Track>, DynamicsError> {
        let sub = self.sub.ok_or_else(|| {
            DynamicsError::Chain("a macro step for a unit configured for exact coupling".into())
        })?;
        if !self.at_committed {
            return Err(DynamicsError::Chain(
                "a macro step starts from an evaluation at the committed state".into(),
            ));
        }
        let tab = self.method.tableau();
        let (t0, end) = (self.t, self.t + big_h);
        let mut knots = Vec::new();
        if behind {
            let first = self.memory.knot.ok_or_else(|| {
                DynamicsError::Chain("no rear hitch at the committed state".into())
            })?;
            knots.push(first);
        }
        match self.method {
            Method::Rk4 => {
                let h = sub.step;
                let n = (big_h / h).round() as usize;
                for k in 0..n {
                    self.t = t0 + k as f64 * h;
                    for s in self.step_stages() {
                        let (rear, a) = self.eval_alone(s, h, front, sub.load)?;
                        if s == 0 && behind {
                            knots.push(rear_knot(self.t, rear, a)?);
                        }
                    }
                    self.integ.advance(tab, h);
                }
                self.t = end;
                if behind {
                    let (rear, a) = self.eval_alone(0, 0.0, front, sub.load)?;
                    knots.push(rear_knot(end, rear, a)?);
                }
            }
            Method::Dopri5 => {
                let control = Controller {
                    h_min: MIN_STEP,
                    h_max: sub.max_step,
                };
                if self.memory.sub_h <= 0.0 {
                    self.memory.sub_h = sub.step;
                }
                let last = tab.stages() - 1;
                let mut t = t0;
                let mut attempts = 0;
                loop {
                    attempts += 1;
                    if attempts > MAX_SUB_STEPS {
                        return Err(DynamicsError::Chain(format!(
                            "more than {MAX_SUB_STEPS} sub-steps in the macro step from t = {t0} s"
                        )));
                    }
                    let h = self.memory.sub_h.min(end - t);
                    self.t = t;
                    let mut at_end = None;
                    for s in self.step_stages() {
                        let r = self.eval_alone(s, h, front, sub.load)?;
                        if s == last {
                            at_end = Some(r);
                        }
                    }
                    let err = ErrorSum::norm([self.integ.error(
                        tab,
                        h,
                        &sub.tolerance,
                        self.link.layout(),
                    )]);
                    let d = control.decide(tab, err, h);
                    if !d.accept {
                        self.memory.sub_h = d.h_next;
                        continue;
                    }
                    self.integ.advance(tab, h);
                    // Landed also when the sum rounds onto the end (as the planner does).
                    let landed = h >= end - t || t + h >= end;
                    if behind {
                        let (rear, a) = at_end.expect("the last stage was evaluated");
                        knots.push(rear_knot(t + h, rear, a)?);
                    }
                    if landed {
                        // A step cut short to land keeps the controller's size for the next.
                        if h == self.memory.sub_h {
                            self.memory.sub_h = d.h_next;
                        }
                        break;
                    }
                    self.memory.sub_h = d.h_next;
                    t += h;
                }
                self.t = end;
            }
        }
        self.at_committed = false;
        if behind {
            Track::new(knots).map(Some)
        } else {
            Ok(None)
        }
    }

    /// Stage `s` of a sub-step of size h from `self.t`, alone: front hitch from the
    /// track, load from the forecast. Returns the rear hitch motion and acceleration.
    fn eval_alone(
        &mut self,
        s: usize,
        h: f64,
        front: Option<&Track>,
        how: LoadForecast,
    ) -> Result<(Option<HitchMotion>, Vector3<f64>), DynamicsError> {
        let tab = self.method.tableau();
        let t = self.t + tab.c[s] * h;
        let at = front.map(|track| track.at(t));
        let load = self.memory.forecast(t, how);
        let y = self.integ.stage_state(tab, s, h);
        let rear = self.link.forward(t, y, at.as_ref().map(|x| &x.0))?;
        self.link.backward(load.as_ref())?;
        let a = self
            .link
            .solve(at.as_ref().map(|x| &x.1), self.integ.stage_rate(s));
        Ok((rear, a))
    }
}

fn rear_knot(t: f64, rear: Option<HitchMotion>, a: Vector3<f64>) -> Result<Knot, DynamicsError> {
    let m = rear.ok_or_else(|| DynamicsError::Chain("a unit with no rear hitch".into()))?;
    Ok(knot(t, &m, a))
}
