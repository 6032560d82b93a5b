//! The single-process reference run: the whole train in this process.

use crate::engine::Engine;
use dynamics::{Decision, MemberState, Planner, Train, UnitSample};
use scenario::Scenario;

/// The train integrated here.
pub struct InProcess {
    train: Train,
}

impl InProcess {
    pub fn new(scenario: &Scenario) -> anyhow::Result<Self> {
        let train = Train::coupled(
            scenario.models(),
            scenario.forces,
            scenario.start_states()?,
            scenario.schedule.method,
            0.0,
            scenario.schedule.member_coupling(),
        )?
        .in_world(scenario.world.clone());
        Ok(Self { train })
    }

    /// The train continued from its units' saved states (a checkpoint's).
    pub fn resume(scenario: &Scenario, saved: Vec<MemberState>) -> anyhow::Result<Self> {
        let train = Train::resume(
            scenario.models(),
            scenario.forces,
            saved,
            scenario.schedule.method,
            scenario.schedule.member_coupling(),
        )?
        .in_world(scenario.world.clone());
        Ok(Self { train })
    }
}

impl Engine for InProcess {
    fn step(&mut self, h: f64, planner: &Planner) -> anyhow::Result<Decision> {
        Ok(self.train.advance(h, planner)?)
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
