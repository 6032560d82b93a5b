//! The coordinator's side of the protocol (docs/protocol.md): discovery of free nodes,
//! configuration, then lockstep: release each step, advance only when every node has
//! acknowledged it; a node that dies (liveliness) or stays silent (deadline) ends the
//! run with an error naming it.

use crate::discovery::{self, ClaimFor, Wanted};
use crate::launch::{self, Children};
use anyhow::Context;
use dynamics::{Decision, ErrorSum};
use dynamics::{MemberState, Planner, UnitSample};
use net::claim::{Claim, Side};
use net::{
    DropKind, Event, Inbox, Judged, NetOptions, RunToken, Stream, UnitConfig, Verdict, Wire,
};
use proto::parts::{self, Parts};
use proto::{keys, Body, Configure, Deadlines, Envelope, Keys, Place, Role, RunId, Sender, Slot};
use run::stats::Dropped;
use run::{Engine, UnitLost};
use scenario::Scenario;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use zenoh::{Session, Wait};

mod engine;
mod gather;

/// How much longer than a node the coordinator waits for an answer (the nodes' own
/// deadline is the step timeout), so that a node's report of a silent neighbour comes first.
const REPORT_MARGIN: Duration = Duration::from_millis(500);
/// How long the coordinator gathers further reports after the first node failed waiting.
const SETTLE: Duration = Duration::from_millis(300);
/// How long the coordinator listens for conflicting copies of what it took before a
/// checkpoint or the last rows are written (`Engine::settle`).
const SETTLE_CHECK: Duration = Duration::from_millis(50);
/// How long the coordinator waits for the nodes' `Bye` after its `Stop`.
const BYE_WAIT: Duration = Duration::from_millis(500);

/// Options of a distributed run.
#[derive(Clone, Debug)]
pub struct Options {
    pub net: NetOptions,
    /// Start the node processes here (local run) or wait for nodes started elsewhere.
    pub spawn: bool,
    /// Longest wait for every node to appear and be configured.
    pub node_timeout: Duration,
    /// Longest wait for every node's answer to one command.
    pub step_timeout: Duration,
    /// The run token the nodes must prove they hold (spawned nodes get a fresh one).
    pub token: RunToken,
    /// Where spawned nodes write their stderr (`<unit>.log`); the terminal if `None`.
    pub node_logs: Option<std::path::PathBuf>,
    /// Where the node binaries are ([`launch::bin_dir`] if `None`).
    pub bin_dir: Option<std::path::PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            net: NetOptions {
                listen: vec!["tcp/127.0.0.1:0".into()],
                ..NetOptions::default()
            },
            spawn: true,
            node_timeout: Duration::from_secs(30),
            step_timeout: Duration::from_secs(10),
            token: RunToken::none(),
            node_logs: None,
            bin_dir: None,
        }
    }
}

/// A unit of the run and the node running it.
#[derive(Clone, Debug)]
struct Peer {
    name: String,
    role: Role,
    node: u64,
}

/// A distributed run in progress.
pub struct Lockstep {
    session: Session,
    run: RunId,
    inbox: Inbox,
    control: zenoh::pubsub::Publisher<'static>,
    peers: Vec<Peer>,
    step: u64,
    t: f64,
    adaptive: bool,
    step_timeout: Duration,
    children: Children,
    _token: zenoh::liveliness::LivelinessToken,
    stopped: bool,
    /// Each node's stream on its `up` key, and those keys (by unit).
    streams: Vec<Stream>,
    up_keys: Vec<String>,
    /// The control key, where this coordinator's own commands come back.
    control_key: String,
    /// The commands this coordinator sent, to tell its own from forged ones on the
    /// control key.
    sent: Stream,
    /// Drop counts the nodes reported in their `Bye`, by unit name.
    node_drops: BTreeMap<String, BTreeMap<String, u64>>,
    /// A command went unanswered: the nodes may be mid-step, so no snapshot is taken.
    broken: bool,
    /// The last command sent, to send again after [`net::RESEND`] without an answer.
    last_command: Option<Vec<u8>>,
    /// The step number of the last `Observe`.
    observed: Option<u64>,
    /// What the run was started with, to start it again (`restart`).
    scenario: Scenario,
    opts: Options,
    /// The last snapshot and the step it was taken at (a second request at the same
    /// step would be a duplicate on the wire).
    saved: Option<(u64, Vec<MemberState>)>,
    /// The live steering value in force, sent with every `Step` and `Observe`.
    steer: Option<f64>,
}

