//! The sink a Python run adds: it keeps every row by column (the `Result.columns` of
//! NumPy arrays, the same numbers as `timeseries.csv`), tells the job how far the run
//! is, and stops the run at the next row once the job is cancelled.

use crate::job::Shared;
use run::{Row, Sink, SinkEntry};
use std::sync::{Arc, Mutex};

/// The columns of a run's rows, in the CSV's order.
pub type Table = Arc<Mutex<Vec<Vec<f64>>>>;

/// Keeps the rows by column; reports and obeys the job.
struct Columns {
    table: Table,
    shared: Arc<Shared>,
}

impl Sink for Columns {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        let mut table = self.table.lock().unwrap_or_else(|e| e.into_inner());
        for (column, &v) in table.iter_mut().zip(row.values()) {
            column.push(v);
        }
        self.shared.reached(row.t());
        // After the row is kept everywhere before this sink (the CSV first): a cancel
        // loses nothing the run computed.
        self.shared.check()
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }

    fn rewind(&mut self, _part: &[u8], rows: u64) -> anyhow::Result<()> {
        let mut table = self.table.lock().unwrap_or_else(|e| e.into_inner());
        for column in table.iter_mut() {
            column.truncate(rows as usize);
        }
        Ok(())
    }
}

/// The sink's registration, and the table it fills.
pub fn entry(shared: Arc<Shared>) -> (SinkEntry, Table) {
    let table: Table = Arc::default();
    let filled = table.clone();
    let entry = SinkEntry::new("python", move |ctx, _| {
        // Room for every row the schedule makes (the limits bound it), so no column grows
        // by copying itself.
        let rows = ctx.scenario.schedule.rows().min(1e6) as usize + 1;
        *filled.lock().unwrap_or_else(|e| e.into_inner()) =
            vec![Vec::with_capacity(rows); ctx.columns.names().len()];
        Ok(Some(Box::new(Columns {
            table: filled,
            shared,
        }) as Box<dyn Sink>))
    });
    (entry, table)
}
