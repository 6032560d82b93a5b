//! The coupling choreography of one member (docs/model.md §6), written once as a
//! sans-IO state machine: the in-process [`crate::Train`] drives it with an in-memory
//! queue, a distributed node with messages over the wire, and both compute the same
//! numbers because each member computes from its own data and what it received, in
//! the same order.
//!
//! Per stage, a trailer waits for the forward pass from ahead (the previous stage's
//! rear-hitch acceleration and this stage's front hitch motion), solves the previous
//! stage if an acceleration came, runs its forward pass and sends the result behind,
//! waits for the backward pass from behind (unless it is last), runs its backward pass
//! and sends its front load ahead. The leader solves at the end of each of its stages.
//! After the last stage a closing forward pass ([`PassStage::Final`]) carries only the
//! accelerations. At any time a member waits for exactly one message.
//!
//! A macro step ([`Exchange::alone`]) has two stages: 0, the evaluation at the committed
//! state (only when the member holds none), and 1, where each member in turn
//! integrates alone over the macro step and sends its rear hitch's [`Track`] behind
//! ([`Pass::Track`] in place of the forward pass), then the backward pass and the
//! closing forward pass at the new state, exactly as in an evaluation, give every
//! member the load it forecasts from over the next macro step.

use super::member::Member;
use super::track::Track;
use crate::error::DynamicsError;
use crate::unit::{HitchLoad, HitchMotion};
use nalgebra::Vector3;
use std::ops::Range;

/// A neighbour in the chain: the unit ahead (towards the leader) or behind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    Ahead,
    Behind,
}

/// Which pass a message belongs to: an integrator stage, or the closing forward pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PassStage {
    Stage(usize),
    Final,
}

/// What crosses a hitch between two members.
#[derive(Clone, Debug, PartialEq)]
pub enum Pass {
    /// Towards the back: the sender's rear-hitch acceleration of the stage it solved
    /// last (none in the first stage) and its rear hitch motion at this stage (none in
    /// the final pass).
    Forward {
        accel: Option<Vector3<f64>>,
        motion: Option<HitchMotion>,
    },
    /// Towards the front: the load of the sender and everything behind it.
    Backward(HitchLoad),
    /// Towards the back, in a macro step: the sender's rear-hitch acceleration of the
    /// stage it solved last (if any) and its rear hitch's track over the macro step,
    /// whose last knot is the motion at the new committed state.
    Track {
        accel: Option<Vector3<f64>>,
        track: Track,
    },
}

/// What starts a stage of a member: nothing (the leader), the front hitch's motion, or
/// its track over a macro step.
enum Front {
    None,
    Motion(HitchMotion),
    Track(Track),
}

/// Where a member's messages go: called with the side they go to.
trait Emit: FnMut(Side, PassStage, Pass) {}
impl<F: FnMut(Side, PassStage, Pass)> Emit for F {}

/// What a step of the state machine returns.
type Done = Result<(), DynamicsError>;

/// One member's passes for the stages of one step.
#[derive(Clone, Debug)]
pub struct Exchange {
    index: usize,
    units: usize,
    /// The stage in progress; `stages.end` once the stages are done.
    stage: usize,
    end: usize,
    h: f64,
    /// Whether stage 1 integrates alone over the macro step h ([`Exchange::alone`]).
    alone: bool,
    /// An evaluation at this time inside the last step ([`Exchange::interpolated`]).
    at: Option<f64>,
    /// The message this member waits for.
    waits: Option<(Side, PassStage)>,
    /// Rear-hitch acceleration of the stage solved last, for the next forward pass.
    accel: Option<Vector3<f64>>,
}

impl Exchange {
    /// `index`/`units`: the member's place in the train; `stages`:
    /// [`Member::step_stages`] (or `0..1` with `h = 0` for an evaluation at the
    /// committed state); `h`: the step.
    pub fn new(index: usize, units: usize, stages: Range<usize>, h: f64) -> Self {
        let mut x = Self {
            index,
            units,
            stage: stages.start,
            end: stages.end,
            h,
            alone: false,
            at: None,
            waits: None,
            accel: None,
        };
        if index > 0 {
            x.waits = Some((Side::Ahead, x.pass_stage()));
        }
        x
    }

    /// A macro step of size `big_h`: `stages` is [`Member::macro_stages`].
    pub fn alone(index: usize, units: usize, stages: Range<usize>, big_h: f64) -> Self {
        Self {
            alone: true,
            ..Self::new(index, units, stages, big_h)
        }
    }

    /// An evaluation at time `t` inside the last accepted step, at the states of the
    /// members' dense output (an output instant the step passed over).
    pub fn interpolated(index: usize, units: usize, t: f64) -> Self {
        Self {
            at: Some(t),
            ..Self::new(index, units, 0..1, 0.0)
        }
    }

    /// Start the current stage with what came from ahead.
    fn open(&mut self, m: &mut Member, front: Front, out: &mut impl Emit) -> Done {
        match front {
            Front::Track(track) => self.integrate(m, Some(track), out),
            Front::Motion(_) | Front::None if self.alone && self.stage == 1 => {
                self.integrate(m, None, out)
            }
            Front::Motion(motion) => self.forward(m, Some(&motion), out),
            Front::None => self.forward(m, None, out),
        }
    }
    /// Run what needs no input (the leader's first forward pass, or everything for a
    /// one-unit train); emits via `out`.
    pub fn start(
        &mut self,
        m: &mut Member,
        out: &mut impl FnMut(Side, PassStage, Pass),
    ) -> Result<(), DynamicsError> {
        if self.index > 0 {
            return Ok(());
        }
        if self.stage < self.end {
            self.open(m, Front::None, out)
        } else {
            self.finish(out);
            Ok(())
        }
    }