/// The most units a run on zenoh's low-latency transport may have. That transport sends
/// from its receive path while holding the link's lock; with a peer per unit in a full
/// mesh, the declarations of a long train's start can fill two peers' socket buffers
/// towards each other and block both for good (measured here: 10 units start 3 of 3
/// times, 12 units 1 of 2, 16 and 21 units never). Longer trains use the ordinary
/// transport (the default then), whose queues do not block a receive.
pub const LOWLATENCY_MAX_UNITS: usize = 8;

/// Where spawned nodes log, and the transport settings they are started with.
fn children(opts: &Options) -> Children {
    let mut children = Children::default();
    children.log_dir = opts.node_logs.clone();
    children.lease = opts.net.lease;
    children.spin = opts.net.spin;
    children.lowlatency = opts.net.lowlatency == Some(true);
    children
}

/// The `--secure` identity folders of spawned nodes (none otherwise), and the token the
/// nodes must prove: a fresh one for spawned nodes, else the one given or the
/// `--secure` identity's.
fn identities(
    scenario: &Scenario,
    opts: &Options,
) -> anyhow::Result<(Vec<Option<std::path::PathBuf>>, RunToken)> {
    let n = scenario.units.len();
    let (folders, secure_token) = match &opts.net.secure {
        Some(dir) => {
            let me = crate::secure::coordinator(dir, n)?;
            let token = RunToken::from_bytes(me.token());
            let folders = if opts.spawn {
                crate::secure::unit_folders(&me, n)?
                    .into_iter()
                    .map(Some)
                    .collect()
            } else {
                Vec::new()
            };
            (folders, Some(token))
        }
        None => (vec![None; n], None),
    };
    let token = match secure_token {
        _ if opts.spawn => RunToken::random()?,
        Some(t) if opts.token.is_none() => t,
        _ => opts.token.clone(),
    };
    Ok((folders, token))
}

/// The node id each unit must be served by: the spawned node's, the unit's own under
/// `--secure` (a secure node announces itself by its certificate's unit), or any.
fn node_ids(
    session: &Session,
    scenario: &Scenario,
    opts: &Options,
    identities: &[Option<std::path::PathBuf>],
    token: &RunToken,
    children: &mut Children,
) -> anyhow::Result<Vec<Option<u64>>> {
    let n = scenario.units.len();
    if !opts.spawn {
        return Ok(match opts.net.secure {
            Some(_) => (0..n as u64).map(Some).collect(),
            None => vec![None; n],
        });
    }
    let endpoints = net::locators(session);
    anyhow::ensure!(
        !endpoints.is_empty(),
        "the coordinator's session listens nowhere; give --listen"
    );
    let dir = opts.bin_dir.clone().unwrap_or_else(launch::bin_dir);
    (scenario.units.iter().zip(identities))
        .enumerate()
        .map(|(i, (u, identity))| {
            if i > 0 {
                std::thread::sleep(launch::SPAWN_INTERVAL);
            }
            let id = net::random_id();
            let credentials = launch::Credentials {
                token,
                secure: identity.as_deref(),
            };
            children
                .spawn(&dir, u.role, id, &endpoints, &u.name, credentials)
                .map(|_| Some(id))
        })
        .collect()
}

