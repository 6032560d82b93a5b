//! `checkpoint.bin`: where a run can be continued from (docs/checkpoints.md). Written between steps, every `[run] checkpoint_every` accepted steps
//! and at a fault, atomically (a temporary file, synced, then renamed over the old
//! one). It holds everything the rest of the run depends on: the scenario as run, every
//! unit's committed state and rate, the planner's position, the summary's and the
//! figures' accumulators and the length of `timeseries.csv`, so that a run continued
//! from it writes the same bytes as one that never stopped.
//!
//! Layout: [`MAGIC`], the format version (u32, little endian), the SHA-256 of the rest,
//! then the [`Checkpoint`] in bincode (floats as their 8 bytes).

use crate::sinks::decimate::Decimated;
use crate::sinks::summary::SummaryState;
use anyhow::Context;
use dynamics::{MemberState, PlannerState};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The file's name in the run folder.
pub const FILE: &str = "checkpoint.bin";
/// The first bytes of every checkpoint.
pub const MAGIC: &[u8; 16] = b"agritrain-ckpt\n\0";
/// The layout's version: a checkpoint of another is refused, never guessed at.
pub const FORMAT: u32 = 1;
/// The program that writes (and may resume) checkpoints.
pub const PROGRAM: &str = concat!("agritrain ", env!("CARGO_PKG_VERSION"));
/// The largest checkpoint read: far above any run within the limits.
const MAX_BYTES: u64 = 1 << 30;

/// Everything a run needs to continue where it was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The program that wrote it ([`PROGRAM`]).
    pub program: String,
    /// The scenario file as run, and its name (from its `name` key or its file's).
    pub scenario: String,
    pub name: String,
    /// Where the schedule stands.
    pub planner: PlannerState,
    /// Every unit's committed state and rate, in train order.
    pub units: Vec<MemberState>,
    /// Rows written, and the length of `timeseries.csv` with them [bytes].
    pub rows: u64,
    /// The total energy of the first row, E(0) [J], which the energy balance is against.
    #[serde(with = "dynamics::exact")]
    pub e0: Option<f64>,
    pub csv_bytes: u64,
    /// The summary's and the figures' accumulators.
    pub summary: SummaryState,
    pub plots: Option<Decimated>,
    /// Times the run went back to a checkpoint after a node failed (`--restart-nodes`).
    pub restarts: Vec<Restart>,
    /// Times the run was continued by `coordinator resume`.
    pub resumes: u32,
}

/// A checkpoint made of borrowed parts, written without copying them: the same fields in
/// the same order, so its bytes are a [`Checkpoint`]'s (the accumulators of a long run
/// are tens of MB, which a copy and a buffer would triple).
#[derive(Serialize)]
pub struct CheckpointRef<'a> {
    pub program: &'a str,
    pub scenario: &'a str,
    pub name: &'a str,
    pub planner: &'a PlannerState,
    pub units: &'a [MemberState],
    pub rows: u64,
    #[serde(with = "dynamics::exact")]
    pub e0: Option<f64>,
    pub csv_bytes: u64,
    pub summary: &'a SummaryState,
    pub plots: Option<&'a Decimated>,
    pub restarts: &'a [Restart],
    pub resumes: u32,
}

impl<'a> From<&'a Checkpoint> for CheckpointRef<'a> {
    fn from(c: &'a Checkpoint) -> Self {
        CheckpointRef {
            program: &c.program,
            scenario: &c.scenario,
            name: &c.name,
            planner: &c.planner,
            units: &c.units,
            rows: c.rows,
            e0: c.e0,
            csv_bytes: c.csv_bytes,
            summary: &c.summary,
            plots: c.plots.as_ref(),
            restarts: &c.restarts,
            resumes: c.resumes,
        }
    }
}

/// Hashes what passes through it on the way to the file.
struct Hashing<W> {
    out: W,
    hash: Sha256,
}

