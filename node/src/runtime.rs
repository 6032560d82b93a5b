//! The node's state machine (docs/protocol.md): **lobby** (announce, answer one claim,
//! take its configuration: [`crate::lobby`]) → **configure** (declare keys, match the
//! neighbours, report Ready) → **run** (Step, Observe, Commit from the coordinator; the
//! three passes with the neighbours in every stage) → **stop** (Bye, exit 0). Every
//! message is judged by its sender's [`Stream`]: only the one awaited next is taken.
//! Any error sends `Failed` and ends the node.

use crate::lobby::Lobby;
use crate::outbox::{Outbox, To};
use crate::wait::{describe_places, waiting_on, Interrupt, Source};
use dynamics::{Exchange, Member, MemberState, Pass, PassStage, Side};
use net::{DropKind, Event, Inbox, Judged, RunToken, Stream, UnitConfig, Wire};
use proto::{
    Body, Configure, DropCount, Envelope, Evaluation, Keys, Phase, Place, Role, RunId, Sender,
    Slot, Stage,
};
use std::time::Duration;
use zenoh::{Session, Wait};

/// Serve one unit on an open session: wait up to `wait` to be claimed and configured
/// by a coordinator holding `token`, then run until it stops the run.
pub fn serve(
    session: &Session,
    role: Role,
    id: u64,
    wait: Duration,
    token: &RunToken,
) -> anyhow::Result<()> {
    serve_as(session, role, id, wait, token, None)
}

/// [`serve`], taking only a claim for unit `unit` if given (a `--secure` node holds
/// that unit's certificate, and the access control lets it speak for no other).
pub fn serve_as(
    session: &Session,
    role: Role,
    id: u64,
    wait: Duration,
    token: &RunToken,
    unit: Option<u32>,
) -> anyhow::Result<()> {
    let lobby = Lobby {
        session,
        role,
        id,
        token,
        unit,
    };
    let mut inbox = Inbox::new(&format!("{}-node {id:016x}", role.as_str()));
    inbox.subscribe(session, &lobby.key())?;
    let announced = session
        .liveliness()
        .declare_token(proto::keys::lobby_token(lobby.seat(), role, id))
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let (run, cfg, broken) = lobby
        .wait(&mut inbox, net::deadline(wait))
        .map_err(|e| anyhow::anyhow!("{e} (waited {:.0} s)", wait.as_secs_f64()))?;
    let index = cfg.index;
    let configured = match broken {
        Some(e) => Err(anyhow::anyhow!("its configuration: {e}")),
        None => Node::configure(session, inbox, &lobby, run, cfg),
    };
    let mut node = match configured {
        Ok(n) => n,
        Err(e) => {
            let failed = Envelope::new(
                run,
                Sender::Unit(index),
                0,
                Body::Failed {
                    reason: format!("{e:#}"),
                    waiting_on: None,
                },
            );
            let _ = session
                .put(Keys::new(run).up(index), proto::encode(&failed))
                .wait();
            return Err(e);
        }
    };
    drop(announced);
    // A panic in the physics is a failure like any other: the coordinator hears why.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| node.run()))
        .unwrap_or_else(|panic| {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(anyhow::anyhow!("internal error (panic): {what}"))
        });
    match &result {
        Ok(()) => {
            let drops = node.inbox.drops().counts();
            let drops = drops
                .into_iter()
                .map(|(kind, count)| DropCount { kind, count })
                .collect();
            node.send_up(node.step, Body::Bye { drops });
        }
        Err(e) => node.send_up(
            node.step,
            Body::Failed {
                reason: format!("{e:#}"),
                waiting_on: waiting_on(e),
            },
        ),
    }
    if let Some(line) = node.inbox.drops().closing_line() {
        eprintln!("{line}");
    }
    result
}

pub use crate::outbox::LOSE_ENV;

