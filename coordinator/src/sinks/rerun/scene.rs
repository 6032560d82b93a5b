//! What the recording draws, derived once from the scenario: each unit's geometry
//! (body, wheels, hitches, tool line) and the time-series panels with the columns of
//! the [`Columns`] table they show.

use crate::scenario::{Scenario, UnitEntry};
use crate::sinks::plots::PALETTE;
use crate::sinks::{Col, Columns};
use dynamics::{Outline, Powers, Steer, SteerInput, Unit, UnitModel};
use nalgebra::Matrix3;
use nalgebra::Vector3;

/// Length of a hitch-force arrow per newton [m/N]: 1 m per 10 kN.
pub const HITCH_FORCE_SCALE: f64 = 1e-4;
/// Length of a tyre-load arrow per newton [m/N]: 1 m per 20 kN.
pub const TYRE_LOAD_SCALE: f64 = 5e-5;
/// Chassis colours by unit: the tractor, the hopper, then the seeders.
const UNIT_COLOURS: [[u8; 3]; 3] = [[54, 124, 43], [235, 190, 30], [190, 105, 45]];

/// A wheel as drawn: body-frame centre, size, whether it steers.
pub(super) struct WheelGeom {
    /// Its label, e.g. "11", and the entity of its frame, a child of the unit's.
    pub name: String,
    pub path: String,
    pub centre: Vector3<f64>,
    pub radius: f64,
    pub width: f64,
    pub steered: bool,
}

/// A unit as drawn: its outline (`dynamics::Unit::outline`) placed in the recording.
pub(super) struct UnitGeom {
    pub name: String,
    /// Entity of its body frame: `world/train/<unit>`.
    pub path: String,
    pub colour: [u8; 3],
    /// Body box, hitches and tool line, body coordinates.
    pub outline: Outline,
    pub wheels: Vec<WheelGeom>,
    /// The angle its steering law prescribes (ψ, or θ of an articulated tractor).
    pub steer_input: SteerInput,
    /// The unit, for its wheels' steer angles.
    model: UnitModel,
}

impl UnitGeom {
    pub fn new(entry: &UnitEntry, index: usize) -> Self {
        let model = &entry.model;
        let outline = model.outline();
        let path = format!("world/train/{}", entry.name);
        let wheels = model
            .chassis()
            .wheels
            .iter()
            .zip(&outline.wheels)
            .map(|(w, o)| WheelGeom {
                name: w.name.clone(),
                path: format!("{path}/wheel{}", w.name),
                centre: o.centre,
                radius: o.radius,
                width: o.width,
                steered: w.steer != Steer::None,
            })
            .collect();
        Self {
            name: entry.name.clone(),
            path,
            colour: UNIT_COLOURS[index.min(UNIT_COLOURS.len() - 1)],
            outline,
            wheels,
            steer_input: model.steered_by().unwrap_or(SteerInput::Psi),
            model: model.clone(),
        }
    }

    /// The pose of a hinged half-frame at time `t`, in the unit's body frame: the hinge
    /// point and R_Z(θ) (docs/model.md §2), if the unit has one.
    pub fn hinged_pose(&self, t: f64) -> Option<(Vector3<f64>, Matrix3<f64>)> {
        let h = self.outline.hinged.as_ref()?;
        let (s, c) = self.model.steer_input(t).unwrap_or(0.0).sin_cos();
        let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        Some((h.hinge, rz))
    }

    /// Centre of wheel `w` at time `t`, body coordinates: a hinged half-frame's wheels
    /// swung about the hinge.
    pub fn wheel_centre(&self, w: usize, t: f64) -> Vector3<f64> {
        let c = self.wheels[w].centre;
        match (self.hinged_pose(t), &self.outline.hinged) {
            (Some((hinge, rz)), Some(h)) if h.wheels.contains(&w) => hinge + rz * (c - hinge),
            _ => c,
        }
    }

    /// Steer angle of wheel `w` at time `t` [rad] (zero for unsteered wheels).
    pub fn wheel_steer(&self, w: usize, t: f64) -> f64 {
        self.model.wheel_steer(w, t)
    }
}

