//! A job: a run, a sweep or an analysis going in a thread of its own, so that Python
//! waits on it without the GIL, draws its progress, and cancels it (Ctrl-C) the way a
//! signal stops the command line: the run stops at its next row, its files are
//! finished, and what it computed is kept.

use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

/// The error a cancelled job stops with.
#[derive(Debug)]
pub struct Cancelled;

impl std::fmt::Display for Cancelled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("interrupted (KeyboardInterrupt)")
    }
}

impl std::error::Error for Cancelled {}

/// Whether `e` is a job's cancel, whether bare or as the cause of a failed run (whose
/// error is a field of its own, not its source).
pub fn cancelled(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.is::<Cancelled>()
            || (c.downcast_ref::<run::Failed>())
                .is_some_and(|f| f.error.chain().any(|c| c.is::<Cancelled>()))
    })
}

/// What a job and Python share while it goes.
#[derive(Default)]
pub struct Shared {
    /// The simulated time reached [s], as f64 bits (a run).
    t: AtomicU64,
    /// The steps done or runs done, as the job counts them.
    pub done: Arc<AtomicUsize>,
    /// Set by [`Job::cancel`]: stop at the next row, start no further run.
    pub stop: Arc<AtomicBool>,
    finished: Mutex<Option<Outcome>>,
    ended: Condvar,
}

impl Shared {
    /// The run reached simulated time `t`.
    pub fn reached(&self, t: f64) {
        self.t.store(t.to_bits(), Ordering::Relaxed);
    }

    /// An error if the job was cancelled: the run must stop.
    pub fn check(&self) -> anyhow::Result<()> {
        match self.stop.load(Ordering::SeqCst) {
            true => Err(Cancelled.into()),
            false => Ok(()),
        }
    }
}

/// What a job hands back to Python: built with the GIL held, once it ended.
pub type Outcome = anyhow::Result<Box<dyn ToPython>>;

/// A job's result, turned into Python objects.
pub trait ToPython: Send {
    fn to_python<'py>(self: Box<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>>;
}

/// A job going in its thread (`agritrain._native.Job`).
#[pyclass(module = "agritrain._native")]
pub struct Job {
    shared: Arc<Shared>,
    /// The job's total: simulated seconds of a run, runs of a sweep, speeds of modes.
    #[pyo3(get)]
    total: f64,
    /// What `progress` counts: "s" (simulated time) or "runs".
    #[pyo3(get)]
    unit: &'static str,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Job {
    /// Start `work` in a thread of its own.
    pub fn start(
        total: f64,
        unit: &'static str,
        work: impl FnOnce(Arc<Shared>) -> Outcome + Send + 'static,
    ) -> PyResult<Job> {
        let shared = Arc::new(Shared::default());
        let inside = shared.clone();
        let thread = std::thread::Builder::new()
            .name("agritrain-job".into())
            .spawn(move || {
                let outcome =
                    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(inside.clone())))
                        .unwrap_or_else(|p| Err(run::report::panicked(p)));
                *inside.finished.lock().unwrap_or_else(|e| e.into_inner()) = Some(outcome);
                inside.ended.notify_all();
            })
            .map_err(|e| crate::RunError::new_err(format!("starting a job's thread: {e}")))?;
        Ok(Job {
            shared,
            total,
            unit,
            thread: Some(thread),
        })
    }
}

#[pymethods]
impl Job {
    /// Wait up to `timeout` seconds for the job to end, without the GIL; whether it did.
    fn wait(&self, py: Python<'_>, timeout: f64) -> bool {
        let shared = self.shared.clone();
        let timeout = Duration::try_from_secs_f64(timeout.max(0.0)).unwrap_or(Duration::MAX);
        py.detach(move || {
            let finished = shared.finished.lock().unwrap_or_else(|e| e.into_inner());
            let (finished, _) = shared
                .ended
                .wait_timeout_while(finished, timeout, |f| f.is_none())
                .unwrap_or_else(|e| e.into_inner());
            finished.is_some()
        })
    }

    /// How far the job is, in `unit`: the simulated time reached, or the runs done.
    fn progress(&self) -> f64 {
        match self.unit {
            "s" => f64::from_bits(self.shared.t.load(Ordering::Relaxed)),
            _ => self.shared.done.load(Ordering::SeqCst) as f64,
        }
    }

    /// Ask the job to stop: a run at its next row (its files finished, its summary
    /// saying why it stopped), a sweep before its next run.
    fn cancel(&self) {
        self.shared.stop.store(true, Ordering::SeqCst);
    }

    /// Whether the job was asked to stop.
    fn cancelled(&self) -> bool {
        self.shared.stop.load(Ordering::SeqCst)
    }

    /// The job's result once it ended (waiting for it without the GIL), or its error as
    /// an exception; a result is taken once.
    fn result<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        if let Some(t) = self.thread.take() {
            py.detach(move || t.join()).ok();
        }
        let outcome = self
            .shared
            .finished
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take();
        match outcome {
            Some(Ok(value)) => value.to_python(py),
            Some(Err(e)) => Err(crate::py_err(e)),
            None => Err(crate::RunError::new_err(
                "the job's result was taken already",
            )),
        }
    }
}
