//! The node's state machine (docs/protocol.md): **lobby** (announce, wait for a
//! configuration) → **configure** (declare keys, match the neighbours, report Ready) →
//! **run** (Step, Observe, Commit from the coordinator; the three passes with the
//! neighbours in every stage) → **stop**. Any error sends `Failed` and ends the node.

use dynamics::{Exchange, HitchLoad, HitchMotion, Member, Pass, PassStage, Side};
use nalgebra::Vector3;
use net::{Event, Inbox, UnitConfig, Wire};
use proto::{keys, Body, Configure, Envelope, Evaluation, Keys, Phase, Role, RunId, Sender, Stage};
use std::collections::VecDeque;
use std::time::{Duration, Instant};
use zenoh::{Session, Wait};

/// Serve one unit on an open session: wait up to `wait` to be configured, then run
/// until the coordinator stops the run. Returns when the run ends.
pub fn serve(session: &Session, role: Role, id: u64, wait: Duration) -> anyhow::Result<()> {
    let mut inbox = Inbox::new(&format!("{}-node {id:016x}", role.as_str()));
    inbox.subscribe(session, &keys::configure(role, id))?;
    let lobby = session
        .liveliness()
        .declare_token(keys::lobby_token(role, id))
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let deadline = Instant::now() + wait;
    let (run, cfg) = loop {
        match inbox.next(deadline) {
            None => anyhow::bail!(
                "no coordinator configured this {}-node within {:.0} s",
                role.as_str(),
                wait.as_secs_f64()
            ),
            Some(Event::Message { key, bytes }) => {
                if let Some(env) = inbox.accept(&key, &bytes, None) {
                    match env.body {
                        Body::Configure(cfg) if cfg.node == id => break (env.run, *cfg),
                        other => inbox.drops().drop_message(
                            format!("unexpected {} in the lobby", other.kind()),
                            &key,
                        ),
                    }
                }
            }
            Some(Event::Liveliness { .. }) => {}
        }
    };
    let mut node = Node::configure(session, inbox, run, cfg)?;
    drop(lobby);
    let result = node.run();
    if let Err(e) = &result {
        node.send_up(
            0,
            Body::Failed {
                reason: format!("{e:#}"),
            },
        );
    }
    result
}

/// Who a hitch message comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum From {
    Ahead,
    Behind,
    Coordinator,
}

/// A configured node.
struct Node {
    inbox: Inbox,
    run: RunId,
    keys: Keys,
    index: u32,
    units: u32,
    member: Member,
    tolerance_adaptive: bool,
    /// Error tolerances of adaptive methods.
    tol: dynamics::Tolerance,
    deadlines: proto::Deadlines,
    up: zenoh::pubsub::Publisher<'static>,
    to_behind: Option<zenoh::pubsub::Publisher<'static>>,
    to_ahead: Option<zenoh::pubsub::Publisher<'static>>,
    _token: zenoh::liveliness::LivelinessToken,
    /// Valid messages that arrived before they were awaited.
    pending: VecDeque<(From, Envelope)>,
    /// Steps completed.
    step: u64,
}

impl Node {
    fn configure(
        session: &Session,
        mut inbox: Inbox,
        run: RunId,
        cfg: Configure,
    ) -> anyhow::Result<Node> {
        let keys = Keys::new(run);
        let (index, units) = (cfg.index, cfg.units);
        let unit = UnitConfig::from_document(&cfg.unit)?;
        let member = Member::new(unit.unit, unit.forces, cfg.state, unit.method, cfg.t0)?;
        inbox.drops().owner = format!("{} node (unit {index})", cfg.name);
        inbox.subscribe(session, &keys.control())?;
        if index > 0 {
            inbox.subscribe(session, &keys.forward(index))?;
        }
        if index + 1 < units {
            inbox.subscribe(session, &keys.backward(index + 1))?;
        }
        inbox.watch(session, &keys.coordinator_alive())?;
        let up = net::publisher(session, keys.up(index))?;
        let to_behind = (index + 1 < units)
            .then(|| net::publisher(session, keys.forward(index + 1)))
            .transpose()?;
        let to_ahead = (index > 0)
            .then(|| net::publisher(session, keys.backward(index)))
            .transpose()?;
        let token = session
            .liveliness()
            .declare_token(keys.alive(index))
            .wait()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        // Declarations propagate asynchronously: wait until the coordinator and both
        // neighbours subscribe to what this node publishes before reporting Ready.
        let deadline = Instant::now() + Duration::from_millis(cfg.deadlines.command_ms);
        for (what, p) in [
            ("the coordinator", Some(&up)),
            ("the unit behind", to_behind.as_ref()),
            ("the unit ahead", to_ahead.as_ref()),
        ] {
            if let Some(p) = p {
                anyhow::ensure!(
                    net::wait_matching(p, deadline)?,
                    "{} never subscribed to {}",
                    what,
                    p.key_expr()
                );
            }
        }
        let node = Node {
            inbox,
            run,
            keys,
            index,
            units,
            tolerance_adaptive: member.tableau().e.is_some(),
            tol: unit.tolerance,
            member,
            deadlines: cfg.deadlines,
            up,
            to_behind,
            to_ahead,
            _token: token,
            pending: VecDeque::new(),
            step: 0,
        };
        node.send_up(0, Body::Ready);
        Ok(node)
    }

