//! The rerun sink: the train in 3D and the paper's figures as time series, saved to
//! `recording.rrd` and, on request, streamed to a live viewer (docs/viewer.md).
//!
//! The file and the viewer each get a thread and a recording stream of their own, fed
//! by channels: the file's channel never drops a row and is joined at the end (so the
//! footer is written); the viewer's is bounded and never waited on for long, so a viewer
//! that is missing, slow or gone can neither stall the run nor cost the file a row.

use crate::output::{columns, row, Sink};
use crate::plots::PALETTE;
use crate::scenario::{Scenario, UnitEntry};
use anyhow::Context;
use dynamics::Steer;
use dynamics::{krylov, Unit, UnitModel, UnitSample};
use nalgebra::{Matrix3, Vector3};
use rerun::RecordingStream;
use std::net::{TcpStream, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// Where the recording goes.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum RerunTarget {
    /// No recording at all (`--rerun off`).
    Off,
    /// Only `recording.rrd` in the run folder: the default, without `--rerun`.
    #[default]
    File,
    /// Start a viewer (`rerun` on PATH) and stream to it, besides `recording.rrd`.
    Spawn,
    /// Stream to a viewer listening at this URL, besides `recording.rrd`.
    Connect(String),
    /// Save to this file instead of `recording.rrd`.
    Save(PathBuf),
}

/// The viewer a bare `--rerun connect` streams to.
pub const DEFAULT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";
/// The recording's file name in the run folder.
pub const RECORDING_FILE: &str = "recording.rrd";
/// The rerun application id of every run.
pub const APP_ID: &str = "agritrain";

impl RerunTarget {
    /// The CLI forms `--rerun spawn | connect [URL] | save FILE | off`.
    pub fn parse(mode: &str, arg: Option<&str>) -> anyhow::Result<RerunTarget> {
        match (mode, arg) {
            ("off", None) => Ok(RerunTarget::Off),
            ("spawn", None) => Ok(RerunTarget::Spawn),
            ("connect", url) => {
                let url = url.unwrap_or(DEFAULT_URL);
                viewer_address(url)?;
                Ok(RerunTarget::Connect(url.to_string()))
            }
            ("save", Some(file)) if !file.is_empty() => Ok(RerunTarget::Save(file.into())),
            ("save", _) => anyhow::bail!("--rerun save needs a file, e.g. `--rerun save run.rrd`"),
            ("off" | "spawn", Some(a)) => {
                anyhow::bail!("--rerun {mode} takes no argument, got `{a}`")
            }
            (m, _) => {
                anyhow::bail!("unknown --rerun mode `{m}` (spawn, connect [URL], save FILE or off)")
            }
        }
    }
}

/// Host and port of a viewer URL `rerun+http://HOST:PORT/proxy` (rerun's own parser).
fn viewer_address(url: &str) -> anyhow::Result<(String, u16)> {
    let uri: rerun::external::re_uri::ProxyUri = url.parse().map_err(|e| {
        anyhow::anyhow!("bad viewer URL `{url}`: {e} (expected e.g. {DEFAULT_URL})")
    })?;
    let host = uri.origin.host.to_string();
    let host = host
        .trim_start_matches('[')
        .trim_end_matches(']')
        .to_string();
    Ok((host, uri.origin.port))
}

/// Whether something accepts connections at the viewer's address (checked before a
/// gRPC sink is made: one with nobody listening retries forever).
fn listening(url: &str) -> bool {
    let Ok((host, port)) = viewer_address(url) else {
        return false;
    };
    let Ok(addrs) = (host.as_str(), port).to_socket_addrs() else {
        return false;
    };
    addrs
        .into_iter()
        .any(|a| TcpStream::connect_timeout(&a, Duration::from_millis(300)).is_ok())
}

// ---------------------------------------------------------------- the scene

/// Tyre width as a fraction of the free radius, for display only (the model has none).
const TYRE_WIDTH_PER_RADIUS: f64 = 0.45;
/// Length of a hitch-force arrow per newton [m/N]: 1 m per 10 kN.
pub const HITCH_FORCE_SCALE: f64 = 1e-4;
/// Length of a tyre-load arrow per newton [m/N]: 1 m per 20 kN.
pub const TYRE_LOAD_SCALE: f64 = 5e-5;
/// Chassis colours by unit: the tractor, the hopper, then the seeders.
const UNIT_COLOURS: [[u8; 3]; 3] = [[54, 124, 43], [235, 190, 30], [190, 105, 45]];

/// A wheel as drawn: body-frame centre, size, steer law.
struct WheelGeom {
    /// Its label, e.g. "11", and the entity of its frame, a child of the unit's.
    name: String,
    path: String,
    centre: Vector3<f64>,
    radius: f64,
    width: f64,
    steer: Steer,
}

/// A unit as drawn, derived from its geometry (wheel centres, axle, hitch points).
struct UnitGeom {
    name: String,
    /// Entity of its body frame: `world/train/<unit>`.
    path: String,
    colour: [u8; 3],
    body_centre: Vector3<f64>,
    body_half: Vector3<f64>,
    wheels: Vec<WheelGeom>,
    front_hitch: Option<Vector3<f64>>,
    rear_hitch: Option<Vector3<f64>>,
    /// The implement's tool line: centre and working width.
    tool: Option<(Vector3<f64>, f64)>,
    /// Ackermann ratio of a tractor's front axle (0 for trailers).
    mu: f64,
}

