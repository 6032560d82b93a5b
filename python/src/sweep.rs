//! `agritrain.sweep`: a base scenario run with parameters varied, as `coordinator
//! sweep` runs it (the same expansion, merits and `sweep.csv`), either here on every
//! core or case by case elsewhere (Dask): [`SweepPlan::cases`] gives each run's scenario text,
//! [`sweep_case`] runs one on any machine, and [`sweep_merge`] writes the sweep's
//! `sweep.csv` and figures from their outcomes.

use crate::job::{Job, Outcome, ToPython};
use crate::run::Scratch;
use crate::scenario::Scenario;
use anyhow::Context;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use scenario::Limits;
use std::path::{Path, PathBuf};
use std::time::Instant;
use sweep::{Combine, Outcome as RunOutcome, Sweep, Varied};

/// A sweep expanded and checked, before any run (`agritrain._native.SweepPlan`).
#[pyclass(module = "agritrain._native")]
pub struct SweepPlan {
    sweep: Sweep,
    /// The sweep file to copy into the folder, or the one written for a sweep given in
    /// Python.
    file: String,
    /// The base scenario's text, written beside as `base.toml` when it is not the file
    /// it was read from (a scenario changed in Python).
    base: Option<String>,
}

/// Expand a sweep: a sweep file (`file`), or a base scenario with `vary` (key, values)
/// combined by `combine` ("grid" or "zip").
fn expand(
    file: Option<PathBuf>,
    base: Option<Scenario>,
    vary: Vec<(String, Vec<f64>)>,
    combine: &str,
    name: Option<String>,
) -> anyhow::Result<SweepPlan> {
    let limits = Limits::default();
    if let Some(path) = file {
        let sweep = Sweep::load(&path, &limits)?;
        let text = std::fs::read_to_string(&path)?;
        return Ok(SweepPlan {
            sweep,
            file: text,
            base: None,
        });
    }
    let base = base.ok_or_else(|| anyhow::anyhow!("a sweep needs a base scenario"))?;
    let how = match combine {
        "grid" => Combine::Grid,
        "zip" => Combine::Zip,
        _ => anyhow::bail!("combine must be \"grid\" or \"zip\", not {combine:?}"),
    };
    let varied: Vec<Varied> = (vary.into_iter())
        .map(|(key, values)| Varied { key, values })
        .collect();
    let name = name.unwrap_or_else(|| base.inner.name.clone());
    let at = base.inner.path.clone();
    let sweep = Sweep::expand(&name, &at, &base.inner, &varied, how, &limits)
        .map_err(|e| anyhow::anyhow!("{}: {e}", at.display()))?;
    // The sweep file names the base by its path if that file holds the base as it is,
    // else base.toml beside it, which the folder then holds.
    let changed = std::fs::read_to_string(&at).ok().as_deref() != Some(base.inner.text.as_str());
    let named = match changed {
        true => PathBuf::from("base.toml"),
        false => std::path::absolute(&at).unwrap_or(at.clone()),
    };
    Ok(SweepPlan {
        file: sweep_file(&name, &named, &varied, combine),
        base: changed.then(|| base.inner.text.clone()),
        sweep,
    })
}

/// The sweep file that says what a sweep given in Python varied.
fn sweep_file(name: &str, base: &Path, varied: &[Varied], combine: &str) -> String {
    let mut doc = toml_edit::DocumentMut::new();
    doc["name"] = toml_edit::value(name);
    doc["base"] = toml_edit::value(base.display().to_string());
    doc["combine"] = toml_edit::value(combine);
    let mut vary = toml_edit::ArrayOfTables::new();
    for v in varied {
        let mut t = toml_edit::Table::new();
        t["key"] = toml_edit::value(v.key.as_str());
        t["values"] = toml_edit::value(v.values.iter().copied().collect::<toml_edit::Array>());
        vary.push(t);
    }
    doc["vary"] = toml_edit::Item::ArrayOfTables(vary);
    doc.to_string()
}

/// What a finished sweep gives Python: its folder (if kept) and `sweep.csv`.
struct Finished {
    folder: Option<PathBuf>,
    csv: String,
}

impl ToPython for Finished {
    fn to_python<'py>(self: Box<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = PyDict::new(py);
        d.set_item("folder", self.folder)?;
        d.set_item("csv", self.csv)?;
        Ok(d.into_any())
    }
}

