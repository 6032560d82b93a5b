//! `checkpoint.bin`: where a run can be continued from (docs/checkpoints.md). Written
//! between steps, every `[run] checkpoint_every` accepted steps and at a fault,
//! atomically (a temporary file, synced, then renamed over the old one). It holds
//! everything the rest of the run depends on: the scenario as run, every unit's
//! committed state and rate, the planner's position, and each sink's part (the CSV's
//! length and hash, the summary's and the figures' accumulators), so that a run
//! continued from it writes the same bytes as one that never stopped.
//!
//! Layout: [`MAGIC`], the format version (u32, little endian), the SHA-256 of the rest,
//! then the [`Head`] and the sinks' parts (name, length, bytes) in the encoding of
//! [`codec`](crate::codec). Every length is bounded by what is left of the file.

use crate::codec::{config, Counter, MAX_BYTES};
use crate::sinks::Track;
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
pub const FORMAT: u32 = 5;
/// The program that writes (and may resume) checkpoints.
pub const PROGRAM: &str = concat!("agritrain ", env!("CARGO_PKG_VERSION"));
/// The most sink parts a checkpoint may name.
const MAX_PARTS: u32 = 64;

/// Where the run stands, besides its sinks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Head {
    /// The program that wrote it ([`PROGRAM`]).
    pub program: String,
    /// The scenario file as run, and its name (from its `name` key or its file's).
    pub scenario: String,
    pub name: String,
    /// Where the schedule stands.
    pub planner: PlannerState,
    /// Every unit's committed state and rate, in train order.
    pub units: Vec<MemberState>,
    /// Rows written.
    pub rows: u64,
    /// The total energy of the first row, E(0) [J], which the energy balance is against.
    #[serde(with = "dynamics::exact")]
    pub e0: Option<f64>,
    /// The tractor's path that the trailers' lateral offsets are measured from.
    pub track: Track,
    /// Times the run went back to a checkpoint after a node failed (`--restart-nodes`).
    pub restarts: Vec<Restart>,
    /// Times the run was continued by `coordinator resume`.
    pub resumes: u32,
}

/// Everything a run needs to continue where it was.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    pub head: Head,
    /// Each sink's part, by the sink's name, in the order they were written.
    pub parts: Vec<(String, Vec<u8>)>,
}

impl std::ops::Deref for Checkpoint {
    type Target = Head;
    fn deref(&self) -> &Head {
        &self.head
    }
}

impl std::ops::DerefMut for Checkpoint {
    fn deref_mut(&mut self) -> &mut Head {
        &mut self.head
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

/// Something that writes its part of a checkpoint (a sink, or a part already read).
pub trait Part {
    fn save(&self, out: &mut dyn Write) -> anyhow::Result<()>;
}

/// A part already in bytes.
struct Bytes<'a>(&'a [u8]);

impl Part for Bytes<'_> {
    fn save(&self, out: &mut dyn Write) -> anyhow::Result<()> {
        out.write_all(self.0)?;
        Ok(())
    }
}

/// The body: the head, then every part as (name, length, bytes), each part written
/// straight from its sink (the accumulators of a long run are tens of MB, which a copy
/// would double): once to count its length, once into `out`.
fn write_body(head: &Head, parts: &[(&str, &dyn Part)], out: &mut dyn Write) -> anyhow::Result<()> {
    let mut out = out;
    bincode::serde::encode_into_std_write(head, &mut out, config())?;
    let count = u32::try_from(parts.len()).context("too many sink parts")?;
    bincode::encode_into_std_write(count, &mut out, config())?;
    for (name, part) in parts {
        let mut counter = Counter::default();
        part.save(&mut counter)?;
        bincode::serde::encode_into_std_write(*name, &mut out, config())?;
        bincode::encode_into_std_write(counter.0, &mut out, config())?;
        let mut exact = Exact {
            out: &mut out,
            left: counter.0,
        };
        part.save(&mut exact)?;
        anyhow::ensure!(
            exact.left == 0,
            "the {name} part changed between its two writings"
        );
    }
    Ok(())
}

/// Writes at most `left` bytes (a part must write what it counted).
struct Exact<'a> {
    out: &'a mut dyn Write,
    left: u64,
}

impl Write for Exact<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if buf.len() as u64 > self.left {
            return Err(std::io::Error::other("a part wrote more than it counted"));
        }
        self.out.write_all(buf)?;
        self.left -= buf.len() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// Write a checkpoint of `head` and `parts` into `dir` atomically (a temporary file,