/// A configured node.
struct Node {
    session: Session,
    inbox: Inbox,
    run: RunId,
    /// The lobby key, where later claims of other runs are refused, and the node's id.
    lobby_key: String,
    id: u64,
    index: u32,
    units: u32,
    member: Member,
    tolerance_adaptive: bool,
    /// Macro coupling: a Step is a macro step, the unit integrating alone.
    alone: bool,
    /// Error tolerances of adaptive methods.
    tol: dynamics::Tolerance,
    deadlines: proto::Deadlines,
    outbox: Outbox,
    _token: zenoh::liveliness::LivelinessToken,
    /// The streams of the coordinator and the two neighbours, by [`Source`], and the key
    /// each arrives on (none for a neighbour the unit does not have).
    streams: [Stream; 3],
    stream_keys: [Option<String>; 3],
    /// Steps completed.
    step: u64,
    /// The step number of the latest `Step` taken (ahead of `step` until it commits).
    latest: u64,
}

impl Node {
    fn configure(
        session: &Session,
        mut inbox: Inbox,
        lobby: &Lobby,
        run: RunId,
        cfg: Configure,
    ) -> anyhow::Result<Node> {
        let keys = Keys::new(run);
        let (index, units) = (cfg.index, cfg.units);
        anyhow::ensure!(
            index < units && units <= proto::MAX_UNITS,
            "configured as unit {index} of a train of {units}"
        );
        if let Some(why) = cfg.deadlines.problem() {
            anyhow::bail!("configured with {why}");
        }
        let unit = UnitConfig::from_document(&cfg.unit)?;
        let saved = MemberState {
            state: cfg.state,
            rate: cfg.rate,
            t: cfg.t0,
            memory: cfg.memory,
        };
        let member = Member::resume(unit.unit, unit.forces, saved, unit.method)?
            .with_coupling(unit.coupling)
            .in_world(unit.world);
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
        let deadline = net::deadline(Duration::from_millis(cfg.deadlines.command_ms));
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
        let stream_keys = [
            Some(keys.control()),
            (index > 0).then(|| keys.forward(index)),
            (index + 1 < units).then(|| keys.backward(index + 1)),
        ];
        let node = Node {
            session: session.clone(),
            inbox,
            run,
            lobby_key: lobby.key(),
            id: lobby.id,
            index,
            units,
            tolerance_adaptive: member.awaits_verdict(),
            alone: member.steps_alone(),
            tol: unit.tolerance,
            member,
            deadlines: cfg.deadlines,
            outbox: Outbox::new(run, index, up, to_behind, to_ahead),
            _token: token,
            streams: Default::default(),
            stream_keys,
            step: 0,
            latest: 0,
        };
        node.send_up(0, Body::Ready);
        Ok(node)
    }

    fn send_up(&self, step: u64, body: Body) {
        let _ = self.outbox.send(To::Coordinator, step, body);
    }

    /// Send again what may have been lost ([`Outbox::resend`]).
    fn resend(&mut self) {
        self.outbox.resend(&self.inbox.drops().owner);
    }

    /// The stream a message on `key` belongs to, if its sender is the one that
    /// publishes there.
    fn source(&self, key: &str, env: &Envelope) -> Option<Source> {
        let from = [Source::Coordinator, Source::Ahead, Source::Behind]
            .into_iter()
            .find(|&f| self.stream_keys[f as usize].as_deref() == Some(key))?;
        let sender = match from {
            Source::Coordinator => Sender::Coordinator,
            Source::Ahead => Sender::Unit(self.index - 1),
            Source::Behind => Sender::Unit(self.index + 1),
        };
        (env.sender == sender).then_some(from)
    }

    /// The places that may come from the unit ahead before they are awaited: only the
    /// first pass of the next evaluation (a step, an observation at the committed state,
    /// or one inside the last step, numbered as the next step), which can overtake its
    /// command. Nothing else may come early.
    fn early(&self) -> [Slot; 4] {
        let pass = |step, evaluation, k| {
            Slot::new(step, Place::Pass(Stage::new(evaluation, Phase::Stage(k))))
        };
        [
            pass(self.latest + 1, Evaluation::Step, 0),
            pass(self.latest + 1, Evaluation::Step, 1),
            pass(self.latest, Evaluation::Observe, 0),
            pass(self.latest + 1, Evaluation::Observe, 0),
        ]
    }

