//! `timeseries.csv`: the header and one line per output instant, every value of the
//! [`Columns`] table in `{:?}` form (the shortest text that reads back to the same
//! f64: lossless), flushed after every row so that a crash loses nothing computed.

use super::{Columns, Row, Sink};
use anyhow::Context;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The CSV file of a run.
pub struct CsvSink {
    out: BufWriter<File>,
    path: PathBuf,
    /// Bytes in the file so far (all flushed).
    bytes: u64,
}

impl CsvSink {
    /// Creates the file and writes its header.
    pub fn create(path: &Path, columns: &Columns) -> anyhow::Result<Self> {
        let file = File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let mut me = Self {
            out: BufWriter::new(file),
            path: path.to_path_buf(),
            bytes: 0,
        };
        me.line(&columns.names().join(","))?;
        Ok(me)
    }

    /// Continues the file of a run from its first `bytes` (a checkpoint's): what
    /// follows them was written after the checkpoint and is written again.
    pub fn append(path: &Path, columns: &Columns, bytes: u64) -> anyhow::Result<Self> {
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .with_context(|| format!("opening {} to continue it", path.display()))?;
        let mut me = Self {
            out: BufWriter::new(file),
            path: path.to_path_buf(),
            bytes: 0,
        };
        let header = format!("{}\n", columns.names().join(","));
        let mut head = vec![0; header.len()];
        let read = std::io::Read::read_exact(me.out.get_mut(), &mut head);
        anyhow::ensure!(
            read.is_ok() && head == header.as_bytes(),
            "{}: its header is not this scenario's columns",
            path.display()
        );
        me.rewind(bytes)?;
        Ok(me)
    }

    /// Drop everything after the first `bytes` and continue from there.
    pub fn rewind(&mut self, bytes: u64) -> anyhow::Result<()> {
        self.out.flush()?;
        let file = self.out.get_mut();
        let len = file.metadata()?.len();
        anyhow::ensure!(
            len >= bytes,
            "{} has {len} bytes, fewer than the {bytes} the checkpoint counts: it was changed after the run",
            self.path.display()
        );
        file.set_len(bytes)?;
        file.seek(SeekFrom::Start(bytes))?;
        self.bytes = bytes;
        Ok(())
    }

    /// Bytes written so far.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    fn line(&mut self, text: &str) -> anyhow::Result<()> {
        writeln!(self.out, "{text}")?;
        self.out.flush()?;
        self.bytes += text.len() as u64 + 1;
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
}
