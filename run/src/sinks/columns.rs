//! The output schema: every column of `timeseries.csv` as (name, unit, getter), built
//! once per scenario. Every sink reads its values through this table, by the [`Col`]
//! handles it hands out, so a sink cannot ask for a column that does not exist.
//! The units are the README's column table.

use super::totals::{rpm, Totals};
use dynamics::{Powers, TyreSample, Unit, UnitSample, WheelSample};
use nalgebra::Vector3;
use scenario::Scenario;

/// A column of one [`Columns`] table: only the table makes them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Col(usize);

impl Col {
    /// Its place in a row.
    pub fn index(self) -> usize {
        self.0
    }
}

/// How a column's value is read from an output instant.
type Getter = Box<dyn Fn(&[UnitSample], &Totals) -> f64 + Send + Sync>;

/// One output column.
pub struct Column {
    /// CSV header, e.g. `tractor.wheel11.rpm`.
    pub name: String,
    /// SI unit as in the README (`m/s`, `rpm`, `J`, …).
    pub unit: &'static str,
    get: Getter,
}

/// A wheel's columns.
#[derive(Debug, Clone)]
pub struct WheelCols {
    /// Its label, e.g. `11`.
    pub name: String,
    /// ω [rad/s] and the same in rpm.
    pub omega: Col,
    pub rpm: Col,
    /// Tyre load N [N].
    pub load: Col,
}

/// A unit's columns.
#[derive(Debug, Clone)]
pub struct UnitCols {
    pub name: String,
    /// CM position X, Y, Z [m].
    pub position: [Col; 3],
    /// CM velocity, world frame [m/s].
    pub velocity: [Col; 3],
    /// CM velocity in the body frame [m/s]: forward, left, up.
    pub velocity_body: [Col; 3],
    /// The body's angular velocity about its own z axis, the yaw rate [rad/s].
    pub yaw_rate: Col,
    pub wheels: Vec<WheelCols>,
    /// Force at the front hitch, world frame [N] (none for the tractor).
    pub hitch: Option<[Col; 3]>,
    /// The same force on this unit in its drawbar's frame [N]: the draft (along the
    /// unit's heading, positive when pulled forward) and the side force (positive to the
    /// unit's left), by [`drawbar_frame`].
    pub drawbar: Option<[Col; 2]>,
    /// Each wheel's side: +1 left (body +y), −1 right, 0 on the centre line.
    pub sides: Vec<f64>,
    /// Behind the tractor, off flat ground or in slip contact: the lateral offset from
    /// the tractor's path [m].
    pub lateral_offset: Option<Col>,
    /// In slip contact: its crab angle, its wheels' slips and a driving unit's traction.
    pub slip: Option<SlipCols>,
}

/// A unit in slip contact's columns (docs/model.md §12).
#[derive(Debug, Clone)]
pub struct SlipCols {
    /// Crab angle [rad].
    pub crab: Col,
    /// Each wheel's slip angle α [rad] and slip ratio κ [-], in wheel order.
    pub alpha: Vec<Col>,
    pub kappa: Vec<Col>,
    /// A driving unit's wheel slip [-] and tractive efficiency [-].
    pub traction: Option<[Col; 2]>,
}

/// The train's energy columns [J].
#[derive(Debug, Clone, Copy)]
pub struct EnergyCols {
    pub total: Col,
    pub kinetic: Col,
    pub potential: Col,
    pub spring: Col,
    /// E(t) − E(0) − Σ work.
    pub balance: Col,
}

/// Every output column of a scenario, in CSV order, with handles by meaning.
pub struct Columns {
    columns: Vec<Column>,
    pub time: Col,
    /// Steering input [rad]: ψ (`psi`), or an articulated tractor's θ (`theta`).
    pub psi: Col,
    pub units: Vec<UnitCols>,
    pub drive_force: Col,
    pub energy: EnergyCols,
    /// Power [W] and work [J] of each channel, in [`Powers::NAMES`] order.
    pub power: Vec<Col>,
    pub work: Vec<Col>,
    /// A paced run's lateness, wall time minus paced time [s] (the last column; absent
    /// from a run as fast as possible, whose files stay as they were).
    pub lateness: Option<Col>,
}

/// Builds the table column by column.
#[derive(Default)]
struct Builder {
    columns: Vec<Column>,
}

