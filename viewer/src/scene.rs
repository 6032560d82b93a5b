//! What the recording draws, derived once from the scenario: each unit's geometry
//! (body, wheels, hitches, tool line) and the time-series panels with the columns of
//! the [`Columns`] table they show.

use dynamics::{Outline, Powers, Steer, SteerInput, Unit, UnitModel};
use figures::PALETTE;
use nalgebra::Matrix3;
use nalgebra::Vector3;
use run::{Col, Columns};
use scenario::{Scenario, UnitEntry};

/// Length of a hitch-force arrow per newton [m/N]: 1 m per 10 kN.
pub const HITCH_FORCE_SCALE: f64 = 1e-4;
/// Length of a tyre-load arrow per newton [m/N]: 1 m per 20 kN.
pub const TYRE_LOAD_SCALE: f64 = 5e-5;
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
    /// Whether it leads the train (drawn with a cab and a bonnet).
    pub leader: bool,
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
            colour: figures::unit_colour(index),
            outline,
            wheels,
            steer_input: model.steered_by().unwrap_or(SteerInput::Psi),
            leader: index == 0,
            model: model.clone(),
        }
    }

    /// Height of its highest part above the body origin [m]: body boxes, tyres and,
    /// for the leader, the cab; force arrows are drawn above it.
    pub fn roof(&self) -> f64 {
        let o = &self.outline;
        let mut top = o.body_centre.z + o.body_half.z;
        if let Some(h) = &o.hinged {
            top = top.max(h.body_centre.z + h.body_half.z);
        }
        for w in &self.wheels {
            top = top.max(w.centre.z + w.radius);
        }
        if self.leader {
            top += 1.5;
        }
        top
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
    /// A column divided by E(0) (the energy balance relative to the energy at the start).
    PerE0(Col),
    Sum(Vec<Col>),
    /// A wheel's steer angle.
    Steer {
        unit: usize,
        wheel: usize,
    },
}

/// One time series: an entity with one scalar per output row, the value times `scale`
/// (e.g. 1e-3 for kN from N).
pub(super) struct Series {
    pub path: String,
    pub name: String,
    pub colour: [u8; 3],
    pub value: Value,
    pub scale: f64,
}

/// A time-series panel of the layout.
pub(super) struct Panel {
    pub title: String,
    pub origin: String,
    pub series: Vec<Series>,
    /// The smallest y-range shown [plotted unit]: values that vary by less draw flat.
    pub resolution: f64,
    /// Where its legend goes; `None` hides it (the series are named by the title or
    /// coloured as the units' bodies).
    pub legend: Option<Corner>,
}

/// A top corner of a plot, for its legend (above the data: [`Panel::y_range`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Corner {
    LeftTop,
    RightTop,
}

impl Panel {
    /// The y-range to show for data between `lo` and `hi`: at least the resolution
    /// wide, with a band on top for the legend (a sixth of the plot per entry, at most
    /// half of it) so that the legend covers no data.
    pub fn y_range(&self, lo: f64, hi: f64) -> (f64, f64) {
        let span = (hi - lo).max(self.resolution);
        let mid = 0.5 * (lo + hi);
        let band = match self.legend {
            Some(_) => (self.series.len() as f64 / 6.0).min(0.5),
            None => 0.0,
        };
        (
            mid - 0.5 * span,
            mid + 0.5 * span + span * band / (1.0 - band),
        )
    }

    /// The entity of the invisible points that hold the panel's y-range open: at least
    /// [`Panel::resolution`] wide, with room above the data for the legend.
    pub fn range_path(&self) -> String {
        format!("{}/range", self.origin.trim_start_matches('/'))
    }
}

