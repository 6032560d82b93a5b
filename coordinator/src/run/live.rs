//! Live input and state (docs/protocol.md, "Live input and state"): a session of its
//! own on which a run takes its steering from `agritrain/run/<name>/input/steering`
//! (law `live`) and publishes every output row on `agritrain/run/<name>/state`, in
//! the JSON payloads of [`net::live`], for any zenoh client.

use crate::scenario::{HeldSteering, Scenario};
use crate::sinks::{Columns, Row, Sink};
use net::live::Rejected;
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
            input_key: net::live::input_key(&name),
            state_key: net::live::state_key(&name),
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

    /// The sink that publishes every row on the state key.
    pub fn state_sink(&self, columns: &Arc<Columns>) -> anyhow::Result<StateSink> {
        let publisher = self
            .session
            .declare_publisher(self.state_key.clone())
            .wait()
            .map_err(|e| anyhow::anyhow!("declaring {}: {e}", self.state_key))?;
        Ok(StateSink {
            publisher,
            id: self.id.clone(),
            names: columns.names(),
            rows: 0,
        })
    }

    /// For summary.json: what the live input brought.
    pub fn summary(&self) -> serde_json::Value {
        let mut v = serde_json::json!({
            "run_id": self.id,
            "input_key": self.input_key,
            "state_key": self.state_key,
        });
        if let Some((state, _)) = &self.input {
            let s = state.lock().unwrap_or_else(|p| p.into_inner());
            let rejected: BTreeMap<&str, u64> = Rejected::ALL
                .iter()
                .map(|r| (r.name(), s.rejected.get(r).copied().unwrap_or(0)))
                .collect();
            v["accepted"] = s.accepted.into();
            v["rejected"] = serde_json::json!(rejected);
            v["fallbacks"] = s.fallbacks.into();
            v["safe_steps"] = s.safe_steps.into();
        }
        v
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

/// Where the held steering value comes from at each step boundary.
pub enum Steerer {
    /// A held table replaying a live run.
    Table(HeldSteering),
    /// The live input: the latest good value, else the safe one after the timeout.
    Input {
        state: Arc<Mutex<InputState>>,
        safe: f64,
        timeout: Duration,
        since: Instant,
        key: String,
    },
}

impl Steerer {
    /// The source of a scenario's held steering, if it has one; a live law needs the
    /// live session.
    pub fn of(scenario: &Scenario, live: Option<&Live>) -> anyhow::Result<Option<Steerer>> {
        Ok(match &scenario.held {
            None => None,
            Some(h @ HeldSteering::Table { .. }) => Some(Steerer::Table(h.clone())),
            Some(HeldSteering::Input { safe, timeout }) => {
                let live = live.and_then(|l| Some((l, l.input.as_ref()?)));
                let Some((live, (state, _))) = live else {
                    anyhow::bail!("steering law `live` takes its input on the live session, which a sweep has not (a held table, law = \"table\" with hold = true, can replay a live run)")
                };
                Some(Steerer::Input {
                    state: Arc::clone(state),
                    safe: *safe,
                    timeout: Duration::from_secs_f64(*timeout),
                    since: Instant::now(),
                    key: live.input_key.clone(),
                })
            }
        })
    }

    /// The value in force from step boundary t on.
    pub fn value(&mut self, t: f64) -> f64 {
        match self {
            Steerer::Table(h) => h.table_value(t).unwrap_or(0.0),
            Steerer::Input {
                state,
                safe,
                timeout,
                since,
                key,
            } => {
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
    }
}
