//! How a run went, as `summary.json` says under `run`: typed, so that nothing is read
//! back by a string key.

use crate::checkpoint::Restart;
use dynamics::Method;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The run's statistics.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunStats {
    pub scenario: String,
    pub integrator: Option<Method>,
    /// The schedule's step [s].
    pub step: f64,
    /// How the units are coupled in time: `exact`, or `macro, H = … s, load …`.
    #[serde(default)]
    pub coupling: String,
    pub wall_seconds: f64,
    pub real_time_factor: f64,
    pub completed: bool,
    /// The error that stopped it, if it did not complete.
    pub stopped_by: Option<String>,
    /// What the network dropped (a distributed run only).
    pub dropped_messages: Option<Dropped>,
    pub restarts: Vec<Restart>,
    pub resumes: u32,
    /// A paced run only (`--pace`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pace: Option<PaceStats>,
    /// A run with live keys only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub live: Option<LiveStats>,
    /// A run on other ground than flat only: the SHA-256 of the ground's canonical bytes
    /// (its kind and every parameter's bits, a grid's samples included), in hex, which
    /// names the surface a result was computed on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground_sha256: Option<String>,
}

/// Messages dropped, by kind: the coordinator's, and each node's by unit name.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Dropped {
    pub coordinator: BTreeMap<String, u64>,
    pub nodes: BTreeMap<String, BTreeMap<String, u64>>,
}

/// How a paced run kept its pace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaceStats {
    /// Simulated time per wall time.
    pub factor: f64,
    /// The worst lateness at a step boundary [s].
    pub max_lateness_seconds: f64,
    /// Step boundaries more than one step late, of all.
    pub late_steps: u64,
    pub steps: u64,
    pub kept_pace: bool,
}

/// What a run's live keys carried.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LiveStats {
    pub run_id: String,
    pub input_key: String,
    pub state_key: String,
    /// Input values taken, and those dropped by reason (a live steering law only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accepted: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rejected: Option<BTreeMap<String, u64>>,
    /// Times the safe value took over, and step boundaries held at it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fallbacks: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safe_steps: Option<u64>,
}