    fn send(
        &self,
        to: &zenoh::pubsub::Publisher<'static>,
        step: u64,
        body: Body,
    ) -> anyhow::Result<()> {
        net::send(
            to,
            &Envelope::new(self.run, Sender::Unit(self.index), step, body),
        )
    }

    fn send_up(&self, step: u64, body: Body) {
        let _ = self.send(&self.up, step, body);
    }

    /// Where an envelope on `key` comes from, if it is a sender we listen to there.
    fn source(&self, key: &str, env: &Envelope) -> Option<From> {
        if key == self.keys.control() && env.sender == Sender::Coordinator {
            Some(From::Coordinator)
        } else if key == self.keys.forward(self.index)
            && env.sender == Sender::Unit(self.index.wrapping_sub(1))
        {
            Some(From::Ahead)
        } else if key == self.keys.backward(self.index + 1)
            && env.sender == Sender::Unit(self.index + 1)
        {
            Some(From::Behind)
        } else {
            None
        }
    }

    /// The next valid message of this run from a sender we listen to, or `None` at the
    /// deadline. Anything else is dropped and counted; the coordinator's disappearance
    /// is an error.
    fn next_valid(&mut self, deadline: Instant) -> anyhow::Result<Option<(From, Envelope)>> {
        loop {
            match self.inbox.next(deadline) {
                None => return Ok(None),
                Some(Event::Liveliness { alive: false, .. }) => {
                    anyhow::bail!("the coordinator went away")
                }
                Some(Event::Liveliness { .. }) => {}
                Some(Event::Message { key, bytes }) => {
                    let Some(env) = self.inbox.accept(&key, &bytes, Some(self.run)) else {
                        continue;
                    };
                    match self.source(&key, &env) {
                        Some(f) => return Ok(Some((f, env))),
                        None => {
                            let reason = format!(
                                "{} from an unexpected sender {:?}",
                                env.body.kind(),
                                env.sender
                            );
                            self.inbox.drops().drop_message(reason, &key);
                        }
                    }
                }
            }
        }
    }

    /// Keep a message that arrived before it is awaited (bounded), or drop a stale one.
    fn keep_for_later(&mut self, from: From, env: Envelope, current: u64) {
        if env.step >= current && self.pending.len() < 64 {
            self.pending.push_back((from, env));
        } else {
            self.inbox.drops().drop_message(
                format!("stale or unexpected {}", env.body.kind()),
                "a run key",
            );
        }
    }

    /// Wait for the next message from `from` for (step, stage); a Stop from the
    /// coordinator ends the wait with an error.
    fn wait(
        &mut self,
        from: From,
        step: u64,
        stage: Option<Stage>,
        limit_ms: u64,
    ) -> anyhow::Result<Envelope> {
        let matches = |f: From, e: &Envelope| {
            f == from && e.step == step && stage.is_none_or(|s| e.body.stage() == Some(s))
        };
        if let Some(i) = self.pending.iter().position(|(f, e)| matches(*f, e)) {
            return Ok(self.pending.remove(i).expect("index in range").1);
        }
        let deadline = Instant::now() + Duration::from_millis(limit_ms);
        loop {
            let Some((f, env)) = self.next_valid(deadline)? else {
                anyhow::bail!(
                    "no message from {from:?} for step {step} stage {stage:?} within {limit_ms} ms"
                );
            };
            if let (From::Coordinator, Body::Stop { reason }) = (f, &env.body) {
                anyhow::bail!("stopped by the coordinator: {reason}");
            }
            if matches(f, &env) {
                return Ok(env);
            }
            self.keep_for_later(f, env, step);
        }
    }