/// Where a plotted value comes from: columns of the [`Columns`] table.
pub(super) enum Value {
    Column(Col),
    /// Total energy change E − E(0).
    EnergyChange(Col),
    Sum(Vec<Col>),
    /// A wheel's steer angle.
    Steer {
        unit: usize,
        wheel: usize,
    },
}

/// One time series: an entity with one scalar per output row.
pub(super) struct Series {
    pub path: String,
    pub name: String,
    pub colour: [u8; 3],
    pub value: Value,
}

/// A time-series panel of the layout.
pub(super) struct Panel {
    pub title: String,
    pub origin: String,
    pub series: Vec<Series>,
}

/// Everything drawn, derived once from the scenario.
pub(super) struct Scene {
    pub units: Vec<UnitGeom>,
    pub panels: Vec<Panel>,
    /// Centre and half-size of the ground grid, and its spacing [m].
    pub ground: ([f64; 2], f64, f64),
    /// The tractor's start (X, Y, heading) and how far the run can take it [m].
    pub start: [f64; 3],
    pub reach: f64,
}

impl Scene {
    pub fn new(scenario: &Scenario, columns: &Columns) -> Self {
        let units: Vec<UnitGeom> = scenario
            .units
            .iter()
            .enumerate()
            .map(|(i, u)| UnitGeom::new(u, i))
            .collect();
        let s = &scenario.start;
        Self {
            panels: panels(columns, &units),
            units,
            ground: ground(scenario),
            start: [s.x, s.y, s.heading],
            reach: reach(scenario),
        }
    }
}

/// A panel's series as (entity leaf, name, value).
type Entries = Vec<(String, String, Value)>;

/// A panel of series coloured in order, under `/plots/<origin>`.
fn panel(title: &str, origin: &str, series: Entries) -> Panel {
    Panel {
        title: title.to_string(),
        origin: format!("/plots/{origin}"),
        series: series
            .into_iter()
            .enumerate()
            .map(|(i, (leaf, name, value))| Series {
                path: format!("plots/{origin}/{leaf}"),
                name,
                colour: PALETTE[i % PALETTE.len()],
                value,
            })
            .collect(),
    }
}

/// The time-series panels: Figs. 6 and 7 of the paper, ψ, hitch forces, tyre loads and
/// the energy audit, with the values of the CSV columns of the same names.
fn panels(columns: &Columns, units: &[UnitGeom]) -> Vec<Panel> {
    let leader = &columns.units[0];
    let fig6 = leader.wheels.iter().map(|w| {
        let n = &w.name;
        (
            format!("omega{n}"),
            format!("ω{n} [rpm]"),
            Value::Column(w.rpm),
        )
    });
    let mut out = vec![panel(
        "Fig. 6: tractor wheel speeds ω [rpm]",
        "fig6_wheel_speeds",
        fig6.collect(),
    )];
    for (k, (q, sub)) in ["vx", "vy", "vz"].iter().zip(["x", "y", "z"]).enumerate() {
        let series = columns.units.iter().map(|u| {
            let name = format!("{} v_{sub} [m/s]", u.name);
            (u.name.clone(), name, Value::Column(u.velocity[k]))
        });
        let title = format!("Fig. 7: CM velocity v_{sub} [m/s]");
        out.push(panel(&title, &format!("fig7_{q}"), series.collect()));
    }
    // ψ of a steered tractor, θ of an articulated one, where ψ is.
    let input = units[0].steer_input;
    let mut steering: Entries = vec![(
        input.name().into(),
        format!("{} [rad]", input.symbol()),
        Value::Column(columns.psi),
    )];
    for (w, g) in units[0].wheels.iter().enumerate() {
        if g.steered {
            let n = &g.name;
            let name = format!("ψ{n} (Ackermann) [rad]");
            steering.push((format!("psi{n}"), name, Value::Steer { unit: 0, wheel: w }));
        }
    }
    let title = match input {
        SteerInput::Psi => "Steering ψ [rad]",
        SteerInput::Theta => "Articulation θ [rad]",
    };
    out.push(panel(title, "steering", steering));
    let mut hitch = Vec::new();
    for u in &columns.units {
        for (k, (q, sub)) in ["fx", "fy", "fz"].iter().zip(["x", "y", "z"]).enumerate() {
            if let Some(f) = u.hitch {
                let name = format!("{} F_{sub} [N]", u.name);
                hitch.push((format!("{}/{q}", u.name), name, Value::Column(f[k])));
            }
        }
    }
    out.push(panel("Hitch forces F [N]", "hitch_forces", hitch));
    let mut loads = Vec::new();
    for u in &columns.units {
        for w in &u.wheels {
            let n = &w.name;
            let name = format!("{} N{n} [N]", u.name);
            loads.push((format!("{}/wheel{n}", u.name), name, Value::Column(w.load)));
        }
    }
    out.push(panel("Tyre loads N [N]", "tyre_loads", loads));
    let total = columns.energy.total;
    debug_assert_eq!(columns.work.len(), Powers::NAMES.len());
    out.push(panel(
        "Energy [J]",
        "energy",
        vec![
            ("total".into(), "E [J]".into(), Value::Column(total)),
            (
                "change".into(),
                "E − E(0) [J]".into(),
                Value::EnergyChange(total),
            ),
            (
                "work".into(),
                "Σ work [J]".into(),
                Value::Sum(columns.work.clone()),
            ),
        ],
    ));
    let balance = Value::Column(columns.energy.balance);
    let name = "E − E(0) − Σ work [J]";
    out.push(panel(
        &format!("Energy balance {name}"),
        "energy_balance",
        vec![("balance".into(), name.into(), balance)],
    ));
    out
}