    /// Wait up to `limit_ms` for a message from `from` at one of the `awaited` places.
    /// Everything else is judged by its stream: held, dropped and counted, or, if it
    /// conflicts with what was taken, an error. A Stop ends the wait ([`Interrupt`]).
    fn receive(
        &mut self,
        from: Source,
        awaited: &[Slot],
        limit_ms: u64,
    ) -> anyhow::Result<Envelope> {
        let key = self.stream_keys[from as usize]
            .as_deref()
            .unwrap_or_default();
        if let Some(env) = self.streams[from as usize].take_held(awaited, self.inbox.drops(), key) {
            return Ok(env);
        }
        let deadline = net::deadline(Duration::from_millis(limit_ms));
        // Sent again after RESEND without the awaited message, whatever else came
        // meanwhile: the other side's own resends and duplicates keep coming while both
        // wait, and must not hold back the copy that the other side lacks.
        let mut quiet_since = std::time::Instant::now();
        loop {
            if quiet_since.elapsed() >= net::RESEND && std::time::Instant::now() < deadline {
                self.resend();
                quiet_since = std::time::Instant::now();
            }
            let slice = deadline.min(quiet_since + net::RESEND);
            let Some(event) = self.inbox.next(slice) else {
                if std::time::Instant::now() < deadline {
                    continue;
                }
                let what = format!(
                    "no message from {} for {} within {limit_ms} ms",
                    self.describe(from),
                    describe_places(awaited)
                );
                let unit = match from {
                    Source::Coordinator => anyhow::bail!(what),
                    Source::Ahead => self.index - 1,
                    Source::Behind => self.index + 1,
                };
                return Err(Interrupt::Silent { unit, what }.into());
            };
            let (key, bytes) = match event {
                Event::Liveliness { key, alive: false } => {
                    if !net::really_gone(&self.session, &key) {
                        self.inbox.drops().drop(DropKind::Liveliness, &key, "a token on the coordinator's key went away, the coordinator's is alive");
                        continue;
                    }
                    anyhow::bail!("the coordinator went away");
                }
                Event::Liveliness { .. } => continue,
                Event::Message { key, bytes } => (key, bytes),
            };
            if key == self.lobby_key {
                if let Some(env) = self.inbox.accept(&key, &bytes, None) {
                    self.lobby_message(&key, env);
                }
                continue;
            }
            let Some(env) = self.inbox.accept(&key, &bytes, Some(self.run)) else {
                continue;
            };
            let Some(source) = self.source(&key, &env) else {
                let detail = format!("{} claiming to be from {:?}", env.body.kind(), env.sender);
                self.inbox.drops().drop(DropKind::Sender, &key, &detail);
                continue;
            };
            if let (Source::Coordinator, Body::Stop { reason }) = (source, &env.body) {
                return Err(Interrupt::Stopped(reason.clone()).into());
            }
            let here: &[Slot] = if source == from { awaited } else { &[] };
            let next = self.early();
            let early: &[Slot] = if source == Source::Ahead { &next } else { &[] };
            let stream = &mut self.streams[source as usize];
            match stream.judge_counted(env, &bytes, (here, early), self.inbox.drops(), &key) {
                Judged::Taken(env) => return Ok(env),
                Judged::Later => {}
                Judged::Conflict(what) => anyhow::bail!(
                    "{what} on {key}, both claiming to come from {}: someone outside the run publishes on its keys (docs/security.md); stopping rather than choosing one",
                    self.describe(source)
                ),
            }
        }
    }

    /// A message on the lobby key after this node was claimed: another run's claim is
    /// refused, anything else dropped.
    fn lobby_message(&mut self, key: &str, env: Envelope) {
        match env.body {
            Body::Claim { node, index, .. } if node == self.id && env.run != self.run => {
                let reason = format!("this node serves run {} already", self.run);
                let refusal = Envelope::new(
                    env.run,
                    Sender::Unit(index),
                    0,
                    Body::Refused {
                        node: self.id,
                        reason,
                    },
                );
                let _ = self
                    .session
                    .put(Keys::new(env.run).up(index), proto::encode(&refusal))
                    .wait();
            }
            other => {
                self.inbox
                    .drops()
                    .drop(DropKind::Unexpected, key, other.kind());
            }
        }
    }

    fn describe(&self, from: Source) -> String {
        match from {
            Source::Coordinator => "the coordinator".into(),
            Source::Ahead => format!("unit {} (ahead)", self.index.wrapping_sub(1)),
            Source::Behind => format!("unit {} (behind)", self.index + 1),
        }
    }