impl<W: Write> Write for Hashing<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.out.write(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

impl CheckpointRef<'_> {
    /// Write it into the run folder atomically (a temporary file, synced, renamed), the
    /// body streamed through the hash, whose place in the header is filled in last.
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        use std::io::{Seek, SeekFrom};
        let path = Checkpoint::path(dir);
        let tmp = dir.join(format!("{FILE}.tmp"));
        let file =
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let mut out = std::io::BufWriter::new(file);
        out.write_all(MAGIC)?;
        out.write_all(&FORMAT.to_le_bytes())?;
        out.write_all(&[0; 32])?;
        let mut body = Hashing {
            out,
            hash: Sha256::new(),
        };
        bincode::serde::encode_into_std_write(self, &mut body, config())?;
        let digest = body.hash.finalize();
        let mut file = body.out.into_inner().map_err(|e| e.into_error())?;
        file.seek(SeekFrom::Start((MAGIC.len() + 4) as u64))?;
        file.write_all(&digest)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, &path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))?;
        Ok(())
    }
}

/// A node that failed and the checkpoint the train went back to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Restart {
    /// The failure, as reported.
    pub reason: String,
    /// Steps completed when it failed, and those of the checkpoint gone back to.
    pub failed_at_step: u64,
    pub resumed_from_step: u64,
}

/// Why a checkpoint cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum Refused {
    #[error("{0}: not an agritrain checkpoint")]
    NotACheckpoint(PathBuf),
    #[error("{path}: a checkpoint of format {found}; this program reads format {FORMAT}")]
    Format { path: PathBuf, found: u32 },
    #[error(
        "{path}: written by {found}; this is {PROGRAM}, which resumes only its own checkpoints"
    )]
    Program { path: PathBuf, found: String },
    #[error("{0}: damaged (its checksum does not match its contents)")]
    Damaged(PathBuf),
    #[error("{path}: written for another scenario than {scenario} (the checkpoint's scenario {name:?} differs from the file)")]
    Scenario {
        path: PathBuf,
        scenario: PathBuf,
        name: String,
    },
}

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_fixed_int_encoding()
}

impl Checkpoint {
    /// The checkpoint's path in a run folder.
    pub fn path(dir: &Path) -> PathBuf {
        dir.join(FILE)
    }

    /// The file's bytes.
    pub fn to_bytes(&self) -> anyhow::Result<Vec<u8>> {
        let body = bincode::serde::encode_to_vec(self, config())?;
        let mut out = Vec::with_capacity(MAGIC.len() + 36 + body.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT.to_le_bytes());
        out.extend_from_slice(&Sha256::digest(&body));
        out.extend_from_slice(&body);
        Ok(out)
    }

