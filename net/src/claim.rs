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

    fn mac(
        &self,
        side: &[u8],
        run: RunId,
        node: u64,
        index: u32,
        nonces: &[&[u8; 16]],
    ) -> Hmac<Sha256> {
        let mut m = Hmac::<Sha256>::new_from_slice(&self.0).expect("HMAC takes any key length");
        m.update(b"agritrain claim v1\0");
        m.update(side);
        m.update(&run.0.to_le_bytes());
        m.update(&node.to_le_bytes());
        m.update(&index.to_le_bytes());
        for n in nonces {
            m.update(&n[..]);
        }
        m
    }

    /// The node's proof in `Claimed`: over the coordinator's nonce and its own.
    pub fn node_proof(
        &self,
        run: RunId,
        node: u64,
        index: u32,
        theirs: &[u8; 16],
        mine: &[u8; 16],
    ) -> [u8; 32] {
        self.mac(b"node", run, node, index, &[theirs, mine])
            .finalize()
            .into_bytes()
            .into()
    }

    /// The coordinator's proof in `Configure`: over the node's nonce.
    pub fn coordinator_proof(
        &self,
        run: RunId,
        node: u64,
        index: u32,
        node_nonce: &[u8; 16],
    ) -> [u8; 32] {
        self.mac(b"coordinator", run, node, index, &[node_nonce])
            .finalize()
            .into_bytes()
            .into()
    }

    /// Check a node's proof (in constant time).
    pub fn check_node(
        &self,
        run: RunId,
        node: u64,
        index: u32,
        theirs: &[u8; 16],
        mine: &[u8; 16],
        proof: &[u8; 32],
    ) -> bool {
        self.mac(b"node", run, node, index, &[theirs, mine])
            .verify_slice(proof)
            .is_ok()
    }

    /// Check a coordinator's proof (in constant time).
    pub fn check_coordinator(
        &self,
        run: RunId,
        node: u64,
        index: u32,
        node_nonce: &[u8; 16],
        proof: &[u8; 32],
    ) -> bool {
        self.mac(b"coordinator", run, node, index, &[node_nonce])
            .verify_slice(proof)
            .is_ok()
    }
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
        let p = t.node_proof(RunId(5), 7, 1, &a, &b);
        assert!(t.check_node(RunId(5), 7, 1, &a, &b, &p));
        assert!(!other.check_node(RunId(5), 7, 1, &a, &b, &p));
        assert!(!t.check_node(RunId(6), 7, 1, &a, &b, &p));
        assert!(!t.check_node(RunId(5), 8, 1, &a, &b, &p));
        assert!(!t.check_node(RunId(5), 7, 2, &a, &b, &p));
        assert!(!t.check_node(RunId(5), 7, 1, &b, &a, &p));
        let c = t.coordinator_proof(RunId(5), 7, 1, &b);
        assert!(t.check_coordinator(RunId(5), 7, 1, &b, &c));
        assert!(!t.check_coordinator(RunId(5), 7, 1, &a, &c));
        // The two sides' proofs differ even over the same inputs.
        assert_ne!(c, t.node_proof(RunId(5), 7, 1, &b, &[0; 16]));
        assert_eq!(RunToken::from_hex(&t.to_hex()).unwrap(), t);
        assert!(RunToken::from_hex("abc").is_err());
        assert!(RunToken::from_hex(&"g".repeat(64)).is_err());
    }
}
