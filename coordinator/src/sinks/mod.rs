//! Where the rows of a run go. Each output instant becomes one [`Row`] (computed once,
//! through the one [`Columns`] table), handed to every sink in turn:
//! `timeseries.csv` ([`csv`]), `summary.json` ([`summary`]), the PNG figures
//! ([`plots`]) and the rerun recording ([`rerun`]). A new sink is a module here that
//! implements [`Sink`], plus a line in `run::run_with`.

pub mod columns;
pub mod csv;
pub mod plots;
pub mod rerun;
pub mod row;
pub mod summary;

pub use columns::{Col, Columns};
pub use row::{Row, Rows};

/// Something that takes the output rows of a run.
pub trait Sink {
    /// One output instant.
    fn write(&mut self, row: &Row) -> anyhow::Result<()>;
    /// The run ended (completed or not): make everything durable.
    fn finish(&mut self) -> anyhow::Result<()>;
}
