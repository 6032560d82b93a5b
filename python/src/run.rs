//! `agritrain.run`: one run of a scenario, in this process or over one node process per
//! unit, exactly as `coordinator run` does it (the same run library, the same engines,
//! the same files), its rows kept by column besides.

use crate::job::{Job, Outcome, Shared, ToPython};
use crate::scenario::Scenario;
use anyhow::Context;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use run::{InProcess, RunSetup};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What a finished run gives Python.
struct Finished {
    /// The run folder, unless the run wrote to a folder of its own that is gone.
    folder: Option<PathBuf>,
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    /// `summary.json` as written.
    summary: String,
    steps: u64,
    wall: f64,
}

impl ToPython for Finished {
    fn to_python<'py>(self: Box<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = PyDict::new(py);
        d.set_item("folder", self.folder)?;
        let columns = PyDict::new(py);
        for (name, values) in self.names.iter().zip(&self.columns) {
            // Little-endian f64s, straight into the bytes NumPy reads (`np.frombuffer`).
            let bytes = PyBytes::new_with(py, 8 * values.len(), |buf| {
                for (out, v) in buf.chunks_exact_mut(8).zip(values) {
                    out.copy_from_slice(&v.to_le_bytes());
                }
                Ok(())
            })?;
            columns.set_item(name, bytes)?;
        }
        d.set_item("columns", columns)?;
        d.set_item("summary", self.summary)?;
        d.set_item("steps", self.steps)?;
        d.set_item("wall", self.wall)?;
        Ok(d.into_any())
    }
}

/// Start a run of `scenario` (`mode` "in-process" or "distributed") as a job: into the
/// folder `out` if given (replacing the run it holds with `force`), else into a folder
/// of its own that is removed at the end. `figures` draws the PNG figures; `bin_dir` is
/// where the node binaries are.
#[pyfunction]
#[pyo3(signature = (scenario, mode, out = None, force = false, figures = false, bin_dir = None))]
pub fn start_run(
    scenario: Scenario,
    mode: &str,
    out: Option<PathBuf>,
    force: bool,
    figures: bool,
    bin_dir: Option<PathBuf>,
) -> PyResult<Job> {
    let distributed = match mode {
        "in-process" => false,
        "distributed" => true,
        _ => {
            return Err(crate::ScenarioError::new_err(format!(
                "mode must be \"in-process\" or \"distributed\", not {mode:?}"
            )))
        }
    };
    let s = scenario.inner;
    let total = s.schedule.duration;
    Job::start(total, "s", move |shared| -> Outcome {
        let how = How {
            distributed,
            figures,
            bin_dir,
        };
        let path = s.path.clone();
        let finished = match out {
            Some(out) => {
                let dir = run::folder::create(&s.name, Some(&out), force)
                    .with_context(|| path.display().to_string())?;
                run_into(&s, &dir, &how, shared, true)?
            }
            None => {
                let dir = Scratch::new()?;
                run_into(&s, &dir.0, &how, shared, false)?
            }
        };
        Ok(Box::new(finished))
    })
}

/// How to run.
struct How {
    distributed: bool,
    figures: bool,
    bin_dir: Option<PathBuf>,
}

/// The run into `dir` with the sinks of the command line (the figures if asked) and the
/// columns' sink; `keep` says whether `dir` stays.
fn run_into(
    s: &::scenario::Scenario,
    dir: &Path,
    how: &How,
    shared: Arc<Shared>,
    keep: bool,
) -> anyhow::Result<Finished> {
    run::folder::write_file(&dir.join("scenario.toml"), s.text.as_bytes())?;
    let (entry, table) = crate::collect::entry(shared);
    let setup = move || -> anyhow::Result<(RunSetup, ())> {
        let mut sinks = vec![entry];
        if how.figures {
            sinks.push(figures::PlotSink::entry());
        }
        let setup = RunSetup {
            sinks,
            ..RunSetup::quiet()
        };
        Ok((setup, ()))
    };
    let outcome = if how.distributed {
        let opts = leader::Options {
            net: net::NetOptions::default(),
            bin_dir: how.bin_dir.clone(),
            ..leader::Options::default()
        };
        leader::drive::distributed(s, dir, &opts, None, true, setup)
    } else {
        let mut engine = InProcess::new(s)?;
        let (setup, ()) = setup()?;
        run::run_in(s, dir, &mut engine, setup, None)
    }
    .with_context(|| s.path.display().to_string())?;
    let summary = std::fs::read_to_string(dir.join(run::sinks::SUMMARY))
        .with_context(|| format!("reading {}", dir.join(run::sinks::SUMMARY).display()))?;
    let columns = std::mem::take(&mut *table.lock().unwrap_or_else(|e| e.into_inner()));
    Ok(Finished {
        folder: keep.then(|| dir.to_path_buf()),
        names: run::Columns::new(s).names(),
        columns,
        summary,
        steps: outcome.report.steps,
        wall: outcome.report.wall.as_secs_f64(),
    })
}

/// A folder of a run's own, removed when dropped (a run without `out`).
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new() -> anyhow::Result<Scratch> {
        let path = std::env::temp_dir().join(format!("agritrain-py-{:016x}", net::random_id()));
        std::fs::create_dir(&path).with_context(|| format!("creating {}", path.display()))?;
        Ok(Scratch(path))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
