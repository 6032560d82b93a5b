//! A run's figures of merit, gathered from its rows as a sink: what an engineer compares
//! across a sweep. Each extreme and count is kept twice, over the steady part (rows with
//! t ≥ `[output] steady_from`) and over the start-up before it, so that the start-up
//! transient (undeformed tyres, the hitch's first jerk) does not stand for the manoeuvre.
//! The peak-to-peak velocities and the traction means come from the run's summary.

use run::sinks::columns::load_transfer;
use run::{Columns, Row, Sink};
use std::sync::Arc;

/// The prefix of the start-up's columns in sweep.csv (`startup.tyre_load_min`, …).
pub const STARTUP: &str = "startup.";

/// The one merit over the whole run: the energy-balance gap.
pub const WHOLE_RUN: &str = "energy_balance_gap";

/// Gathers the figures of merit of one run that its summary does not hold.
pub struct Merit {
    columns: Arc<Columns>,
    steady_from: f64,
    /// The start-up (t < steady_from) and the steady part.
    startup: Part,
    steady: Part,
    k0: Option<f64>,
    worst_balance: f64,
}

/// The extremes of one part of a run; NaN where the part had no row (or no finite value).
#[derive(Debug, Clone)]
struct Part {
    /// Per trailer: the largest |lateral offset| [m], |hitch force| [N] and draft [N].
    offset: Vec<f64>,
    hitch: Vec<f64>,
    draft: Vec<f64>,
    /// The smallest tyre load [N]; 1 if a wheel lifted off, else 0.
    min_load: f64,
    lift_off: f64,
    /// Per unit: the largest |load transfer ratio| [-].
    ltr: Vec<f64>,
    /// The first row with a wheel lifted off [s].
    first_lift_off: f64,
    /// Per unit in slip contact: the largest |crab angle| and |slip angle| [rad].
    crab: Vec<f64>,
    slip_angle: Vec<f64>,
}

/// Keep the larger of `slot` and `v` (a NaN slot takes any finite `v`; NaN `v` never).
fn most(slot: &mut f64, v: f64) {
    if v.is_finite() && (slot.is_nan() || v > *slot) {
        *slot = v;
    }
}

/// Keep the smaller of `slot` and `v`, as [`most`].
fn least(slot: &mut f64, v: f64) {
    if v.is_finite() && (slot.is_nan() || v < *slot) {
        *slot = v;
    }
}

impl Part {
    fn new(columns: &Columns) -> Self {
        let trailers = columns.units.len().saturating_sub(1);
        let slipping = columns.units.iter().filter(|u| u.slip.is_some()).count();
        Part {
            offset: vec![f64::NAN; trailers],
            hitch: vec![f64::NAN; trailers],
            draft: vec![f64::NAN; trailers],
            min_load: f64::NAN,
            lift_off: f64::NAN,
            ltr: vec![f64::NAN; columns.units.len()],
            first_lift_off: f64::NAN,
            crab: vec![f64::NAN; slipping],
            slip_angle: vec![f64::NAN; slipping],
        }
    }

    fn take(&mut self, c: &Columns, row: &Row) {
        let t = row[c.time];
        let mut off = false;
        let mut s = 0;
        for (i, u) in c.units.iter().enumerate() {
            for w in &u.wheels {
                least(&mut self.min_load, row[w.load]);
                off |= row[w.load] == 0.0;
            }
            most(
                &mut self.ltr[i],
                load_transfer(&row.samples[i].wheels, &u.sides).abs(),
            );
            if let Some(sl) = &u.slip {
                most(&mut self.crab[s], row[sl.crab].abs());
                for &a in &sl.alpha {
                    most(&mut self.slip_angle[s], row[a].abs());
                }
                s += 1;
            }
            let Some(k) = i.checked_sub(1) else { continue };
            if let Some(h) = u.hitch {
                let f = (row[h[0]].powi(2) + row[h[1]].powi(2) + row[h[2]].powi(2)).sqrt();
                most(&mut self.hitch[k], f);
            }
            if let Some([draft, _]) = u.drawbar {
                most(&mut self.draft[k], row[draft]);
            }
            if let Some(&d) = row.totals.lateral_offset.get(k) {
                most(&mut self.offset[k], d.abs());
            }
        }
        most(&mut self.lift_off, f64::from(u8::from(off)));
        if off && self.first_lift_off.is_nan() {
            self.first_lift_off = t;
        }
    }

