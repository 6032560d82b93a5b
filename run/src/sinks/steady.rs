//! The steady part's fluctuation statistics in bounded memory, for `summary.json`: per
//! series the peak-to-peak range and the mean period of the upward crossings of its
//! mean (with the hysteresis band of [`dynamics::period`]).
//!
//! The range is a running min/max: exact at any length. The period needs the mean and
//! range of the *whole* steady part before its first crossing can be told, which one
//! pass does not know, so it is found in two phases:
//!
//! - **Exact**, up to [`EXACT_ROWS`] rows: every row is kept and the period is
//!   [`dynamics::period`] of the whole series, today's value to the bit. At 20 rows per
//!   second (the shipped scenarios' `output_interval = 0.05`) that is 6553 s of steady
//!   part, 1 h 49 min.
//! - **Streamed**, from the next row on: each series' crossings are counted against the
//!   mean and band of those first [`EXACT_ROWS`] rows (the kept rows are replayed into
//!   the count, then dropped), and every later row only advances the count. Memory is
//!   then a few numbers per series, whatever the length of the run.
//!
//! Accuracy of the streamed period: it is the exact mean period of the crossings of
//! `m_B`, the mean of the first rows, instead of `m`, the mean of all. Where both
//! levels see the same crossings (the series swings well past both bands, as a steady
//! oscillation of amplitude A ≫ |m_B − m| does), each crossing moves along its
//! interpolating chord by (m_B − m)/s, s its slope, and the period, (last − first)
//! crossing time over n − 1 crossings, by at most 2·|m_B − m| / (s_min·(n − 1)): the
//! error falls as the run grows. For a periodic series of period T, |m_B − m| is at most
//! about A·T/(π·D), D the duration of the first rows (the part of a period they hold
//! beyond whole ones): for a sine of the harmonic scenario's T = 4π s that is 6e-4·A,
//! its slope at the crossings is 0.5·A per second, and the period of a 10 000 s run is
//! then within about 3e-6 s of the exact one. A series without a
//! steady state (a drifting mean) has no such bound, nor much of a period about one
//! mean. The test `long_series_period_is_within_the_stated_bound` checks the bound.

use dynamics::{Crossings, Range};
use serde::{Deserialize, Serialize};

/// Rows of the steady part kept exactly: up to this many, the period is today's value.
pub const EXACT_ROWS: usize = 1 << 17;

/// The statistics of several series sampled at the same times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Steady {
    /// Rows kept exactly (the phase changes at the row after).
    budget: usize,
    rows: u64,
    ranges: Vec<Range>,
    phase: Phase,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum Phase {
    /// Every row so far: the times, and each series' values.
    Exact {
        #[serde(with = "dynamics::exact")]
        t: Vec<f64>,
        #[serde(with = "dynamics::exact")]
        x: Vec<Vec<f64>>,
    },
    /// Past the budget: each series' crossings of the mean of its first rows.
    Streamed(Vec<Crossings>),
}

impl Steady {
    /// `series` series, kept exactly up to [`EXACT_ROWS`] rows.
    pub fn new(series: usize) -> Steady {
        Steady::with_budget(series, EXACT_ROWS)
    }

    /// `series` series kept exactly up to `budget` rows (at least 3, the fewest with a
    /// period).
    pub fn with_budget(series: usize, budget: usize) -> Steady {
        assert!(
            budget >= 3,
            "a budget of {budget} rows cannot hold a period"
        );
        Steady {
            budget,
            rows: 0,
            ranges: vec![Range::default(); series],
            phase: Phase::Exact {
                t: Vec::new(),
                x: vec![Vec::new(); series],
            },
        }
    }

    /// How many series.
    pub fn series(&self) -> usize {
        self.ranges.len()
    }

    /// Rows taken so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Whether the periods are still the exact ones (no more rows than the budget).
    pub fn is_exact(&self) -> bool {
        matches!(self.phase, Phase::Exact { .. })
    }

    /// One row: its time and a value per series, in order.
    pub fn push(&mut self, t: f64, values: impl IntoIterator<Item = f64>) {
        if let Phase::Exact { t: times, x } = &self.phase {
            if times.len() == self.budget {
                self.phase = Phase::Streamed(replay(times, x));
            }
        }
        let mut n = 0;
        match &mut self.phase {
            Phase::Exact { t: times, x } => {
                grow(times, self.budget).push(t);
                for ((xs, r), v) in x.iter_mut().zip(&mut self.ranges).zip(values) {
                    grow(xs, self.budget).push(v);
                    r.push(v);
                    n += 1;
                }
            }
            Phase::Streamed(crossings) => {
                for ((c, r), v) in crossings.iter_mut().zip(&mut self.ranges).zip(values) {
                    c.push(t, v);
                    r.push(v);
                    n += 1;
                }
            }
        }
        assert_eq!(
            n,
            self.series(),
            "a row of {n} values for {} series",
            self.series()
        );
        self.rows += 1;
    }

    /// Peak-to-peak range of series `i` (zero before any row).
    pub fn peak_to_peak(&self, i: usize) -> f64 {
        self.ranges[i].peak_to_peak()
    }

    /// Mean period of series `i` (see the module's note for its accuracy past the
    /// budget); `None` with fewer than two crossings.
    pub fn period(&self, i: usize) -> Option<f64> {
        match &self.phase {
            Phase::Exact { t, x } => dynamics::period(t, &x[i]),
            Phase::Streamed(c) => c[i].mean_period(),
        }
    }
}

/// Each series' crossings of its mean, counted over the rows kept.
fn replay(t: &[f64], x: &[Vec<f64>]) -> Vec<Crossings> {
    x.iter()
        .map(|xs| {
            let mut c = Crossings::about_mean(xs);
            for (&t, &v) in t.iter().zip(xs) {
                c.push(t, v);
            }
            c
        })
        .collect()
}

/// The vector, with room for one more value but never more than `budget` in all.
fn grow(v: &mut Vec<f64>, budget: usize) -> &mut Vec<f64> {
    if v.len() == v.capacity() {
        let more = v.len().max(16).min(budget.saturating_sub(v.len())).max(1);
        v.reserve_exact(more);
    }
    v
}

#[cfg(test)]
mod tests;
