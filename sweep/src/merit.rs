//! A run's figures of merit, gathered from its rows as a sink: what an engineer compares
//! across a sweep. Peak-to-peak velocities, lateral offsets, load transfer and the first
//! lift-off come from the run's summary; the rest is gathered here.

use run::{Columns, Row, Sink};
use std::sync::Arc;

/// Gathers the figures of merit of one run that its summary does not hold.
pub struct Merit {
    columns: Arc<Columns>,
    /// Per trailer: the largest hitch force [N].
    hitch: Vec<f64>,
    min_load: f64,
    lift_off: bool,
    k0: Option<f64>,
    worst_balance: f64,
}

impl Merit {
    pub fn new(columns: &Arc<Columns>) -> Self {
        let trailers = columns.units.len().saturating_sub(1);
        Merit {
            columns: Arc::clone(columns),
            hitch: vec![0.0; trailers],
            min_load: f64::INFINITY,
            lift_off: false,
            k0: None,
            worst_balance: 0.0,
        }
    }

    /// The names of [`Merit::values`], in order.
    pub fn names(columns: &Columns) -> Vec<String> {
        let mut names = Vec::new();
        for u in columns.units.iter().skip(1) {
            names.push(format!("{}.hitch_force_max", u.name));
        }
        names.extend(["tyre_load_min", "lift_off", "energy_balance_gap"].map(String::from));
        names
    }

    /// The values, as [`Merit::names`] lists them: hitch forces [N], the smallest tyre
    /// load [N], 1 if a wheel lifted off (else 0), and the largest |energy balance| over
    /// the first row's kinetic energy.
    pub fn values(&self) -> Vec<f64> {
        let mut v = self.hitch.clone();
        v.push(self.min_load);
        v.push(f64::from(u8::from(self.lift_off)));
        v.push(match self.k0 {
            Some(k) if k > 0.0 => self.worst_balance / k,
            _ => f64::NAN,
        });
        v
    }
}

impl Sink for Merit {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        let c = Arc::clone(&self.columns);
        for (i, u) in c.units.iter().enumerate() {
            for w in &u.wheels {
                let load = row[w.load];
                self.min_load = self.min_load.min(load);
                self.lift_off |= load == 0.0;
            }
            if i == 0 {
                continue;
            }
            if let Some(h) = u.hitch {
                let f = (row[h[0]].powi(2) + row[h[1]].powi(2) + row[h[2]].powi(2)).sqrt();
                self.hitch[i - 1] = self.hitch[i - 1].max(f);
            }
        }
        self.k0.get_or_insert(row[c.energy.kinetic]);
        self.worst_balance = self.worst_balance.max(row[c.energy.balance].abs());
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}
