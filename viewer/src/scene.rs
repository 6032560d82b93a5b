//! What the recording draws, derived once from the scenario: each unit's geometry
//! (body, wheels, hitches, tool line) and the time-series panels with the columns of
//! the [`Columns`] table they show.

pub(super) use crate::panels::*;
use dynamics::{Outline, Steer, SteerInput, Unit, UnitModel};
use nalgebra::Matrix3;
use nalgebra::Vector3;
use run::Columns;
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

    /// Its wheels by axle, front first.
    pub fn axles(&self) -> Vec<Vec<usize>> {
        self.model.chassis().axles()
    }

    /// Steer angle of wheel `w` at time `t` [rad] (zero for unsteered wheels).
    pub fn wheel_steer(&self, w: usize, t: f64) -> f64 {
        self.model.wheel_steer(w, t)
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
    /// How the units are coupled in time, as the status says it.
    pub coupling: String,
    /// The schedule's end, its output interval and the steady part's start [s].
    pub duration: f64,
    pub output_interval: f64,
    pub steady_from: f64,
    /// The paper panel's lines.
    pub paper: Vec<crate::paper::Line>,
    /// How far the train reaches behind the leader's CM when straight [m], for the
    /// chase camera.
    pub length: f64,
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
            length: length(&units),
            panels: panels(columns, &units),
            units,
            ground: ground(scenario),
            relief: (!scenario.world.ground.is_flat())
                .then(|| std::sync::Arc::new(scenario.world.ground.clone())),
            start: [s.x, s.y, s.heading],
            reach: reach(scenario),
            coupling: scenario.schedule.coupling.to_string(),
            duration: scenario.schedule.duration,
            output_interval: scenario.schedule.output_interval,
            steady_from: scenario.steady_from,
            paper: crate::paper::lines(columns),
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

/// How far the straight train reaches behind the leader's CM [m]: the leader's CM to its
/// rear hitch, each trailer's front hitch to its rear hitch, and the last one's front
/// hitch to the rear of its body.
fn length(units: &[UnitGeom]) -> f64 {
    let mut length = 0.0;
    for (i, u) in units.iter().enumerate() {
        let o = &u.outline;
        let front = if i == 0 {
            0.0
        } else {
            o.front_hitch.map_or(0.0, |h| h.x)
        };
        let rear = match (i + 1 < units.len(), o.rear_hitch) {
            (true, Some(h)) => h.x,
            _ => o.body_centre.x - o.body_half.x,
        };
        length += front - rear;
    }
    length.max(5.0)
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
        // Fig. 6 per axle (2), Fig. 7 (3), body frame v_x, v_y, yaw rate, steering (4),
        // a hitch per trailer (n − 1), tyres per unit (n), energy (2): 2n + 10.
        assert_eq!(scene.panels.len(), 16, "2n + 10 panels for n = 3 units");
        let panel = |origin: &str| scene.panels.iter().find(|p| p.origin == origin).unwrap();
        // The units' colours are named in the title: no legend, no band; roundoff
        // draws flat in a range of the resolution.
        let vy = panel("/plots/fig7_vy");
        assert!(
            vy.legend.is_none() && vy.title.contains("tractor blue"),
            "{}",
            vy.title
        );
        let (lo, hi) = vy.y_range(-2.6e-16, 2.6e-16);
        assert!(
            (hi - lo - 0.01).abs() < 1e-12 && (lo + hi).abs() < 1e-12,
            "{lo} {hi}"
        );
        // Two entries per axle: a band of a third of the plot, half the data's range.
        let (lo, hi) = panel("/plots/fig6_wheel_speeds/axle1").y_range(30.0, 40.0);
        assert_eq!(lo, 30.0);
        assert!((hi - 45.0).abs() < 1e-9, "{hi}");
        // Every tab of this train holds at most four panels (with the paper's text):
        // two columns of two, room for the ticks.
        for tab in [
            Tab::Paper,
            Tab::Wheels,
            Tab::Body,
            Tab::Hitches,
            Tab::Tyres,
            Tab::Energy,
        ] {
            let n = scene.panels.iter().filter(|p| p.tab == tab).count();
            let n = n + usize::from(tab == Tab::Paper);
            assert!((1..=4).contains(&n), "{tab:?}: {n} panels");
        }
        // The series that may coincide (left and right wheels) are drawn distinctly.
        let tyres = panel("/plots/tyre_loads/hopper");
        assert_ne!(tyres.series[0].stroke, tyres.series[1].stroke);
        // Two entries: a band of a third of the plot, half the data's range.
        let (lo, hi) = panel("/plots/tyre_loads/hopper").y_range(80.0, 100.0);
        assert_eq!(lo, 80.0);
        assert!((hi - 110.0).abs() < 1e-9, "{hi}");
    }
}
