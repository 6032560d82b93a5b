//! One unit as a member of a train being integrated: its [`Link`] (the physics of one
//! evaluation) and its [`UnitIntegrator`] (state and stages), with the bookkeeping of
//! which stage is being evaluated. The in-process [`crate::Train`] and a distributed
//! node both drive members through the same [`crate::Exchange`], which is why their
//! numbers agree to the bit.

use super::link::Link;
use crate::error::DynamicsError;
use crate::forces::ForceSwitches;
use crate::ground::World;
use crate::sample::UnitSample;
use crate::solve::{
    ErrorSum, MemberCoupling, Method, SubSteps, Tableau, Tolerance, UnitIntegrator,
};
use crate::unit::{HitchLoad, HitchMotion, UnitModel};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

mod alone;
use alone::Memory;
pub use alone::MAX_SUB_STEPS;

/// What a member carries from one step to the next, and so what a checkpoint holds of
/// it: the committed state, the rate there if it is known, and the committed time.
/// Floats are kept as their bits, so a run continued from it is the same run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MemberState {
    #[serde(with = "crate::exact")]
    pub state: Vec<f64>,
    #[serde(with = "crate::exact")]
    pub rate: Option<Vec<f64>>,
    #[serde(with = "crate::exact")]
    pub t: f64,
    /// Macro coupling's memory of the last exchanges (empty in exact coupling).
    #[serde(with = "crate::exact")]
    pub memory: Vec<f64>,
}

/// A unit, its state, and where it stands in the current step.
#[derive(Clone, Debug)]
pub struct Member {
    link: Link,
    integ: UnitIntegrator,
    method: Method,
    /// Committed time [s].
    t: f64,
    /// Stage being evaluated and the step size.
    stage: usize,
    h: f64,
    /// Whether the link's last evaluation was at the committed state.
    at_committed: bool,
    /// Macro coupling: how to sub-step alone, and what the last exchanges left.
    sub: Option<SubSteps>,
    memory: Memory,
    /// The rear hitch motion of the latest forward pass.
    rear: Option<HitchMotion>,
    /// An evaluation at an output instant inside the last step ([`Member::begin_interpolated`]):
    /// its time, its state from the dense output, and its rate (kept apart from the
    /// stages, whose first holds the rate at the committed state).
    observing: Option<f64>,
    /// Where the last accepted step started [s].
    step_start: f64,
    y_obs: Vec<f64>,
    rate_obs: Vec<f64>,
    /// The live steering value in force (its bits), once one was set.
    live: Option<u64>,
}

impl Member {
    pub fn new(
        unit: UnitModel,
        forces: ForceSwitches,
        state: Vec<f64>,
        method: Method,
        t0: f64,
    ) -> Result<Self, DynamicsError> {
        unit.validate()
            .map_err(|e| DynamicsError::Chain(e.to_string()))?;
        let link = Link::new(unit, forces);
        if state.len() != link.layout().len() {
            return Err(DynamicsError::Chain(format!(
                "state of {} values for a unit whose state has {}",
                state.len(),
                link.layout().len()
            )));
        }
        Ok(Self {
            integ: UnitIntegrator::new(state, method.tableau().stages()),
            link,
            method,
            t: t0,
            stage: 0,
            h: 0.0,
            at_committed: false,
            sub: None,
            memory: Memory::default(),
            rear: None,
            observing: None,
            step_start: t0,
            y_obs: Vec::new(),
            rate_obs: Vec::new(),
            live: None,
        })
    }

    /// This member in `world` (ground and gravity; flat and vertical by default). Given
    /// before the first step, as the start states were computed in the same world.
    pub fn in_world(mut self, world: World) -> Self {
        self.link.set_world(world);
        self.at_committed = false;
        self
    }

    /// Coupled as given: in macro coupling it integrates alone over each macro step.
    pub fn with_coupling(mut self, coupling: MemberCoupling) -> Self {
        self.sub = coupling.sub_steps().copied();
        self
    }

    /// Whether it integrates alone between macro exchanges (macro coupling).
    pub fn steps_alone(&self) -> bool {
        self.sub.is_some()
    }

    /// Whether its steps await the controller's verdict: an adaptive method in the exact
    /// coupling (macro steps are fixed; alone, each unit controls its own sub-steps).
    pub fn awaits_verdict(&self) -> bool {
        self.tableau().e.is_some() && !self.steps_alone()
    }

    /// A member continued from `saved` (a checkpoint's, taken between steps).
    pub fn resume(
        unit: UnitModel,
        forces: ForceSwitches,
        saved: MemberState,
        method: Method,
    ) -> Result<Self, DynamicsError> {
        let mut me = Self::new(unit, forces, saved.state, method, saved.t)?;
        if let Some(rate) = saved.rate {
            if rate.len() != me.integ.state().len() {
                return Err(DynamicsError::Chain(format!(
                    "a saved rate of {} values for a state of {}",
                    rate.len(),
                    me.integ.state().len()
                )));
            }
            let y = me.integ.state().to_vec();
            me.integ = UnitIntegrator::resumed(y, Some(rate), method.tableau().stages());
        }
        me.memory = Memory::from_slice(&saved.memory)?;
        Ok(me)
    }

