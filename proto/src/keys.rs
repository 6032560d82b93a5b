//! Key expressions. Everything of a run lives under `agritrain/run/<run id>/`, so two
//! runs on one network never mix; free nodes wait in `agritrain/lobby/`.

use crate::message::{Role, RunId};

/// Root of every key.
pub const ROOT: &str = "agritrain";

/// Which units a free node may serve, as its lobby key says: any (an open run), or only
/// unit `i`: a `--secure` node, whose certificate the access control lets declare and
/// listen in the lobby under its own unit's chunk only, so that no certificate can take
/// another unit's place.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Seat {
    Any,
    Unit(u32),
}

impl Seat {
    /// The seat of a node that may serve only `unit`, if given.
    pub fn of(unit: Option<u32>) -> Seat {
        unit.map_or(Seat::Any, Seat::Unit)
    }

    /// Whether a node in this seat may serve unit `i`.
    pub fn fits(self, i: u32) -> bool {
        match self {
            Seat::Any => true,
            Seat::Unit(u) => u == i,
        }
    }

    fn chunk(self) -> String {
        match self {
            Seat::Any => "any".into(),
            Seat::Unit(i) => i.to_string(),
        }
    }

    fn parse(chunk: &str) -> Option<Seat> {
        match chunk {
            "any" => Some(Seat::Any),
            c if c == "0" || (!c.starts_with('0') && c.len() <= 10) => {
                c.parse().ok().map(Seat::Unit)
            }
            _ => None,
        }
    }
}

/// Liveliness token of a free node: `agritrain/lobby/<seat>/<role>/<node id>`, the seat
/// `any` or the one unit it may serve.
pub fn lobby_token(seat: Seat, role: Role, node: u64) -> String {
    format!(
        "{ROOT}/lobby/{}/{}/{node:016x}",
        seat.chunk(),
        role.as_str()
    )
}

/// Every free node's token.
pub fn lobby_all() -> String {
    format!("{ROOT}/lobby/*/*/*")
}

/// The tokens of the free nodes that may serve unit `i` only (the pattern access control
/// grants that unit's certificate).
pub fn lobby_of(i: u32) -> String {
    format!("{ROOT}/lobby/{i}/*/*")
}

/// Where a free node receives its claim and configuration.
pub fn configure(seat: Seat, role: Role, node: u64) -> String {
    format!("{}/configure", lobby_token(seat, role, node))
}

/// Every free node's configure key.
pub fn configure_all() -> String {
    format!("{}/configure", lobby_all())
}

/// The configure keys of the nodes that may serve unit `i` only.
pub fn configure_of(i: u32) -> String {
    format!("{}/configure", lobby_of(i))
}

/// The key a live run named `name` takes its steering from (docs/protocol.md, "Live
/// input and state"): JSON, apart from the lockstep's envelopes.
pub fn live_input(name: &str) -> String {
    format!("{ROOT}/run/{name}/input/steering")
}

/// The key every output row of the live run named `name` is published on.
pub fn live_state(name: &str) -> String {
    format!("{ROOT}/run/{name}/state")
}

/// Parse a lobby token key into the node's seat, role and id.
pub fn parse_lobby_token(key: &str) -> Option<(Seat, Role, u64)> {
    let rest = key.strip_prefix(&format!("{ROOT}/lobby/"))?;
    let (seat, rest) = rest.split_once('/')?;
    let (role, id) = rest.split_once('/')?;
    let id = (id.len() == 16).then(|| u64::from_str_radix(id, 16).ok())??;
    Some((Seat::parse(seat)?, Role::parse(role)?, id))
}

/// The keys of one run.
#[derive(Clone, Debug)]
pub struct Keys {
    base: String,
}

impl Keys {
    pub fn new(run: RunId) -> Self {
        Self {
            base: format!("{ROOT}/run/{run}"),
        }
    }

    /// The keys of every run: each method gives the pattern with `*` for the run id
    /// (what access control grants on, the same for every run of a set of certificates).
    pub fn every_run() -> Self {
        Self {
            base: format!("{ROOT}/run/*"),
        }
    }

    /// Coordinator → every node: Step, Observe, Commit, Stop.
    pub fn control(&self) -> String {
        format!("{}/control", self.base)
    }

    /// Node → coordinator: Ready, Done, Sample, Failed.
    pub fn up(&self, index: u32) -> String {
        format!("{}/node/{index}/up", self.base)
    }

    pub fn up_all(&self) -> String {
        format!("{}/node/*/up", self.base)
    }

    /// Unit `index - 1` → unit `index`: forward passes across unit index's front hitch.
    pub fn forward(&self, index: u32) -> String {
        format!("{}/hitch/{index}/forward", self.base)
    }

    /// Unit `index` → unit `index - 1`: backward passes across unit index's front hitch.
    pub fn backward(&self, index: u32) -> String {
        format!("{}/hitch/{index}/backward", self.base)
    }

    /// Liveliness token of a configured node.
    pub fn alive(&self, index: u32) -> String {
        format!("{}/alive/node/{index}", self.base)
    }

    pub fn alive_all(&self) -> String {
        format!("{}/alive/node/*", self.base)
    }

    /// Liveliness token of the coordinator.
    pub fn coordinator_alive(&self) -> String {
        format!("{}/alive/coordinator", self.base)
    }

    /// The unit index of a node's alive or up key.
    pub fn index_of(&self, key: &str) -> Option<u32> {
        let rest = key.strip_prefix(&self.base)?;
        let rest = rest
            .strip_prefix("/alive/node/")
            .or_else(|| rest.strip_prefix("/node/"))?;
        rest.split('/').next()?.parse().ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip() {
        let k = Keys::new(RunId(0xab));
        assert_eq!(k.control(), "agritrain/run/00000000000000ab/control");
        assert_eq!(k.index_of(&k.alive(3)), Some(3));
        assert_eq!(k.index_of(&k.up(2)), Some(2));
        assert_eq!(k.index_of("agritrain/run/ffff/alive/node/1"), None);
        for seat in [
            Seat::Any,
            Seat::Unit(0),
            Seat::Unit(12),
            Seat::Unit(u32::MAX),
        ] {
            assert_eq!(
                parse_lobby_token(&lobby_token(seat, Role::Seeder, 77)),
                Some((seat, Role::Seeder, 77))
            );
        }
        assert_eq!(
            lobby_token(Seat::Unit(2), Role::Hopper, 1),
            "agritrain/lobby/2/hopper/0000000000000001"
        );
        for bad in [
            "agritrain/lobby/any/plough/0000000000000001",
            "agritrain/lobby/any/hopper/01",
            "agritrain/lobby/02/hopper/0000000000000001",
            "agritrain/lobby/x/hopper/0000000000000001",
            "agritrain/lobby/hopper/0000000000000001",
        ] {
            assert_eq!(parse_lobby_token(bad), None, "{bad}");
        }
        assert!(Seat::Any.fits(5) && Seat::Unit(5).fits(5) && !Seat::Unit(3).fits(0));
        assert_eq!(Keys::every_run().up(1), "agritrain/run/*/node/1/up");
        assert_eq!(configure_all(), "agritrain/lobby/*/*/*/configure");
        assert_eq!(configure_of(3), "agritrain/lobby/3/*/*/configure");
    }
}
