//! The single-process reference run: the whole train in this process.

use super::drive::Engine;
use crate::scenario::Scenario;
use dynamics::Decision;
use dynamics::{MemberState, Planner, Train, UnitSample};

/// The train integrated here.
pub struct InProcess {
    train: Train,
}

impl InProcess {
    pub fn new(scenario: &Scenario) -> anyhow::Result<Self> {
        let units = scenario.models();
        let states = dynamics::start_states(&units, &scenario.start, &scenario.forces)?;
        let train = Train::new(
            units,
            scenario.forces,
            states,
            scenario.schedule.method,
            0.0,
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
        )?;
        Ok(Self { train })
    }
}

impl Engine for InProcess {
    fn step(&mut self, h: f64, planner: &Planner) -> anyhow::Result<Decision> {
        let r = self
            .train
            .step(h, planner.tolerance(), planner.controller())?;
        Ok(Decision {
            accept: r.accepted,
            h_next: r.h_next,
        })
    }

    fn set_time(&mut self, t: f64) -> anyhow::Result<()> {
        self.train.set_time(t);
        Ok(())
    }

    fn samples(&mut self) -> anyhow::Result<Vec<UnitSample>> {
        Ok(self.train.samples()?)
    }

    fn snapshot(&mut self) -> anyhow::Result<Vec<MemberState>> {
        Ok(self.train.saved())
    }
}
