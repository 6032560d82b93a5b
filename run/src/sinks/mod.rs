//! Where the rows of a run go. Each output instant becomes one [`Row`] (computed once,
//! through the one [`Columns`] table), handed to every sink in turn: `timeseries.csv`
//! ([`csv`]) first, `summary.json` ([`summary`]) last, and between them the sinks the
//! caller registers ([`SinkEntry`]: the figures, the rerun recording, the live state).
//!
//! A new sink is one file that implements [`Sink`] (its checkpoint part and its rewind
//! included) and one [`SinkEntry`] handed to the run.

pub mod collect;
pub mod columns;
pub mod csv;
pub mod decimate;
pub mod row;
pub mod steady;
pub mod summary;
pub mod totals;
pub mod track;

pub use collect::Collect;
pub use columns::{Col, Columns};
pub use row::{Row, Rows};
pub use track::Track;

use crate::checkpoint::Checkpoint;
use csv::CsvSink;
use scenario::Scenario;
use std::io::Write;
use std::path::Path;
use std::sync::Arc;
use summary::Summary;

/// Something that takes the output rows of a run.
pub trait Sink {
    /// One output instant.
    fn write(&mut self, row: &Row) -> anyhow::Result<()>;
    /// The run ended (completed or not): make everything durable.
    fn finish(&mut self) -> anyhow::Result<()>;
    /// Its part of a checkpoint, written into `out`: what it needs to go on as if the
    /// run had never stopped. None by default. Called twice per checkpoint (its length,
    /// then its bytes), so it must write the same bytes each time.
    fn save(&self, out: &mut dyn Write) -> anyhow::Result<()> {
        let _ = out;
        Ok(())
    }
    /// Back to a checkpoint: its part as [`Sink::save`] wrote it, and the rows written
    /// then. The rows after it come again.
    fn rewind(&mut self, part: &[u8], rows: u64) -> anyhow::Result<()> {
        let _ = (part, rows);
        Ok(())
    }
}

/// What a sink is opened with.
pub struct SinkContext<'a> {
    pub scenario: &'a Scenario,
    pub columns: &'a Arc<Columns>,
    /// The run folder.
    pub dir: &'a Path,
    /// Print nothing but errors.
    pub quiet: bool,
}

/// Where a continued run stands for one sink: its part of the checkpoint (`None` if the
/// run that wrote it had no such sink) and the rows on disk.
#[derive(Clone, Copy)]
pub struct Resumed<'a> {
    pub part: Option<&'a [u8]>,
    pub rows: u64,
}

/// Opens a sink, fresh or continued; `None` when this run has none of it.
pub type Opener =
    Box<dyn FnOnce(&SinkContext, Option<Resumed>) -> anyhow::Result<Option<Box<dyn Sink>>>>;

/// One sink's registration: its name (its part's key in a checkpoint) and how to open it.
pub struct SinkEntry {
    pub name: &'static str,
    pub open: Opener,
}

impl SinkEntry {
    pub fn new(
        name: &'static str,
        open: impl FnOnce(&SinkContext, Option<Resumed>) -> anyhow::Result<Option<Box<dyn Sink>>>
            + 'static,
    ) -> SinkEntry {
        SinkEntry {
            name,
            open: Box::new(open),
        }
    }
}

/// The name of the CSV's part in a checkpoint.
pub const CSV: &str = "timeseries.csv";
/// The name of the summary's part in a checkpoint.
pub const SUMMARY: &str = "summary.json";

/// The sinks of one run, opened in its folder.
pub struct Sinks {
    csv: CsvSink,
    /// The registered sinks, in the order they receive each row.
    others: Vec<(&'static str, Box<dyn Sink>)>,
    /// `summary.json`, which the run completes with its statistics at the end.
    pub summary: Summary,
}

impl Sinks {
    /// Every sink of a run: `timeseries.csv`, the registered ones and `summary.json`,
    /// fresh or continued from a checkpoint's parts.
    pub fn open(
        ctx: &SinkContext,
        entries: Vec<SinkEntry>,
        resumed: Option<&Checkpoint>,
    ) -> anyhow::Result<Sinks> {
        let at = |name: &str| resumed.map(|ck| (ck.part(name), ck.rows));
        let csv_path = ctx.dir.join(CSV);
        let csv = match at(CSV) {
            None => CsvSink::create(&csv_path, ctx.columns)?,
            Some((part, _)) => {
                let part = part.ok_or_else(|| anyhow::anyhow!("the checkpoint holds no {CSV}"))?;
                CsvSink::append(&csv_path, ctx.columns, part)?
            }
        };
        let mut summary = Summary::new(&ctx.dir.join(SUMMARY), ctx.scenario, ctx.columns);
        if let Some((part, rows)) = at(SUMMARY) {
            let part = part.ok_or_else(|| anyhow::anyhow!("the checkpoint holds no {SUMMARY}"))?;
            summary.rewind(part, rows)?;
        }
        let mut others = Vec::new();
        for e in entries {
            let resumed = at(e.name).map(|(part, rows)| Resumed { part, rows });
            if let Some(sink) = (e.open)(ctx, resumed)? {
                others.push((e.name, sink));
            }
        }
        Ok(Sinks {
            csv,
            others,
            summary,
        })
    }

    /// Back to a checkpoint of this run (a restart): the rows after it are written again.
    pub fn rewind(&mut self, ck: &Checkpoint) -> anyhow::Result<()> {
        for (name, sink) in self.named() {
            sink.rewind(ck.part(name).unwrap_or_default(), ck.rows)?;
        }
        Ok(())
    }

    /// Every sink with its name, in the order they receive each row.
    pub fn named(&mut self) -> Vec<(&'static str, &mut dyn Sink)> {
        let mut all: Vec<(&'static str, &mut dyn Sink)> = vec![(CSV, &mut self.csv)];
        for (name, s) in &mut self.others {
            all.push((name, &mut **s));
        }
        all.push((SUMMARY, &mut self.summary));
        all
    }

    /// Every sink with its name, to read their checkpoint parts.
    pub fn parts(&self) -> Vec<(&'static str, &dyn Sink)> {
        let mut all: Vec<(&'static str, &dyn Sink)> = vec![(CSV, &self.csv)];
        for (name, s) in &self.others {
            all.push((name, &**s));
        }
        all.push((SUMMARY, &self.summary));
        all
    }

    /// All of them, in the order they receive each row.
    pub fn all(&mut self) -> Vec<&mut dyn Sink> {
        self.named().into_iter().map(|(_, s)| s).collect()
    }
}

/// The sinks a walk writes each row to, and their checkpoint parts (none for a plain
/// list of sinks, which cannot be continued).
pub trait SinkSet {
    fn sinks(&mut self) -> Vec<&mut dyn Sink>;
    fn parts(&self) -> Option<Vec<(&'static str, &dyn Sink)>>;
}

impl SinkSet for Sinks {
    fn sinks(&mut self) -> Vec<&mut dyn Sink> {
        self.all()
    }
    fn parts(&self) -> Option<Vec<(&'static str, &dyn Sink)>> {
        Some(Sinks::parts(self))
    }
}

impl SinkSet for &mut [&mut dyn Sink] {
    fn sinks(&mut self) -> Vec<&mut dyn Sink> {
        self.iter_mut().map(|s| &mut **s as &mut dyn Sink).collect()
    }
    fn parts(&self) -> Option<Vec<(&'static str, &dyn Sink)>> {
        None
    }
}
