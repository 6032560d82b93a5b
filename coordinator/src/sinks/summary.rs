//! `summary.json`: the fluctuations over the steady part beside the paper's values
//! (docs/model.md §7), rows with a lifted-off wheel, the worst energy-balance gap and
//! the run's statistics. Values are read through the [`Columns`] table.

use super::{Columns, Row, Sink};
use crate::scenario::Scenario;
use dynamics::{peak_to_peak, period};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The paper's reported fluctuations (docs/model.md §7), by unit index.
const PAPER_VX: [f64; 3] = [0.25, 0.18, 0.17];
const PAPER_VY: [f64; 3] = [1.156, 0.87, 0.86];
const PAPER_WHEEL_RPM: f64 = 0.275;
const PAPER_WHEEL_PERIOD: f64 = 12.0;

/// Collects the steady part and writes `summary.json` at the end.
pub struct Summary {
    path: PathBuf,
    columns: Arc<Columns>,
    steady_from: f64,
    t: Vec<f64>,
    /// Per unit: vx, vy, vz, then per wheel speed [rpm].
    series: Vec<Vec<Vec<f64>>>,
    lift_off: Vec<Vec<usize>>,
    worst_balance: f64,
    k0: f64,
    pub rows: usize,
    pub last_time: f64,
    pub stats: serde_json::Value,
}

impl Summary {
    pub fn new(path: &Path, scenario: &Scenario, columns: &Arc<Columns>) -> Self {
        Self {
            path: path.to_path_buf(),
            steady_from: scenario.steady_from,
            series: columns
                .units
                .iter()
                .map(|u| vec![Vec::new(); 3 + u.wheels.len()])
                .collect(),
            lift_off: columns
                .units
                .iter()
                .map(|u| vec![0; u.wheels.len()])
                .collect(),
            columns: Arc::clone(columns),
            t: Vec::new(),
            worst_balance: 0.0,
            k0: 0.0,
            rows: 0,
            last_time: 0.0,
            stats: serde_json::Value::Null,
        }
    }

    fn fluctuation(&self, x: &[f64]) -> serde_json::Value {
        json!({ "peak_to_peak": peak_to_peak(x), "period": period(&self.t, x) })
    }

    /// The summary as JSON.
    pub fn to_json(&self) -> serde_json::Value {
        let units: Vec<serde_json::Value> = self
            .columns
            .units
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let s = &self.series[i];
                let wheel: serde_json::Map<String, serde_json::Value> = u
                    .wheels
                    .iter()
                    .enumerate()
                    .map(|(w, wc)| {
                        let mut v = self.fluctuation(&s[3 + w]);
                        if i == 0 {
                            v["paper_peak_to_peak"] = json!(PAPER_WHEEL_RPM);
                            v["paper_period"] = json!(PAPER_WHEEL_PERIOD);
                        }
                        v["lift_off_rows"] = json!(self.lift_off[i][w]);
                        (format!("wheel{}_rpm", wc.name), v)
                    })
                    .collect();
                let mut vx = self.fluctuation(&s[0]);
                let mut vy = self.fluctuation(&s[1]);
                let vz = self.fluctuation(&s[2]);
                vx["paper_peak_to_peak"] = json!(PAPER_VX.get(i));
                vy["paper_peak_to_peak"] = json!(PAPER_VY.get(i));
                json!({ "name": u.name, "vx": vx, "vy": vy, "vz": vz, "wheels": wheel })
            })
            .collect();
        json!({
            "steady_from": self.steady_from,
            "rows": self.rows,
            "last_time": self.last_time,
            "energy_balance_max_gap_relative_to_initial_kinetic": if self.k0 > 0.0 { json!(self.worst_balance / self.k0) } else { json!(null) },
            "units": units,
            "paper": "Fluctuations are peak-to-peak over the steady part (m/s; wheel speeds in rpm); periods in s from crossings of the mean. The paper's parameters are unpublished: compare shapes and orders, not digits.",
            "run": self.stats,
        })
    }

    /// Write `summary.json` (after the run, with its statistics).
    pub fn save(&self) -> anyhow::Result<()> {
        std::fs::write(
            &self.path,
            serde_json::to_string_pretty(&self.to_json())? + "\n",
        )?;
        Ok(())
    }
}

impl Sink for Summary {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        let c = Arc::clone(&self.columns);
        let t = row[c.time];
        self.rows += 1;
        self.last_time = t;
        if self.rows == 1 {
            self.k0 = row[c.energy.kinetic];
        }
        self.worst_balance = self.worst_balance.max(row[c.energy.balance].abs());
        for (u, lift_off) in c.units.iter().zip(&mut self.lift_off) {
            for (w, n) in u.wheels.iter().zip(lift_off) {
                if row[w.load] == 0.0 {
                    *n += 1;
                }
            }
        }
        if t >= self.steady_from {
            self.t.push(t);
            for (u, series) in c.units.iter().zip(&mut self.series) {
                let cols = u.velocity.iter().chain(u.wheels.iter().map(|w| &w.rpm));
                for (x, col) in series.iter_mut().zip(cols) {
                    x.push(row[*col]);
                }
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}