impl UnitGeom {
    fn new(entry: &UnitEntry, index: usize) -> Self {
        let model = &entry.model;
        let chassis = model.chassis();
        let path = format!("world/train/{}", entry.name);
        let wheels: Vec<WheelGeom> = chassis
            .wheels
            .iter()
            .map(|w| WheelGeom {
                name: w.name.clone(),
                path: format!("{path}/wheel{}", w.name),
                centre: w.centre,
                radius: w.radius,
                width: TYRE_WIDTH_PER_RADIUS * w.radius,
                steer: w.steer,
            })
            .collect();
        // The body spans the wheels lengthwise, sits between them and is centred on the
        // CM in height, from the lowest wheel centre up; a trailer's reaches 60 % of the
        // way from its axle to its hitch, the rest is drawn as a drawbar.
        let (mut x0, mut x1, mut y, mut z0) = (f64::MAX, f64::MIN, 0.0_f64, f64::MAX);
        for w in &wheels {
            x0 = x0.min(w.centre.x - w.radius);
            x1 = x1.max(w.centre.x + w.radius);
            y = y.max(w.centre.y.abs() - 0.5 * w.width);
            z0 = z0.min(w.centre.z);
        }
        let (front_hitch, mu, tool) = match model {
            UnitModel::Tractor(t) => (None, t.ackermann_ratio(), None),
            UnitModel::Trailer(t) => {
                let reach = t.axle.x + 0.6 * (t.front_hitch.x - t.axle.x);
                x0 = x0.min(reach);
                x1 = x1.max(reach);
                let tool = t.draft.as_ref().map(|d| (d.tool, d.width));
                (Some(t.front_hitch), 0.0, tool)
            }
        };
        let z1 = (-z0).max(z0 + 0.3);
        let y = y.max(0.3);
        Self {
            name: entry.name.clone(),
            path,
            colour: UNIT_COLOURS[index.min(UNIT_COLOURS.len() - 1)],
            body_centre: Vector3::new(0.5 * (x0 + x1), 0.0, 0.5 * (z0 + z1)),
            body_half: Vector3::new(0.5 * (x1 - x0), y, 0.5 * (z1 - z0)),
            wheels,
            front_hitch,
            rear_hitch: model.rear_hitch(),
            tool,
            mu,
        }
    }
}

/// Where a plotted value comes from, by column of [`crate::output::row`].
enum Value {
    Column(usize),
    /// The column minus its first value.
    Change(usize),
    Sum(Vec<usize>),
    /// A tractor wheel's steer angle from ψ.
    Steer {
        unit: usize,
        wheel: usize,
    },
}

/// One time series: an entity with one scalar per output row.
struct Series {
    path: String,
    name: String,
    colour: [u8; 3],
    value: Value,
}

/// A time-series panel of the layout.
struct Panel {
    title: String,
    origin: String,
    series: Vec<Series>,
}

/// Everything drawn, derived once from the scenario.
struct Scene {
    units: Vec<UnitGeom>,
    panels: Vec<Panel>,
    /// Centre and half-size of the ground grid, and its spacing [m].
    ground: ([f64; 2], f64, f64),
    /// The tractor's start (X, Y, heading) and how far the run can take it [m].
    start: [f64; 3],
    reach: f64,
}

impl Scene {
    fn new(scenario: &Scenario) -> Self {
        let units: Vec<UnitGeom> = scenario
            .units
            .iter()
            .enumerate()
            .map(|(i, u)| UnitGeom::new(u, i))
            .collect();
        let s = &scenario.start;
        Self {
            panels: panels(scenario, &units),
            units,
            ground: ground(scenario),
            start: [s.x, s.y, s.heading],
            reach: reach(scenario),
        }
    }
}

