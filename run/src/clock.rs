//! What a walk does at every step boundary besides stepping: hold back to the pace
//! ([`Pacer`]) and set the steering value held from there on ([`HeldSource`]).

use crate::engine::Engine;
use crate::pace::Pacer;
use crate::steering::HeldSource;

/// What the run loop does at every step boundary besides stepping: hold back to the
/// pace, and set the steering value held from there on.
#[derive(Default)]
pub struct Clock {
    pub pacer: Option<Pacer>,
    pub steering: Option<Box<dyn HeldSource>>,
}

impl Clock {
    /// At committed time t, before its row and the next step: wait for the pace, set
    /// the engine's held steering value. Returns the lateness if paced.
    pub fn boundary(&mut self, t: f64, engine: &mut dyn Engine) -> anyhow::Result<Option<f64>> {
        let lateness = self.pacer.as_mut().map(|p| p.hold(t));
        if let Some(s) = &mut self.steering {
            engine.steer(s.value(t))?;
        }
        Ok(lateness)
    }

    /// The first step is about to be taken at simulated time t: the pace counts from now.
    pub fn first_step(&mut self, t: f64) {
        if let Some(p) = &mut self.pacer {
            p.start(t);
        }
    }
}
