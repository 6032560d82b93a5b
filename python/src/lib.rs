//! # agritrain._native
//!
//! The Rust side of the Python package `agritrain`: scenarios ([`scenario`]), runs in
//! process or over nodes ([`run`]), sweeps ([`sweep`]) and modes ([`modes`]), each going
//! in a thread of its own while Python holds a [`job::Job`] that it waits on without the
//! GIL, reads the progress of, and cancels. It links the run library and the
//! distributed engine (`run`, `leader`), never the command line (`coordinator`). The
//! Python layer (`python/agritrain/`) turns what a job returns into NumPy arrays, a
//! progress bar and exceptions.

mod collect;
mod job;
mod modes;
mod run;
mod scenario;
mod sweep;

use pyo3::prelude::*;

pyo3::create_exception!(
    agritrain,
    ScenarioError,
    pyo3::exceptions::PyValueError,
    "A scenario, a key or a value that is wrong: the message is the command line's."
);
pyo3::create_exception!(
    agritrain,
    RunError,
    pyo3::exceptions::PyRuntimeError,
    "A run, a sweep or an analysis that failed: the message is the command line's."
);
pyo3::create_exception!(
    agritrain,
    Interrupted,
    pyo3::exceptions::PyRuntimeError,
    "A job stopped by cancel() (Ctrl-C in Python): what it computed up to then is kept."
);

/// An error as the command line prints it (`error: {e:#}`, without the `error: `):
/// a [`ScenarioError`] for bad input (the CLI's exit code 2), an [`Interrupted`] for a
/// cancelled job, a [`RunError`] otherwise.
pub(crate) fn py_err(e: anyhow::Error) -> PyErr {
    let text = format!("{e:#}");
    if e.chain().any(|c| c.is::<::scenario::ScenarioError>()) {
        ScenarioError::new_err(text)
    } else if job::cancelled(&e) {
        Interrupted::new_err(text)
    } else {
        RunError::new_err(text)
    }
}

/// agritrain's native module: the scenario, the jobs, the exceptions.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("Interrupted", py.get_type::<Interrupted>())?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<job::Job>()?;
    m.add_class::<sweep::SweepPlan>()?;
    m.add_function(wrap_pyfunction!(run::start_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::start_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_case, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_merge, m)?)?;
    m.add_function(wrap_pyfunction!(modes::start_modes, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