impl Builder {
    fn push(
        &mut self,
        name: String,
        unit: &'static str,
        get: impl Fn(&[UnitSample], &Totals) -> f64 + Send + Sync + 'static,
    ) -> Col {
        self.columns.push(Column {
            name,
            unit,
            get: Box::new(get),
        });
        Col(self.columns.len() - 1)
    }

    /// A value of unit `u`'s sample.
    fn unit(
        &mut self,
        name: String,
        unit: &'static str,
        u: usize,
        f: fn(&UnitSample) -> f64,
    ) -> Col {
        self.push(name, unit, move |s, _| f(&s[u]))
    }

    /// The three components of a vector of unit `u`'s sample, named `<prefix>.<q>`.
    fn vector(
        &mut self,
        prefix: &str,
        names: [&str; 3],
        unit: &'static str,
        u: usize,
        f: fn(&UnitSample) -> &Vector3<f64>,
    ) -> [Col; 3] {
        [0, 1, 2].map(|k| {
            self.push(format!("{prefix}.{}", names[k]), unit, move |s, _| {
                f(&s[u])[k]
            })
        })
    }

    /// A value of wheel `w` of unit `u`.
    fn wheel(
        &mut self,
        name: String,
        unit: &'static str,
        u: usize,
        w: usize,
        f: fn(&WheelSample) -> f64,
    ) -> Col {
        self.push(name, unit, move |s, _| f(&s[u].wheels[w]))
    }

    /// A value of the tyre of wheel `w` of unit `u` (in slip contact).
    fn tyre(
        &mut self,
        name: String,
        unit: &'static str,
        (u, w): (usize, usize),
        f: fn(&TyreSample) -> f64,
    ) -> Col {
        self.push(name, unit, move |s, _| {
            s[u].wheels[w].tyre.as_ref().map_or(f64::NAN, f)
        })
    }

    /// A train-wide value per power channel of the first `count`, named
    /// `<quantity>.<channel>`.
    fn channels(
        &mut self,
        quantity: &str,
        unit: &'static str,
        count: usize,
        f: fn(&Totals, usize) -> f64,
    ) -> Vec<Col> {
        (0..count)
            .map(|k| {
                let name = format!("{quantity}.{}", Powers::NAMES[k]);
                self.push(name, unit, move |_, t| f(t, k))
            })
            .collect()
    }

    /// A train-wide value.
    fn total(&mut self, name: &str, unit: &'static str, f: fn(&Totals) -> f64) -> Col {
        self.push(name.to_string(), unit, move |_, t| f(t))
    }
}

/// The lateral load transfer ratio (N_left − N_right)/(N_left + N_right) of one unit's
/// wheels, left being the body's +y side (a wheel on the centre line counts for
/// neither): 0 for even loads, ±1 when one side has lifted off; NaN with every wheel off.
pub fn load_transfer(wheels: &[WheelSample], sides: &[f64]) -> f64 {
    let (mut left, mut right) = (0.0, 0.0);
    for (w, &side) in wheels.iter().zip(sides) {
        if side > 0.0 {
            left += w.load;
        } else if side < 0.0 {
            right += w.load;
        }
    }
    if left + right > 0.0 {
        (left - right) / (left + right)
    } else {
        f64::NAN
    }
}

/// The hitch force on a unit behind the tractor in its drawbar's frame [N]: x along the
/// unit's heading (its body x axis projected on the horizontal), y to its left, z up.
/// Returns (draft, side): the force that the unit ahead exerts on this one, −F for the
/// column `hitch.f*` F (which is the force on the unit ahead), along x and along y. A
/// drawbar fixed to the body on its centre line points along the heading, so the draft
/// is the pull along the drawbar and the side force the push across it, whatever the
/// world heading (docs/model.md §6). NaN for a sample without a hitch force.
pub fn drawbar_frame(s: &UnitSample) -> [f64; 2] {
    let Some(f) = s.hitch_force else {
        return [f64::NAN; 2];
    };
    let x = s.rotation() * Vector3::x();
    let h = x.xy().normalize();
    [-(f.x * h.x + f.y * h.y), -(-f.x * h.y + f.y * h.x)]
}

impl Columns {
    /// The columns of a scenario's train (see the README for their meaning).
    pub fn new(scenario: &Scenario) -> Columns {
        Self::build(scenario, false)
    }

