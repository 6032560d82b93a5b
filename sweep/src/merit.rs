//! A run's figures of merit, gathered from its rows as a sink: what an engineer compares
//! across a sweep. Peak-to-peak velocities come from the run's summary (its steady part).

use nalgebra::Vector2;
use run::{Columns, Row, Sink};
use std::collections::VecDeque;
use std::sync::Arc;

/// Spacing of the kept points of the tractor's path [m].
const PATH_SPACING: f64 = 0.1;
/// How much of the tractor's path is kept to measure offsets against [m].
const PATH_KEPT: f64 = 300.0;

/// Gathers the figures of merit of one run.
pub struct Merit {
    columns: Arc<Columns>,
    /// The tractor CM's path in the plane, a point every [`PATH_SPACING`].
    path: VecDeque<Vector2<f64>>,
    /// Per trailer: the largest distance of its CM from the tractor's path [m].
    offset: Vec<f64>,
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
            path: VecDeque::new(),
            offset: vec![0.0; trailers],
            hitch: vec![0.0; trailers],
            min_load: f64::INFINITY,
            lift_off: false,
            k0: None,
            worst_balance: 0.0,
        }
    }

    /// The names of [`Merit::values`], in order (after the summary's peak-to-peaks).
    pub fn names(columns: &Columns) -> Vec<String> {
        let mut names = Vec::new();
        for u in columns.units.iter().skip(1) {
            names.push(format!("{}.lateral_offset_max", u.name));
        }
        for u in columns.units.iter().skip(1) {
            names.push(format!("{}.hitch_force_max", u.name));
        }
        names.extend(["tyre_load_min", "lift_off", "energy_balance_gap"].map(String::from));
        names
    }

    /// The values, as [`Merit::names`] lists them: offsets [m], hitch forces [N], the
    /// smallest tyre load [N], 1 if a wheel lifted off (else 0), and the largest
    /// |energy balance| over the first row's kinetic energy.
    pub fn values(&self) -> Vec<f64> {
        let mut v = self.offset.clone();
        v.extend(&self.hitch);
        v.push(self.min_load);
        v.push(f64::from(u8::from(self.lift_off)));
        v.push(match self.k0 {
            Some(k) if k > 0.0 => self.worst_balance / k,
            _ => f64::NAN,
        });
        v
    }

    /// Distance of `p` from the kept path, along its normal: only where `p` projects
    /// inside a segment (a unit still behind the start of the path has no offset yet).
    fn offset_of(&self, p: Vector2<f64>) -> Option<f64> {
        let mut best: Option<f64> = None;
        for (a, b) in self.path.iter().zip(self.path.iter().skip(1)) {
            let ab = b - a;
            let s = (p - a).dot(&ab) / ab.norm_squared();
            if (0.0..=1.0).contains(&s) {
                let d = (p - (a + s * ab)).norm();
                best = Some(best.map_or(d, |b: f64| b.min(d)));
            }
        }
        best
    }
}

impl Sink for Merit {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        let c = Arc::clone(&self.columns);
        let plane =
            |u: usize| Vector2::new(row[c.units[u].position[0]], row[c.units[u].position[1]]);
        let tractor = plane(0);
        if self
            .path
            .back()
            .is_none_or(|last| (tractor - last).norm() >= PATH_SPACING)
        {
            self.path.push_back(tractor);
            if self.path.len() as f64 > PATH_KEPT / PATH_SPACING {
                self.path.pop_front();
            }
        }
        for (i, u) in c.units.iter().enumerate() {
            for w in &u.wheels {
                let load = row[w.load];
                self.min_load = self.min_load.min(load);
                self.lift_off |= load == 0.0;
            }
            if i == 0 {
                continue;
            }
            if let Some(d) = self.offset_of(plane(i)) {
                self.offset[i - 1] = self.offset[i - 1].max(d);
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
