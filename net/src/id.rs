//! Ids of nodes and runs: random enough that two on one network never meet.

use proto::RunId;

/// A random id from the OS's generator (or, if it fails, from the clock and the process
/// id through splitmix64).
pub fn random_id() -> u64 {
    let mut b = [0; 8];
    if getrandom::fill(&mut b).is_ok() {
        return u64::from_le_bytes(b);
    }
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    let mut x = nanos ^ (u64::from(std::process::id()) << 32) ^ 0x9e37_79b9_7f4a_7c15;
    // splitmix64 finaliser
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// A fresh run id.
pub fn new_run_id() -> RunId {
    RunId(random_id())
}

/// The longest wait any option or message may ask for: 30 days.
pub const MAX_WAIT: std::time::Duration = std::time::Duration::from_secs(30 * 24 * 3600);

/// The instant `after` from now, with `after` capped at [`MAX_WAIT`] (a value off the
/// wire or the command line can never overflow the clock).
pub fn deadline(after: std::time::Duration) -> std::time::Instant {
    std::time::Instant::now() + after.min(MAX_WAIT)
}
