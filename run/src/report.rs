//! How a run went: its [`Report`] when it completed, [`Failed`] when it stopped early.

/// How a run went.
#[derive(Debug, Clone)]
pub struct Report {
    pub steps: u64,
    pub rows: u64,
    pub last_time: f64,
    pub wall: std::time::Duration,
}

/// A run that stopped early: the error, and what was completed and is on disk.
#[derive(Debug, thiserror::Error)]
#[error("{error:#} (last completed step {steps} at t = {} s; {rows} rows on disk){}", seconds(*last_time, *step), resume.as_deref().map(|r| format!("; {r}")).unwrap_or_default())]
pub struct Failed {
    pub error: anyhow::Error,
    /// Where the run can be continued from, if a checkpoint was written (or why its
    /// checkpoint is not to be trusted).
    pub resume: Option<String>,
    pub steps: u64,
    pub rows: u64,
    pub last_time: f64,
    /// The schedule's step, which sets how many decimals a time is printed with.
    pub step: f64,
}

/// A time printed to the precision of the step (0.01 s → "1.90", not 1.9000000000000001).
pub fn seconds(t: f64, step: f64) -> String {
    let decimals = (0..=9)
        .find(|&d| {
            let scaled = step * 10f64.powi(d);
            (scaled - scaled.round()).abs() <= 1e-9 * scaled.abs().max(1.0)
        })
        .unwrap_or(9) as usize;
    format!("{t:.decimals$}")
}

/// A panic caught from a run as the error it reports: "internal error (panic): …".
pub fn panicked(payload: Box<dyn std::any::Any + Send>) -> anyhow::Error {
    let what = (payload.downcast_ref::<&str>().map(|s| s.to_string()))
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_default();
    anyhow::anyhow!("internal error (panic): {what}")
}
