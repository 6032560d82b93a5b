//! Counting what a participant drops, by kind. The kinds are a fixed set, so the counts
//! and the warnings stay bounded whatever arrives: the first drop of a kind is warned
//! about at once, later ones at most once per [`WARN_EVERY`] with their count.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// Why a message (or liveliness change) was dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum DropKind {
    /// Not an agritrain message at all.
    Foreign,
    /// Another protocol version.
    Version,
    /// Right header, bytes that do not decode.
    Malformed,
    /// A message of another run.
    OtherRun,
    /// The envelope's sender is not the one that publishes on that key.
    Sender,
    /// An identical copy of a message already taken or held.
    Duplicate,
    /// Older than the receiver's place in the sender's stream.
    Stale,
    /// Not the message expected next from that sender (far ahead, or out of place).
    Unexpected,
    /// A liveliness change that does not concern this run's participants.
    Liveliness,
}

impl DropKind {
    pub const ALL: [DropKind; 9] = [
        DropKind::Foreign,
        DropKind::Version,
        DropKind::Malformed,
        DropKind::OtherRun,
        DropKind::Sender,
        DropKind::Duplicate,
        DropKind::Stale,
        DropKind::Unexpected,
        DropKind::Liveliness,
    ];

    /// Name in summaries and warnings.
    pub fn as_str(self) -> &'static str {
        match self {
            DropKind::Foreign => "foreign",
            DropKind::Version => "other-version",
            DropKind::Malformed => "malformed",
            DropKind::OtherRun => "other-run",
            DropKind::Sender => "wrong-sender",
            DropKind::Duplicate => "duplicate",
            DropKind::Stale => "stale",
            DropKind::Unexpected => "unexpected",
            DropKind::Liveliness => "liveliness",
        }
    }
}

/// Shortest interval between two warnings of one kind.
pub const WARN_EVERY: Duration = Duration::from_secs(5);

/// Counts of dropped messages by kind, with rate-limited warnings on stderr.
#[derive(Debug)]
pub struct Drops {
    counts: [u64; DropKind::ALL.len()],
    /// When each kind was last warned about, and how many were dropped since.
    warned: [Option<(Instant, u64)>; DropKind::ALL.len()],
    /// Who is counting, for the warnings.
    pub owner: String,
    /// Print warnings (off in tests that count only).
    pub verbose: bool,
    /// Warnings issued so far.
    warnings: u64,
}

impl Drops {
    pub fn new(owner: &str) -> Self {
        Self {
            counts: [0; DropKind::ALL.len()],
            warned: [None; DropKind::ALL.len()],
            owner: owner.to_string(),
            verbose: true,
            warnings: 0,
        }
    }

    /// Count a drop of `kind` on `key`; `detail` says what it was. Warns if a warning
    /// of that kind is due.
    pub fn drop(&mut self, kind: DropKind, key: &str, detail: &str) {
        let k = kind as usize;
        self.counts[k] += 1;
        let now = Instant::now();
        let line = match &mut self.warned[k] {
            None => {
                self.warned[k] = Some((now, 0));
                format!(
                    "warning: {}: dropped a message on {key} ({}): {detail}; more of this kind are counted",
                    self.owner,
                    kind.as_str()
                )
            }
            Some((at, since)) if now.duration_since(*at) >= WARN_EVERY => {
                let line = format!(
                    "warning: {}: dropped {} more {} messages in {:.0} s, the last on {key}: {detail}",
                    self.owner,
                    *since + 1,
                    kind.as_str(),
                    now.duration_since(*at).as_secs_f64()
                );
                *at = now;
                *since = 0;
                line
            }
            Some((_, since)) => {
                *since += 1;
                return;
            }
        };
        self.warnings += 1;
        if self.verbose {
            eprintln!("{line}");
        }
    }

    /// Warnings issued so far.
    pub fn warnings(&self) -> u64 {
        self.warnings
    }

    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    pub fn count(&self, kind: DropKind) -> u64 {
        self.counts[kind as usize]
    }

    /// The non-zero counts by kind name.
    pub fn counts(&self) -> BTreeMap<String, u64> {
        DropKind::ALL
            .into_iter()
            .filter(|&k| self.count(k) > 0)
            .map(|k| (k.as_str().to_string(), self.count(k)))
            .collect()
    }

    /// The closing line for stderr, if anything was dropped.
    pub fn closing_line(&self) -> Option<String> {
        (self.total() > 0).then(|| {
            let parts: Vec<String> = self
                .counts()
                .iter()
                .map(|(k, n)| format!("{n} {k}"))
                .collect();
            format!(
                "{}: dropped {} messages in all: {}",
                self.owner,
                self.total(),
                parts.join(", ")
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warnings_are_bounded_per_kind() {
        let mut d = Drops::new("test");
        d.verbose = false;
        for i in 0..100_000 {
            let kind = if i % 2 == 0 {
                DropKind::OtherRun
            } else {
                DropKind::Duplicate
            };
            d.drop(kind, "k", &format!("run {i:x}"));
        }
        // One warning per kind at once; the rest within 5 s are counted silently.
        assert_eq!(d.warnings(), 2);
        assert_eq!(d.total(), 100_000);
        assert_eq!(d.count(DropKind::Duplicate), 50_000);
        let line = d.closing_line().unwrap();
        assert!(
            line.contains("50000 other-run") && line.contains("50000 duplicate"),
            "{line}"
        );
        assert_eq!(Drops::new("x").closing_line(), None);
    }
}
