//! `summary.json`: the fluctuations over the steady part beside the paper's values
//! (docs/model.md §7), rows with a lifted-off wheel, the worst energy-balance gap and
//! the run's statistics. Values are read through the [`Columns`] table.
//!
//! What it accumulates is bounded whatever the run's length: counts and extremes, and
//! the steady part's series in a [`Steady`] (exact periods up to
//! [`EXACT_ROWS`](super::steady::EXACT_ROWS) rows, bounded past them). That state,
//! [`SummaryState`], is the summary's part of a checkpoint. The file itself is the
//! typed [`SummaryFile`].

use super::steady::Steady;
use super::{Columns, Row, Sink};
use crate::codec::{decode_part, encode_part};
use crate::stats::RunStats;
use scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The paper's reported fluctuations, peak-to-peak over the steady part (docs/model.md
/// §10): CM v_x and v_y [m/s] by unit index (tractor, hopper, seeder), the tractor's
/// wheel speeds [rpm] and their period [s]. The figures and the viewer show them too.
pub const PAPER_VX: [f64; 3] = [0.25, 0.18, 0.17];
pub const PAPER_VY: [f64; 3] = [1.156, 0.87, 0.86];
pub const PAPER_WHEEL_RPM: f64 = 0.275;
pub const PAPER_WHEEL_PERIOD: f64 = 12.0;

/// Everything the summary has gathered from the rows so far; serialised bit for bit
/// (floats as their bits), so that a run resumed from it writes the same summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryState {
    /// Rows taken, and the time of the latest [s].
    rows: usize,
    #[serde(with = "dynamics::exact")]
    last_time: f64,
    /// Kinetic energy of the first row [J], and the largest |energy balance| [J].
    #[serde(with = "dynamics::exact")]
    k0: f64,
    #[serde(with = "dynamics::exact")]
    worst_balance: f64,
    /// Per unit and wheel: rows with the wheel lifted off (zero load).
    lift_off: Vec<Vec<usize>>,
    /// Per unit: the time a wheel first lifted off, and which (its index).
    #[serde(with = "dynamics::exact")]
    first_lift_off: Vec<Option<f64>>,
    first_lift_off_wheel: Vec<Option<usize>>,
    /// Per unit: the load transfer ratio of largest magnitude, and its time.
    #[serde(with = "dynamics::exact")]
    ltr: Vec<Option<(f64, f64)>>,
    /// Per trailer: the lateral offset of largest magnitude, and its time.
    #[serde(with = "dynamics::exact")]
    offset: Vec<Option<(f64, f64)>>,
    /// Per unit in slip contact: the crab angle and the slip angle of largest magnitude
    /// with their times, the latter's wheel, and the steady part's sums of the crab
    /// angle, the wheel slip and the tractive efficiency (with their count of rows).
    slip: Vec<Option<SlipState>>,
    /// The steady part: per unit vx, vy, vz, then each wheel's speed [rpm].
    steady: Steady,
}

impl SummaryState {
    /// Nothing gathered yet, for units with these numbers of wheels and as many steady
    /// series.
    pub fn empty(wheels: &[usize], series: usize) -> Self {
        SummaryState {
            rows: 0,
            last_time: 0.0,
            k0: 0.0,
            worst_balance: 0.0,
            lift_off: wheels.iter().map(|&w| vec![0; w]).collect(),
            first_lift_off: vec![None; wheels.len()],
            first_lift_off_wheel: vec![None; wheels.len()],
            ltr: vec![None; wheels.len()],
            offset: vec![None; wheels.len().saturating_sub(1)],
            slip: vec![None; wheels.len()],
            steady: Steady::new(series),
        }
    }
}

/// What the summary gathers of a unit in slip contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlipState {
    #[serde(with = "dynamics::exact")]
    crab: Option<(f64, f64)>,
    #[serde(with = "dynamics::exact")]
    slip_angle: Option<(f64, f64)>,
    slip_angle_wheel: Option<usize>,
    #[serde(with = "dynamics::exact")]
    steady_sums: Vec<f64>,
    steady_rows: usize,
}

impl SlipState {
    fn empty() -> Self {
        SlipState {
            crab: None,
            slip_angle: None,
            slip_angle_wheel: None,
            steady_sums: vec![0.0; 3],
            steady_rows: 0,
        }
    }
}