/// How far the tractor can drive in the run: start or set speed, whichever is higher.
fn reach(scenario: &Scenario) -> f64 {
    let set_speed = scenario
        .units
        .first()
        .and_then(|u| u.model.drive())
        .map_or(0.0, |d| d.set_speed);
    scenario.start.speed.max(set_speed) * scenario.schedule.duration
}

/// A ground grid that holds any path the run can drive: centred on the start, as far
/// out as the set speed takes the train in the run, with at most ~100 lines a side.
fn ground(scenario: &Scenario) -> ([f64; 2], f64, f64) {
    let half = reach(scenario) + 20.0;
    let spacing = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0]
        .into_iter()
        .find(|s| 2.0 * half / s <= 100.0)
        .unwrap_or(1000.0);
    ([scenario.start.x, scenario.start.y], half, spacing)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// An articulated tractor is drawn as two half-frames: its front wheels swing about
    /// the hinge by θ (their distance to it kept), its rear wheels stay; θ is plotted
    /// where ψ is.
    #[test]
    fn articulated_front_wheels_swing_about_the_hinge() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/articulated-turn.toml");
        let scenario = Scenario::load(&path).unwrap();
        let g = UnitGeom::new(&scenario.units[0], 0);
        assert_eq!(g.steer_input, SteerInput::Theta);
        let (hinge, rz) = g.hinged_pose(1.0).expect("a hinged half-frame");
        let theta = rz[(1, 0)].atan2(rz[(0, 0)]);
        assert!((theta - 0.25).abs() < 1e-12, "θ {theta}");
        for (i, w) in g.wheels.iter().enumerate() {
            let c = g.wheel_centre(i, 1.0);
            if i < 2 {
                assert!((c - w.centre).norm() > 0.1, "front wheel {i} swung");
                assert!(((c - hinge).norm() - (w.centre - hinge).norm()).abs() < 1e-12);
            } else {
                assert_eq!(c, w.centre);
            }
        }
        let columns = Columns::new(&scenario);
        let scene = Scene::new(&scenario, &columns);
        let steering = scene.panels.iter().find(|p| p.origin.ends_with("steering"));
        let steering = steering.expect("a steering panel");
        assert_eq!(steering.title, "Articulation θ [rad]");
        assert!(steering.series[0].path.ends_with("theta"));
        assert_eq!(columns.get(columns.psi).name, "theta");
    }
}
