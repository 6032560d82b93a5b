//! The files of a run: `timeseries.csv` (a row per output step, written and flushed as
//! the run goes) and `summary.json` (fluctuations over the steady part beside the
//! paper's values, MODEL.md §7).

use crate::scenario::Scenario;
use dynamics::{peak_to_peak, period};
use dynamics::{Powers, UnitSample};
use serde_json::json;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Where a run writes: a new folder under `runs/` named after the scenario and time,
/// unless given.
pub fn run_dir(scenario: &Scenario, out: Option<&Path>) -> PathBuf {
    match out {
        Some(p) => p.to_path_buf(),
        None => {
            let secs = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs());
            PathBuf::from("runs").join(format!("{}-{}", scenario.name, timestamp(secs)))
        }
    }
}

/// UTC time as YYYYMMDD-HHMMSS (civil-from-days, H. Hinnant's algorithm).
fn timestamp(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// Column names of `timeseries.csv` for a train (see README for units).
pub fn columns(scenario: &Scenario) -> Vec<String> {
    let mut c = vec!["time".to_string(), "psi".to_string()];
    for u in &scenario.units {
        let n = &u.name;
        for q in [
            "x", "y", "z", "alpha", "beta", "gamma", "roll", "pitch", "vx", "vy", "vz", "vx_body",
            "vy_body", "vz_body", "wx", "wy", "wz",
        ] {
            c.push(format!("{n}.{q}"));
        }
        for w in &dynamics::Unit::chassis(&u.model).wheels {
            for q in ["omega", "rpm", "load"] {
                c.push(format!("{n}.wheel{}.{q}", w.name));
            }
        }
        if !u.model.is_leader() {
            for q in ["fx", "fy", "fz"] {
                c.push(format!("{n}.hitch.{q}"));
            }
        }
    }
    c.push("drive_force".into());
    for q in ["total", "kinetic", "potential", "spring"] {
        c.push(format!("energy.{q}"));
    }
    for p in Powers::NAMES {
        c.push(format!("power.{p}"));
    }
    for p in Powers::NAMES {
        c.push(format!("work.{p}"));
    }
    c.push("energy.balance".into());
    c
}

/// The values of one row, in [`columns`] order.
pub fn row(samples: &[UnitSample], e0: f64) -> Vec<f64> {
    let mut r = vec![samples[0].t, samples[0].steer.unwrap_or(0.0)];
    for s in samples {
        r.extend_from_slice(s.position.as_slice());
        r.extend_from_slice(s.angles.as_slice());
        r.extend([s.roll, s.pitch]);
        r.extend_from_slice(s.velocity.as_slice());
        r.extend_from_slice(s.velocity_body.as_slice());
        r.extend_from_slice(s.omega_body.as_slice());
        for w in &s.wheels {
            r.extend([w.speed, w.speed * 60.0 / std::f64::consts::TAU, w.load]);
        }
        if let Some(f) = &s.hitch_force {
            r.extend_from_slice(f.as_slice());
        }
    }
    let sum = |f: &dyn Fn(&UnitSample) -> f64| samples.iter().map(f).sum::<f64>();
    let energy = sum(&|s| s.energy());
    r.push(samples[0].drive_force);
    r.extend([
        energy,
        sum(&|s| s.kinetic),
        sum(&|s| s.potential),
        sum(&|s| s.spring),
    ]);
    let powers: Vec<[f64; 5]> = samples.iter().map(|s| s.powers.to_array()).collect();
    let work: Vec<[f64; 5]> = samples.iter().map(|s| s.work.to_array()).collect();
    for k in 0..5 {
        r.push(powers.iter().map(|p| p[k]).sum());
    }
    let mut total_work = 0.0;
    for k in 0..5 {
        let w: f64 = work.iter().map(|p| p[k]).sum();
        total_work += w;
        r.push(w);
    }
    r.push(energy - e0 - total_work);
    r
}

/// Something that takes the output rows of a run.
pub trait Sink {
    /// One output instant, every unit's sample in train order.
    fn write(&mut self, samples: &[UnitSample]) -> anyhow::Result<()>;
    /// The run ended (completed or not): make everything durable.
    fn finish(&mut self) -> anyhow::Result<()>;
}

/// `timeseries.csv`, flushed after every row so a crash loses nothing computed.
pub struct CsvSink {
    out: BufWriter<File>,
    e0: Option<f64>,
    width: usize,
}

impl CsvSink {
    pub fn create(path: &Path, scenario: &Scenario) -> anyhow::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        let cols = columns(scenario);
        writeln!(out, "{}", cols.join(","))?;
        out.flush()?;
        Ok(Self {
            out,
            e0: None,
            width: cols.len(),
        })
    }
}

impl Sink for CsvSink {
    fn write(&mut self, samples: &[UnitSample]) -> anyhow::Result<()> {
        let e0 = *self
            .e0
            .get_or_insert_with(|| samples.iter().map(UnitSample::energy).sum());
        let r = row(samples, e0);
        anyhow::ensure!(
            r.len() == self.width,
            "row of {} values for {} columns",
            r.len(),
            self.width
        );
        // `{:?}` prints the shortest text that reads back to the same f64: lossless.
        let line: Vec<String> = r.iter().map(|v| format!("{v:?}")).collect();
        writeln!(self.out, "{}", line.join(","))?;
        self.out.flush()?;
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_all()?;
        Ok(())
    }
}

