//! The coordinator's side of the protocol (docs/protocol.md): discovery of free nodes,
//! configuration, then lockstep: release each step, advance only when every node has
//! acknowledged it; a node that dies (liveliness) or stays silent (deadline) ends the
//! run with an error naming it.

use super::drive::Engine;
use super::launch::{self, Children};
use crate::scenario::Scenario;
use anyhow::Context;
use dynamics::{Decision, ErrorSum};
use dynamics::{Planner, UnitSample};
use net::{Event, Inbox, NetOptions, UnitConfig, Wire};
use proto::{keys, Body, Configure, Deadlines, Envelope, Keys, Role, RunId, Sender};
use std::time::{Duration, Instant};
use zenoh::{Session, Wait};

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
        let session = match session {
            Some(s) => s,
            None => net::open(&opts.net)?,
        };
        let identities = match &opts.net.secure {
            Some(dir) => {
                let me = super::secure::coordinator(dir, scenario.units.len())?;
                if opts.spawn {
                    super::secure::unit_folders(&me, scenario.units.len())?
                        .into_iter()
                        .map(Some)
                        .collect()
                } else {
                    Vec::new()
                }
            }
            None => vec![None; scenario.units.len()],
        };
        let run = net::new_run_id();
        let keys = Keys::new(run);
        let mut inbox = Inbox::new("coordinator");
        inbox.subscribe(&session, &keys.up_all())?;
        inbox.watch(&session, &keys.alive_all())?;
        inbox.watch(&session, &keys::lobby_all())?;
        let token = session
            .liveliness()
            .declare_token(keys.coordinator_alive())
            .wait()
            .map_err(zerr)?;
        let control = net::publisher(&session, keys.control())?;
        let mut children = Children::default();

        // Discovery: free nodes announce themselves in the lobby.
        let roles: Vec<Role> = scenario.units.iter().map(|u| u.role).collect();
        let wanted: Vec<Option<u64>> = if opts.spawn {
            let endpoints = net::locators(&session);
            anyhow::ensure!(
                !endpoints.is_empty(),
                "the coordinator's session listens nowhere; give --listen"
            );
            let dir = launch::bin_dir();
            roles
                .iter()
                .zip(&scenario.units)
                .zip(&identities)
                .map(|((&role, u), identity)| {
                    let id = net::random_id();
                    children
                        .spawn(&dir, role, id, &endpoints, &u.name, identity.as_deref())
                        .map(|_| Some(id))
                })
                .collect::<anyhow::Result<_>>()?
        } else {
            vec![None; roles.len()]
        };
        let deadline = Instant::now() + opts.node_timeout;
        let mut free: Vec<(Role, u64)> = Vec::new();
        let mut assigned: Vec<Option<u64>> = vec![None; roles.len()];
        loop {
            // Assign free nodes to units in train order.
            for (i, role) in roles.iter().enumerate() {
                if assigned[i].is_some() {
                    continue;
                }
                if let Some(pos) = free
                    .iter()
                    .position(|&(r, id)| r == *role && wanted[i].is_none_or(|w| w == id))
                {
                    assigned[i] = Some(free.remove(pos).1);
                }
            }
            if assigned.iter().all(Option::is_some) {
                break;
            }
            if let Some((name, status)) = children.exited() {
                anyhow::bail!("the node process for unit {name} exited during start-up ({status})");
            }
            let wait_until = deadline.min(Instant::now() + Duration::from_millis(100));
            match inbox.next(wait_until) {
                Some(Event::Liveliness { key, alive }) => {
                    if let Some((role, id)) = keys::parse_lobby_token(&key) {
                        if alive {
                            free.push((role, id));
                        } else {
                            free.retain(|&(_, x)| x != id);
                        }
                    }
                }
                Some(Event::Message { key, bytes }) => {
                    let _ = inbox.accept(&key, &bytes, Some(run));
                }
                None if Instant::now() >= deadline => {
                    let missing: Vec<String> = assigned
                        .iter()
                        .enumerate()
                        .filter(|(_, a)| a.is_none())
                        .map(|(i, _)| {
                            format!(
                                "unit {i} ({}, a {})",
                                scenario.units[i].name,
                                roles[i].binary()
                            )
                        })
                        .collect();
                    anyhow::bail!(
                        "no node appeared within {:.0} s for {}",
                        opts.node_timeout.as_secs_f64(),
                        missing.join(", ")
                    );
                }
                None => {}
            }
        }
        let peers: Vec<Peer> = scenario
            .units
            .iter()
            .zip(&roles)
            .zip(&assigned)
            .map(|((u, &role), id)| Peer {
                name: u.name.clone(),
                role,
                node: id.expect("assigned"),
            })
            .collect();

        // Configure every node with its unit and initial state.
        let models = scenario.models();
        let states = dynamics::start_states(&models, &scenario.start, &scenario.forces)?;
        let deadlines = Deadlines {
            neighbour_ms: opts.step_timeout.as_millis() as u64,
            command_ms: (opts.step_timeout.as_millis() as u64).max(30_000) * 2,
        };
        for (i, ((p, model), state)) in peers.iter().zip(models).zip(states).enumerate() {
            let publisher = net::publisher(&session, keys::configure(p.role, p.node))?;
            anyhow::ensure!(
                net::wait_matching(&publisher, deadline + Duration::from_secs(5))?,
                "the node for unit {i} ({}) does not listen for its configuration",
                p.name
            );
            let unit = UnitConfig {
                method: scenario.schedule.method,
                tolerance: scenario.schedule.tolerance,
                forces: scenario.forces,
                unit: model,
            };
            let cfg = Configure {
                node: p.node,
                index: i as u32,
                units: peers.len() as u32,
                name: p.name.clone(),
                unit: unit.to_document()?,
                state,
                t0: 0.0,
                deadlines,
            };
            let body = Body::Configure(Box::new(cfg));
            net::send(
                &publisher,
                &Envelope::new(run, Sender::Coordinator, 0, body),
            )?;
        }
        let mut me = Lockstep {
            session,
            run,
            inbox,
            control,
            peers,
            step: 0,
            t: 0.0,
            adaptive: scenario.schedule.method.tableau().e.is_some(),
            step_timeout: opts.node_timeout.max(opts.step_timeout),
            children,
            _token: token,
            stopped: false,
        };
        me.collect(0, "ready").context("configuring the nodes")?;
        me.step_timeout = opts.step_timeout;
        Ok(me)
    }

    pub fn run_id(&self) -> RunId {
        self.run
    }

    /// Process ids of spawned nodes by unit name.
    pub fn node_pids(&self) -> Vec<(String, u32)> {
        self.children.pids()
    }

    /// Messages dropped so far by reason.
    pub fn drops(&mut self) -> std::collections::BTreeMap<String, u64> {
        self.inbox.drops().counts().clone()
    }

    fn command(&self, body: Body) -> anyhow::Result<()> {
        let env = Envelope::new(self.run, Sender::Coordinator, self.step, body);
        net::send(&self.control, &env)
    }

    fn who(&self, i: usize) -> String {
        format!(
            "node of unit {i} ({}, {})",
            self.peers[i].name,
            self.peers[i].role.binary()
        )
    }

    /// Wait for one answer of `kind` for the current step from every node.
    fn collect(&mut self, step: u64, kind: &'static str) -> anyhow::Result<Vec<Body>> {
        let keys = Keys::new(self.run);
        let n = self.peers.len();
        let mut got: Vec<Option<Body>> = vec![None; n];
        let deadline = Instant::now() + self.step_timeout;
        while got.iter().any(Option::is_none) {
            let wait_until = deadline.min(Instant::now() + Duration::from_millis(200));
            match self.inbox.next(wait_until) {
                None => {
                    if let Some((name, status)) = self.children.exited() {
                        anyhow::bail!(
                            "the node process of unit {name} exited ({status}) during step {step}"
                        );
                    }
                    if Instant::now() >= deadline {
                        let silent: Vec<String> = (0..n)
                            .filter(|&i| got[i].is_none())
                            .map(|i| self.who(i))
                            .collect();
                        anyhow::bail!(
                            "no {kind} for step {step} within {:.1} s from {} (frozen or unreachable)",
                            self.step_timeout.as_secs_f64(),
                            silent.join(", ")
                        );
                    }
                }
                Some(Event::Liveliness { key, alive: false }) => {
                    if let Some(i) = keys.index_of(&key) {
                        anyhow::bail!("the {} went away during step {step}", self.who(i as usize));
                    }
                }
                Some(Event::Liveliness { .. }) => {}
                Some(Event::Message { key, bytes }) => {
                    let Some(env) = self.inbox.accept(&key, &bytes, Some(self.run)) else {
                        continue;
                    };
                    let from = keys.index_of(&key);
                    let i = match (env.sender, from) {
                        (Sender::Unit(s), Some(k)) if s == k && (s as usize) < n => s as usize,
                        _ => {
                            self.inbox.drops().drop_message(
                                format!("{} from an unexpected sender", env.body.kind()),
                                &key,
                            );
                            continue;
                        }
                    };
                    if let Body::Failed { reason } = &env.body {
                        anyhow::bail!("the {} failed: {reason}", self.who(i));
                    }
                    if env.step != step || env.body.kind() != kind || got[i].is_some() {
                        self.inbox.drops().drop_message(
                            format!("unexpected {} (step {})", env.body.kind(), env.step),
                            &key,
                        );
                        continue;
                    }
                    got[i] = Some(env.body);
                }
            }
        }
        Ok(got.into_iter().map(|b| b.expect("all answered")).collect())
    }

    /// Stop the nodes and wait for spawned processes to exit.
    pub fn stop(&mut self, reason: &str) {
        if !self.stopped {
            self.stopped = true;
            let _ = self.command(Body::Stop {
                reason: reason.to_string(),
            });
            self.children.shutdown(Duration::from_secs(5));
        }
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

impl Engine for Lockstep {
    fn step(&mut self, h: f64, planner: &Planner) -> anyhow::Result<Decision> {
        self.step += 1;
        self.command(Body::Step { t: self.t, h })?;
        let done = self.collect(self.step, "done")?;
        if !self.adaptive {
            return Ok(Decision {
                accept: true,
                h_next: h,
            });
        }
        // The global error norm, combined in chain order as in the single-process run.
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
        let err = ErrorSum::norm(errors);
        let tab = planner.method().tableau();
        let decision = planner.controller().decide(tab, err, h);
        self.command(Body::Commit {
            accept: decision.accept,
        })?;
        Ok(decision)
    }

    fn set_time(&mut self, t: f64) -> anyhow::Result<()> {
        self.t = t;
        Ok(())
    }

    fn samples(&mut self) -> anyhow::Result<Vec<UnitSample>> {
        self.command(Body::Observe { t: self.t })?;
        self.collect(self.step, "sample")?
            .into_iter()
            .map(|b| match b {
                Body::Sample(s) => Ok(UnitSample::from_wire(*s)?),
                other => anyhow::bail!("expected a sample, got {}", other.kind()),
            })
            .collect()
    }
}
