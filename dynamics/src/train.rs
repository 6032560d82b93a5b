//! The whole train in one process: the reference run (MODEL.md §6, "the
//! single-process solution"). It runs each integrator stage as the three passes of
//! [`Link`] along the chain, exactly as the distributed nodes do over the wire.

use crate::forces::ForceSwitches;
use crate::hitch::{HitchLoad, HitchMotion};
use crate::integrator::{Controller, ErrorSum, Method, Tolerance, UnitIntegrator};
use crate::link::Link;
use crate::sample::UnitSample;
use crate::unit::{Unit, UnitModel};
use crate::DynamicsError;
use nalgebra::Vector3;

/// A train: units in order from the tractor back, each with its state.
#[derive(Clone, Debug)]
pub struct Train {
    links: Vec<Link>,
    integrators: Vec<UnitIntegrator>,
    method: Method,
    t: f64,
    /// Whether the links' last evaluation was at the committed state.
    at_committed: bool,
}

/// What happened in one attempted step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    pub accepted: bool,
    pub error: f64,
    pub h_next: f64,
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
        if units.is_empty() || !units[0].is_leader() || units[1..].iter().any(|u| u.is_leader()) {
            return Err(DynamicsError::Chain(
                "a train is one tractor followed by trailers".into(),
            ));
        }
        for (i, u) in units.iter().enumerate().skip(1) {
            if units[i - 1].rear_hitch().is_none() {
                return Err(DynamicsError::Chain(format!(
                    "unit {} has no rear hitch for unit {}",
                    i - 1,
                    i
                )));
            }
            let _ = u;
        }
        let stages = method.tableau().stages();
        let links: Vec<Link> = units.into_iter().map(|u| Link::new(u, forces)).collect();
        let integrators = links
            .iter()
            .zip(states)
            .map(|(l, y)| {
                assert_eq!(y.len(), l.layout().len(), "state length of a unit");
                UnitIntegrator::new(y, stages)
            })
            .collect();
        Ok(Self {
            links,
            integrators,
            method,
            t: t0,
            at_committed: false,
        })
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    pub fn links(&self) -> &[Link] {
        &self.links
    }

    pub fn method(&self) -> Method {
        self.method
    }

    /// Committed state of unit i.
    pub fn state(&self, i: usize) -> &[f64] {
        self.integrators[i].state()
    }

    /// Evaluate stage s of a step of size h from the committed state: the three passes.
    fn stage(&mut self, s: usize, h: f64) -> Result<(), DynamicsError> {
        let tab = self.method.tableau();
        let t = self.t + tab.c[s] * h;
        let mut front: Option<HitchMotion> = None;
        for (link, integ) in self.links.iter_mut().zip(&mut self.integrators) {
            front = link.forward(t, integ.stage_state(tab, s, h), front.as_ref())?;
        }
        let mut rear: Option<HitchLoad> = None;
        for link in self.links.iter_mut().rev() {
            rear = link.backward(rear.as_ref())?;
        }
        let mut a: Option<Vector3<f64>> = None;
        for (link, integ) in self.links.iter_mut().zip(&mut self.integrators) {
            a = Some(link.solve(a.as_ref(), integ.stage_rate(s)));
        }
        self.at_committed = s == 0;
        Ok(())
    }

    /// Make sure every link holds an evaluation at the committed state.
    pub fn evaluate(&mut self) -> Result<(), DynamicsError> {
        if !self.at_committed {
            self.stage(0, 0.0)?;
        }
        Ok(())
    }

    /// Observables of every unit at the committed state.
    pub fn samples(&mut self) -> Result<Vec<UnitSample>, DynamicsError> {
        self.evaluate()?;
        Ok(self
            .links
            .iter()
            .zip(&self.integrators)
            .map(|(l, i)| l.observe(i.state()))
            .collect())
    }

    /// Attempt one step of size h. Fixed-step methods always accept.
    pub fn step(
        &mut self,
        h: f64,
        tol: &Tolerance,
        control: &Controller,
    ) -> Result<StepReport, DynamicsError> {
        let tab = self.method.tableau();
        for s in 0..tab.stages() {
            if s == 0 && self.integrators[0].has_rate() {
                continue;
            }
            self.stage(s, h)?;
        }
        let (accepted, error, h_next) = if tab.e.is_some() {
            let err = ErrorSum::norm(
                self.integrators
                    .iter()
                    .zip(&self.links)
                    .map(|(i, l)| i.error(tab, h, tol, l.layout())),
            );
            let d = control.decide(tab, err, h);
            (d.accept, err, d.h_next)
        } else {
            (true, 0.0, h)
        };
        if accepted {
            for integ in &mut self.integrators {
                integ.advance(tab, h);
            }
            self.t += h;
            // With FSAL the last stage was evaluated at the new state.
            self.at_committed = tab.fsal;
        } else {
            // Rejected: links now hold stage evaluations, not the committed state.
            for integ in &mut self.integrators {
                integ.reject();
            }
        }
        Ok(StepReport {
            accepted,
            error,
            h_next,
        })
    }

    /// Set the committed time exactly (avoids drift of t = Σ h in fixed-step runs).
    pub fn set_time(&mut self, t: f64) {
        self.t = t;
    }
}
