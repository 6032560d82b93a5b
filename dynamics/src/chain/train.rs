//! The whole train in one process: the reference run (docs/model.md §6, "the
//! single-process solution"). Its members run their passes through [`Exchange`], the
//! choreography the distributed nodes run over the wire, with an in-memory queue in
//! place of the messages.

use super::coupling::{Exchange, Pass, PassStage, Side};
use super::member::{Member, MemberState};
use crate::error::DynamicsError;
use crate::forces::ForceSwitches;
use crate::sample::UnitSample;
use crate::solve::{
    walk, Controller, Coupling, Decision, MemberCoupling, Method, Planner, Schedule, Tolerance,
    Walker,
};
use crate::unit::{Unit, UnitModel};
use std::collections::VecDeque;
use std::ops::Range;

/// A train: units in order from the tractor back, each with its state.
#[derive(Clone, Debug)]
pub struct Train {
    members: Vec<Member>,
    method: Method,
    /// Working storage of one pass sequence, reused: each member's exchange and the
    /// messages in flight (to member, from side, stage, pass).
    exchanges: Vec<Exchange>,
    queue: VecDeque<(usize, Side, PassStage, Pass)>,
}

/// What happened in one attempted step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    pub accepted: bool,
    pub error: f64,
    pub h_next: f64,
}

/// Check that units form a train: one tractor, then trailers, each hitched to a rear hitch.
pub(crate) fn check_chain(units: &[UnitModel]) -> Result<(), DynamicsError> {
    if units.is_empty() || !units[0].is_leader() || units[1..].iter().any(|u| u.is_leader()) {
        return Err(DynamicsError::Chain(
            "a train is one tractor followed by trailers".into(),
        ));
    }
    for i in 1..units.len() {
        if units[i - 1].rear_hitch().is_none() {
            return Err(DynamicsError::Chain(format!(
                "unit {} has no rear hitch for unit {i}",
                i - 1
            )));
        }
    }
    Ok(())
}

impl Train {
    /// A train from its units (tractor first) and their initial states.
    pub fn new(
        units: Vec<UnitModel>,
        forces: ForceSwitches,
        states: Vec<Vec<f64>>,
        method: Method,
        t0: f64,
    ) -> Result<Self, DynamicsError> {
        Self::coupled(units, forces, states, method, t0, MemberCoupling::Exact)
    }

