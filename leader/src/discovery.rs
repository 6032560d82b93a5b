//! Discovery and the claim step (docs/protocol.md, "Claim"): free nodes announce
//! themselves in the lobby; the coordinator asks one node per unit, in train order and
//! by role, with a fresh nonce; it takes only a node that answers with a valid proof of
//! the run token, and moves on from a node that refuses, fails the check or stays silent.

use crate::launch::Children;
use net::claim::{nonce, Claim, RunToken, Side};
use net::{DropKind, Event, Inbox};
use proto::{keys, Body, Envelope, Keys, Role, RunId, Sender};
use std::time::{Duration, Instant};
use zenoh::Session;

/// How long a claimed node has to answer.
const ANSWER: Duration = Duration::from_secs(3);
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
        nonce: [u8; 16],
        since: Instant,
    },
    Claimed(Claimed),
}

/// Find and claim a node for every unit before `deadline`.
#[allow(clippy::too_many_arguments)]
pub fn claim_nodes(
    session: &Session,
    inbox: &mut Inbox,
    run: RunId,
    token: &RunToken,
    wanted: &Wanted,
    deadline: Instant,
    timeout: Duration,
    children: &mut Children,
) -> anyhow::Result<Vec<Claimed>> {
    let keys = Keys::new(run);
    let n = wanted.roles.len();
    let mut units: Vec<Unit> = (0..n).map(|_| Unit::Open).collect();
    let mut free: Vec<(Role, u64)> = Vec::new();
    let mut passed_over: Vec<u64> = Vec::new();
    let mut notes: Vec<String> = Vec::new();
    let note = |notes: &mut Vec<String>, s: String| {
        if notes.len() < MAX_NOTES {
            notes.push(s);
        }
    };
    loop {
        for i in 0..n {
            match units[i] {
                Unit::Asked { node, since, .. } if since.elapsed() > ANSWER => {
                    note(
                        &mut notes,
                        format!("node {node:016x} did not answer the claim for unit {i}"),
                    );
                    passed_over.push(node);
                    units[i] = Unit::Open;
                }
                _ => {}
            }
            if !matches!(units[i], Unit::Open) {
                continue;
            }
            let taken = |id: u64| {
                passed_over.contains(&id)
                    || units.iter().any(|u| match u {
                        Unit::Asked { node, .. } => *node == id,
                        Unit::Claimed(c) => c.node == id,
                        Unit::Open => false,
                    })
            };
            let Some(&(role, node)) = free.iter().find(|&&(r, id)| {
                r == wanted.roles[i] && wanted.ids[i].is_none_or(|w| w == id) && !taken(id)
            }) else {
                continue;
            };
            let mine = nonce()?;
            let publisher = net::publisher(session, keys::configure(role, node))?;
            if !net::wait_matching(&publisher, (Instant::now() + ANSWER).min(deadline))? {
                note(
                    &mut notes,
                    format!("node {node:016x} does not listen for claims"),
                );
                passed_over.push(node);
                continue;
            }
            let claim = Body::Claim {
                node,
                index: i as u32,
                nonce: mine,
            };
            net::send(
                &publisher,
                &Envelope::new(run, Sender::Coordinator, 0, claim),
            )?;
            units[i] = Unit::Asked {
                node,
                nonce: mine,
                since: Instant::now(),
            };
        }
        if units.iter().all(|u| matches!(u, Unit::Claimed(_))) {
            return Ok(units
                .into_iter()
                .filter_map(|u| match u {
                    Unit::Claimed(c) => Some(c),
                    _ => None,
                })
                .collect());
        }
        if let Some((name, status)) = children.exited() {
            anyhow::bail!("the node process for unit {name} exited during start-up ({status})");
        }
        run::interrupt::check()?;
        let wait_until = deadline.min(Instant::now() + Duration::from_millis(100));
        match inbox.next(wait_until) {
            Some(Event::Liveliness { key, alive }) => match keys::parse_lobby_token(&key) {
                Some((role, id)) if alive && free.len() < MAX_FREE => free.push((role, id)),
                Some((_, id)) if !alive => free.retain(|&(_, x)| x != id),
                Some(_) => inbox.drops().drop(DropKind::Liveliness, &key, "lobby full"),
                None => {}
            },
            Some(Event::Message { key, bytes }) => {
                let Some(env) = inbox.accept(&key, &bytes, Some(run)) else {
                    continue;
                };
                let i = match (env.sender, keys.index_of(&key)) {
                    (Sender::Unit(s), Some(k)) if s == k && (s as usize) < n => s as usize,
                    _ => {
                        let detail =
                            format!("{} claiming to be from {:?}", env.body.kind(), env.sender);
                        inbox.drops().drop(DropKind::Sender, &key, &detail);
                        continue;
                    }
                };
                let Unit::Asked {
                    node, nonce: mine, ..
                } = units[i]
                else {
                    inbox
                        .drops()
                        .drop(DropKind::Unexpected, &key, env.body.kind());
                    continue;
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
                        if token.check(Side::Node, &claim, &[&mine, &theirs], &proof) {
                            units[i] = Unit::Claimed(Claimed {
                                node,
                                nonce: theirs,
                            });
                        } else {
                            note(&mut notes, format!("node {node:016x} failed the claim check (it holds another run token)"));
                            passed_over.push(node);
                            units[i] = Unit::Open;
                        }
                    }
                    Body::Refused { node: who, reason } if who == node => {
                        note(&mut notes, format!("node {node:016x} refused: {reason}"));
                        passed_over.push(node);
                        units[i] = Unit::Open;
                    }
                    Body::Failed { reason, .. } => {
                        note(&mut notes, format!("node {node:016x} failed: {reason}"));
                        passed_over.push(node);
                        units[i] = Unit::Open;
                    }
                    other => inbox.drops().drop(DropKind::Unexpected, &key, other.kind()),
                }
            }
            None if Instant::now() >= deadline => {
                let missing: Vec<String> = (0..n)
                    .filter(|&i| !matches!(units[i], Unit::Claimed(_)))
                    .map(|i| {
                        format!(
                            "unit {i} ({}, a {})",
                            wanted.names[i],
                            wanted.roles[i].binary()
                        )
                    })
                    .collect();
                let why = crate::clauses(&notes, "; ");
                anyhow::bail!(
                    "no node appeared within {:.0} s for {}{why}",
                    timeout.as_secs_f64(),
                    missing.join(", ")
                );
            }
            None => {}
        }
    }
}