    /// The one message this member waits for next, or `None` when its part is done.
    pub fn expects(&self) -> Option<(Side, PassStage)> {
        self.waits
    }

    /// Take that message (an error if it is not what [`Exchange::expects`] says),
    /// compute, emit.
    pub fn take(
        &mut self,
        m: &mut Member,
        from: Side,
        stage: PassStage,
        pass: Pass,
        out: &mut impl FnMut(Side, PassStage, Pass),
    ) -> Result<(), DynamicsError> {
        if self.waits != Some((from, stage)) {
            return Err(DynamicsError::Chain(format!(
                "unit {} expects {:?}, not a pass from {from:?} for {stage:?}",
                self.index, self.waits
            )));
        }
        self.waits = None;
        match (stage, pass) {
            (PassStage::Stage(_), Pass::Forward { accel, motion }) if from == Side::Ahead => {
                if let Some(a) = accel {
                    self.accel = Some(m.solve(Some(&a)));
                }
                let motion = motion.ok_or_else(|| {
                    DynamicsError::Chain("a forward pass without hitch motion".into())
                })?;
                if self.alone && self.stage == 1 {
                    return Err(DynamicsError::Chain(
                        "a forward pass where a macro step's track was due".into(),
                    ));
                }
                self.open(m, Front::Motion(motion), out)
            }
            (PassStage::Stage(_), Pass::Track { accel, track }) if from == Side::Ahead => {
                if !(self.alone && self.stage == 1) {
                    return Err(DynamicsError::Chain(format!(
                        "unit {}: a hitch track outside a macro step",
                        self.index
                    )));
                }
                if let Some(a) = accel {
                    self.accel = Some(m.solve(Some(&a)));
                }
                self.open(m, Front::Track(track), out)
            }
            (PassStage::Final, Pass::Forward { accel: Some(a), .. }) if from == Side::Ahead => {
                self.accel = Some(m.solve(Some(&a)));
                self.finish(out);
                Ok(())
            }
            (PassStage::Stage(_), Pass::Backward(load)) if from == Side::Behind => {
                self.backward(m, Some(&load), out)
            }
            (stage, pass) => Err(DynamicsError::Chain(format!(
                "unit {}: unexpected {pass:?} from {from:?} for {stage:?}",
                self.index
            ))),
        }
    }

    fn pass_stage(&self) -> PassStage {
        if self.stage < self.end {
            PassStage::Stage(self.stage)
        } else {
            PassStage::Final
        }
    }

    fn has_behind(&self) -> bool {
        self.index + 1 < self.units
    }

    /// Pass 1 of the current stage; then wait for the backward pass, or run it at once
    /// as the last unit.
    fn forward(
        &mut self,
        m: &mut Member,
        front: Option<&HitchMotion>,
        out: &mut impl Emit,
    ) -> Done {
        match self.at {
            Some(t) => m.begin_interpolated(t)?,
            None => m.begin_stage(self.stage, self.h),
        }
        let rear = m.forward(front)?;
        if !self.has_behind() {
            return self.backward(m, None, out);
        }
        let motion = rear.ok_or_else(|| {
            DynamicsError::Chain(format!("unit {} has no rear hitch", self.index))
        })?;
        let stage = self.pass_stage();
        let accel = self.accel.take();
        out(
            Side::Behind,
            stage,
            Pass::Forward {
                accel,
                motion: Some(motion),
            },
        );
        self.waits = Some((Side::Behind, stage));
        Ok(())
    }

    /// Pass 2 of the current stage, the load sent ahead (or, for the leader, pass 3);
    /// then on to the next stage.
    fn backward(&mut self, m: &mut Member, rear: Option<&HitchLoad>, out: &mut impl Emit) -> Done {
        let front_load = m.backward(rear)?;
        if self.index > 0 {
            let load = front_load
                .ok_or_else(|| DynamicsError::Chain("a trailer without front load".into()))?;
            out(Side::Ahead, self.pass_stage(), Pass::Backward(load));
        } else {
            self.accel = Some(m.solve(None));
        }
        self.stage += 1;
        if self.index > 0 {
            self.waits = Some((Side::Ahead, self.pass_stage()));
            Ok(())
        } else if self.stage < self.end {
            self.open(m, Front::None, out)
        } else {
            self.finish(out);
            Ok(())
        }
    }

    /// Stage 1 of a macro step: integrate alone, send the rear hitch's track behind, and
    /// run pass 1 at the new committed state (the front hitch at the track's end).
    fn integrate(&mut self, m: &mut Member, front: Option<Track>, out: &mut impl Emit) -> Done {
        let rear = m.integrate_alone(self.h, front.as_ref(), self.has_behind())?;
        m.begin_stage(0, 0.0);
        let motion = front.as_ref().map(|t| t.last().motion());
        m.forward(motion.as_ref())?;
        let Some(track) = rear else {
            return self.backward(m, None, out);
        };
        let stage = self.pass_stage();
        let accel = self.accel.take();
        out(Side::Behind, stage, Pass::Track { accel, track });
        self.waits = Some((Side::Behind, stage));
        Ok(())
    }

    /// The closing forward pass: the last stage's rear-hitch acceleration.
    fn finish(&mut self, out: &mut impl Emit) {
        self.waits = None;
        if self.has_behind() {
            let accel = self.accel.take();
            out(
                Side::Behind,
                PassStage::Final,
                Pass::Forward {
                    accel,
                    motion: None,
                },
            );
        }
    }
}

#[cfg(test)]
mod tests;
