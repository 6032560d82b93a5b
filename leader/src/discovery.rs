//! Discovery and the claim step (docs/protocol.md, "Claim"): free nodes announce
//! themselves in the lobby; the coordinator asks one node per unit, in train order and
//! by role, with a fresh nonce; it takes only a node that answers with a valid proof of
//! the run token, and moves on from a node that refuses, fails the check or stays silent.
//! A node that stays silent is asked again after a back-off, never excluded for good
//! (a silent peer must not keep a unit's only node out); a node in the lobby under
//! another unit's seat is never asked for this one (under `--secure` the seat is the
//! node's certificate's unit, which the access control enforces).

use crate::launch::Children;
use net::claim::{nonce, Claim, RunToken, Side};
use net::{DropKind, Event, Inbox};
use proto::keys::{self, Seat};
use proto::{Body, Envelope, Keys, Role, RunId, Sender};
use std::time::{Duration, Instant};
use zenoh::Session;

/// How long a claimed node has to answer.
const ANSWER: Duration = Duration::from_secs(3);
/// How long a node that did not answer a claim waits before it is asked again; doubled
/// after each silence, up to [`MAX_BACK_OFF`].
const BACK_OFF: Duration = Duration::from_millis(500);
const MAX_BACK_OFF: Duration = Duration::from_secs(8);
/// At most this many free nodes are remembered (a flood of fake lobby tokens cannot
/// grow memory).
const MAX_FREE: usize = 1024;
/// At most this many notes on nodes that were passed over go into the error.
const MAX_NOTES: usize = 8;

/// A node that took the claim for a unit: its id and its nonce (for the coordinator's
/// proof in `Configure`).
#[derive(Clone, Copy, Debug)]
pub struct Claimed {
    pub node: u64,
    /// Where it sits in the lobby (its configure key).
    pub seat: Seat,
    pub nonce: [u8; 16],
}

/// What is wanted: each unit's role, name, and (spawned nodes) the node id it must be.
pub struct Wanted<'a> {
    pub roles: &'a [Role],
    pub names: &'a [String],
    pub ids: &'a [Option<u64>],
}

enum Unit {
    Open,
    Asked {
        node: u64,
        seat: Seat,
        nonce: [u8; 16],
        since: Instant,
    },
    Claimed(Claimed),
}

/// A free node in the lobby.
#[derive(Clone, Copy)]
struct Free {
    seat: Seat,
    role: Role,
    node: u64,
}

/// A node that stayed silent: when it may be asked again, and the back-off after that.
struct Silent {
    node: u64,
    until: Instant,
    next: Duration,
}

/// The run the nodes are claimed for: its id, the token they must prove they hold, and
/// how long they have to appear (`deadline`, `timeout` from now when it was set).
pub struct ClaimFor<'a> {
    pub run: RunId,
    pub token: &'a RunToken,
    pub deadline: Instant,
    pub timeout: Duration,
}

/// Find and claim a node for every unit before `claim.deadline`.
pub fn claim_nodes(
    session: &Session,
    inbox: &mut Inbox,
    claim: &ClaimFor,
    wanted: &Wanted,
    children: &mut Children,
) -> anyhow::Result<Vec<Claimed>> {
    let mut claims = Claims::new(session, claim, wanted);
    loop {
        claims.ask_the_open()?;
        if let Some(done) = claims.all_claimed() {
            return Ok(done);
        }
        if let Some((name, status)) = children.exited() {
            anyhow::bail!("the node process for unit {name} exited during start-up ({status})");
        }
        run::interrupt::check()?;
        let wait_until = claim
            .deadline
            .min(Instant::now() + Duration::from_millis(100));
        match inbox.next(wait_until) {
            Some(Event::Liveliness { key, alive }) => claims.lobby(inbox, &key, alive),
            Some(Event::Message { key, bytes }) => claims.answer(inbox, &key, &bytes),
            None if Instant::now() >= claim.deadline => return Err(claims.missing()),
            None => {}
        }
    }
}

