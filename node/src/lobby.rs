//! The lobby and the claim step (docs/protocol.md, "Claim"): a free node announces
//! itself, answers one coordinator's `Claim` with its proof and nonce, and takes only
//! the `Configure` of that run that carries the coordinator's proof. Any other claim is
//! refused with a reason, so a second coordinator learns at once that the node is taken.

use net::claim::{nonce, Claim, RunToken, Side};
use net::{DropKind, Event, Inbox};
use proto::parts::{Assembler, PartsError};
use proto::{keys, Body, Configure, Envelope, Keys, Role, RunId, Sender};
use std::time::{Duration, Instant};
use zenoh::{Session, Wait};

/// How long a node waits for the `Configure` of the run whose claim it answered.
pub const CLAIM_TIMEOUT: Duration = Duration::from_secs(10);

/// Who this node is in the lobby.
pub struct Lobby<'a> {
    pub session: &'a Session,
    pub role: Role,
    pub id: u64,
    pub token: &'a RunToken,
    /// The only unit this node may serve (its certificate's), if any.
    pub unit: Option<u32>,
}

/// A claim this node answered, waiting for its configuration (and its parts).
struct Pending {
    run: RunId,
    index: u32,
    mine: [u8; 16],
    until: Instant,
    parts: Assembler,
}

impl Lobby<'_> {
    /// The key where this node receives claims and its configuration.
    pub fn key(&self) -> String {
        keys::configure(self.seat(), self.role, self.id)
    }

    /// The seat this node takes in the lobby: its certificate's unit, or any.
    pub fn seat(&self) -> keys::Seat {
        keys::Seat::of(self.unit)
    }

    /// Wait until `deadline` for a coordinator to claim and configure this node. A
    /// configuration that came in parts has its document rebuilt into `unit`, or the
    /// reason it could not be (the node then fails the run with it).
    pub fn wait(
        &self,
        inbox: &mut Inbox,
        deadline: Instant,
    ) -> anyhow::Result<(RunId, Configure, Option<PartsError>)> {
        let mut pending: Option<Pending> = None;
        loop {
            let Some(event) = inbox.next(deadline) else {
                anyhow::bail!("no coordinator claimed and configured this node in time");
            };
            let Event::Message { key, bytes } = event else {
                continue;
            };
            let Some(env) = inbox.accept(&key, &bytes, None) else {
                continue;
            };
            if env.sender != Sender::Coordinator {
                inbox.drops().drop(DropKind::Sender, &key, env.body.kind());
                continue;
            }
            if pending.as_ref().is_some_and(|p| Instant::now() > p.until) {
                eprintln!("warning: the coordinator of run {} claimed this node but never configured it; free again", pending.as_ref().map_or(RunId(0), |p| p.run));
                pending = None;
            }
            match env.body {
                Body::Claim {
                    node,
                    index,
                    nonce: theirs,
                } if node == self.id => match &pending {
                    Some(p) if p.run != env.run => self.refuse(
                        env.run,
                        index,
                        format!("answering a claim of run {} already", p.run),
                    ),
                    Some(p) if p.index == index => {
                        inbox.drops().drop(DropKind::Duplicate, &key, "claim")
                    }
                    _ => {
                        let mine = nonce()?;
                        let claim = Claim {
                            run: env.run,
                            node: self.id,
                            index,
                        };
                        let proof = self.token.proof(Side::Node, &claim, &[&theirs, &mine]);
                        let body = Body::Claimed {
                            node: self.id,
                            nonce: mine,
                            proof,
                        };
                        self.answer(env.run, index, body)?;
                        pending = Some(Pending {
                            run: env.run,
                            index,
                            mine,
                            until: Instant::now() + CLAIM_TIMEOUT,
                            parts: Assembler::default(),
                        });
                    }
                },
                Body::ConfigurePart {
                    node,
                    part,
                    count,
                    bytes,
                } if node == self.id => match &mut pending {
                    Some(p) if p.run == env.run => match p.parts.take(part, count, bytes) {
                        // A large configuration takes its time: each part extends the wait.
                        Ok(()) => p.until = p.until.max(Instant::now() + CLAIM_TIMEOUT),
                        Err(e) => inbox.drops().drop(
                            DropKind::Unexpected,
                            &key,
                            &format!("configure part: {e}"),
                        ),
                    },
                    _ => inbox.drops().drop(
                        DropKind::Unexpected,
                        &key,
                        "configure part without a claim",
                    ),
                },
                Body::Configure(cfg) if cfg.node == self.id => match &pending {
                    Some(p)
                        if p.run == env.run
                            && p.index == cfg.index
                            && self.token.check(
                                Side::Coordinator,
                                &Claim {
                                    run: env.run,
                                    node: self.id,
                                    index: cfg.index,
                                },
                                &[&p.mine],
                                &cfg.proof,
                            ) =>
                    {
                        let mut cfg = *cfg;
                        let broken = match cfg.parts.take() {
                            None => None,
                            Some(said) => match p.parts.finish(&said) {
                                Ok(doc) => {
                                    cfg.unit = doc;
                                    None
                                }
                                Err(e) => Some(e),
                            },
                        };
                        return Ok((env.run, cfg, broken));
                    }
                    Some(p) if p.run == env.run => {
                        eprintln!(
                            "warning: a configuration for run {} failed the claim check (another run token?); ignored",
                            env.run
                        );
                        inbox.drops().drop(
                            DropKind::Unexpected,
                            &key,
                            "configure with a wrong proof",
                        );
                    }
                    _ => {
                        inbox
                            .drops()
                            .drop(DropKind::Unexpected, &key, "configure without a claim")
                    }
                },
                other => inbox.drops().drop(DropKind::Unexpected, &key, other.kind()),
            }
        }
    }

    /// Answer a claim of `run` on its `up` key for `index`.
    fn answer(&self, run: RunId, index: u32, body: Body) -> anyhow::Result<()> {
        let key = Keys::new(run).up(index);
        let env = Envelope::new(run, Sender::Unit(index), 0, body);
        self.session
            .put(key.clone(), proto::encode(&env))
            .wait()
            .map_err(|e| anyhow::anyhow!("answering the claim on {key}: {e}"))
    }

    /// Tell the coordinator of `run` that this node does not serve it.
    pub fn refuse(&self, run: RunId, index: u32, reason: String) {
        let _ = self.answer(
            run,
            index,
            Body::Refused {
                node: self.id,
                reason,
            },
        );
    }
}
