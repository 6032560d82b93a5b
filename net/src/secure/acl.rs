//! The access-control table of a run: who may put, subscribe, declare liveliness tokens
//! and watch them on which keys, and towards whom. Everything else is denied. Every
//! participant carries the same table; zenoh applies it to each link by the common name
//! of the peer's certificate, on ingress (what that peer may send here) and on egress
//! (what may be sent to that peer).

use super::Who;
use proto::{keys, Keys};
use serde_json::{json, Value};

/// A kind of zenoh message the access control filters (as zenoh's config names them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Message {
    Put,
    DeclareSubscriber,
    LivelinessToken,
    DeclareLivelinessSubscriber,
    LivelinessQuery,
}

impl Message {
    pub fn name(self) -> &'static str {
        match self {
            Message::Put => "put",
            Message::DeclareSubscriber => "declare_subscriber",
            Message::LivelinessToken => "liveliness_token",
            Message::DeclareLivelinessSubscriber => "declare_liveliness_subscriber",
            Message::LivelinessQuery => "liveliness_query",
        }
    }
}

/// One permission: `by` may send `message` on keys matching `key` to each of `to`. (A
/// subscriber's or liveliness subscriber's declaration goes to those who publish or hold
/// tokens; a put or token to those who subscribe.)
#[derive(Clone, Debug)]
pub struct Grant {
    pub by: Who,
    pub to: Vec<Who>,
    pub message: Message,
    pub key: String,
}

/// The whole table for a train of `units` units: one row per message a participant
/// sends or declaration it makes (docs/protocol.md). A new key of the protocol is one
/// more row here.
pub fn grants(units: u32) -> Vec<Grant> {
    use Message::*;
    let run = Keys::every_run();
    let nodes: Vec<Who> = (0..units).map(Who::Unit).collect();
    let c = vec![Who::Coordinator];
    let g = |by: Who, to: &[Who], message: Message, key: String| Grant {
        by,
        to: to.to_vec(),
        message,
        key,
    };
    let mut t = vec![
        g(Who::Coordinator, &nodes, Put, run.control()),
        g(Who::Coordinator, &nodes, DeclareSubscriber, run.up_all()),
        // Is a node whose token vanished really gone? (net::still_alive)
        g(Who::Coordinator, &nodes, LivelinessQuery, run.alive_all()),
        g(
            Who::Coordinator,
            &nodes,
            LivelinessToken,
            run.coordinator_alive(),
        ),
        g(
            Who::Coordinator,
            &nodes,
            DeclareLivelinessSubscriber,
            run.alive_all(),
        ),
        g(
            Who::Coordinator,
            &nodes,
            DeclareLivelinessSubscriber,
            keys::lobby_all(),
        ),
    ];
    for i in 0..units {
        let me = Who::Unit(i);
        t.extend([
            // The lobby: each certificate under its own unit's seat only.
            g(Who::Coordinator, &[me], Put, keys::configure_of(i)),
            g(me, &c, DeclareSubscriber, keys::configure_of(i)),
            g(me, &c, LivelinessToken, keys::lobby_of(i)),
            g(me, &c, Put, run.up(i)),
            g(me, &c, DeclareSubscriber, run.control()),
            g(me, &c, LivelinessToken, run.alive(i)),
            g(me, &c, DeclareLivelinessSubscriber, run.coordinator_alive()),
            g(me, &c, LivelinessQuery, run.coordinator_alive()),
        ]);
        if i > 0 {
            let ahead = [Who::Unit(i - 1)];
            t.push(g(me, &ahead, Put, run.backward(i)));
            t.push(g(me, &ahead, DeclareSubscriber, run.forward(i)));
        }
        if i + 1 < units {
            let behind = [Who::Unit(i + 1)];
            t.push(g(me, &behind, Put, run.forward(i + 1)));
            t.push(g(me, &behind, DeclareSubscriber, run.backward(i + 1)));
        }
    }
    t
}

/// The `access_control` section of a zenoh config for [`grants`]: default deny; per
/// grant an ingress rule for its sender and an egress rule for its receivers.
pub fn access_control(units: u32) -> Value {
    let everyone = std::iter::once(Who::Coordinator).chain((0..units).map(Who::Unit));
    let subjects: Vec<Value> = everyone
        .map(|w| json!({ "id": w.folder(), "cert_common_names": [w.common_name()] }))
        .collect();
    let mut rules = Vec::new();
    let mut policies = Vec::new();
    for (n, grant) in grants(units).iter().enumerate() {
        for (flow, subjects) in [("ingress", vec![grant.by]), ("egress", grant.to.clone())] {
            let id = format!("{n}-{}-{}-{flow}", grant.by.folder(), grant.message.name());
            rules.push(json!({
                "id": id,
                "key_exprs": [grant.key],
                "messages": [grant.message.name()],
                "flows": [flow],
                "permission": "allow",
            }));
            let subjects: Vec<String> = subjects.iter().map(|w| w.folder()).collect();
            policies.push(json!({ "rules": [id], "subjects": subjects }));
        }
    }
    json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    })
}