/// The claim step as it goes: each unit's standing, the free nodes seen, the nodes
/// passed over, and why (for the error if a unit stays unclaimed).
struct Claims<'a> {
    session: &'a Session,
    claim: &'a ClaimFor<'a>,
    wanted: &'a Wanted<'a>,
    keys: Keys,
    units: Vec<Unit>,
    free: Vec<Free>,
    /// Nodes that refused or failed the check: not asked again.
    passed_over: Vec<u64>,
    /// Nodes that did not answer: asked again after their back-off.
    silent: Vec<Silent>,
    notes: Vec<String>,
}

impl<'a> Claims<'a> {
    fn new(session: &'a Session, claim: &'a ClaimFor<'a>, wanted: &'a Wanted<'a>) -> Self {
        Self {
            session,
            claim,
            wanted,
            keys: Keys::new(claim.run),
            units: (0..wanted.roles.len()).map(|_| Unit::Open).collect(),
            free: Vec::new(),
            passed_over: Vec::new(),
            silent: Vec::new(),
            notes: Vec::new(),
        }
    }

    fn note(&mut self, s: String) {
        if self.notes.len() < MAX_NOTES {
            self.notes.push(s);
        }
    }

    /// Unit `i` is open again; `node` is not asked again.
    fn pass_over(&mut self, i: usize, node: u64, why: String) {
        self.note(why);
        self.passed_over.push(node);
        self.units[i] = Unit::Open;
    }

    /// Node `node` did not answer the claim for unit `i`: unit `i` is open again, and the
    /// node is asked again only after its back-off.
    fn silence(&mut self, i: usize, node: u64) {
        self.note(format!(
            "node {node:016x} did not answer the claim for unit {i}"
        ));
        self.units[i] = Unit::Open;
        self.back_off(node);
    }

    /// Node `node` is not asked again before its back-off, which doubles each time.
    fn back_off(&mut self, node: u64) {
        if let Some(s) = self.silent.iter_mut().find(|s| s.node == node) {
            s.until = Instant::now() + s.next;
            s.next = (s.next * 2).min(MAX_BACK_OFF);
        } else if self.silent.len() < MAX_FREE {
            self.silent.push(Silent {
                node,
                until: Instant::now() + BACK_OFF,
                next: BACK_OFF * 2,
            });
        }
    }

    /// Gives up on claims unanswered for [`ANSWER`], then asks a free node for every
    /// open unit.
    fn ask_the_open(&mut self) -> anyhow::Result<()> {
        for i in 0..self.units.len() {
            if let Unit::Asked { node, since, .. } = self.units[i] {
                if since.elapsed() > ANSWER {
                    self.silence(i, node);
                }
            }
            if matches!(self.units[i], Unit::Open) {
                self.ask(i)?;
            }
        }
        Ok(())
    }

    /// Whether node `id` is asked, claimed, passed over or waiting out its back-off.
    fn taken(&self, id: u64) -> bool {
        self.passed_over.contains(&id)
            || self
                .silent
                .iter()
                .any(|s| s.node == id && Instant::now() < s.until)
            || self.units.iter().any(|u| match u {
                Unit::Asked { node, .. } => *node == id,
                Unit::Claimed(c) => c.node == id,
                Unit::Open => false,
            })
    }

    /// Sends a claim for unit `i` to a free node of its role and seat, if there is one.
    fn ask(&mut self, i: usize) -> anyhow::Result<()> {
        let (role, want) = (self.wanted.roles[i], self.wanted.ids[i]);
        let Some(Free { seat, role, node }) = self.free.iter().copied().find(|f| {
            f.role == role
                && f.seat.fits(i as u32)
                && want.is_none_or(|w| w == f.node)
                && !self.taken(f.node)
        }) else {
            return Ok(());
        };
        let mine = nonce()?;
        let publisher = net::publisher(self.session, keys::configure(seat, role, node))?;
        let until = (Instant::now() + ANSWER).min(self.claim.deadline);
        if !net::wait_matching(&publisher, until)? {
            self.note(format!("node {node:016x} does not listen for claims"));
            self.back_off(node);
            return Ok(());
        }
        let claim = Body::Claim {
            node,
            index: i as u32,
            nonce: mine,
        };
        let run = self.claim.run;
        net::send(
            &publisher,
            &Envelope::new(run, Sender::Coordinator, 0, claim),
        )?;
        self.units[i] = Unit::Asked {
            node,
            seat,
            nonce: mine,
            since: Instant::now(),
        };
        Ok(())
    }