/// What a node needs of the scenario to run `model`, one of its units: the document
/// that travels in its `Configure`.
pub fn unit_config(scenario: &Scenario, model: dynamics::UnitModel) -> UnitConfig {
    UnitConfig {
        method: scenario.schedule.method,
        tolerance: scenario.schedule.tolerance,
        forces: scenario.forces,
        unit: model,
        coupling: scenario.schedule.member_coupling(),
        world: scenario.world.clone(),
    }
}

/// A document in parts: what `Configure` says of them, and the parts.
type InParts = (Parts, Vec<Vec<u8>>);

/// The configuration document of unit `i`: inline if it fits one part, else its parts
/// (a grid's samples travel in it) and what `Configure` says of them.
fn configuration(unit: &UnitConfig, i: usize) -> anyhow::Result<(String, Option<InParts>)> {
    let doc = unit.to_document()?;
    if doc.len() <= parts::PART_BYTES {
        return Ok((doc, None));
    }
    let split = parts::split(&doc).map_err(|e| anyhow::anyhow!("unit {i}: {e}"))?;
    Ok((String::new(), Some(split)))
}

/// Sends every claimed node its unit, its start (or saved) state and its deadlines.
fn configure(
    session: &Session,
    claim: &ClaimFor,
    scenario: &Scenario,
    opts: &Options,
    peers: &[Peer],
    claimed: &[discovery::Claimed],
    states: Vec<MemberState>,
) -> anyhow::Result<()> {
    // A node refuses deadlines past `Deadlines::MAX_MS`; it waits twice this for a command.
    let most = Duration::from_millis(Deadlines::MAX_MS / 2);
    let step_ms = opts.step_timeout.min(most).as_millis() as u64;
    let deadlines = Deadlines {
        neighbour_ms: step_ms,
        command_ms: step_ms.max(30_000) * 2,
    };
    let run = claim.run;
    for (i, ((p, model), state)) in peers.iter().zip(scenario.models()).zip(states).enumerate() {
        let publisher = net::publisher(session, keys::configure(claimed[i].seat, p.role, p.node))?;
        anyhow::ensure!(
            net::wait_matching(&publisher, claim.deadline + Duration::from_secs(5))?,
            "the node for unit {i} ({}) does not listen for its configuration",
            p.name
        );
        let unit = unit_config(scenario, model);
        let index = i as u32;
        let proof = claim.token.proof(
            Side::Coordinator,
            &Claim {
                run,
                node: p.node,
                index,
            },
            &[&claimed[i].nonce],
        );
        let (doc, in_parts) = configuration(&unit, i)?;
        let envelope = |body| Envelope::new(run, Sender::Coordinator, 0, body);
        let mut parts = None;
        if let Some((said, chunks)) = in_parts {
            for (part, bytes) in chunks.into_iter().enumerate() {
                let body = Body::ConfigurePart {
                    node: p.node,
                    part: part as u32,
                    count: said.count,
                    bytes,
                };
                net::send(&publisher, &envelope(body))?;
            }
            parts = Some(said);
        }
        let cfg = Configure {
            node: p.node,
            index,
            units: peers.len() as u32,
            name: p.name.clone(),
            unit: doc,
            parts,
            state: state.state,
            rate: state.rate,
            t0: state.t,
            memory: state.memory,
            deadlines,
            proof,
        };
        net::send(&publisher, &envelope(Body::Configure(Box::new(cfg))))?;
    }
    Ok(())
}

fn zerr(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("{e}")
}

impl Lockstep {
    /// Open a session, find (or start) a node for every unit, configure them and wait
    /// until all are ready. `session` may be given (tests share a process).
    pub fn start(
        scenario: &Scenario,
        opts: &Options,
        session: Option<Session>,
    ) -> anyhow::Result<Lockstep> {
        Self::open(scenario, opts, session, None)
    }

    /// As [`Lockstep::start`], the units continuing from their saved states (a
    /// checkpoint's) instead of the scenario's start.
    pub fn resume(
        scenario: &Scenario,
        opts: &Options,
        session: Option<Session>,
        saved: &[MemberState],
    ) -> anyhow::Result<Lockstep> {
        anyhow::ensure!(
            saved.len() == scenario.units.len(),
            "{} saved states for a train of {} units",
            saved.len(),
            scenario.units.len()
        );
        Self::open(scenario, opts, session, Some(saved))
    }