/// `summary.json` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryFile {
    /// Where the steady part begins [s].
    pub steady_from: f64,
    /// Rows written, and the time of the last [s].
    pub rows: usize,
    pub last_time: f64,
    /// The largest |energy balance| over the kinetic energy of the first row (`None`
    /// when the train stood still).
    pub energy_balance_max_gap_relative_to_initial_kinetic: Option<f64>,
    pub units: Vec<UnitSummary>,
    /// How to read the paper's values.
    pub paper: String,
    /// How the run went.
    pub run: RunStats,
}

/// One unit's fluctuations over the steady part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitSummary {
    pub name: String,
    /// CM velocity components, world frame [m/s].
    pub vx: Fluctuation,
    pub vy: Fluctuation,
    pub vz: Fluctuation,
    /// Each wheel's speed [rpm], by `wheel<ij>_rpm`.
    pub wheels: BTreeMap<String, Fluctuation>,
    /// When a wheel of the unit first lifted off (zero load), if one did.
    pub first_lift_off: Option<LiftOff>,
    /// The lateral load transfer ratio (N_left − N_right)/(N_left + N_right) of largest
    /// magnitude over the run, and when (`None` if every wheel was always off).
    pub ltr_extreme: Option<Extreme>,
    /// Behind the tractor: the lateral offset from the tractor's path of largest
    /// magnitude [m], positive to the left, and when.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lateral_offset_extreme: Option<Extreme>,
    /// In slip contact: its crab and slip angles, and a driving unit's traction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slip: Option<SlipSummary>,
}

/// A unit in slip contact (docs/model.md §12).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlipSummary {
    /// The crab angle (heading less the CM velocity's direction) of largest magnitude
    /// [rad], and when; and its mean over the steady part.
    pub crab_extreme: Option<Extreme>,
    pub crab_steady_mean: Option<f64>,
    /// The slip angle of largest magnitude over the unit's wheels [rad], when, and the
    /// wheel's label.
    pub slip_angle_extreme: Option<Extreme>,
    pub slip_angle_wheel: Option<String>,
    /// A driving unit: how its driven wheels pull.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traction: Option<TractionSummary>,
}

/// A driving unit's wheel slip (D497's travel reduction, mean over the driven wheels) and
/// tractive efficiency, means over the steady part [-] (`None` without steady rows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TractionSummary {
    pub wheel_slip_steady_mean: Option<f64>,
    pub tractive_efficiency_steady_mean: Option<f64>,
}

/// The first lift-off of a unit's wheel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LiftOff {
    /// [s]
    pub time: f64,
    /// The wheel's label, e.g. `11`.
    pub wheel: String,
}

/// The value of largest magnitude of a series, with its sign, and its time [s].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Extreme {
    pub value: f64,
    pub time: f64,
}

/// Keep `(value, t)` in `slot` if it is larger in magnitude than what is there (NaN never).
fn extreme(slot: &mut Option<(f64, f64)>, value: f64, t: f64) {
    if value.is_finite() && slot.is_none_or(|(v, _)| value.abs() > v.abs()) {
        *slot = Some((value, t));
    }
}

/// The peak-to-peak fluctuation and period of one series, beside the paper's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fluctuation {
    /// `None` when not finite (no steady rows).
    pub peak_to_peak: Option<f64>,
    /// From crossings of the mean [s]; `None` with fewer than two.
    pub period: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paper_peak_to_peak: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paper_period: Option<f64>,
    /// Rows with the wheel lifted off (wheels only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_off_rows: Option<usize>,
}

/// What the summary says of the paper's values.
const PAPER_NOTE: &str = "Fluctuations are peak-to-peak over the steady part (m/s; wheel speeds in rpm); periods in s from crossings of the mean. The paper's parameters are unpublished: compare shapes and orders, not digits.";

/// Collects the run's statistics and writes `summary.json` at the end.
pub struct Summary {
    path: PathBuf,
    columns: Arc<Columns>,
    steady_from: f64,
    /// Where each unit's series begin in the steady part.
    first_series: Vec<usize>,
    state: SummaryState,
    /// How the run went, filled in by the run at its end.
    pub stats: RunStats,
}