    /// The columns of a paced run: [`Columns::new`]'s and `lateness` [s].
    pub fn paced(scenario: &Scenario) -> Columns {
        Self::build(scenario, true)
    }

    fn build(scenario: &Scenario, paced: bool) -> Columns {
        let mut b = Builder::default();
        let time = b.unit("time".into(), "s", 0, |s| s.t);
        let input = scenario.steer_input().name();
        let psi = b.unit(input.into(), "rad", 0, |s| s.steer.unwrap_or(0.0));
        let mut units = Vec::new();
        // On other ground than flat: each unit's ground height, load transfer ratio and
        // (behind the tractor) lateral offset from the tractor's path.
        let ground = (!scenario.world.ground.is_flat())
            .then(|| std::sync::Arc::new(scenario.world.ground.clone()));
        // In slip contact: each tyre's slips and forces, each unit's crab angle, the
        // tractor's wheel slip and tractive efficiency, the trailers' lateral offsets and
        // the slip power (absent from a rolling run, whose files stay as they were).
        let slipping = scenario.units.iter().any(|u| u.model.chassis().slips());
        for (u, entry) in scenario.units.iter().enumerate() {
            let n = &entry.name;
            let position = b.vector(n, ["x", "y", "z"], "m", u, |s| &s.position);
            b.vector(n, ["alpha", "beta", "gamma"], "rad", u, |s| &s.angles);
            b.unit(format!("{n}.roll"), "rad", u, |s| s.roll);
            b.unit(format!("{n}.pitch"), "rad", u, |s| s.pitch);
            let velocity = b.vector(n, ["vx", "vy", "vz"], "m/s", u, |s| &s.velocity);
            let body = ["vx_body", "vy_body", "vz_body"];
            let velocity_body = b.vector(n, body, "m/s", u, |s| &s.velocity_body);
            let [_, _, yaw_rate] = b.vector(n, ["wx", "wy", "wz"], "rad/s", u, |s| &s.omega_body);
            let wheels: Vec<(WheelCols, Option<(Col, Col)>)> = (entry.model.chassis().wheels)
                .iter()
                .enumerate()
                .map(|(w, wheel)| {
                    let at = format!("{n}.wheel{}", wheel.name);
                    let cols = WheelCols {
                        name: wheel.name.clone(),
                        omega: b.wheel(format!("{at}.omega"), "rad/s", u, w, |w| w.speed),
                        rpm: b.wheel(format!("{at}.rpm"), "rpm", u, w, |w| rpm(w.speed)),
                        load: b.wheel(format!("{at}.load"), "N", u, w, |w| w.load),
                    };
                    let slips = wheel.tyre.is_some().then(|| {
                        let kappa = b.tyre(format!("{at}.kappa"), "-", (u, w), |t| t.kappa);
                        let alpha = b.tyre(format!("{at}.alpha"), "rad", (u, w), |t| t.alpha);
                        b.tyre(format!("{at}.fx"), "N", (u, w), |t| t.fx);
                        b.tyre(format!("{at}.fy"), "N", (u, w), |t| t.fy);
                        (alpha, kappa)
                    });
                    (cols, slips)
                })
                .collect();
            let slips: Option<Vec<(Col, Col)>> = wheels.iter().map(|(_, s)| *s).collect();
            let wheels: Vec<WheelCols> = wheels.into_iter().map(|(c, _)| c).collect();
            let sides: Vec<f64> = (entry.model.chassis().wheels.iter())
                .map(|w| {
                    if w.centre.y.abs() > 1e-9 {
                        w.centre.y.signum()
                    } else {
                        0.0
                    }
                })
                .collect();
            if let Some(ground) = &ground {
                let g = std::sync::Arc::clone(ground);
                b.push(format!("{n}.ground_z"), "m", move |s, _| {
                    let p = &s[u].position;
                    g.height(p.x, p.y).unwrap_or(f64::NAN)
                });
                let sides = sides.clone();
                b.push(format!("{n}.ltr"), "-", move |s, _| {
                    load_transfer(&s[u].wheels, &sides)
                });
            }
            let lateral_offset = (u > 0 && (ground.is_some() || slipping)).then(|| {
                b.push(format!("{n}.lateral_offset"), "m", move |_, t| {
                    t.lateral_offset[u - 1]
                })
            });
            let slip = slips.map(|slips| SlipCols {
                crab: b.unit(format!("{n}.crab"), "rad", u, |s| {
                    s.crab.unwrap_or(f64::NAN)
                }),
                alpha: slips.iter().map(|s| s.0).collect(),
                kappa: slips.iter().map(|s| s.1).collect(),
                traction: entry.model.drive().is_some().then(|| {
                    [
                        b.unit(format!("{n}.wheel_slip"), "-", u, |s| {
                            s.traction.map_or(f64::NAN, |t| t.slip)
                        }),
                        b.unit(format!("{n}.tractive_efficiency"), "-", u, |s| {
                            s.traction.map_or(f64::NAN, |t| t.efficiency)
                        }),
                    ]
                }),
            });
            let hitch = (!entry.model.is_leader()).then(|| {
                let at = format!("{n}.hitch");
                b.vector(&at, ["fx", "fy", "fz"], "N", u, |s| {
                    s.hitch_force.as_ref().expect("checked: behind the tractor")
                })
            });
            let drawbar = hitch.is_some().then(|| {
                [("draft", 0), ("side", 1)].map(|(q, k)| {
                    b.push(format!("{n}.hitch.{q}"), "N", move |s, _| {
                        drawbar_frame(&s[u])[k]
                    })
                })
            });
            units.push(UnitCols {
                name: n.clone(),
                position,
                velocity,
                velocity_body,
                yaw_rate,
                wheels,
                hitch,
                drawbar,
                sides,
                lateral_offset,
                slip,
            });
        }
        let drive_force = b.unit("drive_force".into(), "N", 0, |s| s.drive_force);
        let total = b.total("energy.total", "J", |t| t.energy);
        let kinetic = b.total("energy.kinetic", "J", |t| t.kinetic);
        let potential = b.total("energy.potential", "J", |t| t.potential);
        let spring = b.total("energy.spring", "J", |t| t.spring);
        let channels = Powers::COUNT - usize::from(!slipping);
        let power = b.channels("power", "W", channels, |t, k| t.power[k]);
        let work = b.channels("work", "J", channels, |t, k| t.work[k]);
        let energy = EnergyCols {
            total,
            kinetic,
            potential,
            spring,
            balance: b.total("energy.balance", "J", |t| t.balance),
        };
        let lateness = paced.then(|| b.total("lateness", "s", |t| t.lateness));
        Columns {
            columns: b.columns,
            time,
            psi,
            units,
            drive_force,
            energy,
            power,
            work,
            lateness,
        }
    }