/// Everything drawn, derived once from the scenario.
pub(super) struct Scene {
    pub units: Vec<UnitGeom>,
    pub panels: Vec<Panel>,
    /// Centre and half-size of the ground grid, and its spacing [m].
    pub ground: ([f64; 2], f64, f64),
    /// The ground, when it is not flat (drawn as a mesh, and what the tracks lie on).
    pub relief: Option<std::sync::Arc<dynamics::Ground>>,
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
            relief: (!scenario.world.ground.is_flat())
                .then(|| std::sync::Arc::new(scenario.world.ground.clone())),
            start: [s.x, s.y, s.heading],
            reach: reach(scenario),
        }
    }

    /// The ground's height at (x, y) for the drawing: 0 on flat ground (exactly) and
    /// where the ground has none (off a grid).
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.relief
            .as_ref()
            .map_or(0.0, |g| g.height(x, y).unwrap_or(0.0))
    }
}

/// A panel's series as (entity leaf, name, value).
type Entries = Vec<(String, String, Value)>;

/// How a panel is drawn: title, resolution, legend, and the scale of its values.
struct Style {
    title: String,
    resolution: f64,
    legend: Option<Corner>,
    scale: f64,
}

impl Style {
    fn new(title: &str, resolution: f64, legend: Option<Corner>) -> Self {
        Self {
            title: title.to_string(),
            resolution,
            legend,
            scale: 1.0,
        }
    }

    /// Values times 1e-3 (kN from N, kJ from J).
    fn kilo(mut self) -> Self {
        self.scale = 1e-3;
        self
    }
}

/// A panel of series under `/plots/<origin>`, coloured in palette order, or by the
/// given colours.
fn panel(style: Style, origin: &str, series: Entries, colours: Option<Vec<[u8; 3]>>) -> Panel {
    Panel {
        title: style.title,
        origin: format!("/plots/{origin}"),
        resolution: style.resolution,
        legend: style.legend,
        series: series
            .into_iter()
            .enumerate()
            .map(|(i, (leaf, name, value))| Series {
                path: format!("plots/{origin}/{leaf}"),
                name,
                colour: colours
                    .as_ref()
                    .and_then(|c| c.get(i).copied())
                    .unwrap_or(PALETTE[i % PALETTE.len()]),
                value,
                scale: style.scale,
            })
            .collect(),
    }
}

/// Where a wheel sits on its unit, e.g. "front-left": front or rear by its centre
/// against the mean of the unit's wheels (nothing for a single axle), left for +y.
pub(super) fn wheel_place(unit: &UnitGeom, w: usize) -> String {
    let n = unit.wheels.len() as f64;
    let mean = unit.wheels.iter().map(|w| w.centre.x).sum::<f64>() / n;
    let c = unit.wheels[w].centre;
    let side = if c.y >= 0.0 { "left" } else { "right" };
    if c.x > mean + 0.05 {
        format!("front-{side}")
    } else if c.x < mean - 0.05 {
        format!("rear-{side}")
    } else {
        side.to_string()
    }
}

