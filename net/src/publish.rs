//! Publishers for lockstep traffic, tuned for latency, and sending an envelope on one.

use proto::Envelope;
use std::time::Instant;
use zenoh::pubsub::Publisher;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::{Session, Wait};

/// A publisher for lockstep traffic: never dropped under congestion, not batched.
pub fn publisher(session: &Session, key: String) -> anyhow::Result<Publisher<'static>> {
    session
        .declare_publisher(key.clone())
        .congestion_control(CongestionControl::Block)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(|e| anyhow::anyhow!("declaring publisher {key}: {e}"))
}

/// Wait until a publisher has at least one matching subscriber.
pub fn wait_matching(publisher: &Publisher<'static>, deadline: Instant) -> anyhow::Result<bool> {
    let listener = publisher
        .matching_listener()
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    if publisher
        .matching_status()
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?
        .matching()
    {
        return Ok(true);
    }
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Ok(false);
        }
        match listener
            .recv_timeout(left)
            .map_err(|e| anyhow::anyhow!("{e}"))?
        {
            Some(s) if s.matching() => return Ok(true),
            Some(_) => {}
            None => return Ok(false),
        }
    }
}

/// Encode an envelope and publish it.
pub fn send(publisher: &Publisher<'static>, envelope: &Envelope) -> anyhow::Result<()> {
    publisher
        .put(proto::encode(envelope))
        .wait()
        .map_err(|e| anyhow::anyhow!("sending on {}: {e}", publisher.key_expr()))
}