/// The time-series panels: Figs. 6 and 7 of the paper, ψ, hitch forces, tyre loads and
/// the energy audit, with the values of the CSV columns of the same names.
fn panels(scenario: &Scenario, units: &[UnitGeom]) -> Vec<Panel> {
    let cols = columns(scenario);
    let col = |name: String| {
        cols.iter()
            .position(|c| *c == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let colour = |i: usize| PALETTE[i % PALETTE.len()];
    let panel = |title: &str, origin: &str, series: Vec<(String, String, Value)>| Panel {
        title: title.to_string(),
        origin: format!("/plots/{origin}"),
        series: series
            .into_iter()
            .enumerate()
            .map(|(i, (leaf, name, value))| Series {
                path: format!("plots/{origin}/{leaf}"),
                name,
                colour: colour(i),
                value,
            })
            .collect(),
    };
    let leader = &units[0];
    let mut out = vec![panel(
        "Fig. 6: tractor wheel speeds ω [rpm]",
        "fig6_wheel_speeds",
        leader
            .wheels
            .iter()
            .map(|w| {
                let n = &w.name;
                (
                    format!("omega{n}"),
                    format!("ω{n} [rpm]"),
                    Value::Column(col(format!("{}.wheel{n}.rpm", leader.name))),
                )
            })
            .collect(),
    )];
    for (q, sub) in ["vx", "vy", "vz"].iter().zip(["x", "y", "z"]) {
        out.push(panel(
            &format!("Fig. 7: CM velocity v_{sub} [m/s]"),
            &format!("fig7_{q}"),
            units
                .iter()
                .map(|u| {
                    (
                        u.name.clone(),
                        format!("{} v_{sub} [m/s]", u.name),
                        Value::Column(col(format!("{}.{q}", u.name))),
                    )
                })
                .collect(),
        ));
    }
    let mut steering = vec![(
        "psi".to_string(),
        "ψ [rad]".to_string(),
        Value::Column(col("psi".into())),
    )];
    for (w, g) in leader.wheels.iter().enumerate() {
        if g.steer != Steer::None {
            let n = &g.name;
            steering.push((
                format!("psi{n}"),
                format!("ψ{n} (Ackermann) [rad]"),
                Value::Steer { unit: 0, wheel: w },
            ));
        }
    }
    out.push(panel("Steering ψ [rad]", "steering", steering));
    let mut hitch = Vec::new();
    for u in units.iter().skip(1) {
        for (q, sub) in ["fx", "fy", "fz"].iter().zip(["x", "y", "z"]) {
            hitch.push((
                format!("{}/{q}", u.name),
                format!("{} F_{sub} [N]", u.name),
                Value::Column(col(format!("{}.hitch.{q}", u.name))),
            ));
        }
    }
    out.push(panel("Hitch forces F [N]", "hitch_forces", hitch));
    let mut loads = Vec::new();
    for u in units {
        for w in &u.wheels {
            let n = &w.name;
            loads.push((
                format!("{}/wheel{n}", u.name),
                format!("{} N{n} [N]", u.name),
                Value::Column(col(format!("{}.wheel{n}.load", u.name))),
            ));
        }
    }
    out.push(panel("Tyre loads N [N]", "tyre_loads", loads));
    let total = col("energy.total".into());
    let work: Vec<usize> = dynamics::Powers::NAMES
        .iter()
        .map(|p| col(format!("work.{p}")))
        .collect();
    out.push(panel(
        "Energy [J]",
        "energy",
        vec![
            ("total".into(), "E [J]".into(), Value::Column(total)),
            ("change".into(), "E − E(0) [J]".into(), Value::Change(total)),
            ("work".into(), "Σ work [J]".into(), Value::Sum(work)),
        ],
    ));
    out.push(panel(
        "Energy balance E − E(0) − Σ work [J]",
        "energy_balance",
        vec![(
            "balance".into(),
            "E − E(0) − Σ work [J]".into(),
            Value::Column(col("energy.balance".into())),
        )],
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

// ---------------------------------------------------------------- logging

fn f32s(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// A rotation as rerun's column-major 3×3 matrix.
fn mat3(r: &Matrix3<f64>) -> rerun::datatypes::Mat3x3 {
    let mut m = [0.0f32; 9];
    for (d, s) in m.iter_mut().zip(r.as_slice()) {
        *d = *s as f32;
    }
    rerun::datatypes::Mat3x3(m)
}

/// A wheel's orientation in its chassis: steer δ about body z, then spin θ about the axle.
fn wheel_rotation(delta: f64, spin: f64) -> Matrix3<f64> {
    let (sd, cd) = delta.sin_cos();
    let (ss, cs) = spin.sin_cos();
    let rz = Matrix3::new(cd, -sd, 0.0, sd, cd, 0.0, 0.0, 0.0, 1.0);
    let ry = Matrix3::new(cs, 0.0, ss, 0.0, 1.0, 0.0, -ss, 0.0, cs);
    rz * ry
}

/// Distance between the points kept of a trail [m].
const TRAIL_SPACING: f64 = 0.5;
/// Points per logged piece of a trail.
const TRAIL_PIECE: usize = 32;
/// Pieces kept per trail; older ones are cleared (1 km at the spacing above).
const TRAIL_PIECES: usize = 64;

/// A line strip kept bounded: a point every [`TRAIL_SPACING`], logged in pieces of
/// [`TRAIL_PIECE`] points (only the growing piece is re-sent), the oldest cleared.
struct Trail {
    path: String,
    colour: [u8; 3],
    radius: f32,
    points: Vec<[f32; 3]>,
    piece: usize,
    last: Option<Vector3<f64>>,
}

impl Trail {
    fn new(path: String, colour: [u8; 3], radius: f32) -> Self {
        Self {
            path,
            colour,
            radius,
            points: Vec::with_capacity(TRAIL_PIECE),
            piece: 0,
            last: None,
        }
    }

    fn push(&mut self, rec: &RecordingStream, p: Vector3<f64>) -> rerun::RecordingStreamResult<()> {
        if self.last.is_some_and(|l| (p - l).norm() < TRAIL_SPACING) {
            return Ok(());
        }
        self.last = Some(p);
        self.points.push(f32s(&p));
        rec.log(
            format!("{}/{}", self.path, self.piece),
            &rerun::LineStrips3D::new([self.points.clone()])
                .with_colors([self.colour])
                .with_radii([self.radius]),
        )?;
        if self.points.len() == TRAIL_PIECE {
            let tail = self.points[TRAIL_PIECE - 1];
            self.points.clear();
            self.points.push(tail);
            self.piece += 1;
            if self.piece >= TRAIL_PIECES {
                rec.log(
                    format!("{}/{}", self.path, self.piece - TRAIL_PIECES),
                    &rerun::Clear::flat(),
                )?;
            }
        }
        Ok(())
    }
}

/// Logs a run into one recording stream: the static scene once, then each row. One
/// painter per stream, each on its own thread (rerun's time is per thread).
struct Painter {
    scene: Arc<Scene>,
    /// Total energy and all values of the first row.
    e0: Option<f64>,
    first: Option<Vec<f64>>,
    /// Per unit: the CM trail, then one track per wheel.
    trails: Vec<Vec<Trail>>,
}

impl Painter {
    fn new(scene: Arc<Scene>) -> Self {
        let trails = scene
            .units
            .iter()
            .map(|u| {
                let mut t = vec![Trail::new(
                    format!("world/trails/{}/cm", u.name),
                    u.colour,
                    0.05,
                )];
                for w in &u.wheels {
                    t.push(Trail::new(
                        format!("world/trails/{}/wheel{}", u.name, w.name),
                        [110, 80, 50],
                        0.08,
                    ));
                }
                t
            })
            .collect();
        Self {
            scene,
            e0: None,
            first: None,
            trails,
        }
    }

    /// Geometry, series styles and the layout: logged once, static.
    fn setup(&self, rec: &RecordingStream) -> anyhow::Result<()> {
        rec.set_log_time_enabled(false);
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        let ([cx, cy], half, spacing) = self.scene.ground;
        let mut lines = Vec::new();
        let k0 = ((cx - half) / spacing).floor() as i64;
        let k1 = ((cx + half) / spacing).ceil() as i64;
        let j0 = ((cy - half) / spacing).floor() as i64;
        let j1 = ((cy + half) / spacing).ceil() as i64;
        let (xa, xb) = ((k0 as f64 * spacing) as f32, (k1 as f64 * spacing) as f32);
        let (ya, yb) = ((j0 as f64 * spacing) as f32, (j1 as f64 * spacing) as f32);
        for k in k0..=k1 {
            let x = (k as f64 * spacing) as f32;
            lines.push(vec![[x, ya, 0.0], [x, yb, 0.0]]);
        }
        for j in j0..=j1 {
            let y = (j as f64 * spacing) as f32;
            lines.push(vec![[xa, y, 0.0], [xb, y, 0.0]]);
        }
        rec.log_static(
            "world/ground",
            &rerun::LineStrips3D::new(lines)
                .with_colors([[150, 150, 150]])
                .with_radii([0.02]),
        )?;
        for u in &self.scene.units {
            self.setup_unit(rec, u)?;
        }
        for p in &self.scene.panels {
            for s in &p.series {
                rec.log_static(
                    s.path.as_str(),
                    &rerun::SeriesLines::new()
                        .with_names([s.name.as_str()])
                        .with_colors([s.colour])
                        .with_widths([1.5f32]),
                )?;
            }
        }
        send_blueprint(rec, &self.scene)
    }

    fn setup_unit(&self, rec: &RecordingStream, u: &UnitGeom) -> anyhow::Result<()> {
        rec.log_static(
            format!("{}/body", u.path),
            &rerun::Boxes3D::from_centers_and_half_sizes(
                [f32s(&u.body_centre)],
                [f32s(&u.body_half)],
            )
            .with_colors([u.colour])
            .with_fill_mode(rerun::FillMode::Solid)
            .with_labels([u.name.as_str()]),
        )?;
        rec.log_static(
            format!("{}/cm", u.path),
            &rerun::Points3D::new([[0.0f32; 3]])
                .with_radii([0.12])
                .with_colors([[20, 20, 20]]),
        )?;
        let (front, back) = (
            u.body_centre.x + u.body_half.x,
            u.body_centre.x - u.body_half.x,
        );
        let mut hitches = Vec::new();
        let mut bars = Vec::new();
        for (h, edge) in [(u.front_hitch, front), (u.rear_hitch, back)] {
            if let Some(h) = h {
                hitches.push(f32s(&h));
                bars.push(vec![[edge as f32, 0.0, h.z as f32], f32s(&h)]);
            }
        }
        if !hitches.is_empty() {
            rec.log_static(
                format!("{}/hitches", u.path),
                &rerun::Points3D::new(hitches)
                    .with_radii([0.1])
                    .with_colors([[220, 30, 30]]),
            )?;
            rec.log_static(
                format!("{}/drawbars", u.path),
                &rerun::LineStrips3D::new(bars)
                    .with_radii([0.06])
                    .with_colors([[60, 60, 60]]),
            )?;
        }
        if let Some((c, width)) = u.tool {
            let half = 0.5 * width as f32;
            let (x, z) = (c.x as f32, c.z as f32 + 0.05);
            rec.log_static(
                format!("{}/tool", u.path),
                &rerun::LineStrips3D::new([[[x, -half, z], [x, half, z]]])
                    .with_radii([0.05])
                    .with_colors([[120, 60, 20]])
                    .with_labels(["tool line"]),
            )?;
        }
        for w in &u.wheels {
            rec.log_static(
                format!("{}/tyre", w.path),
                &rerun::Cylinders3D::from_lengths_and_radii([w.width as f32], [w.radius as f32])
                    .with_rotation_axis_angles([rerun::RotationAxisAngle::new(
                        [1.0, 0.0, 0.0],
                        rerun::Angle::from_degrees(-90.0),
                    )])
                    .with_colors([[35, 35, 35]])
                    .with_fill_mode(rerun::FillMode::Solid),
            )?;
            // Spokes on both faces, so that the spin shows.
            let (r, y) = (0.85 * w.radius as f32, 0.5 * w.width as f32 + 0.01);
            let mut spokes = Vec::new();
            for y in [-y, y] {
                spokes.push(vec![[-r, y, 0.0], [r, y, 0.0]]);
                spokes.push(vec![[0.0, y, -r], [0.0, y, r]]);
            }
            rec.log_static(
                format!("{}/spokes", w.path),
                &rerun::LineStrips3D::new(spokes)
                    .with_radii([0.03])
                    .with_colors([[250, 210, 30]]),
            )?;
        }
        Ok(())
    }

    /// One output row: poses, forces, trails and every series.
    fn row(
        &mut self,
        rec: &RecordingStream,
        step: u64,
        samples: &[UnitSample],
    ) -> anyhow::Result<()> {
        anyhow::ensure!(
            samples.len() == self.scene.units.len(),
            "{} samples for a train of {} units",
            samples.len(),
            self.scene.units.len()
        );
        rec.set_time_sequence("step", step as i64);
        rec.set_duration_secs("sim_time", samples[0].t);
        let psi = samples[0].steer.unwrap_or(0.0);
        let scene = Arc::clone(&self.scene);
        for ((u, s), trails) in scene.units.iter().zip(samples).zip(&mut self.trails) {
            let r = krylov::rotation(&s.angles);
            rec.log(
                u.path.as_str(),
                &rerun::Transform3D::from_translation_mat3x3(f32s(&s.position), mat3(&r)),
            )?;
            let mut contacts = Vec::with_capacity(u.wheels.len());
            let mut loads = Vec::with_capacity(u.wheels.len());
            for ((w, ws), track) in u.wheels.iter().zip(&s.wheels).zip(&mut trails[1..]) {
                let delta = w.steer.angle_rate(psi, 0.0, u.mu).0;
                rec.log(
                    w.path.as_str(),
                    &rerun::Transform3D::from_translation_mat3x3(
                        f32s(&w.centre),
                        mat3(&wheel_rotation(delta, ws.angle)),
                    ),
                )?;
                let mut contact = s.position + r * w.centre;
                contact.z = 0.0;
                // Load arrows stand beside the tyre, on its outer side, to be seen.
                let out = w.centre.y.signum() * (0.5 * w.width + 0.15);
                contacts.push(f32s(&(contact + r * Vector3::new(0.0, out, 0.0))));
                loads.push([0.0, 0.0, (ws.load * TYRE_LOAD_SCALE) as f32]);
                contact.z = 0.02;
                track.push(rec, contact)?;
            }
            rec.log(
                format!("world/forces/{}/tyre_loads", u.name),
                &rerun::Arrows3D::from_vectors(loads)
                    .with_origins(contacts)
                    .with_colors([[40, 90, 220]])
                    .with_radii([0.04]),
            )?;
            if let (Some(f), Some(h)) = (&s.hitch_force, &u.front_hitch) {
                rec.log(
                    format!("world/forces/{}/hitch", u.name),
                    &rerun::Arrows3D::from_vectors([f32s(&(f * HITCH_FORCE_SCALE))])
                        .with_origins([f32s(&(s.position + r * h))])
                        .with_colors([[220, 30, 30]])
                        .with_radii([0.06]),
                )?;
            }
            trails[0].push(rec, s.position)?;
        }
        let e0 = *self
            .e0
            .get_or_insert_with(|| samples.iter().map(UnitSample::energy).sum());
        let values = row(samples, e0);
        let first = self.first.get_or_insert_with(|| values.clone());
        for p in &scene.panels {
            for s in &p.series {
                let v = match &s.value {
                    Value::Column(c) => values[*c],
                    Value::Change(c) => values[*c] - first[*c],
                    Value::Sum(cs) => cs.iter().map(|c| values[*c]).sum(),
                    Value::Steer { unit, wheel } => {
                        let u = &scene.units[*unit];
                        u.wheels[*wheel].steer.angle_rate(psi, 0.0, u.mu).0
                    }
                };
                rec.log(s.path.as_str(), &rerun::Scalars::single(v))?;
            }
        }
        Ok(())
    }
}

/// The layout, built by hand so that the 3D view can follow the tractor (the high-level
/// blueprint API cannot set a view's eye): the train followed by the camera above an
/// overview of the field, beside a grid of every plot panel; time on `sim_time`.
fn send_blueprint(rec: &RecordingStream, scene: &Scene) -> anyhow::Result<()> {
    use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg, RecordingId};
    use rerun::external::re_sdk_types::blueprint::archetypes as bpa;
    use rerun::external::re_sdk_types::blueprint::components as bpc;
    use rerun::external::uuid::Uuid;

    let app = rec
        .store_info()
        .map(|i| i.application_id().clone())
        .context("recording disabled")?;
    let (bp, storage) = rerun::RecordingStreamBuilder::new(app)
        .recording_id(RecordingId::random())
        .blueprint()
        .memory()?;
    bp.set_time_sequence("blueprint", 0);
    let view = |class: &str, name: &str, origin: &str, contents: &[&str]| {
        let path = format!("/view/{}", Uuid::new_v4());
        bp.log(
            format!("{path}/ViewContents"),
            &bpa::ViewContents::new(contents.iter().map(|q| bpc::QueryExpression((*q).into()))),
        )?;
        bp.log(
            path.as_str(),
            &bpa::ViewBlueprint::new(bpc::ViewClass(class.into()))
                .with_display_name(name)
                .with_space_origin(origin),
        )?;
        anyhow::Ok(path)
    };
    let leader = format!("/{}", scene.units[0].path);
    // The following camera keeps a distance set by the view's bounds, so this view holds
    // the train and its forces only (the viewer's own grid shows the ground passing).
    let follow = view(
        "3D",
        &format!("Train (camera follows the {})", scene.units[0].name),
        "/world",
        &["+ /world/train/**", "+ /world/forces/**"],
    )?;
    // The field: from the left of the middle of the longest path, looking down on it.
    let [x, y, h] = scene.start;
    let (f, l) = ([h.cos(), h.sin()], [-h.sin(), h.cos()]);
    let at = |a: f64, b: f64, z: f64| {
        [
            (x + a * f[0] + b * l[0]) as f32,
            (y + a * f[1] + b * l[1]) as f32,
            z as f32,
        ]
    };
    bp.log(
        format!("{follow}/EyeControls3D"),
        &bpa::EyeControls3D::new()
            .with_kind(bpc::Eye3DKind::Orbital)
            .with_tracking_entity(leader.as_str()),
    )?;
    let field = view("3D", "Field", "/world", &["$origin/**"])?;
    let r = scene.reach.max(20.0);
    bp.log(
        format!("{field}/EyeControls3D"),
        &bpa::EyeControls3D::new()
            .with_kind(bpc::Eye3DKind::Orbital)
            .with_position(at(0.3 * r, 0.6 * r, 0.4 * r))
            .with_look_target(at(0.45 * r, 0.0, 0.0))
            .with_eye_up([0.0, 0.0, 1.0]),
    )?;
    let mut plots = Vec::new();
    for p in &scene.panels {
        plots.push(view("TimeSeries", &p.title, &p.origin, &["$origin/**"])?);
    }
    let container = |kind: bpc::ContainerKind, items: &[String]| {
        let path = format!("/container/{}", Uuid::new_v4());
        let arch = bpa::ContainerBlueprint::new(kind).with_contents(
            items
                .iter()
                .map(|p| bpc::IncludedContent(p.as_str().into())),
        );
        (path, arch)
    };
    let (left, left_arch) = container(bpc::ContainerKind::Vertical, &[follow, field]);
    bp.log(left.as_str(), &left_arch.with_row_shares([3.0f32, 2.0]))?;
    let (grid, grid_arch) = container(bpc::ContainerKind::Grid, &plots);
    bp.log(grid.as_str(), &grid_arch.with_grid_columns(3u32))?;
    let root_id = Uuid::new_v4();
    let root = format!("/container/{root_id}");
    bp.log(
        root.as_str(),
        &bpa::ContainerBlueprint::new(bpc::ContainerKind::Horizontal)
            .with_contents([
                bpc::IncludedContent(left.as_str().into()),
                bpc::IncludedContent(grid.as_str().into()),
            ])
            .with_col_shares([2.0f32, 3.0]),
    )?;
    bp.log(
        "viewport",
        &bpa::ViewportBlueprint::new()
            .with_root_container(bpc::RootContainer(root_id.into()))
            .with_auto_views(false),
    )?;
    bp.log(
        "time_panel",
        &bpa::TimePanelBlueprint::new().with_timeline(bpc::TimelineName("sim_time".into())),
    )?;
    let msgs = storage.take();
    let Some(LogMsg::SetStoreInfo(info)) = msgs.first() else {
        anyhow::bail!("the blueprint stream did not start with its store info");
    };
    let blueprint_id = info.info.store_id.clone();
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}

// ---------------------------------------------------------------- the sink

type Row = (u64, Vec<UnitSample>);

/// Rows the viewer's channel holds before rows are skipped for the viewer.
const LIVE_QUEUE: usize = 16_384;
/// How long the end of a run waits for the viewer to take the last rows.
const LIVE_FLUSH: Duration = Duration::from_secs(2);
/// How long the end of a run waits for the viewer's stream to close, once flushed.
const LIVE_CLOSE: Duration = Duration::from_secs(1);

/// The viewer's recorder: fed without waiting, abandoned if it stalls.
struct Live {
    tx: Option<SyncSender<Row>>,
    done: Receiver<()>,
    handle: Option<JoinHandle<()>>,
    skipped: u64,
}

/// The rerun sink: `recording.rrd` always, a live viewer on request.
pub struct RerunSink {
    file: Option<Sender<Row>>,
    file_thread: Option<JoinHandle<anyhow::Result<()>>>,
    live: Option<Live>,
    path: PathBuf,
    rows: u64,
}

impl RerunSink {
    /// The sink for a target, or `None` for [`RerunTarget::Off`]. The file is created
    /// here; a viewer that cannot be reached is reported on stderr and the run goes on.
    pub fn new(
        target: &RerunTarget,
        scenario: &Scenario,
        run_dir: &Path,
    ) -> anyhow::Result<Option<RerunSink>> {
        let (path, viewer) = match target {
            RerunTarget::Off => return Ok(None),
            RerunTarget::File => (run_dir.join(RECORDING_FILE), None),
            RerunTarget::Spawn => (run_dir.join(RECORDING_FILE), Some(None)),
            RerunTarget::Connect(url) => {
                viewer_address(url)?;
                (run_dir.join(RECORDING_FILE), Some(Some(url.clone())))
            }
            RerunTarget::Save(p) => (p.clone(), None),
        };
        let scene = Arc::new(Scene::new(scenario));
        let recording = recording_id(scenario, run_dir);
        let rec = builder(scenario, &recording)?
            .save(&path)
            .with_context(|| format!("creating {}", path.display()))?;
        let (tx, rx) = mpsc::channel::<Row>();
        let painter = Painter::new(Arc::clone(&scene));
        let file_thread = std::thread::Builder::new()
            .name("rerun-file".into())
            .spawn(move || record_file(rec, painter, rx))?;
        let live = viewer.map(|url| spawn_live(url, scenario, recording, scene));
        Ok(Some(RerunSink {
            file: Some(tx),
            file_thread: Some(file_thread),
            live: live.transpose()?,
            path,
            rows: 0,
        }))
    }

    /// The recording file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Waits for the file (its footer written) and, briefly, for the viewer.
    fn close(&mut self) -> anyhow::Result<()> {
        drop(self.file.take());
        if let Some(mut live) = self.live.take() {
            drop(live.tx.take());
            match live.done.recv_timeout(LIVE_FLUSH + Duration::from_secs(1)) {
                Err(mpsc::RecvTimeoutError::Timeout) => eprintln!(
                    "rerun: the viewer has not taken the last rows in time; left behind ({} has all)",
                    self.path.display()
                ),
                _ => {
                    // Flushed: give its stream a moment to close the connection cleanly.
                    let began = std::time::Instant::now();
                    while live.handle.as_ref().is_some_and(|h| !h.is_finished())
                        && began.elapsed() < LIVE_CLOSE
                    {
                        std::thread::sleep(Duration::from_millis(10));
                    }
                    if let Some(h) = live.handle.take().filter(|h| h.is_finished()) {
                        let _ = h.join();
                    }
                }
            }
            if live.skipped > 0 {
                eprintln!(
                    "rerun: the viewer fell behind and missed {} rows ({} has all)",
                    live.skipped,
                    self.path.display()
                );
            }
        }
        match self.file_thread.take() {
            Some(h) => h
                .join()
                .map_err(|_| anyhow::anyhow!("the rerun file thread panicked"))?
                .with_context(|| format!("writing {}", self.path.display())),
            None => Ok(()),
        }
    }
}

/// Same application and recording id for the file and the viewer: one recording.
fn builder(scenario: &Scenario, recording: &str) -> anyhow::Result<rerun::RecordingStreamBuilder> {
    Ok(
        rerun::RecordingStreamBuilder::new(rerun::ApplicationId::try_new(APP_ID)?)
            .recording_id(recording)
            .recording_name(scenario.name.clone())
            .send_properties(true)
            .enabled(true),
    )
}

/// The run folder's name, which is unique per run, or the scenario's name.
fn recording_id(scenario: &Scenario, run_dir: &Path) -> String {
    run_dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| !n.is_empty())
        .unwrap_or_else(|| scenario.name.clone())
}

/// The file's thread: every row, in order, then the stream is dropped (footer).
fn record_file(
    rec: RecordingStream,
    mut painter: Painter,
    rx: Receiver<Row>,
) -> anyhow::Result<()> {
    painter.setup(&rec)?;
    for (step, samples) in rx {
        painter.row(&rec, step, &samples)?;
    }
    rec.flush_blocking()?;
    drop(rec);
    Ok(())
}

/// Start the viewer's thread: it spawns or checks the viewer, then streams what it is fed.
fn spawn_live(
    url: Option<String>,
    scenario: &Scenario,
    recording: String,
    scene: Arc<Scene>,
) -> anyhow::Result<Live> {
    let (tx, rx) = mpsc::sync_channel::<Row>(LIVE_QUEUE);
    let (done_tx, done) = mpsc::channel();
    let builder = builder(scenario, &recording)?;
    let handle = std::thread::Builder::new()
        .name("rerun-viewer".into())
        .spawn(move || {
            let Some(rec) = connect(url, builder) else {
                return;
            };
            let mut painter = Painter::new(scene);
            let mut result = painter.setup(&rec);
            for (step, samples) in rx.iter() {
                if result.is_err() {
                    break;
                }
                result = painter.row(&rec, step, &samples);
            }
            if let Err(e) = result {
                eprintln!("rerun: streaming to the viewer stopped: {e:#}");
            }
            let _ = rec.flush_with_timeout(LIVE_FLUSH);
            let _ = done_tx.send(());
            // Dropping may block on a viewer that stopped reading; nobody waits for it.
            drop(rec);
        })?;
    Ok(Live {
        tx: Some(tx),
        done,
        handle: Some(handle),
        skipped: 0,
    })
}

/// A stream to the viewer if one is listening (spawned first for `None`).
fn connect(url: Option<String>, builder: rerun::RecordingStreamBuilder) -> Option<RecordingStream> {
    let url = match url {
        Some(url) => url,
        None => match rerun::spawn(&rerun::SpawnOptions {
            wait_for_bind: true,
            ..Default::default()
        }) {
            Ok(info) => format!("rerun+http://127.0.0.1:{}/proxy", info.port),
            Err(e) => {
                eprintln!("rerun: could not start a viewer ({e}); recording to the file only");
                return None;
            }
        },
    };
    if !listening(&url) {
        eprintln!("rerun: no viewer listening at {url}; recording to the file only");
        return None;
    }
    match builder.connect_grpc_opts(url.clone()) {
        Ok(rec) => Some(rec),
        Err(e) => {
            eprintln!("rerun: cannot stream to {url} ({e}); recording to the file only");
            None
        }
    }
}

impl Sink for RerunSink {
    fn write(&mut self, samples: &[UnitSample]) -> anyhow::Result<()> {
        let step = self.rows;
        self.rows += 1;
        if let Some(live) = &mut self.live {
            if let Some(tx) = &live.tx {
                match tx.try_send((step, samples.to_vec())) {
                    Ok(()) => {}
                    Err(TrySendError::Full(_)) => live.skipped += 1,
                    Err(TrySendError::Disconnected(_)) => live.tx = None,
                }
            }
        }
        let sent = self
            .file
            .as_ref()
            .is_some_and(|tx| tx.send((step, samples.to_vec())).is_ok());
        if !sent {
            // The file's thread has ended: report why.
            self.close()?;
            anyhow::bail!("{} is closed", self.path.display());
        }
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        self.close()
    }
}

impl Drop for RerunSink {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cli_forms_parse() {
        assert_eq!(RerunTarget::parse("off", None).unwrap(), RerunTarget::Off);
        assert_eq!(
            RerunTarget::parse("spawn", None).unwrap(),
            RerunTarget::Spawn
        );
        assert_eq!(
            RerunTarget::parse("connect", None).unwrap(),
            RerunTarget::Connect(DEFAULT_URL.into())
        );
        let url = "rerun+http://localhost:9000/proxy";
        assert_eq!(
            RerunTarget::parse("connect", Some(url)).unwrap(),
            RerunTarget::Connect(url.into())
        );
        assert_eq!(
            RerunTarget::parse("save", Some("a/b.rrd")).unwrap(),
            RerunTarget::Save("a/b.rrd".into())
        );
        assert_eq!(RerunTarget::default(), RerunTarget::File);
        for (mode, arg) in [
            ("save", None),
            ("spawn", Some("x")),
            ("view", None),
            ("connect", Some("http://127.0.0.1:9876")),
        ] {
            assert!(RerunTarget::parse(mode, arg).is_err(), "{mode} {arg:?}");
        }
        assert_eq!(
            viewer_address("rerun+http://127.0.0.1:4321/proxy").unwrap(),
            ("127.0.0.1".to_string(), 4321)
        );
    }

    /// The wheel frame: steer turns the axle about z, spin turns the rim about the axle.
    #[test]
    fn wheel_rotation_steers_then_spins() {
        let r = wheel_rotation(0.3, 0.0);
        let axle = r * Vector3::y();
        assert!((axle - Vector3::new(-0.3f64.sin(), 0.3f64.cos(), 0.0)).norm() < 1e-12);
        let r = wheel_rotation(0.3, 1.1);
        assert!(
            (r * Vector3::y() - axle).norm() < 1e-12,
            "spin keeps the axle"
        );
        // Rolling forward (positive spin about +y) moves the top of the rim forward.
        let top = wheel_rotation(0.0, 0.1) * Vector3::z();
        assert!(top.x > 0.0);
        let m = mat3(&Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0));
        assert_eq!(
            m.0,
            [1.0, 4.0, 7.0, 2.0, 5.0, 8.0, 3.0, 6.0, 9.0],
            "column-major"
        );
    }
}
