//! `agritrain.modes`: the train linearised about its steady run at each speed, as
//! `coordinator modes` analyses it (the same `modes.csv` rows and critical speeds).

use crate::job::{Job, Outcome, ToPython};
use crate::run::Scratch;
use crate::scenario::Scenario;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// What a finished analysis gives Python: its folder (if kept), `modes.csv` and
/// `critical_speeds.json`.
struct Finished {
    folder: Option<PathBuf>,
    csv: String,
    critical: String,
}

impl ToPython for Finished {
    fn to_python<'py>(self: Box<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = PyDict::new(py);
        d.set_item("folder", self.folder)?;
        d.set_item("csv", self.csv)?;
        d.set_item("critical", self.critical)?;
        Ok(d.into_any())
    }
}

/// Start the modes analysis of `scenario` as a job: at `speeds` [m/s] (default: around
/// its start speed), about `about` ("straight" or "turn"), critical speeds to
/// `tolerance` [m/s]; into `out` if given (replacing an analysis with `force`), with the
/// figures and `modes.rrd` if `figures`.
#[pyfunction]
#[pyo3(signature = (scenario, speeds = None, about = "straight", tolerance = modes::TOLERANCE, out = None, force = false, figures = false))]
pub fn start_modes(
    scenario: Scenario,
    speeds: Option<Vec<f64>>,
    about: &str,
    tolerance: f64,
    out: Option<PathBuf>,
    force: bool,
    figures: bool,
) -> PyResult<Job> {
    let about = modes::about(about).map_err(crate::py_err)?;
    let s = scenario.inner;
    let total = speeds
        .as_ref()
        .map_or_else(|| modes::speeds::around(s.start.speed).len(), Vec::len);
    Job::start(total as f64, "speeds", move |_| -> Outcome {
        let scratch = match out {
            Some(_) => None,
            None => Some(Scratch::new()?),
        };
        let dir = out
            .clone()
            .or_else(|| scratch.as_ref().map(|d| d.0.clone()));
        let opts = modes::ModesOptions {
            scenario: s.path.clone(),
            out: dir,
            force,
            speeds,
            about,
            tolerance,
            quiet: true,
            figures,
            limits: s.limits,
        };
        let done = modes::modes_of(&s, &opts)?;
        let read = |f: &str| std::fs::read_to_string(done.dir.join(f));
        Ok(Box::new(Finished {
            folder: out,
            csv: read(modes::FILES[0])?,
            critical: read(modes::FILES[1])?,
        }))
    })
}
