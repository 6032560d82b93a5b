//! The whole train in one process: the reference run (MODEL.md §6, "the
//! single-process solution"). It runs each integrator stage as the three passes of
//! [`Member`] along the chain, exactly as the distributed nodes do over the wire.

use crate::forces::ForceSwitches;
use crate::hitch::{HitchLoad, HitchMotion};
use crate::integrator::{Controller, ErrorSum, Method, Tolerance};
use crate::member::Member;
use crate::sample::UnitSample;
use crate::unit::{Unit, UnitModel};
use crate::DynamicsError;
use nalgebra::Vector3;

/// A train: units in order from the tractor back, each with its state.
#[derive(Clone, Debug)]
pub struct Train {
    members: Vec<Member>,
    method: Method,
}

/// What happened in one attempted step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    pub accepted: bool,
    pub error: f64,
    pub h_next: f64,
}

/// Check that units form a train: one tractor, then trailers, each hitched to a rear hitch.
pub fn check_chain(units: &[UnitModel]) -> Result<(), DynamicsError> {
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
        check_chain(&units)?;
        let members = units
            .into_iter()
            .zip(states)
            .map(|(u, y)| Member::new(u, forces, y, method, t0))
            .collect::<Result<_, _>>()?;
        Ok(Self { members, method })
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

    /// Evaluate stage s of a step of size h from the committed state: the three passes.
    fn stage(&mut self, s: usize, h: f64) -> Result<(), DynamicsError> {
        let mut front: Option<HitchMotion> = None;
        for m in &mut self.members {
            m.begin_stage(s, h);
            front = m.forward(front.as_ref())?;
        }
        let mut rear: Option<HitchLoad> = None;
        for m in self.members.iter_mut().rev() {
            rear = m.backward(rear.as_ref())?;
        }
        let mut a: Option<Vector3<f64>> = None;
        for m in &mut self.members {
            a = Some(m.solve(a.as_ref()));
        }
        Ok(())
    }

    /// Make sure every member holds an evaluation at the committed state.
    pub fn evaluate(&mut self) -> Result<(), DynamicsError> {
        if self.members[0].needs_evaluation() {
            self.stage(0, 0.0)?;
        }
        Ok(())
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
        for s in self.members[0].step_stages() {
            self.stage(s, h)?;
        }
        let (accepted, error, h_next) = if tab.e.is_some() {
            let err = ErrorSum::norm(self.members.iter().map(|m| m.error(tol)));
            let d = control.decide(tab, err, h);
            (d.accept, err, d.h_next)
        } else {
            (true, 0.0, h)
        };
        for m in &mut self.members {
            m.commit(accepted);
        }
        Ok(StepReport {
            accepted,
            error,
            h_next,
        })
    }

    /// Set the committed time exactly (avoids drift of t = Σ h in fixed-step runs).
    pub fn set_time(&mut self, t: f64) {
        for m in &mut self.members {
            m.set_time(t);
        }
    }
}
