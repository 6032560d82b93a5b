//! The single-process reference run: the whole train in this process.

use super::drive::Engine;
use crate::scenario::Scenario;
use dynamics::{Coupling, Decision};
use dynamics::{MemberState, Planner, Train, UnitSample};

/// The train integrated here.
pub struct InProcess {
    train: Train,
}

impl InProcess {
    pub fn new(scenario: &Scenario) -> anyhow::Result<Self> {
        let units = scenario.models();
        let states = dynamics::start_states(&units, &scenario.start, &scenario.forces)?;
        let train = Train::coupled(
            units,
            scenario.forces,
            states,
            scenario.schedule.method,
            0.0,
            scenario.schedule.sub_steps(),
        )?;
        Ok(Self { train })
    }

    /// The train continued from its units' saved states (a checkpoint's).
    pub fn resume(scenario: &Scenario, saved: Vec<MemberState>) -> anyhow::Result<Self> {
        let train = Train::resume(
            scenario.models(),
            scenario.forces,
            saved,
            scenario.schedule.method,
            scenario.schedule.sub_steps(),
        )?;
        Ok(Self { train })
    }
}

impl Engine for InProcess {
    fn step(&mut self, h: f64, planner: &Planner) -> anyhow::Result<Decision> {
        let r = match planner.coupling() {
            Coupling::Exact => self
                .train
                .step(h, planner.tolerance(), planner.controller())?,
            Coupling::Macro { .. } => self.train.step_alone(h)?,
        };
        Ok(Decision {
            accept: r.accepted,
            h_next: r.h_next,
        })
    }

    fn set_time(&mut self, t: f64) -> anyhow::Result<()> {
        self.train.set_time(t);
        Ok(())
    }

    fn steer(&mut self, angle: f64) -> anyhow::Result<()> {
        Ok(self.train.set_live_steering(angle)?)
    }

    fn samples(&mut self) -> anyhow::Result<Vec<UnitSample>> {
        Ok(self.train.samples()?)
    }

    fn samples_at(&mut self, t: f64) -> anyhow::Result<Vec<UnitSample>> {
        Ok(self.train.samples_at(t)?)
    }

    fn snapshot(&mut self) -> anyhow::Result<Vec<MemberState>> {
        Ok(self.train.saved())
    }
}