    /// [`Train::new`], its members coupled as `coupling` says.
    pub fn coupled(
        units: Vec<UnitModel>,
        forces: ForceSwitches,
        states: Vec<Vec<f64>>,
        method: Method,
        t0: f64,
        coupling: MemberCoupling,
    ) -> Result<Self, DynamicsError> {
        check_chain(&units)?;
        let members = units
            .into_iter()
            .zip(states)
            .map(|(u, y)| Member::new(u, forces, y, method, t0).map(|m| m.with_coupling(coupling)))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self::of(members, method))
    }

    /// A train continued from its members' saved states (a checkpoint's).
    pub fn resume(
        units: Vec<UnitModel>,
        forces: ForceSwitches,
        saved: Vec<MemberState>,
        method: Method,
        coupling: MemberCoupling,
    ) -> Result<Self, DynamicsError> {
        check_chain(&units)?;
        if saved.len() != units.len() {
            return Err(DynamicsError::Chain(format!(
                "{} saved states for a train of {} units",
                saved.len(),
                units.len()
            )));
        }
        let members = units
            .into_iter()
            .zip(saved)
            .map(|(u, s)| Member::resume(u, forces, s, method).map(|m| m.with_coupling(coupling)))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self::of(members, method))
    }

    /// This train in `world` (ground and gravity; flat and vertical by default), given
    /// before the first step: its start states come from [`crate::start_states_in`] with
    /// the same world.
    pub fn in_world(mut self, world: crate::ground::World) -> Self {
        self.members = self
            .members
            .into_iter()
            .map(|m| m.in_world(world.clone()))
            .collect();
        self
    }

    /// The ground and gravity the train runs in.
    pub fn world(&self) -> &crate::ground::World {
        self.members[0].link().world()
    }

    fn of(members: Vec<Member>, method: Method) -> Self {
        Self {
            exchanges: Vec::with_capacity(members.len()),
            queue: VecDeque::with_capacity(2),
            members,
            method,
        }
    }

    /// Every member's saved state (between steps only).
    pub fn saved(&self) -> Vec<MemberState> {
        self.members.iter().map(Member::saved).collect()
    }

    pub fn time(&self) -> f64 {
        self.members[0].time()
    }

    pub fn members(&self) -> &[Member] {
        &self.members
    }

    pub fn method(&self) -> Method {
        self.method
    }

    /// Committed state of unit i.
    pub fn state(&self, i: usize) -> &[f64] {
        self.members[i].state()
    }

    /// Evaluate the given stages of a step of size h from the committed state: every
    /// member's [`Exchange`], messages delivered in the order they are sent.
    fn passes(&mut self, stages: Range<usize>, h: f64) -> Result<(), DynamicsError> {
        let n = self.members.len();
        self.exchanges.clear();
        self.exchanges
            .extend((0..n).map(|i| Exchange::new(i, n, stages.clone(), h)));
        self.deliver()
    }

    /// Run the exchanges set up, messages delivered in the order they are sent.
    fn deliver(&mut self) -> Result<(), DynamicsError> {
        self.queue.clear();
        let queue = &mut self.queue;
        for (i, (x, m)) in self.exchanges.iter_mut().zip(&mut self.members).enumerate() {
            x.start(m, &mut |side, stage, pass| {
                queue.push_back(route(i, side, stage, pass))
            })?;
        }
        while let Some((i, from, stage, pass)) = queue.pop_front() {
            self.exchanges[i].take(
                &mut self.members[i],
                from,
                stage,
                pass,
                &mut |side, st, p| queue.push_back(route(i, side, st, p)),
            )?;
        }
        debug_assert!(self.exchanges.iter().all(|x| x.expects().is_none()));
        Ok(())
    }

    /// Make sure every member holds an evaluation at the committed state.
    pub fn evaluate(&mut self) -> Result<(), DynamicsError> {
        if self.members[0].needs_evaluation() {
            self.passes(0..1, 0.0)?;
        }
        Ok(())
    }

    /// Observables of every unit at time `t` inside the last accepted step, from the
    /// method's dense output (an output instant the step passed over).
    pub fn samples_at(&mut self, t: f64) -> Result<Vec<UnitSample>, DynamicsError> {
        let n = self.members.len();
        self.exchanges.clear();
        self.exchanges
            .extend((0..n).map(|i| Exchange::interpolated(i, n, t)));
        self.deliver()?;
        Ok(self.members.iter().map(Member::observe).collect())
    }

    /// Observables of every unit at the committed state.
    pub fn samples(&mut self) -> Result<Vec<UnitSample>, DynamicsError> {
        self.evaluate()?;
        Ok(self.members.iter().map(Member::observe).collect())
    }

    /// Attempt one step of size h. Fixed-step methods always accept.
    pub fn step(
        &mut self,
        h: f64,
        tol: &Tolerance,
        control: &Controller,
    ) -> Result<StepReport, DynamicsError> {
        let tab = self.method.tableau();
        self.passes(self.members[0].step_stages(), h)?;
        let (d, error) = control.judge(tab, self.members.iter().map(|m| m.error(tol)), h);
        let (accepted, h_next) = (d.accept, d.h_next);
        for m in &mut self.members {
            m.commit(accepted);
        }
        Ok(StepReport {
            accepted,
            error,
            h_next,
        })
    }

    /// Macro coupling: one macro step of size `big_h`, each member integrating alone in
    /// chain order, then the exchange at the new state. Always accepted.
    pub fn step_alone(&mut self, big_h: f64) -> Result<StepReport, DynamicsError> {
        let n = self.members.len();
        let stages = self.members[0].macro_stages();
        self.exchanges.clear();
        self.exchanges
            .extend((0..n).map(|i| Exchange::alone(i, n, stages.clone(), big_h)));
        self.deliver()?;
        Ok(StepReport {
            accepted: true,
            error: 0.0,
            h_next: big_h,
        })
    }

    /// The live steering value in force from the committed state on (law `live`),
    /// given to every member as a node of the distributed run is given it.
    pub fn set_live_steering(&mut self, angle: f64) -> Result<(), DynamicsError> {
        self.members
            .iter_mut()
            .try_for_each(|m| m.set_live_steering(angle))
    }

    /// One step of the planner's schedule in its coupling: a step of size h solved
    /// across the chain (exact), or a macro step with each member alone (macro). The one
    /// place the coupling is decided for a train in one process.
    pub fn advance(&mut self, h: f64, planner: &Planner) -> Result<Decision, DynamicsError> {
        let r = match planner.coupling() {
            Coupling::Exact => self.step(h, planner.tolerance(), planner.controller())?,
            Coupling::Macro { .. } => self.step_alone(h)?,
        };
        Ok(Decision {
            accept: r.accepted,
            h_next: r.h_next,
        })
    }

    /// Run `schedule` from the committed state to its end, calling `row(t, samples)` at
    /// the start and at every output instant (rows inside a step from the dense output),
    /// the way the run library walks it without its sinks. Returns the accepted steps.
    pub fn run(
        &mut self,
        schedule: Schedule,
        row: impl FnMut(f64, Vec<UnitSample>),
    ) -> Result<u64, DynamicsError> {
        let mut planner = Planner::new(schedule);
        let mut walker = RowWalker { train: self, row };
        walker.row(walker.train.time(), false)?;
        walk(&mut planner, &mut walker)?;
        Ok(planner.steps())
    }

    /// Set the committed time exactly (avoids drift of t = Σ h in fixed-step runs).
    pub fn set_time(&mut self, t: f64) {
        for m in &mut self.members {
            m.set_time(t);
        }
    }
}

/// Walks a train through a schedule, handing each row's samples to `row`.
struct RowWalker<'a, F> {
    train: &'a mut Train,
    row: F,
}

impl<F: FnMut(f64, Vec<UnitSample>)> Walker for RowWalker<'_, F> {
    type Error = DynamicsError;
    fn step(&mut self, h: f64, planner: &Planner) -> Result<Decision, DynamicsError> {
        self.train.advance(h, planner)
    }
    fn committed(&mut self, t: f64, _before: f64, _: &Planner) -> Result<(), DynamicsError> {
        self.train.set_time(t);
        Ok(())
    }
    fn row(&mut self, t: f64, dense: bool) -> Result<(), DynamicsError> {
        let samples = if dense {
            self.train.samples_at(t)?
        } else {
            self.train.samples()?
        };
        (self.row)(t, samples);
        Ok(())
    }
}

/// A message emitted by member `i` towards `side`: its receiver and the side it comes
/// from there.
fn route(i: usize, side: Side, stage: PassStage, pass: Pass) -> (usize, Side, PassStage, Pass) {
    match side {
        Side::Behind => (i + 1, Side::Ahead, stage, pass),
        Side::Ahead => (i - 1, Side::Behind, stage, pass),
    }
}