    fn open(
        scenario: &Scenario,
        opts: &Options,
        session: Option<Session>,
        saved: Option<&[MemberState]>,
    ) -> anyhow::Result<Lockstep> {
        let units = scenario.units.len();
        anyhow::ensure!(
            opts.net.lowlatency != Some(true) || units <= LOWLATENCY_MAX_UNITS,
            "--lowlatency true carries at most {LOWLATENCY_MAX_UNITS} units, and this train has {units}: zenoh's low-latency transport sends from its receive path under the link's lock, so in a mesh of more peers two of them can block sending to each other for good (docs/protocol.md); give --lowlatency false"
        );
        let session = match session {
            Some(s) => s,
            None => net::open(&opts.net)?,
        };
        let (identities, token) = identities(scenario, opts)?;
        let run = net::new_run_id();
        let keys = Keys::new(run);
        let mut inbox = Inbox::new("coordinator");
        inbox.subscribe(&session, &keys.up_all())?;
        inbox.watch(&session, &keys.alive_all())?;
        inbox.watch(&session, &keys::lobby_all())?;
        let alive = session
            .liveliness()
            .declare_token(keys.coordinator_alive())
            .wait()
            .map_err(zerr)?;
        let control = net::publisher(&session, keys.control())?;
        // Our own commands come back here; anyone else's is a forgery.
        inbox.subscribe(&session, &keys.control())?;
        let mut children = children(opts);

        // Discovery: free nodes announce themselves in the lobby and are claimed.
        let names: Vec<String> = scenario.units.iter().map(|u| u.name.clone()).collect();
        let roles: Vec<Role> = scenario.units.iter().map(|u| u.role).collect();
        let ids = node_ids(&session, scenario, opts, &identities, &token, &mut children)?;
        let claim = ClaimFor {
            run,
            token: &token,
            deadline: net::deadline(opts.node_timeout),
            timeout: opts.node_timeout,
        };
        let wanted = Wanted {
            roles: &roles,
            names: &names,
            ids: &ids,
        };
        let claimed = discovery::claim_nodes(&session, &mut inbox, &claim, &wanted, &mut children)?;
        let peers: Vec<Peer> = (names.into_iter().zip(roles).zip(&claimed))
            .map(|((name, role), c)| Peer {
                name,
                role,
                node: c.node,
            })
            .collect();

        let states: Vec<MemberState> = match saved {
            Some(saved) => saved.to_vec(),
            None => scenario.start_members()?,
        };
        let t0 = states.first().map_or(0.0, |s| s.t);
        configure(&session, &claim, scenario, opts, &peers, &claimed, states)?;
        let n = peers.len();
        let mut me = Lockstep {
            session,
            run,
            inbox,
            control,
            peers,
            step: 0,
            t: t0,
            adaptive: dynamics::Planner::new(scenario.schedule).adaptive(),
            step_timeout: opts.node_timeout.max(opts.step_timeout),
            children,
            _token: alive,
            stopped: false,
            streams: (0..n).map(|_| Stream::default()).collect(),
            up_keys: (0..n as u32).map(|i| keys.up(i)).collect(),
            control_key: keys.control(),
            sent: Stream::default(),
            node_drops: BTreeMap::new(),
            broken: false,
            last_command: None,
            observed: None,
            saved: None,
            steer: None,
            scenario: scenario.clone(),
            opts: opts.clone(),
        };
        me.collect(Slot::new(0, Place::Ready))
            .context("configuring the nodes")?;
        me.step_timeout = opts.step_timeout;
        Ok(me)
    }

    pub fn run_id(&self) -> RunId {
        self.run
    }

    /// The node id serving each unit, in train order.
    pub fn node_ids(&self) -> Vec<u64> {
        self.peers.iter().map(|p| p.node).collect()
    }