    /// The values, as [`Merit::names`] lists them.
    fn values(&self, columns: &Columns) -> Vec<f64> {
        let mut v = self.offset.clone();
        v.extend(&self.hitch);
        let drawbars = columns.units.iter().skip(1).map(|u| u.drawbar.is_some());
        v.extend(
            self.draft
                .iter()
                .zip(drawbars)
                .filter_map(|(&d, on)| on.then_some(d)),
        );
        v.extend([self.min_load, self.lift_off]);
        v.extend(&self.ltr);
        v.push(self.first_lift_off);
        for (crab, slip) in self.crab.iter().zip(&self.slip_angle) {
            v.extend([*crab, *slip]);
        }
        v
    }
}

impl Merit {
    /// A run of these columns whose steady part begins at `steady_from` [s].
    pub fn new(columns: &Arc<Columns>, steady_from: f64) -> Self {
        Merit {
            columns: Arc::clone(columns),
            steady_from,
            startup: Part::new(columns),
            steady: Part::new(columns),
            k0: None,
            worst_balance: 0.0,
        }
    }

    /// The names of the merits kept per part ([`Merit::steady`], [`Merit::startup`]):
    /// each trailer's largest |lateral offset| [m], |hitch force| [N] and draft [N], the
    /// smallest tyre load [N], lift-off (1 or 0), each unit's largest |load transfer
    /// ratio|, the first lift-off's time [s], and in slip contact the largest |crab
    /// angle| and |slip angle| [rad].
    pub fn names(columns: &Columns) -> Vec<String> {
        let trailers = || columns.units.iter().skip(1);
        let mut names: Vec<String> = Vec::new();
        names.extend(trailers().map(|u| format!("{}.lateral_offset_max", u.name)));
        names.extend(trailers().map(|u| format!("{}.hitch_force_max", u.name)));
        let drawbars = trailers().filter(|u| u.drawbar.is_some());
        names.extend(drawbars.map(|u| format!("{}.hitch_draft_max", u.name)));
        names.extend(["tyre_load_min", "lift_off"].map(String::from));
        names.extend(columns.units.iter().map(|u| format!("{}.ltr_max", u.name)));
        names.push("first_lift_off_time".into());
        for u in columns.units.iter().filter(|u| u.slip.is_some()) {
            names.push(format!("{}.crab_max", u.name));
            names.push(format!("{}.slip_angle_max", u.name));
        }
        names
    }

    /// The merits over the steady part, as [`Merit::names`] lists them.
    pub fn steady(&self) -> Vec<f64> {
        self.steady.values(&self.columns)
    }

    /// The merits over the start-up, as [`Merit::names`] lists them.
    pub fn startup(&self) -> Vec<f64> {
        self.startup.values(&self.columns)
    }

    /// The largest |energy balance| over the whole run, over the first row's kinetic
    /// energy: an audit of the integration, whose balance runs from t = 0, so not split.
    pub fn energy_balance_gap(&self) -> f64 {
        match self.k0 {
            Some(k) if k > 0.0 => self.worst_balance / k,
            _ => f64::NAN,
        }
    }
}

impl Sink for Merit {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        let c = Arc::clone(&self.columns);
        if row[c.time] >= self.steady_from {
            self.steady.take(&c, row);
        } else {
            self.startup.take(&c, row);
        }
        self.k0.get_or_insert(row[c.energy.kinetic]);
        self.worst_balance = self.worst_balance.max(row[c.energy.balance].abs());
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}