    /// The live steering value in force from now on (between steps; law `live`). Every
    /// member of the train is given it: when it changes, all forget their rate at the
    /// committed state alike (it was evaluated with the old value). The leader's law
    /// must be `live`.
    pub fn set_live_steering(&mut self, angle: f64) -> Result<(), DynamicsError> {
        if self.live == Some(angle.to_bits()) {
            return Ok(());
        }
        if let Some(law) = self.link.unit_mut().steering_mut() {
            if !law.set_live(angle) {
                return Err(DynamicsError::Chain(format!(
                    "a live steering value for a tractor whose law is {law:?}"
                )));
            }
        }
        self.live = Some(angle.to_bits());
        if self.integ.has_rate() || self.at_committed {
            let y = self.integ.state().to_vec();
            self.integ = UnitIntegrator::resumed(y, None, self.method.tableau().stages());
            self.at_committed = false;
        }
        Ok(())
    }

    /// What the next step needs of this member (between steps only).
    pub fn saved(&self) -> MemberState {
        MemberState {
            state: self.integ.state().to_vec(),
            rate: self.integ.rate().map(<[f64]>::to_vec),
            t: self.t,
            memory: if self.sub.is_some() {
                self.memory.to_vec()
            } else {
                Vec::new()
            },
        }
    }

    pub fn link(&self) -> &Link {
        &self.link
    }

    pub fn tableau(&self) -> &'static Tableau {
        self.method.tableau()
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    pub fn set_time(&mut self, t: f64) {
        self.t = t;
    }

    /// The committed state.
    pub fn state(&self) -> &[f64] {
        self.integ.state()
    }

    /// The stages a step must evaluate: stage 0 is skipped when its rate at the
    /// committed state is already known (FSAL, or an output evaluation).
    pub fn step_stages(&self) -> std::ops::Range<usize> {
        let first = usize::from(self.integ.has_rate());
        first..self.tableau().stages()
    }

    /// Whether observing needs an evaluation at the committed state first.
    pub fn needs_evaluation(&self) -> bool {
        !self.at_committed
    }

    /// Select stage s of a step of size h (h = 0 with s = 0 evaluates the committed state).
    pub fn begin_stage(&mut self, s: usize, h: f64) {
        self.stage = s;
        self.h = h;
        self.observing = None;
    }

    /// Select an evaluation at time `t` inside the last accepted step, its state from
    /// the method's dense output (an output instant the step passed over).
    pub fn begin_interpolated(&mut self, t: f64) -> Result<(), DynamicsError> {
        let tab = self.method.tableau();
        let h = self.integ.last_h().ok_or_else(|| {
            DynamicsError::Chain(format!(
                "no step with dense output to interpolate at t = {t} s"
            ))
        })?;
        // From the step's start, which both modes set alike (the committed time after
        // it may differ in its last bit: the sum t + h here, the planner's count there).
        let theta = (t - self.step_start) / h;
        if !(0.0..=1.0).contains(&theta) {
            return Err(DynamicsError::Chain(format!(
                "t = {t} s lies outside the last step ({} to {} s)",
                self.step_start,
                self.step_start + h
            )));
        }
        let n = self.integ.state().len();
        self.y_obs.resize(n, 0.0);
        self.rate_obs.resize(n, 0.0);
        self.integ.dense(tab, theta, &mut self.y_obs);
        self.stage = 0;
        self.h = 0.0;
        self.observing = Some(t);
        Ok(())
    }

    /// Pass 1 of the selected stage.
    pub fn forward(
        &mut self,
        front: Option<&HitchMotion>,
    ) -> Result<Option<HitchMotion>, DynamicsError> {
        let tab = self.method.tableau();
        let rear = if let Some(t) = self.observing {
            self.link.forward(t, &self.y_obs, front)?
        } else {
            let t = self.t + tab.c[self.stage] * self.h;
            let y = self.integ.stage_state(tab, self.stage, self.h);
            self.link.forward(t, y, front)?
        };
        self.rear = rear;
        Ok(rear)
    }

    /// Pass 2 of the selected stage.
    pub fn backward(
        &mut self,
        rear: Option<&HitchLoad>,
    ) -> Result<Option<HitchLoad>, DynamicsError> {
        if let (Some(_), 0, None, Some(load)) = (self.sub, self.stage, self.observing, rear) {
            self.memory.record(self.t, *load);
        }
        self.link.backward(rear)
    }

    /// Pass 3 of the selected stage: stores the stage's rate.
    pub fn solve(&mut self, a_front: Option<&Vector3<f64>>) -> Vector3<f64> {
        if self.observing.is_some() {
            self.at_committed = false;
            return self.link.solve(a_front, &mut self.rate_obs);
        }
        let a = self.link.solve(a_front, self.integ.stage_rate(self.stage));
        self.at_committed = self.stage == 0;
        if self.sub.is_some() && self.stage == 0 {
            self.memory.knot = self.rear.map(|m| alone::knot(self.t, &m, a));
        }
        a
    }

    /// This unit's part of the error norm of the step just computed.
    pub fn error(&self, tol: &Tolerance) -> ErrorSum {
        self.integ
            .error(self.tableau(), self.h, tol, self.link.layout())
    }

    /// Accept (advance by h) or reject the step just computed.
    pub fn commit(&mut self, accept: bool) {
        let tab = self.tableau();
        // A rejected step leaves the state as it is: k[0] still holds its rate.
        if accept {
            self.step_start = self.t;
            self.integ.advance(tab, self.h);
            self.t += self.h;
            // With FSAL the last stage was evaluated at the new state.
            self.at_committed = tab.fsal;
        }
    }

    /// Observables at the committed state (after an evaluation there).
    pub fn observe(&self) -> UnitSample {
        if self.observing.is_some() {
            return self.link.observe(&self.y_obs);
        }
        debug_assert!(self.at_committed);
        self.link.observe(self.integ.state())
    }
}
