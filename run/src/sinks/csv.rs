//! `timeseries.csv`: the header and one line per output instant, every value of the
//! [`Columns`] table in `{:?}` form (the shortest text that reads back to the same
//! f64: lossless), flushed after every row so that a crash loses nothing computed.
//! Its part of a checkpoint is its length and the SHA-256 of those bytes, so that a
//! continued run refuses a file changed since (docs/checkpoints.md).

use super::{Columns, Row, Sink};
use crate::codec::{decode_part, encode_part};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The CSV file of a run.
pub struct CsvSink {
    out: BufWriter<File>,
    path: PathBuf,
    /// Bytes in the file so far (all flushed), and their hash.
    bytes: u64,
    hash: Sha256,
}

/// What a checkpoint holds of the CSV: the file's length then and the SHA-256 of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CsvPart {
    pub bytes: u64,
    pub sha256: [u8; 32],
}

impl CsvPart {
    /// The CSV's part of a checkpoint, read back.
    pub fn decode(part: &[u8]) -> anyhow::Result<CsvPart> {
        decode_part(part, "timeseries.csv")
    }
}

impl CsvSink {
    /// Creates the file and writes its header.
    pub fn create(path: &Path, columns: &Columns) -> anyhow::Result<Self> {
        let file = crate::folder::create_file(path)?;
        let mut me = Self {
            out: BufWriter::new(file),
            path: path.to_path_buf(),
            bytes: 0,
            hash: Sha256::new(),
        };
        me.line(&columns.names().join(","))?;
        Ok(me)
    }

    /// Continues the file of a run from the length in its checkpoint `part`: what
    /// follows was written after the checkpoint and is written again.
    pub fn append(path: &Path, columns: &Columns, part: &[u8]) -> anyhow::Result<Self> {
        let file = crate::folder::open_file(path)?;
        let mut me = Self {
            out: BufWriter::new(file),
            path: path.to_path_buf(),
            bytes: 0,
            hash: Sha256::new(),
        };
        let header = format!("{}\n", columns.names().join(","));
        let mut head = vec![0; header.len()];
        let read = std::io::Read::read_exact(me.out.get_mut(), &mut head);
        anyhow::ensure!(
            read.is_ok() && head == header.as_bytes(),
            "{}: its header is not this scenario's columns",
            path.display()
        );
        me.cut(&CsvPart::decode(part)?)?;
        Ok(me)
    }

    /// Drop everything after the checkpoint's length and continue from there, once the
    /// bytes before it are those the checkpoint hashed.
    fn cut(&mut self, part: &CsvPart) -> anyhow::Result<()> {
        self.out.flush()?;
        let bytes = part.bytes;
        let file = self.out.get_mut();
        let len = file.metadata()?.len();
        anyhow::ensure!(
            len >= bytes,
            "{} has {len} bytes, fewer than the {bytes} the checkpoint counts: it was changed after the run",
            self.path.display()
        );
        file.seek(SeekFrom::Start(0))?;
        let mut hash = Sha256::new();
        let copied = std::io::copy(&mut (&mut *file).take(bytes), &mut HashWriter(&mut hash))?;
        anyhow::ensure!(
            copied == bytes && hash.clone().finalize().as_slice() == part.sha256,
            "{}: its first {bytes} bytes are not those the checkpoint holds the hash of: it was changed after the run",
            self.path.display()
        );
        file.set_len(bytes)?;
        file.seek(SeekFrom::Start(bytes))?;
        self.bytes = bytes;
        self.hash = hash;
        Ok(())
    }

    /// Bytes written so far.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    fn line(&mut self, text: &str) -> anyhow::Result<()> {
        writeln!(self.out, "{text}")?;
        self.out.flush()?;
        self.hash.update(text.as_bytes());
        self.hash.update(b"\n");
        self.bytes += text.len() as u64 + 1;
        Ok(())
    }
}

/// Feeds what is written into a hash.
struct HashWriter<'a>(&'a mut Sha256);

impl Write for HashWriter<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.update(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Sink for CsvSink {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        let line: Vec<String> = row.values().iter().map(|v| format!("{v:?}")).collect();
        self.line(&line.join(","))
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_all()?;
        Ok(())
    }

    fn save(&self, out: &mut dyn Write) -> anyhow::Result<()> {
        let part = CsvPart {
            bytes: self.bytes,
            sha256: self.hash.clone().finalize().into(),
        };
        encode_part(&part, out)
    }

    fn rewind(&mut self, part: &[u8], _rows: u64) -> anyhow::Result<()> {
        self.cut(&CsvPart::decode(part)?)
    }
}
