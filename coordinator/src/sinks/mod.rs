//! Where the rows of a run go. Each output instant becomes one [`Row`] (computed once,
//! through the one [`Columns`] table), handed to every sink in turn:
//! `timeseries.csv` ([`csv`]), `summary.json` ([`summary`]), the PNG figures
//! ([`plots`]) and the rerun recording ([`rerun`]). A new sink is a module here that
//! implements [`Sink`], plus a line in [`Sinks::open`].

pub mod columns;
pub mod csv;
pub mod decimate;
pub mod plots;
pub mod rerun;
pub mod row;
pub mod steady;
pub mod summary;

pub use columns::{Col, Columns};
pub use row::{Row, Rows};

use crate::run::checkpoint::Checkpoint;
use crate::scenario::Scenario;
use csv::CsvSink;
use decimate::Decimated;
use plots::PlotSink;
use rerun::{RerunSink, RerunTarget};
use std::path::Path;
use std::sync::Arc;
use summary::{Summary, SummaryState};

/// What a run writes besides `timeseries.csv` and `summary.json`.
#[derive(Debug, Clone, Default)]
pub struct Extras {
    /// The rerun recording and live viewer.
    pub rerun: RerunTarget,
    /// The figures as PNG (fig6-wheel-speeds.png, fig7-cm-velocities.png, hitch-forces.png).
    pub plots: bool,
    /// No progress bar and no closing line.
    pub quiet: bool,
    /// Pacing and the live keys (`--pace`, `--live…`).
    pub live: crate::run::live::LiveOptions,
}

impl Extras {
    /// Only the CSV and the summary, silently (tests).
    pub fn none() -> Self {
        Extras {
            rerun: RerunTarget::Off,
            plots: false,
            quiet: true,
            live: Default::default(),
        }
    }
}

/// The sinks of one run, opened in its folder.
pub struct Sinks {
    /// `summary.json`, which the run completes with its statistics at the end.
    pub summary: Summary,
    csv: CsvSink,
    plots: Option<PlotSink>,
    rerun: Option<RerunSink>,
    /// Sinks the run adds besides (the live state).
    extra: Vec<Box<dyn Sink>>,
}

/// What a checkpoint holds of the sinks.
pub struct SinksState<'a> {
    pub csv_bytes: u64,
    pub summary: &'a SummaryState,
    pub plots: Option<&'a Decimated>,
}

impl Sinks {
    /// Every sink the run writes to: `timeseries.csv`, the figures and the recording
    /// as `extras` asks, and `summary.json`.
    pub fn open(
        scenario: &Scenario,
        columns: &Arc<Columns>,
        dir: &Path,
        extras: &Extras,
    ) -> anyhow::Result<Sinks> {
        Ok(Sinks {
            csv: CsvSink::create(&dir.join("timeseries.csv"), columns)?,
            plots: extras.plots.then(|| PlotSink::new(scenario, columns, dir)),
            rerun: RerunSink::new(&extras.rerun, scenario, columns, dir)?,
            summary: Summary::new(&dir.join("summary.json"), scenario, columns),
            extra: Vec::new(),
        })
    }

    /// The sinks of a run continued from a checkpoint: the CSV cut back to the
    /// checkpoint's length, the summary and the figures from its accumulators, the
    /// recording continued in a file of its own (docs/checkpoints.md).
    pub fn resume(
        scenario: &Scenario,
        columns: &Arc<Columns>,
        dir: &Path,
        extras: &Extras,
        ck: &Checkpoint,
    ) -> anyhow::Result<Sinks> {
        let mut summary = Summary::new(&dir.join("summary.json"), scenario, columns);
        summary.restore(ck.summary.clone())?;
        let plots = match (extras.plots, &ck.plots) {
            (true, Some(curves)) => {
                let mut p = PlotSink::new(scenario, columns, dir);
                p.restore(curves.clone())?;
                Some(p)
            }
            _ => None,
        };
        Ok(Sinks {
            csv: CsvSink::append(&dir.join("timeseries.csv"), columns, ck.csv_bytes)?,
            plots,
            rerun: RerunSink::continuing(&extras.rerun, scenario, columns, dir, ck.rows)?,
            summary,
            extra: Vec::new(),
        })
    }

    /// One more sink, after the others.
    pub fn add(&mut self, sink: Box<dyn Sink>) {
        self.extra.push(sink);
    }

    /// Back to a checkpoint of this run (a restart): the rows after it are written again.
    pub fn rewind(&mut self, ck: &Checkpoint) -> anyhow::Result<()> {
        self.csv.rewind(ck.csv_bytes)?;
        self.summary.restore(ck.summary.clone())?;
        if let (Some(p), Some(curves)) = (&mut self.plots, &ck.plots) {
            p.restore(curves.clone())?;
        }
        if let Some(r) = &mut self.rerun {
            r.rewind(ck.rows);
        }
        Ok(())
    }

    /// What a checkpoint holds of them now.
    pub fn state(&self) -> SinksState<'_> {
        SinksState {
            csv_bytes: self.csv.bytes(),
            summary: self.summary.state(),
            plots: self.plots.as_ref().map(PlotSink::state),
        }
    }

    /// All of them, in the order they receive each row.
    pub fn all(&mut self) -> Vec<&mut dyn Sink> {
        let mut all: Vec<&mut dyn Sink> = vec![&mut self.csv];
        if let Some(p) = &mut self.plots {
            all.push(p);
        }
        if let Some(r) = &mut self.rerun {
            all.push(r);
        }
        for e in &mut self.extra {
            all.push(&mut **e);
        }
        all.push(&mut self.summary);
        all
    }
}

/// The sinks a run loop writes each row to, and what a checkpoint holds of them (none
/// for a plain list of sinks, which cannot be continued).
pub trait Outputs {
    fn sinks(&mut self) -> Vec<&mut dyn Sink>;
    fn state(&self) -> Option<SinksState<'_>>;
}

impl Outputs for Sinks {
    fn sinks(&mut self) -> Vec<&mut dyn Sink> {
        self.all()
    }
    fn state(&self) -> Option<SinksState<'_>> {
        Some(Sinks::state(self))
    }
}

impl Outputs for &mut [&mut dyn Sink] {
    fn sinks(&mut self) -> Vec<&mut dyn Sink> {
        self.iter_mut().map(|s| &mut **s as &mut dyn Sink).collect()
    }
    fn state(&self) -> Option<SinksState<'_>> {
        None
    }
}

/// Something that takes the output rows of a run.
pub trait Sink {
    /// One output instant.
    fn write(&mut self, row: &Row) -> anyhow::Result<()>;
    /// The run ended (completed or not): make everything durable.
    fn finish(&mut self) -> anyhow::Result<()>;
}
