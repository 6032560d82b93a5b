//! A sink that keeps the rows of a run in memory, from a time on: for a caller that wants
//! the rows themselves (a test's independent computation over them, a library user).

use super::{Row, Sink};

/// Keeps every row with t ≥ `from` (every row with [`Collect::all`]).
#[derive(Debug, Default)]
pub struct Collect {
    pub from: f64,
    pub rows: Vec<Row>,
}

impl Collect {
    /// Every row.
    pub fn all() -> Collect {
        Collect::since(f64::NEG_INFINITY)
    }

    /// The rows with t ≥ `from` [s].
    pub fn since(from: f64) -> Collect {
        Collect {
            from,
            rows: Vec::new(),
        }
    }
}

impl Sink for Collect {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        if row.t() >= self.from {
            self.rows.push(row.clone());
        }
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}