impl Summary {
    pub fn new(path: &Path, scenario: &Scenario, columns: &Arc<Columns>) -> Self {
        let mut first_series = Vec::new();
        let mut series = 0;
        for u in &columns.units {
            first_series.push(series);
            series += 3 + u.wheels.len();
        }
        Self {
            path: path.to_path_buf(),
            steady_from: scenario.steady_from,
            first_series,
            state: SummaryState::empty(
                &columns
                    .units
                    .iter()
                    .map(|u| u.wheels.len())
                    .collect::<Vec<_>>(),
                series,
            ),
            columns: Arc::clone(columns),
            stats: RunStats::default(),
        }
    }

    /// What the summary has gathered so far.
    pub fn state(&self) -> &SummaryState {
        &self.state
    }

    /// Continue from a checkpoint's state, which must be of this train.
    pub fn restore(&mut self, state: SummaryState) -> anyhow::Result<()> {
        let wheels: Vec<usize> = self.columns.units.iter().map(|u| u.wheels.len()).collect();
        let theirs: Vec<usize> = state.lift_off.iter().map(Vec::len).collect();
        anyhow::ensure!(
            theirs == wheels && state.steady.series() == self.state.steady.series(),
            "the summary state is of a train with wheels {theirs:?} and {} series, not {wheels:?} and {}",
            state.steady.series(),
            self.state.steady.series()
        );
        let units = wheels.len();
        let shapes = [
            state.first_lift_off.len(),
            state.first_lift_off_wheel.len(),
            state.ltr.len(),
            state.offset.len() + 1,
            state.slip.len(),
        ];
        anyhow::ensure!(
            shapes.iter().all(|&n| n == units)
                && (state.first_lift_off_wheel.iter().zip(&wheels))
                    .all(|(w, &n)| w.is_none_or(|w| w < n))
                && (state.slip.iter().zip(&wheels)).all(|(s, &n)| {
                    s.as_ref().is_none_or(|s| {
                        s.steady_sums.len() == 3 && s.slip_angle_wheel.is_none_or(|w| w < n)
                    })
                }),
            "the summary state's extremes are not of a train of {units} units"
        );
        self.state = state;
        Ok(())
    }

    /// Rows taken so far.
    pub fn rows(&self) -> usize {
        self.state.rows
    }

    /// Time of the latest row [s].
    pub fn last_time(&self) -> f64 {
        self.state.last_time
    }

    /// Peak-to-peak and period of steady series `i`.
    fn fluctuation(&self, i: usize) -> Fluctuation {
        let s = &self.state.steady;
        Fluctuation {
            peak_to_peak: Some(s.peak_to_peak(i)).filter(|v| v.is_finite()),
            period: s.period(i),
            paper_peak_to_peak: None,
            paper_period: None,
            lift_off_rows: None,
        }
    }

    /// One unit's part of the summary (`i` in train order).
    fn unit(&self, i: usize) -> UnitSummary {
        let u = &self.columns.units[i];
        let s = self.first_series[i];
        let wheels = u
            .wheels
            .iter()
            .enumerate()
            .map(|(w, wc)| {
                let mut v = self.fluctuation(s + 3 + w);
                if i == 0 {
                    v.paper_peak_to_peak = Some(PAPER_WHEEL_RPM);
                    v.paper_period = Some(PAPER_WHEEL_PERIOD);
                }
                v.lift_off_rows = Some(self.state.lift_off[i][w]);
                (format!("wheel{}_rpm", wc.name), v)
            })
            .collect();
        let mut vx = self.fluctuation(s);
        let mut vy = self.fluctuation(s + 1);
        vx.paper_peak_to_peak = PAPER_VX.get(i).copied();
        vy.paper_peak_to_peak = PAPER_VY.get(i).copied();
        let st = &self.state;
        let as_extreme = |e: Option<(f64, f64)>| e.map(|(value, time)| Extreme { value, time });
        UnitSummary {
            name: u.name.clone(),
            vx,
            vy,
            vz: self.fluctuation(s + 2),
            wheels,
            first_lift_off: st.first_lift_off[i].zip(st.first_lift_off_wheel[i]).map(
                |(time, w)| LiftOff {
                    time,
                    wheel: u.wheels[w].name.clone(),
                },
            ),
            ltr_extreme: as_extreme(st.ltr[i]),
            lateral_offset_extreme: i.checked_sub(1).and_then(|k| as_extreme(st.offset[k])),
            slip: st.slip[i].as_ref().map(|sl| {
                let mean = |k: usize| {
                    (sl.steady_rows > 0).then(|| sl.steady_sums[k] / sl.steady_rows as f64)
                };
                let drives = u.slip.as_ref().is_some_and(|c| c.traction.is_some());
                SlipSummary {
                    crab_extreme: as_extreme(sl.crab),
                    crab_steady_mean: mean(0),
                    slip_angle_extreme: as_extreme(sl.slip_angle),
                    slip_angle_wheel: sl.slip_angle_wheel.map(|w| u.wheels[w].name.clone()),
                    traction: drives.then(|| TractionSummary {
                        wheel_slip_steady_mean: mean(1),
                        tractive_efficiency_steady_mean: mean(2),
                    }),
                }
            }),
        }
    }