    fn run(&mut self) -> anyhow::Result<()> {
        match self.run_steps() {
            Err(e) if matches!(e.downcast_ref::<Interrupt>(), Some(Interrupt::Stopped(_))) => {
                Ok(())
            }
            other => other,
        }
    }

    fn run_steps(&mut self) -> anyhow::Result<()> {
        loop {
            let next = self.step + 1;
            let awaited = [
                Slot::new(next, Place::Step),
                Slot::new(self.step, Place::Observe),
                Slot::new(next, Place::Observe),
                Slot::new(self.step, Place::Snapshot),
            ];
            let env = self.receive(Source::Coordinator, &awaited, self.deadlines.command_ms)?;
            match env.body {
                Body::Step { t, h, steer } => {
                    self.latest = next;
                    self.member.set_time(t);
                    if let Some(angle) = steer {
                        self.member.set_live_steering(angle)?;
                    }
                    let (i, n) = (self.index as usize, self.units as usize);
                    let x = if self.alone {
                        Exchange::alone(i, n, self.member.macro_stages(), h)
                    } else {
                        Exchange::new(i, n, self.member.step_stages(), h)
                    };
                    self.exchange(next, x, Evaluation::Step)?;
                    if self.tolerance_adaptive {
                        let error = self.member.error(&self.tol).to_wire();
                        self.send_up(next, Body::Done { error: Some(error) });
                        let commit = [Slot::new(next, Place::Commit)];
                        let verdict =
                            self.receive(Source::Coordinator, &commit, self.deadlines.command_ms)?;
                        match verdict.body {
                            Body::Commit { accept } => self.member.commit(accept),
                            other => anyhow::bail!(
                                "expected commit for step {next}, got {}",
                                other.kind()
                            ),
                        }
                    } else {
                        // A macro step has committed its sub-steps already.
                        if !self.alone {
                            self.member.commit(true);
                        }
                        self.send_up(next, Body::Done { error: None });
                    }
                    self.step = next;
                }
                Body::Observe { t, dense, steer } if !dense || env.step == next => {
                    // At the step number of the step before it, or numbered as a step of
                    // its own: inside the last step (dense output), or after another.
                    let at = env.step;
                    if at == next {
                        self.latest = next;
                        self.step = next;
                    }
                    if let Some(angle) = steer {
                        self.member.set_live_steering(angle)?;
                    }
                    let (i, n) = (self.index as usize, self.units as usize);
                    if dense {
                        let x = Exchange::interpolated(i, n, t);
                        self.exchange(at, x, Evaluation::Observe)?;
                    } else {
                        self.member.set_time(t);
                        if self.member.needs_evaluation() {
                            self.exchange(at, Exchange::new(i, n, 0..1, 0.0), Evaluation::Observe)?;
                        }
                    }
                    let sample = self.member.observe().to_wire();
                    self.send_up(at, Body::Sample(Box::new(sample)));
                }
                Body::Snapshot => {
                    let saved = self.member.saved().to_wire();
                    self.send_up(self.step, Body::Saved(Box::new(saved)));
                }
                other => anyhow::bail!("unexpected {} at step {}", other.kind(), self.step),
            }
        }
    }

    /// The passes of one evaluation with the neighbours (docs/model.md §6), as the
    /// choreography every member runs ([`Exchange`]) says, each message marked with the
    /// `evaluation` it belongs to.
    fn exchange(
        &mut self,
        step: u64,
        mut x: Exchange,
        evaluation: Evaluation,
    ) -> anyhow::Result<()> {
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
                Side::Ahead => Source::Ahead,
                Side::Behind => Source::Behind,
            };
            let wire = net::pass::wire_stage(evaluation, stage)?;
            let awaited = [Slot::new(step, Place::Pass(wire))];
            let env = self.receive(from, &awaited, self.deadlines.neighbour_ms)?;
            let pass = net::pass::from_body(env.body)?;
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
        let to = match side {
            Side::Ahead => To::Ahead,
            Side::Behind => To::Behind,
        };
        let body = net::pass::to_body(evaluation, stage, pass)?;
        self.outbox.send(to, step, body)
    }
}
