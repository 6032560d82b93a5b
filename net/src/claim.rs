//! The claim step's proofs (docs/protocol.md, "Claim"): a node serves one coordinator,
//! and each side shows the other that it holds the run token, with HMAC-SHA256 over
//! the run, the node, the unit and both sides' fresh nonces. The token never travels.

use hmac::{Hmac, Mac};
use proto::RunId;
use sha2::Sha256;
use std::path::Path;

/// The secret that the coordinator and its nodes share: given to spawned nodes in
/// [`TOKEN_ENV`], read from a file, or carried by a `--secure` identity.
#[derive(Clone, PartialEq, Eq)]
pub struct RunToken([u8; 32]);

/// Environment variable through which a coordinator hands its token to the nodes it
/// spawns (the environment of a process is readable only by its user and root).
pub const TOKEN_ENV: &str = "AGRITRAIN_RUN_TOKEN";

impl std::fmt::Debug for RunToken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RunToken(..)")
    }
}

impl RunToken {
    /// No token: the claim still confirms the assignment both ways, but anyone can
    /// answer it (the insecure default, docs/security.md).
    pub fn none() -> Self {
        Self([0; 32])
    }

    pub fn is_none(&self) -> bool {
        self.0 == [0; 32]
    }

    /// A fresh random token.
    pub fn random() -> anyhow::Result<Self> {
        let mut t = [0; 32];
        getrandom::fill(&mut t).map_err(|e| anyhow::anyhow!("no randomness: {e}"))?;
        Ok(Self(t))
    }

    pub fn from_bytes(bytes: [u8; 32]) -> Self {
        Self(bytes)
    }

    /// 64 hex digits.
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Parse 64 hex digits (surrounding whitespace allowed).
    pub fn from_hex(text: &str) -> anyhow::Result<Self> {
        let t = text.trim();
        anyhow::ensure!(
            t.len() == 64 && t.bytes().all(|c| c.is_ascii_hexdigit()),
            "a run token is 64 hex digits"
        );
        let mut out = [0; 32];
        for (i, o) in out.iter_mut().enumerate() {
            *o = u8::from_str_radix(&t[2 * i..2 * i + 2], 16)?;
        }
        Ok(Self(out))
    }

    /// Read a token file (64 hex digits).
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let meta = std::fs::metadata(path)
            .map_err(|e| anyhow::anyhow!("run token {}: {e}", path.display()))?;
        anyhow::ensure!(
            meta.is_file() && meta.len() <= 1024,
            "run token {}: not a small regular file",
            path.display()
        );
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("run token {}: {e}", path.display()))?;
        Self::from_hex(&text).map_err(|e| anyhow::anyhow!("run token {}: {e}", path.display()))
    }

    /// The token of spawned nodes, from [`TOKEN_ENV`], if set.
    pub fn from_env() -> anyhow::Result<Option<Self>> {
        match std::env::var(TOKEN_ENV) {
            Ok(v) => Self::from_hex(&v)
                .map(Some)
                .map_err(|e| anyhow::anyhow!("{TOKEN_ENV}: {e}")),
            Err(_) => Ok(None),
        }
    }

    fn mac(&self, side: Side, claim: &Claim, nonces: &[&[u8; 16]]) -> Hmac<Sha256> {
        let mut m = Hmac::<Sha256>::new_from_slice(&self.0).expect("HMAC takes any key length");
        m.update(b"agritrain claim v1\0");
        m.update(match side {
            Side::Node => b"node".as_slice(),
            Side::Coordinator => b"coordinator".as_slice(),
        });
        m.update(&claim.run.0.to_le_bytes());
        m.update(&claim.node.to_le_bytes());
        m.update(&claim.index.to_le_bytes());
        for n in nonces {
            m.update(&n[..]);
        }
        m
    }

    /// `side`'s proof for `claim` over `nonces`: the node's over the coordinator's nonce
    /// and its own, the coordinator's over the node's.
    pub fn proof(&self, side: Side, claim: &Claim, nonces: &[&[u8; 16]]) -> [u8; 32] {
        self.mac(side, claim, nonces).finalize().into_bytes().into()
    }

    /// Check `side`'s proof (in constant time).
    pub fn check(&self, side: Side, claim: &Claim, nonces: &[&[u8; 16]], proof: &[u8; 32]) -> bool {
        self.mac(side, claim, nonces).verify_slice(proof).is_ok()
    }
}

/// Who proves: the two halves of a claim use different proofs over the same inputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Node,
    Coordinator,
}

/// What a claim is about: node `node` serving unit `index` of run `run`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Claim {
    pub run: RunId,
    pub node: u64,
    pub index: u32,
}

/// A fresh nonce.
pub fn nonce() -> anyhow::Result<[u8; 16]> {
    let mut n = [0; 16];
    getrandom::fill(&mut n).map_err(|e| anyhow::anyhow!("no randomness: {e}"))?;
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proofs_bind_token_run_node_unit_and_nonces() {
        let t = RunToken::random().unwrap();
        let other = RunToken::random().unwrap();
        let (a, b) = (nonce().unwrap(), nonce().unwrap());
        let claim = Claim {
            run: RunId(5),
            node: 7,
            index: 1,
        };
        let p = t.proof(Side::Node, &claim, &[&a, &b]);
        assert!(t.check(Side::Node, &claim, &[&a, &b], &p));
        assert!(!other.check(Side::Node, &claim, &[&a, &b], &p));
        for changed in [
            Claim {
                run: RunId(6),
                ..claim
            },
            Claim { node: 8, ..claim },
            Claim { index: 2, ..claim },
        ] {
            assert!(!t.check(Side::Node, &changed, &[&a, &b], &p));
        }
        assert!(!t.check(Side::Node, &claim, &[&b, &a], &p));
        // The two sides' proofs differ even over the same inputs.
        assert!(!t.check(Side::Coordinator, &claim, &[&a, &b], &p));
        let c = t.proof(Side::Coordinator, &claim, &[&b]);
        assert!(t.check(Side::Coordinator, &claim, &[&b], &c));
        assert!(!t.check(Side::Coordinator, &claim, &[&a], &c));
        assert_eq!(RunToken::from_hex(&t.to_hex()).unwrap(), t);
        assert!(RunToken::from_hex("abc").is_err());
        assert!(RunToken::from_hex(&"g".repeat(64)).is_err());
    }
}
