//! Live input and state (docs/protocol.md, "Live input and state"): a session of its
//! own on which a run takes its steering from `agritrain/run/<name>/input/steering`
//! (law `live`) and publishes every output row on `agritrain/run/<name>/state`, in
//! the JSON payloads of [`net::live`], for any zenoh client.

use net::live::Rejected;
use run::stats::LiveStats;
use run::{HeldSource, Row, Sink, SinkContext, SinkEntry};
use scenario::{HeldSteering, Scenario};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::{Session, Wait};

/// Where the live keys are served unless told otherwise.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7448";

/// How a run meets the wall clock and the outside world (`--pace`, `--live…`).
#[derive(Debug, Clone, Default)]
pub struct LiveOptions {
    /// Simulated time at this factor × wall clock (1: real time); as fast as possible
    /// if `None`.
    pub pace: Option<f64>,
    /// Publish every row on the state key even when the steering is not live.
    pub publish: bool,
    /// The live session's endpoints ([`DEFAULT_LISTEN`] if none is given).
    pub listen: Vec<String>,
    pub connect: Vec<String>,
    /// `<name>` in the live keys: the scenario's name unless given.
    pub name: Option<String>,
}

/// What the live input has brought so far.
#[derive(Debug, Default)]
pub struct InputState {
    /// The latest good value and when it came.
    latest: Option<(f64, Instant)>,
    accepted: u64,
    rejected: BTreeMap<Rejected, u64>,
    /// Whether the safe value is in force for want of input, and how often it took over.
    on_safe: bool,
    fallbacks: u64,
    /// Step boundaries at which the safe value was held after a fallback.
    safe_steps: u64,
}

/// The live side of a run: its session, its id and keys, the input it listens to.
pub struct Live {
    session: Session,
    /// The id clients quote in their input (`run`), fresh for every run.
    pub id: String,
    pub input_key: String,
    pub state_key: String,
    input: Option<(Arc<Mutex<InputState>>, zenoh::pubsub::Subscriber<()>)>,
}

impl Live {
    /// Open the live session if the run needs it (a `live` law, or `publish`).
    pub fn open(
        scenario: &Scenario,
        opts: &LiveOptions,
        quiet: bool,
    ) -> anyhow::Result<Option<Live>> {
        let wants_input = matches!(scenario.held, Some(HeldSteering::Input { .. }));
        if !wants_input && !opts.publish {
            return Ok(None);
        }
        let name = opts.name.clone().unwrap_or_else(|| scenario.name.clone());
        net::live::check_name(&name).map_err(|e| anyhow::anyhow!("--live-name: {e}"))?;
        let listen = if opts.listen.is_empty() && opts.connect.is_empty() {
            vec![DEFAULT_LISTEN.to_string()]
        } else {
            opts.listen.clone()
        };
        let session = net::open(&net::NetOptions {
            listen,
            connect: opts.connect.clone(),
            ..Default::default()
        })
        .map_err(|e| anyhow::anyhow!("opening the live session: {e:#}"))?;
        let id = net::new_run_id().to_string();
        let mut me = Live {
            input_key: proto::keys::live_input(&name),
            state_key: proto::keys::live_state(&name),
            id,
            input: None,
            session,
        };
        if wants_input {
            let limit = scenario.steer_input().limit();
            let state = Arc::new(Mutex::new(InputState::default()));
            let (shared, id, key) = (Arc::clone(&state), me.id.clone(), me.input_key.clone());
            let sub = me
                .session
                .declare_subscriber(me.input_key.clone())
                .callback(move |sample| {
                    let bytes = sample.payload().to_bytes();
                    let verdict = net::live::decode_input(&bytes, &id, limit);
                    let mut s = shared.lock().unwrap_or_else(|p| p.into_inner());
                    match verdict {
                        Ok(v) => {
                            s.latest = Some((v, Instant::now()));
                            s.accepted += 1;
                        }
                        Err(why) => {
                            let n = s.rejected.entry(why).or_default();
                            *n += 1;
                            if *n == 1 {
                                eprintln!(
                                    "warning: live input on {key} rejected ({}), the last good value is kept; further ones are counted in summary.json",
                                    why.name()
                                );
                            }
                        }
                    }
                })
                .wait()
                .map_err(|e| anyhow::anyhow!("subscribing to {}: {e}", me.input_key))?;
            me.input = Some((state, sub));
        }
        if !quiet {
            println!(
                "live: run id {} on {}; state on {}{}",
                me.id,
                net::locators(&me.session).join(" "),
                me.state_key,
                if wants_input {
                    format!("; steering from {}", me.input_key)
                } else {
                    String::new()
                }
            );
        }
        Ok(Some(me))
    }

