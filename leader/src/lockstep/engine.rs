//! The lockstep leader as the run's [`Engine`]: a step is `Step` then every `Done` (and
//! `Commit` for adaptive methods), a row is `Observe` then every `Sample`.

use super::*;

impl Engine for Lockstep {
    fn step(&mut self, h: f64, planner: &Planner) -> anyhow::Result<Decision> {
        self.step += 1;
        self.command(Body::Step {
            t: self.t,
            h,
            steer: self.steer,
        })?;
        let done = self.collect(Slot::new(self.step, Place::Done))?;
        if !self.adaptive {
            return Ok(Decision {
                accept: true,
                h_next: h,
            });
        }
        // Every unit's part of the error, judged in chain order as in the single-process run.
        let errors = done
            .into_iter()
            .enumerate()
            .map(|(i, b)| match b {
                Body::Done { error: Some(e) } => Ok(ErrorSum::from_wire(e)?),
                _ => Err(anyhow::anyhow!(
                    "the {} sent no error estimate for step {}",
                    self.who(i),
                    self.step
                )),
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let (decision, _) = planner
            .controller()
            .judge(planner.method().tableau(), errors, h);
        self.command(Body::Commit {
            accept: decision.accept,
        })?;
        Ok(decision)
    }

    fn restart(&mut self, saved: &[MemberState]) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.opts.spawn,
            "a run whose nodes were started elsewhere cannot restart them"
        );
        self.stop("restarting the train from a checkpoint");
        // The new run's nodes, the same session; the old run's drop counts are kept.
        let drops = std::mem::take(&mut self.node_drops);
        let mut next = Lockstep::resume(
            &self.scenario,
            &self.opts,
            Some(self.session.clone()),
            saved,
        )?;
        next.node_drops = drops;
        next.steer = self.steer;
        *self = next;
        Ok(())
    }

    fn close(&mut self, completed: bool) -> Option<Dropped> {
        self.stop(if completed {
            "run complete"
        } else {
            "run failed"
        });
        Some(Dropped {
            coordinator: self.drops(),
            nodes: self.node_drops.clone(),
        })
    }

    fn set_time(&mut self, t: f64) -> anyhow::Result<()> {
        self.t = t;
        Ok(())
    }

    fn steer(&mut self, angle: f64) -> anyhow::Result<()> {
        self.steer = Some(angle);
        Ok(())
    }

    fn snapshot(&mut self) -> anyhow::Result<Vec<MemberState>> {
        anyhow::ensure!(
            !self.broken,
            "the nodes did not answer a command; their state is not known"
        );
        if let Some((step, saved)) = &self.saved {
            if *step == self.step {
                return Ok(saved.clone());
            }
        }
        self.command(Body::Snapshot)?;
        let saved = self
            .collect(Slot::new(self.step, Place::Saved))?
            .into_iter()
            .map(|b| match b {
                // The committed time is the coordinator's (the nodes learn it with
                // the next command).
                Body::Saved(s) => Ok(MemberState {
                    t: self.t,
                    ..MemberState::from_wire(*s)?
                }),
                other => anyhow::bail!("expected a saved state, got {}", other.kind()),
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        self.saved = Some((self.step, saved.clone()));
        Ok(saved)
    }

    /// Long enough for a copy sent beside an answer to arrive: the answers of one
    /// command come within this of each other on any link the run keeps pace on.
    fn settle(&mut self) -> anyhow::Result<()> {
        anyhow::ensure!(
            !self.broken,
            "the nodes did not answer a command; their state is not known"
        );
        self.settle_for(SETTLE_CHECK)
    }

    fn samples(&mut self) -> anyhow::Result<Vec<UnitSample>> {
        self.observe(self.t, false)
    }

    fn samples_at(&mut self, t: f64) -> anyhow::Result<Vec<UnitSample>> {
        self.observe(t, true)
    }
}

impl Lockstep {
    /// `Observe` at t (dense: inside the last step), and every unit's sample. One inside
    /// the last step, or after another at the same step number, takes a step number of
    /// its own, so that no two share a place in any stream.
    fn observe(&mut self, t: f64, dense: bool) -> anyhow::Result<Vec<UnitSample>> {
        if dense || self.observed == Some(self.step) {
            self.step += 1;
        }
        self.observed = Some(self.step);
        self.command(Body::Observe {
            t,
            dense,
            steer: self.steer,
        })?;
        self.collect(Slot::new(self.step, Place::Sample))?
            .into_iter()
            .map(|b| match b {
                Body::Sample(s) => Ok(UnitSample::from_wire(*s)?),
                other => anyhow::bail!("expected a sample, got {}", other.kind()),
            })
            .collect()
    }
}
