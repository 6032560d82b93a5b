//! `timeseries.csv`: the header and one line per output instant, every value of the
//! [`Columns`] table in `{:?}` form (the shortest text that reads back to the same
//! f64: lossless), flushed after every row so that a crash loses nothing computed.

use super::{Columns, Row, Sink};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// The CSV file of a run.
pub struct CsvSink {
    out: BufWriter<File>,
}

impl CsvSink {
    /// Creates the file and writes its header.
    pub fn create(path: &Path, columns: &Columns) -> anyhow::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(out, "{}", columns.names().join(","))?;
        out.flush()?;
        Ok(Self { out })
    }
}

impl Sink for CsvSink {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        let line: Vec<String> = row.values().iter().map(|v| format!("{v:?}")).collect();
        writeln!(self.out, "{}", line.join(","))?;
        self.out.flush()?;
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_all()?;
        Ok(())
    }
}