/// The paper's reported fluctuations (MODEL.md §7), by unit index.
const PAPER_VX: [f64; 3] = [0.25, 0.18, 0.17];
const PAPER_VY: [f64; 3] = [1.156, 0.87, 0.86];
const PAPER_WHEEL_RPM: f64 = 0.275;
const PAPER_WHEEL_PERIOD: f64 = 12.0;

/// Collects the steady part and writes `summary.json` at the end.
pub struct Summary {
    path: PathBuf,
    steady_from: f64,
    names: Vec<(String, Vec<String>)>,
    t: Vec<f64>,
    /// Per unit: vx, vy, vz, then per wheel speed [rpm].
    series: Vec<Vec<Vec<f64>>>,
    lift_off: Vec<Vec<usize>>,
    worst_balance: f64,
    e0: Option<f64>,
    k0: f64,
    pub rows: usize,
    pub last_time: f64,
    pub stats: serde_json::Value,
}

impl Summary {
    pub fn new(path: &Path, scenario: &Scenario) -> Self {
        let names: Vec<(String, Vec<String>)> = scenario
            .units
            .iter()
            .map(|u| {
                let wheels = dynamics::Unit::chassis(&u.model)
                    .wheels
                    .iter()
                    .map(|w| w.name.clone())
                    .collect();
                (u.name.clone(), wheels)
            })
            .collect();
        Self {
            path: path.to_path_buf(),
            steady_from: scenario.steady_from,
            series: names
                .iter()
                .map(|(_, w)| vec![Vec::new(); 3 + w.len()])
                .collect(),
            lift_off: names.iter().map(|(_, w)| vec![0; w.len()]).collect(),
            names,
            t: Vec::new(),
            worst_balance: 0.0,
            e0: None,
            k0: 0.0,
            rows: 0,
            last_time: 0.0,
            stats: serde_json::Value::Null,
        }
    }

    fn fluctuation(&self, t: &[f64], x: &[f64]) -> serde_json::Value {
        json!({ "peak_to_peak": peak_to_peak(x), "period": period(t, x) })
    }

    /// The summary as JSON.
    pub fn to_json(&self) -> serde_json::Value {
        let units: Vec<serde_json::Value> = self
            .names
            .iter()
            .enumerate()
            .map(|(i, (name, wheels))| {
                let s = &self.series[i];
                let wheel: serde_json::Map<String, serde_json::Value> = wheels
                    .iter()
                    .enumerate()
                    .map(|(w, n)| {
                        let mut v = self.fluctuation(&self.t, &s[3 + w]);
                        if i == 0 {
                            v["paper_peak_to_peak"] = json!(PAPER_WHEEL_RPM);
                            v["paper_period"] = json!(PAPER_WHEEL_PERIOD);
                        }
                        v["lift_off_rows"] = json!(self.lift_off[i][w]);
                        (format!("wheel{n}_rpm"), v)
                    })
                    .collect();
                let mut vx = self.fluctuation(&self.t, &s[0]);
                let mut vy = self.fluctuation(&self.t, &s[1]);
                let vz = self.fluctuation(&self.t, &s[2]);
                vx["paper_peak_to_peak"] = json!(PAPER_VX.get(i));
                vy["paper_peak_to_peak"] = json!(PAPER_VY.get(i));
                json!({ "name": name, "vx": vx, "vy": vy, "vz": vz, "wheels": wheel })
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
}

impl Sink for Summary {
    fn write(&mut self, samples: &[UnitSample]) -> anyhow::Result<()> {
        let t = samples[0].t;
        self.rows += 1;
        self.last_time = t;
        let energy: f64 = samples.iter().map(UnitSample::energy).sum();
        let e0 = *self.e0.get_or_insert(energy);
        if self.rows == 1 {
            self.k0 = samples.iter().map(|s| s.kinetic).sum();
        }
        let work: f64 = samples.iter().map(|s| s.work.total()).sum();
        self.worst_balance = self.worst_balance.max((energy - e0 - work).abs());
        for (i, s) in samples.iter().enumerate() {
            for (w, ws) in s.wheels.iter().enumerate() {
                if ws.load == 0.0 {
                    self.lift_off[i][w] += 1;
                }
            }
        }
        if t >= self.steady_from {
            self.t.push(t);
            for (i, s) in samples.iter().enumerate() {
                let series = &mut self.series[i];
                for (k, x) in series.iter_mut().take(3).enumerate() {
                    x.push(s.velocity[k]);
                }
                for (w, ws) in s.wheels.iter().enumerate() {
                    series[3 + w].push(ws.speed * 60.0 / std::f64::consts::TAU);
                }
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}

impl Summary {
    /// Write `summary.json` (after the run, with its statistics).
    pub fn save(&self) -> anyhow::Result<()> {
        std::fs::write(
            &self.path,
            serde_json::to_string_pretty(&self.to_json())? + "\n",
        )?;
        Ok(())
    }
}