    /// Every column, in CSV order.
    pub fn iter(&self) -> impl Iterator<Item = &Column> {
        self.columns.iter()
    }

    pub fn len(&self) -> usize {
        self.columns.len()
    }

    pub fn is_empty(&self) -> bool {
        self.columns.is_empty()
    }

    /// The CSV header: every column's name.
    pub fn names(&self) -> Vec<String> {
        self.columns.iter().map(|c| c.name.clone()).collect()
    }

    /// The column of a handle.
    pub fn get(&self, c: Col) -> &Column {
        &self.columns[c.0]
    }

    /// The values of one output instant, in column order.
    pub(super) fn values(&self, samples: &[UnitSample], totals: &Totals) -> Vec<f64> {
        self.columns
            .iter()
            .map(|c| (c.get)(samples, totals))
            .collect()
    }

    /// Whether samples fit this table: one per unit, with its wheels and, behind the
    /// tractor, a hitch force.
    pub(super) fn check(&self, samples: &[UnitSample]) -> anyhow::Result<()> {
        anyhow::ensure!(
            samples.len() == self.units.len(),
            "{} samples for a train of {} units",
            samples.len(),
            self.units.len()
        );
        for (u, s) in self.units.iter().zip(samples) {
            anyhow::ensure!(
                s.wheels.len() == u.wheels.len() && s.hitch_force.is_some() == u.hitch.is_some(),
                "the sample of {} has {} wheels and {} hitch force; its columns {} and {}",
                u.name,
                s.wheels.len(),
                if s.hitch_force.is_some() { "a" } else { "no" },
                u.wheels.len(),
                if u.hitch.is_some() { "one" } else { "none" },
            );
        }
        Ok(())
    }
}