    /// Process ids of spawned nodes by unit name.
    pub fn node_pids(&self) -> Vec<(String, u32)> {
        self.children.pids()
    }

    /// Messages the coordinator dropped so far, by kind.
    pub fn drops(&mut self) -> BTreeMap<String, u64> {
        self.inbox.drops().counts()
    }

    /// Messages each node dropped, by unit name, as reported in their `Bye`.
    pub fn node_drops(&self) -> &BTreeMap<String, BTreeMap<String, u64>> {
        &self.node_drops
    }

    fn command(&mut self, body: Body) -> anyhow::Result<()> {
        let env = Envelope::new(self.run, Sender::Coordinator, self.step, body);
        let bytes = proto::encode(&env);
        self.sent.record(env.slot(), bytes.clone());
        self.last_command = Some(bytes.clone());
        self.control
            .put(bytes)
            .wait()
            .map_err(|e| anyhow::anyhow!("sending on {}: {e}", self.control.key_expr()))
    }

    /// Send the last command again (see [`net::RESEND`]).
    fn resend(&mut self) {
        if let Some(bytes) = self.last_command.clone() {
            let _ = self.control.put(bytes).wait();
        }
    }

    fn who(&self, i: usize) -> String {
        format!(
            "node of unit {i} ({}, {})",
            self.peers[i].name,
            self.peers[i].role.binary()
        )
    }

    /// Wait for the answer at `slot` (step and kind) from every node. Each node's
    /// stream takes only that; a node's `Failed`, a node that goes away or stays
    /// silent, a conflicting message and a forged command end the run with an error.
    fn collect(&mut self, slot: Slot) -> anyhow::Result<Vec<Body>> {
        let got = self.gather(slot);
        self.broken |= got.is_err();
        got
    }

    /// Stop the nodes and wait for spawned processes to exit.
    pub fn stop(&mut self, reason: &str) {
        if !self.stopped {
            self.stopped = true;
            let _ = self.command(Body::Stop {
                reason: reason.to_string(),
            });
            let heard = self.collect_byes();
            // A node that said nothing to the Stop is frozen or cut off: no grace for it.
            for (p, heard) in self.peers.iter().zip(heard) {
                if !heard {
                    self.children.kill(&p.name);
                }
            }
            self.children.shutdown(Duration::from_secs(5));
            if let Some(line) = self.inbox.drops().closing_line() {
                eprintln!("{line}");
            }
        }
    }

    /// The nodes' `Bye`s after a Stop, for up to [`BYE_WAIT`]: their drop counts.
    /// Returns which nodes answered.
    fn collect_byes(&mut self) -> Vec<bool> {
        let keys = Keys::new(self.run);
        let deadline = Instant::now() + BYE_WAIT;
        let n = self.peers.len();
        let mut heard = vec![false; n];
        while heard.iter().any(|h| !h) {
            let Some(Event::Message { key, bytes }) = self.inbox.next(deadline) else {
                if Instant::now() >= deadline {
                    break;
                }
                continue;
            };
            let Some(env) = self.inbox.accept(&key, &bytes, Some(self.run)) else {
                continue;
            };
            match (env.sender, keys.index_of(&key), env.body) {
                (Sender::Unit(s), Some(k), Body::Bye { drops })
                    if s == k && (s as usize) < n && !heard[s as usize] =>
                {
                    heard[s as usize] = true;
                    let counts = drops
                        .into_iter()
                        .take(16)
                        .map(|d| (d.kind, d.count))
                        .collect();
                    self.node_drops
                        .insert(self.peers[s as usize].name.clone(), counts);
                }
                (Sender::Unit(s), Some(k), Body::Failed { .. }) if s == k && (s as usize) < n => {
                    heard[s as usize] = true;
                }
                _ => {}
            }
        }
        heard
    }

    pub fn session(&self) -> &Session {
        &self.session
    }
}

impl Drop for Lockstep {
    fn drop(&mut self) {
        self.stop("the coordinator ended the run");
    }
}