    /// The summary as written.
    pub fn file(&self) -> SummaryFile {
        let st = &self.state;
        SummaryFile {
            steady_from: self.steady_from,
            rows: st.rows,
            last_time: st.last_time,
            energy_balance_max_gap_relative_to_initial_kinetic: (st.k0 > 0.0)
                .then(|| st.worst_balance / st.k0),
            units: (0..self.columns.units.len())
                .map(|i| self.unit(i))
                .collect(),
            paper: PAPER_NOTE.to_string(),
            run: self.stats.clone(),
        }
    }

    /// Write `summary.json` (after the run, with its statistics).
    pub fn save_file(&self) -> anyhow::Result<()> {
        let text = serde_json::to_string_pretty(&self.file())? + "\n";
        crate::folder::write_file(&self.path, text.as_bytes())?;
        Ok(())
    }
}

impl Sink for Summary {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        let c = &self.columns;
        let st = &mut self.state;
        let t = row[c.time];
        st.rows += 1;
        st.last_time = t;
        if st.rows == 1 {
            st.k0 = row[c.energy.kinetic];
        }
        st.worst_balance = st.worst_balance.max(row[c.energy.balance].abs());
        for (i, (u, lift_off)) in c.units.iter().zip(&mut st.lift_off).enumerate() {
            for (k, (w, n)) in u.wheels.iter().zip(lift_off).enumerate() {
                if row[w.load] == 0.0 {
                    *n += 1;
                    if st.first_lift_off[i].is_none() {
                        st.first_lift_off[i] = Some(t);
                        st.first_lift_off_wheel[i] = Some(k);
                    }
                }
            }
            let ltr = super::columns::load_transfer(&row.samples[i].wheels, &u.sides);
            extreme(&mut st.ltr[i], ltr, t);
        }
        for (slot, &d) in st.offset.iter_mut().zip(&row.totals.lateral_offset) {
            extreme(slot, d, t);
        }
        for (u, slot) in c.units.iter().zip(&mut st.slip) {
            let Some(cols) = &u.slip else { continue };
            let sl = slot.get_or_insert_with(SlipState::empty);
            extreme(&mut sl.crab, row[cols.crab], t);
            for (w, &a) in cols.alpha.iter().enumerate() {
                let before = sl.slip_angle;
                extreme(&mut sl.slip_angle, row[a], t);
                if sl.slip_angle != before {
                    sl.slip_angle_wheel = Some(w);
                }
            }
            if t >= self.steady_from {
                let [slip, efficiency] = cols.traction.map_or([0.0; 2], |[s, e]| [row[s], row[e]]);
                for (sum, v) in sl
                    .steady_sums
                    .iter_mut()
                    .zip([row[cols.crab], slip, efficiency])
                {
                    *sum += v;
                }
                sl.steady_rows += 1;
            }
        }
        if t >= self.steady_from {
            let cols = c.units.iter().flat_map(|u| {
                u.velocity
                    .iter()
                    .chain(u.wheels.iter().map(|w| &w.rpm))
                    .map(|col| row[*col])
            });
            st.steady.push(t, cols);
        }
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }

    fn save(&self, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
        encode_part(&self.state, out)
    }

    fn rewind(&mut self, part: &[u8], _rows: u64) -> anyhow::Result<()> {
        self.restore(decode_part(part, "summary.json")?)
    }
}