/// The time-series panels: Figs. 6 and 7 of the paper, ψ, the hitch forces of each
/// trailer, the tyre loads of each unit and the energy audit, with the values of the
/// CSV columns of the same names (forces in kN, energy in kJ).
fn panels(columns: &Columns, units: &[UnitGeom]) -> Vec<Panel> {
    use Corner::*;
    let leader = &columns.units[0];
    let fig6 = leader.wheels.iter().enumerate().map(|(i, w)| {
        let n = &w.name;
        let name = format!("ω{n} {}", wheel_place(&units[0], i));
        (format!("omega{n}"), name, Value::Column(w.rpm))
    });
    let mut out = vec![panel(
        Style::new("Fig. 6: ω [rpm]", 0.1, Some(RightTop)),
        "fig6_wheel_speeds",
        fig6.collect(),
        None,
    )];
    // Each unit in its body's colour: the 3D view is the legend.
    let unit_colours: Vec<[u8; 3]> = units.iter().map(|u| u.colour).collect();
    for (k, (q, sub)) in ["vx", "vy", "vz"].iter().zip(["x", "y", "z"]).enumerate() {
        let series = columns
            .units
            .iter()
            .map(|u| (u.name.clone(), u.name.clone(), Value::Column(u.velocity[k])));
        let title = format!("Fig. 7: CM v_{sub} [m/s]");
        out.push(panel(
            Style::new(&title, 0.01, None),
            &format!("fig7_{q}"),
            series.collect(),
            Some(unit_colours.clone()),
        ));
    }
    // ψ of a steered tractor, θ of an articulated one, where ψ is.
    let input = units[0].steer_input;
    let mut steering: Entries = vec![(
        input.name().into(),
        input.symbol().to_string(),
        Value::Column(columns.psi),
    )];
    for (w, g) in units[0].wheels.iter().enumerate() {
        if g.steered {
            let n = &g.name;
            let name = format!("ψ{n} {}", wheel_place(&units[0], w));
            steering.push((format!("psi{n}"), name, Value::Steer { unit: 0, wheel: w }));
        }
    }
    let title = match input {
        SteerInput::Psi => "Steering ψ [rad]",
        SteerInput::Theta => "Articulation θ [rad]",
    };
    out.push(panel(
        Style::new(title, 0.01, Some(RightTop)),
        "steering",
        steering,
        None,
    ));
    for u in &columns.units {
        let Some(f) = u.hitch else { continue };
        let hitch = ["fx", "fy", "fz"]
            .iter()
            .zip(["x", "y", "z"])
            .enumerate()
            .map(|(k, (q, sub))| (q.to_string(), format!("F_{sub}"), Value::Column(f[k])))
            .collect();
        out.push(panel(
            Style::new(&format!("Hitch {} [kN]", u.name), 0.1, Some(RightTop)).kilo(),
            &format!("hitch_forces/{}", u.name),
            hitch,
            None,
        ));
    }
    for (i, u) in columns.units.iter().enumerate() {
        let loads = u.wheels.iter().enumerate().map(|(w, c)| {
            let n = &c.name;
            let name = format!("N{n} {}", wheel_place(&units[i], w));
            (format!("wheel{n}"), name, Value::Column(c.load))
        });
        out.push(panel(
            Style::new(&format!("Tyres {} [kN]", u.name), 0.1, Some(RightTop)).kilo(),
            &format!("tyre_loads/{}", u.name),
            loads.collect(),
            None,
        ));
    }
    // Off flat ground or in slip contact: each trailer's drift from the tractor's path.
    let drift: Entries = (columns.units.iter())
        .filter_map(|u| {
            Some((
                u.name.clone(),
                u.name.clone(),
                Value::Column(u.lateral_offset?),
            ))
        })
        .collect();
    if !drift.is_empty() {
        let colours = (columns.units.iter().zip(&unit_colours))
            .filter(|(u, _)| u.lateral_offset.is_some())
            .map(|(_, c)| *c)
            .collect();
        out.push(panel(
            Style::new("Drift [m]", 0.01, None),
            "lateral_offset",
            drift,
            Some(colours),
        ));
    }
    // In slip contact: each unit's slip angles, and the tractor's slip and efficiency.
    for (i, u) in columns.units.iter().enumerate() {
        let Some(slip) = &u.slip else { continue };
        let mut angles: Entries = vec![("crab".into(), "crab".into(), Value::Column(slip.crab))];
        angles.extend(
            u.wheels
                .iter()
                .zip(&slip.alpha)
                .enumerate()
                .map(|(w, (c, &a))| {
                    let n = &c.name;
                    (
                        format!("alpha{n}"),
                        format!("α{n} {}", wheel_place(&units[i], w)),
                        Value::Column(a),
                    )
                }),
        );
        out.push(panel(
            Style::new(&format!("α {} [rad]", u.name), 0.001, Some(RightTop)),
            &format!("slip_angles/{}", u.name),
            angles,
            None,
        ));
        if let Some([wheel_slip, efficiency]) = slip.traction {
            let mut series: Entries = vec![
                (
                    "wheel_slip".into(),
                    "wheel slip s".into(),
                    Value::Column(wheel_slip),
                ),
                (
                    "efficiency".into(),
                    "tractive efficiency".into(),
                    Value::Column(efficiency),
                ),
            ];
            series.extend(
                u.wheels
                    .iter()
                    .zip(&slip.kappa)
                    .enumerate()
                    .map(|(w, (c, &k))| {
                        let n = &c.name;
                        (
                            format!("kappa{n}"),
                            format!("κ{n} {}", wheel_place(&units[i], w)),
                            Value::Column(k),
                        )
                    }),
            );
            out.push(panel(
                Style::new(&format!("Slip {} [-]", u.name), 0.001, Some(RightTop)),
                &format!("traction/{}", u.name),
                series,
                None,
            ));
        }
    }
    let total = columns.energy.total;
    debug_assert!(columns.work.len() <= Powers::NAMES.len());
    out.push(panel(
        Style::new("Energy [kJ]", 1.0, Some(LeftTop)).kilo(),
        "energy",
        vec![
            (
                "change".into(),
                "E − E(0)".into(),
                Value::EnergyChange(total),
            ),
            (
                "work".into(),
                "Σ work".into(),
                Value::Sum(columns.work.clone()),
            ),
        ],
        None,
    ));
    let balance = Value::PerE0(columns.energy.balance);
    out.push(panel(
        Style::new("Balance / E(0)", 1e-6, None),
        "energy_balance",
        vec![(
            "balance".into(),
            "(E − E(0) − Σ work) / E(0)".into(),
            balance,
        )],
        None,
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
/// out as the set speed takes the train in the run, with at most ~40 lines a side.
fn ground(scenario: &Scenario) -> ([f64; 2], f64, f64) {
    let half = reach(scenario) + 20.0;
    let spacing = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0]
        .into_iter()
        .find(|s| 2.0 * half / s <= 40.0)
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
        assert_eq!(wheel_place(&g, 0), "front-left");
        assert_eq!(wheel_place(&g, 3), "rear-right");
        assert!(steering.series[0].path.ends_with("theta"));
        assert_eq!(columns.get(columns.psi).name, "theta");
    }

    /// A panel's y-range is at least its resolution wide around the data (roundoff draws
    /// flat), topped by the legend's band (a sixth of the plot per entry, at most half).
    #[test]
    fn y_range_holds_the_resolution_and_the_legend_band() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/straight.toml");
        let scenario = Scenario::load(&path).unwrap();
        let columns = Columns::new(&scenario);
        let scene = Scene::new(&scenario, &columns);
        assert_eq!(scene.panels.len(), 12, "2n + 6 panels for n = 3 units");
        let panel = |origin: &str| scene.panels.iter().find(|p| p.origin == origin).unwrap();
        let vy = panel("/plots/fig7_vy");
        assert!(vy.legend.is_none(), "the units' colours are the key");
        let (lo, hi) = vy.y_range(-2.6e-16, 2.6e-16);
        assert!(
            (hi - lo - 0.01).abs() < 1e-12 && (lo + hi).abs() < 1e-12,
            "{lo} {hi}"
        );
        // Four entries: the band is capped at half the plot, the data fill the lower half.
        let (lo, hi) = panel("/plots/fig6_wheel_speeds").y_range(30.0, 40.0);
        assert_eq!(lo, 30.0);
        assert!((hi - 50.0).abs() < 1e-9, "{hi}");
        // Two entries: a band of a third of the plot, half the data's range.
        let (lo, hi) = panel("/plots/tyre_loads/hopper").y_range(80.0, 100.0);
        assert_eq!(lo, 80.0);
        assert!((hi - 110.0).abs() < 1e-9, "{hi}");
    }
}
