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

use crate::scenario::Scenario;
use csv::CsvSink;
use plots::PlotSink;
use rerun::{RerunSink, RerunTarget};
use std::path::Path;
use std::sync::Arc;
use summary::Summary;

/// What a run writes besides `timeseries.csv` and `summary.json`.
#[derive(Debug, Clone, Default)]
pub struct Extras {
    /// The rerun recording and live viewer.
    pub rerun: RerunTarget,
    /// The figures as PNG (fig6-wheel-speeds.png, fig7-cm-velocities.png, hitch-forces.png).
    pub plots: bool,
    /// No progress bar and no closing line.
    pub quiet: bool,
}

impl Extras {
    /// Only the CSV and the summary, silently (tests).
    pub fn none() -> Self {
        Extras {
            rerun: RerunTarget::Off,
            plots: false,
            quiet: true,
        }
    }
}

/// The sinks of one run, opened in its folder.
pub struct Sinks {
    /// `summary.json`, which the run completes with its statistics at the end.
    pub summary: Summary,
    others: Vec<Box<dyn Sink>>,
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
        let mut others: Vec<Box<dyn Sink>> = vec![Box::new(CsvSink::create(
            &dir.join("timeseries.csv"),
            columns,
        )?)];
        if extras.plots {
            others.push(Box::new(PlotSink::new(scenario, columns, dir)));
        }
        if let Some(r) = RerunSink::new(&extras.rerun, scenario, columns, dir)? {
            others.push(Box::new(r));
        }
        let summary = Summary::new(&dir.join("summary.json"), scenario, columns);
        Ok(Sinks { summary, others })
    }

    /// All of them, in the order they receive each row.
    pub fn all(&mut self) -> Vec<&mut dyn Sink> {
        let mut all: Vec<&mut dyn Sink> = self
            .others
            .iter_mut()
            .map(|s| s.as_mut() as &mut dyn Sink)
            .collect();
        all.push(&mut self.summary);
        all
    }
}

/// Something that takes the output rows of a run.
pub trait Sink {
    /// One output instant.
    fn write(&mut self, row: &Row) -> anyhow::Result<()>;
    /// The run ended (completed or not): make everything durable.
    fn finish(&mut self) -> anyhow::Result<()>;
}
