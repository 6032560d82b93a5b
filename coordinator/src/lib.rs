//! # coordinator
//!
//! The application on top of agritrain's libraries: the command line (`run`,
//! `resume`, `sweep`, `modes`, `certs`), the live keys ([`live`]) and the choice of engine and
//! sinks for a run ([`app`]). The physics is `dynamics`, the scenario files `scenario`,
//! the headless run `run`, the distributed engine `leader`, the recording `viewer`, the
//! PNG figures `figures`, the sweeps `sweep`.

pub mod app;
pub mod live;

pub use app::{resume, run, run_engine, NetOptions, RunConfig, RunOptions};
pub use leader::lockstep::{self, Lockstep};
pub use live::LiveOptions;
pub use run::{
    run_with, Checkpoint, Columns, Engine, InProcess, Report, Row, RunOutcome, RunSetup, Sink,
};
pub use scenario::{Scenario, ScenarioError, UnitEntry};
pub use viewer::RerunTarget;
