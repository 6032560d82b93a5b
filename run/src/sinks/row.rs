//! One output instant, computed once for every sink: the units' samples, the train-wide
//! totals (energies, powers, works, the energy balance against E(0)) and the value of
//! every column of the [`Columns`] table.

use super::columns::{Col, Columns};
use super::totals::Totals;
use super::track::Track;
use dynamics::UnitSample;
use std::sync::Arc;

/// One output instant: every unit's sample in train order, the totals and the value
/// of every column.
#[derive(Debug, Clone)]
pub struct Row {
    pub samples: Vec<UnitSample>,
    pub totals: Totals,
    /// E(0), the total energy of the run's first row [J].
    pub e0: f64,
    values: Vec<f64>,
}

impl Row {
    /// Simulation time [s].
    pub fn t(&self) -> f64 {
        self.samples[0].t
    }

    /// Every column's value, in column order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
}

impl std::ops::Index<Col> for Row {
    type Output = f64;

    fn index(&self, c: Col) -> &f64 {
        &self.values[c.index()]
    }
}

/// Makes the rows of one run, in order: it keeps E(0) from the first, and the
/// tractor's path that the trailers' offsets are measured from.
pub struct Rows {
    columns: Arc<Columns>,
    e0: Option<f64>,
    track: Track,
    /// The lateness of the next row (paced runs).
    lateness: f64,
}

impl Rows {
    pub fn new(columns: Arc<Columns>) -> Rows {
        Rows {
            columns,
            e0: None,
            track: Track::default(),
            lateness: 0.0,
        }
    }

    /// Continue a run whose first row had total energy `e0` and whose tractor drove
    /// `track` (a checkpoint's).
    pub fn continuing(columns: Arc<Columns>, e0: Option<f64>, track: Track) -> Rows {
        Rows {
            columns,
            e0,
            track,
            lateness: 0.0,
        }
    }

    /// The lateness of the rows from now on, if the run is paced.
    pub fn set_lateness(&mut self, lateness: Option<f64>) {
        self.lateness = lateness.unwrap_or(0.0);
    }

    /// E(0), once the first row is made.
    pub fn e0(&self) -> Option<f64> {
        self.e0
    }

    /// The tractor's path so far.
    pub fn track(&self) -> &Track {
        &self.track
    }

    /// The next output instant, from every unit's sample; an error if the samples do
    /// not fit the table.
    pub fn row(&mut self, samples: Vec<UnitSample>) -> anyhow::Result<Row> {
        self.columns.check(&samples)?;
        let mut totals = Totals::new(&samples, self.e0);
        totals.lateness = self.lateness;
        totals.lateral_offset = self.track.advance(&samples);
        let e0 = *self.e0.get_or_insert(totals.energy);
        let values = self.columns.values(&samples, &totals);
        Ok(Row {
            samples,
            totals,
            e0,
            values,
        })
    }
}