    fn run(&mut self) -> anyhow::Result<()> {
        loop {
            let next = self.step + 1;
            // The next command is for the next step (Step) or the current one (Observe, Stop).
            let env = self.wait_command()?;
            match env.body {
                Body::Step { t, h } if env.step == next => {
                    self.member.set_time(t);
                    let stages = self.member.step_stages();
                    self.exchange(next, stages, h, Evaluation::Step)?;
                    if self.tolerance_adaptive {
                        let error = self.member.error(&self.tol).to_wire();
                        self.send_up(next, Body::Done { error: Some(error) });
                        let verdict =
                            self.wait(From::Coordinator, next, None, self.deadlines.command_ms)?;
                        match verdict.body {
                            Body::Commit { accept } => self.member.commit(accept),
                            other => anyhow::bail!(
                                "expected commit for step {next}, got {}",
                                other.kind()
                            ),
                        }
                    } else {
                        self.member.commit(true);
                        self.send_up(next, Body::Done { error: None });
                    }
                    self.step = next;
                }
                Body::Observe { t } if env.step == self.step => {
                    self.member.set_time(t);
                    if self.member.needs_evaluation() {
                        self.exchange(self.step, 0..1, 0.0, Evaluation::Observe)?;
                    }
                    let sample = self.member.observe().to_wire();
                    self.send_up(self.step, Body::Sample(Box::new(sample)));
                }
                Body::Stop { .. } => return Ok(()),
                other => anyhow::bail!(
                    "unexpected {} for step {} at step {}",
                    other.kind(),
                    env.step,
                    self.step
                ),
            }
        }
    }

    /// The coordinator's next command. Hitch messages of that command can overtake it;
    /// they are kept for the exchange.
    fn wait_command(&mut self) -> anyhow::Result<Envelope> {
        if let Some(i) = self
            .pending
            .iter()
            .position(|(f, _)| *f == From::Coordinator)
        {
            return Ok(self.pending.remove(i).expect("index in range").1);
        }
        let deadline = Instant::now() + Duration::from_millis(self.deadlines.command_ms);
        loop {
            let Some((f, env)) = self.next_valid(deadline)? else {
                anyhow::bail!(
                    "no command from the coordinator within {} ms",
                    self.deadlines.command_ms
                );
            };
            if f == From::Coordinator {
                return Ok(env);
            }
            self.keep_for_later(f, env, self.step);
        }
    }

    /// The passes of one evaluation with the neighbours (docs/model.md §6), as the
    /// choreography every member runs ([`Exchange`]) says, each message marked with the
    /// `evaluation` it belongs to.
    fn exchange(
        &mut self,
        step: u64,
        stages: std::ops::Range<usize>,
        h: f64,
        evaluation: Evaluation,
    ) -> anyhow::Result<()> {
        let mut x = Exchange::new(self.index as usize, self.units as usize, stages, h);
        let mut outbox = Vec::with_capacity(1);
        x.start(&mut self.member, &mut |side, stage, pass| {
            outbox.push((side, stage, pass))
        })?;
        loop {
            for (side, stage, pass) in outbox.drain(..) {
                self.send_pass(step, evaluation, side, stage, pass)?;
            }
            let Some((side, stage)) = x.expects() else {
                return Ok(());
            };
            let from = match side {
                Side::Ahead => From::Ahead,
                Side::Behind => From::Behind,
            };
            let wire = wire_stage(evaluation, stage)?;
            let env = self.wait(from, step, Some(wire), self.deadlines.neighbour_ms)?;
            let pass = pass_of(env.body)?;
            x.take(&mut self.member, side, stage, pass, &mut |s, st, p| {
                outbox.push((s, st, p))
            })?;
        }
    }

    /// Send a pass to the neighbour on `side`.
    fn send_pass(
        &self,
        step: u64,
        evaluation: Evaluation,
        side: Side,
        stage: PassStage,
        pass: Pass,
    ) -> anyhow::Result<()> {
        let stage = wire_stage(evaluation, stage)?;
        let to = match side {
            Side::Ahead => &self.to_ahead,
            Side::Behind => &self.to_behind,
        };
        let to = to
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("unit {} has no neighbour {side:?}", self.index))?;
        let body = match pass {
            Pass::Forward { accel, motion } => Body::Forward {
                stage,
                accel: accel.map(|a| a.to_wire()),
                motion: motion.map(|m| m.to_wire()),
            },
            Pass::Backward(load) => Body::Backward {
                stage,
                load: load.to_wire(),
            },
        };
        self.send(to, step, body)
    }
}

/// The wire's name of a pass of `evaluation`.
fn wire_stage(evaluation: Evaluation, stage: PassStage) -> anyhow::Result<Stage> {
    let phase = match stage {
        PassStage::Stage(s) => Phase::Stage(u8::try_from(s)?),
        PassStage::Final => Phase::Closing,
    };
    Ok(Stage::new(evaluation, phase))
}

/// The pass a hitch message carries.
fn pass_of(body: Body) -> anyhow::Result<Pass> {
    Ok(match body {
        Body::Forward { accel, motion, .. } => Pass::Forward {
            accel: accel.map(Vector3::from_wire).transpose()?,
            motion: motion.map(HitchMotion::from_wire).transpose()?,
        },
        Body::Backward { load, .. } => Pass::Backward(HitchLoad::from_wire(load)?),
        other => anyhow::bail!("expected a hitch pass, got {}", other.kind()),
    })
}