/// Write the folder of a sweep from its outcomes: `sweep.toml`, `sweep.csv`, figures.
fn finish(
    plan: &SweepPlan,
    out: Option<PathBuf>,
    outcomes: Vec<RunOutcome>,
    seconds: f64,
) -> anyhow::Result<Finished> {
    let scratch;
    let dir = match &out {
        Some(d) => d.clone(),
        None => {
            scratch = Scratch::new()?;
            scratch.0.clone()
        }
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    std::fs::write(dir.join("sweep.toml"), &plan.file)?;
    if let Some(base) = &plan.base {
        std::fs::write(dir.join("base.toml"), base)?;
    }
    sweep::merge(&plan.sweep, &dir, outcomes, seconds, true)?;
    let csv = std::fs::read_to_string(dir.join("sweep.csv"))?;
    Ok(Finished { folder: out, csv })
}

/// Start a sweep in this process as a job: `jobs` runs at a time (one per core by
/// default), each run's files kept under `out/runs/<k>/` with `keep_runs`.
#[pyfunction]
#[pyo3(signature = (plan, out = None, jobs = None, keep_runs = false))]
pub fn start_sweep(
    plan: PyRef<'_, SweepPlan>,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    keep_runs: bool,
) -> PyResult<Job> {
    let plan = plan.clone_plan();
    let total = plan.sweep.cases.len() as f64;
    if keep_runs && out.is_none() {
        return Err(crate::ScenarioError::new_err(
            "keep_runs needs out: the folder the runs are kept in",
        ));
    }
    Job::start(total, "runs", move |shared| -> Outcome {
        let began = Instant::now();
        let runs = sweep::Runs {
            jobs,
            keep_runs,
            bar: false,
            done: shared.done.clone(),
            stop: shared.stop.clone(),
        };
        let dir = out.clone().unwrap_or_default();
        let outcomes = sweep::run_cases(&plan.sweep, &dir, &runs)?;
        let finished = finish(&plan, out, outcomes, began.elapsed().as_secs_f64())?;
        shared.check()?;
        Ok(Box::new(finished))
    })
}

impl SweepPlan {
    fn clone_plan(&self) -> SweepPlan {
        SweepPlan {
            sweep: self.sweep.clone(),
            file: self.file.clone(),
            base: self.base.clone(),
        }
    }
}

#[pymethods]
impl SweepPlan {
    /// Expand and check a sweep (see [`expand`]).
    #[new]
    #[pyo3(signature = (file = None, base = None, vary = Vec::new(), combine = "grid", name = None))]
    fn new(
        file: Option<PathBuf>,
        base: Option<Scenario>,
        vary: Vec<(String, Vec<f64>)>,
        combine: &str,
        name: Option<String>,
    ) -> PyResult<SweepPlan> {
        // Everything that stops a sweep before it runs is its input's fault (the CLI's
        // exit code 2).
        expand(file, base, vary, combine, name)
            .map_err(|e| crate::ScenarioError::new_err(format!("{e:#}")))
    }

    /// How many runs.
    fn __len__(&self) -> usize {
        self.sweep.cases.len()
    }

    /// The varied keys, in order.
    #[getter]
    fn keys(&self) -> Vec<String> {
        self.sweep.keys.clone()
    }

    /// Each run as [`sweep_case`] takes it: its scenario's text (the varied values set),
    /// the path it is read at (where its relative files are) and its name. The merits
    /// of a run are a function of that text alone.
    fn cases(&self) -> Vec<(String, PathBuf, String)> {
        (self.sweep.cases.iter())
            .map(|c| {
                (
                    c.scenario.text.clone(),
                    c.scenario.path.clone(),
                    c.scenario.name.clone(),
                )
            })
            .collect()
    }

    /// The sweep's name.
    #[getter]
    fn name(&self) -> String {
        self.sweep.name.clone()
    }
}

/// Run one case of a sweep given by [`SweepPlan::cases`] here, without the GIL: the
/// scenario checked again from its text, then run as a sweep runs it. Its merits (or
/// `None`), its error (or `None`) and its wall time [s].
#[pyfunction]
pub fn sweep_case(
    py: Python<'_>,
    text: String,
    path: PathBuf,
    name: String,
) -> (Option<Vec<f64>>, Option<String>, f64) {
    let began = Instant::now();
    let outcome = py.detach(move || {
        let mut scenario = match ::scenario::Scenario::parse(&text, &path) {
            Ok(s) => s,
            Err(e) => {
                return RunOutcome {
                    merits: Err(e.to_string()),
                    wall: began.elapsed().as_secs_f64(),
                }
            }
        };
        scenario.name = name;
        let case = sweep::Case {
            values: Vec::new(),
            scenario,
        };
        sweep::run_case(&case, None)
    });
    match outcome.merits {
        Ok(m) => (Some(m), None, outcome.wall),
        Err(e) => (None, Some(e), outcome.wall),
    }
}

/// Write a sweep's `sweep.toml`, `sweep.csv` and figures into `out` from the outcomes of
/// its cases ([`sweep_case`], in the order of [`SweepPlan::cases`]), wherever they ran;
/// `seconds` is the sweep's wall time.
#[pyfunction]
#[pyo3(signature = (plan, outcomes, seconds, out = None))]
pub fn sweep_merge<'py>(
    py: Python<'py>,
    plan: &SweepPlan,
    outcomes: Vec<(Option<Vec<f64>>, Option<String>, f64)>,
    seconds: f64,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let outcomes = (outcomes.into_iter())
        .map(|(m, e, wall)| RunOutcome {
            merits: match (m, e) {
                (Some(m), None) => Ok(m),
                (_, Some(e)) => Err(e),
                (None, None) => Err("no outcome".into()),
            },
            wall,
        })
        .collect();
    let finished = py
        .detach(|| finish(plan, out, outcomes, seconds))
        .map_err(crate::py_err)?;
    Box::new(finished).to_python(py)
}