/// synced, renamed), the body streamed through the hash, whose place in the header is
/// filled in last.
pub fn write(dir: &Path, head: &Head, parts: &[(&str, &dyn Part)]) -> anyhow::Result<()> {
    use std::io::{Seek, SeekFrom};
    let path = Checkpoint::path(dir);
    let tmp = dir.join(format!("{FILE}.tmp"));
    let file = crate::folder::create_file(&tmp)?;
    let mut out = std::io::BufWriter::new(file);
    out.write_all(MAGIC)?;
    out.write_all(&FORMAT.to_le_bytes())?;
    out.write_all(&[0; 32])?;
    let mut body = Hashing {
        out,
        hash: Sha256::new(),
    };
    write_body(head, parts, &mut body)?;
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

impl Checkpoint {
    /// The checkpoint's path in a run folder.
    pub fn path(dir: &Path) -> PathBuf {
        dir.join(FILE)
    }

    /// A sink's part, by its name.
    pub fn part(&self, name: &str) -> Option<&[u8]> {
        self.parts
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, b)| b.as_slice())
    }

    /// Its parts as [`Part`]s, to write them again.
    fn as_parts(&self) -> Vec<(&str, Bytes<'_>)> {
        self.parts
            .iter()
            .map(|(n, b)| (n.as_str(), Bytes(b)))
            .collect()
    }

    /// The file's bytes.
    pub fn to_bytes(&self) -> anyhow::Result<Vec<u8>> {
        let parts = self.as_parts();
        let parts: Vec<(&str, &dyn Part)> =
            parts.iter().map(|(n, b)| (*n, b as &dyn Part)).collect();
        let mut body = Vec::new();
        write_body(&self.head, &parts, &mut body)?;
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
        let ck = Self::from_body(body).ok_or_else(|| Refused::Damaged(path.clone()))?;
        if ck.head.program != PROGRAM {
            return Err(Refused::Program {
                path,
                found: ck.head.program,
            }
            .into());
        }
        Ok(ck)
    }

    /// The head and the parts of a body whose hash matched; `None` if it does not
    /// parse, if a length claims more than is left, or if anything is left over.
    fn from_body(body: &[u8]) -> Option<Checkpoint> {
        let (head, mut at): (Head, usize) =
            bincode::serde::decode_from_slice(body, config()).ok()?;
        let next = |at: &mut usize| -> Option<u64> {
            let (v, used): (u64, usize) =
                bincode::decode_from_slice(body.get(*at..)?, config()).ok()?;
            *at += used;
            Some(v)
        };
        let (count, used): (u32, usize) =
            bincode::decode_from_slice(body.get(at..)?, config()).ok()?;
        at += used;
        if count > MAX_PARTS {
            return None;
        }
        let mut parts = Vec::new();
        for _ in 0..count {
            let (name, used): (String, usize) =
                bincode::serde::decode_from_slice(body.get(at..)?, config()).ok()?;
            at += used;
            let len = usize::try_from(next(&mut at)?).ok()?;
            let bytes = body.get(at..at.checked_add(len)?)?.to_vec();
            at += len;
            parts.push((name, bytes));
        }
        (at == body.len()).then_some(Checkpoint { head, parts })
    }

    /// Write it into the run folder atomically: a half-written checkpoint is never
    /// the one a resume finds.
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        let parts = self.as_parts();
        let parts: Vec<(&str, &dyn Part)> =
            parts.iter().map(|(n, b)| (*n, b as &dyn Part)).collect();
        write(dir, &self.head, &parts)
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
            meta.is_file() && meta.len() <= MAX_BYTES as u64,
            "{}: not a regular file of at most {MAX_BYTES} bytes",
            path.display()
        );
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        Self::from_bytes(&bytes, &path)
    }

    /// Check that the checkpoint belongs to the scenario file `text` (at `scenario`).
    pub fn check_scenario(&self, text: &str, dir: &Path, scenario: &Path) -> anyhow::Result<()> {
        if self.scenario != text {
            return Err(Refused::Scenario {
                path: Self::path(dir),
                scenario: scenario.to_path_buf(),
                name: self.name.clone(),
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
        Checkpoint {
            head: Head {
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
                track: Track::default(),
                restarts: vec![Restart {
                    reason: "gone".into(),
                    failed_at_step: 70,
                    resumed_from_step: 60,
                }],
                resumes: 1,
            },
            parts: vec![
                ("a".into(), vec![1, 2, 3]),
                ("b".into(), vec![]),
                ("c".into(), vec![0; 100]),
            ],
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
        old.head.program = "agritrain 0.0.1".into();
        let text = refused(&old.to_bytes().unwrap());
        assert!(text.contains("written by agritrain 0.0.1"), "{text}");
    }

    /// A checkpoint whose checksum was recomputed over a forged length is refused, not
    /// an allocation of what the length claims.
    #[test]
    fn a_forged_length_is_refused_before_anything_is_allocated() {
        let ck = checkpoint();
        let bytes = ck.to_bytes().unwrap();
        let header = MAGIC.len() + 4 + 32;
        let body = &bytes[header..];
        // The first unit's state vector: its length, then its floats. Claim 2^62 of them.
        let mut forged_units = body.to_vec();
        let at = find(
            &forged_units,
            &3u64.to_le_bytes(),
            &(1.0f64 / 3.0).to_le_bytes(),
        );
        forged_units[at..at + 8].copy_from_slice(&(1u64 << 62).to_le_bytes());
        // The last part's length.
        let mut forged_part = body.to_vec();
        let at = find(&forged_part, &100u64.to_le_bytes(), &[0; 8]);
        forged_part[at..at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        for forged in [forged_units, forged_part] {
            let mut file = bytes[..header].to_vec();
            file[MAGIC.len() + 4..header].copy_from_slice(&Sha256::digest(&forged));
            file.extend_from_slice(&forged);
            let e = Checkpoint::from_bytes(&file, Path::new("ck")).unwrap_err();
            assert!(format!("{e:#}").contains("damaged"), "{e:#}");
        }
    }

    /// Where `len` stands before `next` in `bytes`.
    fn find(bytes: &[u8], len: &[u8], next: &[u8]) -> usize {
        let pattern = [len, next].concat();
        bytes
            .windows(pattern.len())
            .position(|w| w == pattern)
            .expect("the pattern is in the checkpoint")
    }
}
