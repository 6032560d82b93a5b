//! # coordinator
//!
//! Reads a scenario, runs the train (in this process, or distributed over zenoh in
//! lockstep) and writes the outputs of the run.
//!
//! - [`scenario`]: the scenario file, read and checked ([`Scenario`], [`ScenarioError`]).
//! - [`run`]: the drive loop and its engines (in process, lockstep), [`run()`](run::run).
//! - [`sinks`]: the outputs, all reading one column table ([`Columns`]): CSV, summary,
//!   PNG figures, the rerun recording.
//! - [`sweep`]: a base scenario run many times with parameters varied, on every core.

pub mod run;
pub mod scenario;
pub mod sinks;
pub mod sweep;

pub use run::checkpoint::Checkpoint;
pub use run::drive::{drive, Engine, Failed, Report};
pub use run::live::LiveOptions;
pub use run::lockstep::{self, Lockstep};
pub use run::{
    resume, run, run_dir, run_from, run_with, Extras, How, InProcess, NetOptions, RunOptions,
    RunOutcome,
};
pub use scenario::{Scenario, ScenarioError, UnitEntry};
pub use sinks::csv::CsvSink;
pub use sinks::decimate::Decimated;
pub use sinks::plots::PlotSink;
pub use sinks::rerun::{RerunSink, RerunTarget};
pub use sinks::summary::{Summary, SummaryState};
pub use sinks::{Col, Columns, Row, Rows, Sink};