    /// The endpoints the live session listens on.
    pub fn locators(&self) -> Vec<String> {
        net::locators(&self.session)
    }

    /// The registration of the sink that publishes every row on the state key.
    pub fn state_entry(&self) -> SinkEntry {
        let (session, key, id) = (
            self.session.clone(),
            self.state_key.clone(),
            self.id.clone(),
        );
        SinkEntry::new("live state", move |ctx: &SinkContext, _| {
            let publisher = session
                .declare_publisher(key.clone())
                .wait()
                .map_err(|e| anyhow::anyhow!("declaring {key}: {e}"))?;
            Ok(Some(Box::new(StateSink {
                publisher,
                id,
                names: ctx.columns.names(),
                rows: 0,
            }) as Box<dyn Sink>))
        })
    }

    /// The steering source of a `live` law: the latest good input, else the safe value.
    pub fn steering(&self, scenario: &Scenario) -> Option<Box<dyn HeldSource>> {
        let (state, _) = self.input.as_ref()?;
        let Some(HeldSteering::Input { safe, timeout }) = &scenario.held else {
            return None;
        };
        Some(Box::new(LiveInput {
            state: Arc::clone(state),
            safe: *safe,
            timeout: Duration::from_secs_f64(*timeout),
            since: Instant::now(),
            key: self.input_key.clone(),
        }))
    }

    /// For summary.json at the end of the run: what the live keys carried.
    pub fn stats_source(&self) -> impl FnOnce() -> LiveStats {
        let input = self.input.as_ref().map(|(s, _)| Arc::clone(s));
        let (run_id, input_key, state_key) = (
            self.id.clone(),
            self.input_key.clone(),
            self.state_key.clone(),
        );
        move || {
            let mut v = LiveStats {
                run_id,
                input_key,
                state_key,
                ..Default::default()
            };
            if let Some(state) = input {
                let s = state.lock().unwrap_or_else(|p| p.into_inner());
                v.accepted = Some(s.accepted);
                v.rejected = Some(
                    Rejected::ALL
                        .iter()
                        .map(|r| {
                            (
                                r.name().to_string(),
                                s.rejected.get(r).copied().unwrap_or(0),
                            )
                        })
                        .collect(),
                );
                v.fallbacks = Some(s.fallbacks);
                v.safe_steps = Some(s.safe_steps);
            }
            v
        }
    }
}

/// Publishes every output row on the state key (a sink: it sees what the CSV sees).
pub struct StateSink {
    publisher: zenoh::pubsub::Publisher<'static>,
    id: String,
    names: Vec<String>,
    rows: u64,
}

impl Sink for StateSink {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        let bytes = net::live::encode_state(&self.id, self.rows, &self.names, row.values());
        self.rows += 1;
        // A client that is not there neither stops nor slows the run.
        let _ = self.publisher.put(bytes).wait();
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}

/// The live input as the source of the held steering value: the latest good value,
/// else the safe one once none came for the timeout.
struct LiveInput {
    state: Arc<Mutex<InputState>>,
    safe: f64,
    timeout: Duration,
    since: Instant,
    key: String,
}

impl HeldSource for LiveInput {
    fn value(&mut self, t: f64) -> f64 {
        let LiveInput {
            state,
            safe,
            timeout,
            since,
            key,
        } = self;
        let now = Instant::now();
        let mut s = state.lock().unwrap_or_else(|p| p.into_inner());
        let heard = s.latest.map_or(*since, |(_, at)| at);
        match s.latest {
            Some((v, at)) if now.duration_since(at) <= *timeout => {
                if s.on_safe {
                    s.on_safe = false;
                    eprintln!("live input on {key} is back at t = {t} s: {v} rad");
                }
                v
            }
            _ => {
                let silent = now.duration_since(heard);
                if silent > *timeout {
                    if !s.on_safe {
                        s.on_safe = true;
                        s.fallbacks += 1;
                        eprintln!(
                            "warning: no good live input on {key} for {:.2} s (timeout {:.2} s) at t = {t} s: steering at the safe value {safe} rad",
                            silent.as_secs_f64(),
                            timeout.as_secs_f64()
                        );
                    }
                    s.safe_steps += 1;
                }
                *safe
            }
        }
    }
}