    /// Every unit's claimed node, once all are.
    fn all_claimed(&self) -> Option<Vec<Claimed>> {
        self.units
            .iter()
            .map(|u| match u {
                Unit::Claimed(c) => Some(*c),
                _ => None,
            })
            .collect()
    }

    /// A lobby token came or went.
    fn lobby(&mut self, inbox: &mut Inbox, key: &str, alive: bool) {
        match keys::parse_lobby_token(key) {
            Some((seat, role, node)) if alive && self.free.len() < MAX_FREE => {
                self.free.push(Free { seat, role, node })
            }
            Some((seat, _, node)) if !alive => {
                self.free.retain(|f| (f.seat, f.node) != (seat, node))
            }
            Some(_) => inbox.drops().drop(DropKind::Liveliness, key, "lobby full"),
            None => {}
        }
    }

    /// A message on a unit's up key: the asked node's answer to its claim, if it is one.
    fn answer(&mut self, inbox: &mut Inbox, key: &str, bytes: &[u8]) {
        let run = self.claim.run;
        let Some(env) = inbox.accept(key, bytes, Some(run)) else {
            return;
        };
        let i = match (env.sender, self.keys.index_of(key)) {
            (Sender::Unit(s), Some(k)) if s == k && (s as usize) < self.units.len() => s as usize,
            _ => {
                let detail = format!("{} claiming to be from {:?}", env.body.kind(), env.sender);
                inbox.drops().drop(DropKind::Sender, key, &detail);
                return;
            }
        };
        let Unit::Asked {
            node,
            seat,
            nonce: mine,
            ..
        } = self.units[i]
        else {
            inbox
                .drops()
                .drop(DropKind::Unexpected, key, env.body.kind());
            return;
        };
        match env.body {
            Body::Claimed {
                node: who,
                nonce: theirs,
                proof,
            } if who == node => {
                let claim = Claim {
                    run,
                    node,
                    index: i as u32,
                };
                if self
                    .claim
                    .token
                    .check(Side::Node, &claim, &[&mine, &theirs], &proof)
                {
                    self.units[i] = Unit::Claimed(Claimed {
                        node,
                        seat,
                        nonce: theirs,
                    });
                } else {
                    let why = format!(
                        "node {node:016x} failed the claim check (it holds another run token)"
                    );
                    self.pass_over(i, node, why);
                }
            }
            Body::Refused { node: who, reason } if who == node => {
                self.pass_over(i, node, format!("node {node:016x} refused: {reason}"));
            }
            Body::Failed { reason, .. } => {
                self.pass_over(i, node, format!("node {node:016x} failed: {reason}"));
            }
            other => inbox.drops().drop(DropKind::Unexpected, key, other.kind()),
        }
    }

    /// The error when time is up: the units still unclaimed, and what was passed over.
    fn missing(&self) -> anyhow::Error {
        let w = self.wanted;
        let missing: Vec<String> = (0..self.units.len())
            .filter(|&i| !matches!(self.units[i], Unit::Claimed(_)))
            .map(|i| format!("unit {i} ({}, a {})", w.names[i], w.roles[i].binary()))
            .collect();
        let why = crate::clauses(&self.notes, "; ");
        anyhow::anyhow!(
            "no node appeared within {:.0} s for {}{why}",
            self.claim.timeout.as_secs_f64(),
            missing.join(", ")
        )
    }
}
