//! Key expressions. Everything of a run lives under `agritrain/run/<run id>/`, so two
//! runs on one network never mix; free nodes wait in `agritrain/lobby/`.

use crate::message::{Role, RunId};

/// Root of every key.
pub const ROOT: &str = "agritrain";

/// Liveliness token of a free node: `agritrain/lobby/<role>/<node id>`.
pub fn lobby_token(role: Role, node: u64) -> String {
    format!("{ROOT}/lobby/{}/{node:016x}", role.as_str())
}

/// Every free node's token.
pub fn lobby_all() -> String {
    format!("{ROOT}/lobby/*/*")
}

/// Where a free node receives its configuration.
pub fn configure(role: Role, node: u64) -> String {
    format!("{}/configure", lobby_token(role, node))
}

/// Every free node's configure key (the pattern access control grants on).
pub fn configure_all() -> String {
    format!("{}/configure", lobby_all())
}

/// Parse a lobby token key into the node's role and id.
pub fn parse_lobby_token(key: &str) -> Option<(Role, u64)> {
    let rest = key.strip_prefix(&format!("{ROOT}/lobby/"))?;
    let (role, id) = rest.split_once('/')?;
    Some((Role::parse(role)?, u64::from_str_radix(id, 16).ok()?))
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
        assert_eq!(
            parse_lobby_token(&lobby_token(Role::Seeder, 77)),
            Some((Role::Seeder, 77))
        );
        assert_eq!(parse_lobby_token("agritrain/lobby/plough/01"), None);
        assert_eq!(Keys::every_run().up(1), "agritrain/run/*/node/1/up");
        assert_eq!(configure_all(), "agritrain/lobby/*/*/configure");
    }
}
