//! The curves of the figures in bounded memory: at most [`POINTS`] (+ 2) points per
//! curve however long the run, decimated as the rows come.
//!
//! Rows are gathered in buckets of `k` consecutive rows, shared by every curve; each
//! bucket keeps, per curve, the row with the least and the one with the greatest value.
//! While a run has at most [`POINTS`] rows every bucket is one row and the curves are
//! the rows themselves, so the figures of short runs are the undecimated ones. When the
//! buckets are full, neighbours merge pairwise (k doubles), so a run of any length ends
//! with between [`POINTS`]/4 and [`POINTS`]/2 buckets of two points each, plus the
//! run's first and latest row, which every curve keeps so that it spans the run.
//!
//! Why min/max per bucket rather than every k-th row: these are fluctuation plots, read
//! for their peaks (the paper's peak-to-peak values, wheel speeds at a lift-off). Every
//! k-th row drops a one-row spike with probability (k − 1)/k and aliases an oscillation
//! near the sampling rate into a slower one; min/max keeps every extreme, so the drawn
//! envelope and the axis range are those of all rows. With 1000–2000 buckets across a
//! plot area about 1450 pixels wide, a bucket is 0.7–1.4 pixels: the figure shows what
//! the full series would, down to about a pixel.

use serde::{Deserialize, Serialize};

/// Points per curve at most (besides the first and latest row); also the longest run
/// drawn undecimated, in rows.
pub const POINTS: usize = 4000;

/// A row's value on a curve: the row's index, its time [s] and the value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub row: u64,
    #[serde(with = "dynamics::exact")]
    pub t: f64,
    #[serde(with = "dynamics::exact")]
    pub v: f64,
}

/// One bucket of one curve: its least and greatest value (a NaN gives way to any number).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Extremes {
    lo: Point,
    hi: Point,
}

impl Extremes {
    fn of(p: Point) -> Extremes {
        Extremes { lo: p, hi: p }
    }

    /// Takes in a later point or bucket (ties keep the earlier row).
    fn merge(&mut self, later: Extremes) {
        if later.lo.v < self.lo.v || self.lo.v.is_nan() {
            self.lo = later.lo;
        }
        if later.hi.v > self.hi.v || self.hi.v.is_nan() {
            self.hi = later.hi;
        }
    }
}

/// Several curves sampled at the same rows, decimated together.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decimated {
    /// Rows per bucket: 1, 2, 4, …
    k: u64,
    rows: u64,
    /// Per curve: its first point, its latest point and its buckets.
    first: Vec<Option<Point>>,
    last: Vec<Option<Point>>,
    buckets: Vec<Vec<Extremes>>,
}

impl Decimated {
    pub fn new(curves: usize) -> Decimated {
        Decimated {
            k: 1,
            rows: 0,
            first: vec![None; curves],
            last: vec![None; curves],
            buckets: vec![Vec::new(); curves],
        }
    }

    /// How many curves.
    pub fn curves(&self) -> usize {
        self.buckets.len()
    }

    /// Rows taken so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// One row: its time and a value per curve, in order.
    pub fn push(&mut self, t: f64, values: impl IntoIterator<Item = f64>) {
        let opens = self.rows.is_multiple_of(self.k);
        if opens {
            while self.buckets[0].len() >= capacity(self.k) {
                self.halve();
            }
        }
        let mut n = 0;
        let curves = self
            .buckets
            .iter_mut()
            .zip(&mut self.first)
            .zip(&mut self.last);
        for (((buckets, first), last), v) in curves.zip(values) {
            let p = Point {
                row: self.rows,
                t,
                v,
            };
            first.get_or_insert(p);
            *last = Some(p);
            match buckets.last_mut() {
                Some(b) if !opens => b.merge(Extremes::of(p)),
                _ => buckets.push(Extremes::of(p)),
            }
            n += 1;
        }
        assert_eq!(
            n,
            self.curves(),
            "a row of {n} values for {} curves",
            self.curves()
        );
        self.rows += 1;
    }

    /// Merges neighbouring buckets pairwise: k doubles.
    fn halve(&mut self) {
        for buckets in &mut self.buckets {
            let merged = buckets
                .chunks(2)
                .map(|pair| {
                    let mut b = pair[0];
                    if let Some(&later) = pair.get(1) {
                        b.merge(later);
                    }
                    b
                })
                .collect();
            *buckets = merged;
        }
        self.k *= 2;
    }

    /// Whether every row is a point still (no bucket holds more than one row).
    pub fn is_whole(&self) -> bool {
        self.k == 1
    }

    /// Times of the first and the latest row [s]; `None` before any (or without curves).
    pub fn span(&self) -> Option<(f64, f64)> {
        Some((
            self.first.first()?.as_ref()?.t,
            self.last.first()?.as_ref()?.t,
        ))
    }

    /// The points of curve `i` in row order: its first row, each bucket's extremes and
    /// its latest row, each row once.
    pub fn points(&self, i: usize) -> Vec<Point> {
        let mut points: Vec<Point> = Vec::with_capacity(2 * self.buckets[i].len() + 2);
        let buckets = self.buckets[i].iter().flat_map(|b| {
            let (a, c) = if b.hi.row < b.lo.row {
                (b.hi, b.lo)
            } else {
                (b.lo, b.hi)
            };
            [a, c]
        });
        for p in self.first[i].into_iter().chain(buckets).chain(self.last[i]) {
            if points.last().is_none_or(|q| q.row < p.row) {
                points.push(p);
            }
        }
        points
    }
}

/// Buckets held at most with k rows each: [`POINTS`] one-row buckets (one point each),
/// half as many of several rows (two points each).
fn capacity(k: u64) -> usize {
    if k == 1 {
        POINTS
    } else {
        POINTS / 2
    }
}

#[cfg(test)]
mod tests;