    /// Read a checkpoint's bytes; `path` names it in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> anyhow::Result<Checkpoint> {
        let path = path.to_path_buf();
        let Some(rest) = bytes.strip_prefix(MAGIC.as_slice()) else {
            return Err(Refused::NotACheckpoint(path).into());
        };
        let (format, rest) = rest
            .split_first_chunk::<4>()
            .ok_or_else(|| Refused::Damaged(path.clone()))?;
        let found = u32::from_le_bytes(*format);
        if found != FORMAT {
            return Err(Refused::Format { path, found }.into());
        }
        let (digest, body) = rest
            .split_first_chunk::<32>()
            .ok_or_else(|| Refused::Damaged(path.clone()))?;
        if Sha256::digest(body).as_slice() != digest {
            return Err(Refused::Damaged(path).into());
        }
        let (ck, used): (Checkpoint, usize) = bincode::serde::decode_from_slice(body, config())
            .map_err(|_| Refused::Damaged(path.clone()))?;
        if used != body.len() {
            return Err(Refused::Damaged(path).into());
        }
        if ck.program != PROGRAM {
            return Err(Refused::Program {
                path,
                found: ck.program,
            }
            .into());
        }
        Ok(ck)
    }

    /// Write it into the run folder atomically: a half-written checkpoint is never
    /// the one a resume finds.
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        CheckpointRef::from(self).write(dir)
    }

    /// The checkpoint of a run folder.
    pub fn read(dir: &Path) -> anyhow::Result<Checkpoint> {
        let path = Self::path(dir);
        let meta = std::fs::metadata(&path).with_context(|| {
            format!(
                "{}: no checkpoint in this run folder (a run writes one every [run] checkpoint_every steps)",
                path.display()
            )
        })?;
        anyhow::ensure!(
            meta.is_file() && meta.len() <= MAX_BYTES,
            "{}: not a regular file of at most {MAX_BYTES} bytes",
            path.display()
        );
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        Self::from_bytes(&bytes, &path)
    }

    /// Check that the checkpoint belongs to the scenario file `text` (at `scenario`).
    pub fn check_scenario(&self, text: &str, dir: &Path, scenario: &Path) -> anyhow::Result<()> {
        if self.scenario != text {
            let name = toml::from_str::<toml::Table>(&self.scenario)
                .ok()
                .and_then(|t| t.get("name")?.as_str().map(str::to_string))
                .unwrap_or_default();
            return Err(Refused::Scenario {
                path: Self::path(dir),
                scenario: scenario.to_path_buf(),
                name,
            }
            .into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checkpoint() -> Checkpoint {
        let columns_free = crate::sinks::summary::SummaryState::empty(&[4, 2], 9);
        Checkpoint {
            program: PROGRAM.into(),
            scenario: "name = \"x\"\n".into(),
            name: "x".into(),
            planner: PlannerState {
                t: 0.1 + 0.2,
                steps: 60,
                h: 1e-3 / 3.0,
                outputs: 12,
            },
            units: vec![MemberState {
                state: vec![1.0 / 3.0, -0.0, f64::MIN_POSITIVE],
                rate: Some(vec![2.0, f64::MAX, 5e-324]),
                t: 0.1 + 0.2,
                memory: vec![0.1 + 0.2, -0.0, 1.0 / 3.0],
            }],
            rows: 13,
            e0: Some(-1.0 / 7.0),
            csv_bytes: 4096,
            summary: columns_free,
            plots: Some(Decimated::new(3)),
            restarts: vec![Restart {
                reason: "gone".into(),
                failed_at_step: 70,
                resumed_from_step: 60,
            }],
            resumes: 1,
        }
    }

    #[test]
    fn a_checkpoint_reads_back_to_the_bit() {
        let ck = checkpoint();
        let bytes = ck.to_bytes().unwrap();
        let back = Checkpoint::from_bytes(&bytes, Path::new("c")).unwrap();
        assert_eq!(back.to_bytes().unwrap(), bytes);
        assert_eq!(back.units[0].state[1].to_bits(), (-0.0f64).to_bits());
        assert_eq!(back, ck);
    }

    #[test]
    fn the_streamed_file_is_the_checkpoint_s_bytes() {
        let dir = std::env::temp_dir().join(format!("agritrain-ck-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ck = checkpoint();
        ck.write(&dir).unwrap();
        assert_eq!(
            std::fs::read(Checkpoint::path(&dir)).unwrap(),
            ck.to_bytes().unwrap()
        );
        assert_eq!(Checkpoint::read(&dir).unwrap(), ck);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn foreign_damaged_and_other_versions_are_refused_by_name() {
        let bytes = checkpoint().to_bytes().unwrap();
        let refused = |b: &[u8]| {
            format!(
                "{:#}",
                Checkpoint::from_bytes(b, Path::new("run/checkpoint.bin")).unwrap_err()
            )
        };
        assert!(refused(b"hello").contains("not an agritrain checkpoint"));
        let mut other = bytes.clone();
        other[MAGIC.len()] = 9;
        assert!(refused(&other).contains("format 9"), "{}", refused(&other));
        let mut flipped = bytes.clone();
        let last = flipped.len() - 1;
        flipped[last] ^= 1;
        assert!(refused(&flipped).contains("damaged"));
        assert!(refused(&bytes[..bytes.len() - 3]).contains("damaged"));
        let mut old = checkpoint();
        old.program = "agritrain 0.0.1".into();
        let text = refused(&old.to_bytes().unwrap());
        assert!(text.contains("written by agritrain 0.0.1"), "{text}");
    }
}
