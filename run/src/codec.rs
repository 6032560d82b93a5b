//! The one encoding of checkpoints and of their sinks' parts: bincode 2 with fixed-size
//! integers (floats as their 8 bytes), and a bound on what any length read may claim, so
//! that a forged length is an error, never an allocation.

use std::io::Write;

/// The most any one checkpoint may hold [bytes]: far above any run within the limits.
pub const MAX_BYTES: usize = 1 << 30;

/// The encoding's configuration.
pub fn config() -> impl bincode::config::Config {
    bincode::config::standard()
        .with_fixed_int_encoding()
        .with_limit::<MAX_BYTES>()
}

/// `value` encoded into `out` (a sink's part of a checkpoint, for `Sink::save`).
pub fn encode_part<T: serde::Serialize>(value: &T, out: &mut dyn Write) -> anyhow::Result<()> {
    let mut out = out;
    bincode::serde::encode_into_std_write(value, &mut out, config())?;
    Ok(())
}

/// A part written by [`encode_part`], read back whole (an error if anything is left).
pub fn decode_part<T: serde::de::DeserializeOwned>(part: &[u8], what: &str) -> anyhow::Result<T> {
    let (v, used): (T, usize) = bincode::serde::decode_from_slice(part, config())
        .map_err(|e| anyhow::anyhow!("the checkpoint's part for {what} is damaged: {e}"))?;
    anyhow::ensure!(
        used == part.len(),
        "the checkpoint's part for {what} has {} bytes more than it holds",
        part.len() - used
    );
    Ok(v)
}

/// Counts what is written through it (a part's length before its bytes).
#[derive(Default)]
pub struct Counter(pub u64);

impl Write for Counter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0 += buf.len() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}
