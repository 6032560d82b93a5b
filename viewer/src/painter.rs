//! Logs a run into one recording stream: the static scene once (geometry, series
//! styles), then each row (poses, forces, trails, every series, the status text); the
//! layout goes after the first row, once its timelines exist.

use super::blueprint::{send_blueprint, Feed};
use super::bodies::{hitch_force, pose, wheels};
use super::scene::{Scene, UnitGeom, Value, HITCH_FORCE_SCALE, TYRE_LOAD_SCALE};
use crate::terrain::Near;
use crate::trails::*;
use nalgebra::Vector3;
use rerun::RecordingStream;
use run::Row;
use std::sync::Arc;

/// Logs a run into one recording stream: the static scene once, then each row. One
/// painter per stream, each on its own thread (rerun's time is per thread).
pub(super) struct Painter {
    scene: Arc<Scene>,
    /// Per unit: the CM trail, one track per wheel, then its seed rows (if a tool).
    trails: Vec<Vec<Trail>>,
    /// Per unit: the recent wheel tracks and seed rows.
    recent: Vec<Recent>,
    /// The stream this painter feeds: the file or a live viewer.
    feed: Feed,
    /// Whether the layout has been sent (after the first row).
    laid_out: bool,
    /// Simulated and wall time of the first row, for the real-time factor.
    first: Option<(f64, f64)>,
    /// Per panel: the values' range so far and the y-range its range points hold.
    ranges: Vec<Range>,
    /// The ground near the tractor, on other ground than flat.
    near: Option<Near>,
}

/// Half-size of the ground patch drawn about the tractor in the following view [m].
const NEAR_HALF: f64 = 15.0;

/// A panel's values so far (min, max) and the y-range logged for them.
struct Range {
    data: (f64, f64),
    held: Option<(f64, f64)>,
}

impl Painter {
    pub fn new(scene: Arc<Scene>, feed: Feed) -> Self {
        let trails = scene
            .units
            .iter()
            .map(|u| {
                let mut t = vec![Trail::new(
                    format!("world/trails/{}/cm", u.name),
                    u.colour,
                    TRAIL_WIDTH,
                )];
                for w in &u.wheels {
                    t.push(Trail::new(
                        format!("world/trails/{}/wheel{}", u.name, w.name),
                        TRACK,
                        TRAIL_WIDTH,
                    ));
                }
                if u.outline.tool.is_some() {
                    for k in 0..SEED_ROWS {
                        t.push(Trail::new(
                            format!("world/trails/{}/seed_row{k}", u.name),
                            SEED,
                            TRAIL_WIDTH,
                        ));
                    }
                }
                t
            })
            .collect();
        let recent = scene
            .units
            .iter()
            .map(|u| {
                let rows = if u.outline.tool.is_some() {
                    SEED_ROWS
                } else {
                    0
                };
                let mut colours = vec![TRACK; u.wheels.len()];
                colours.extend(std::iter::repeat_n(SEED, rows));
                Recent::new(format!("world/recent/{}", u.name), colours)
            })
            .collect();
        let ranges = scene
            .panels
            .iter()
            .map(|_| Range {
                data: (f64::INFINITY, f64::NEG_INFINITY),
                held: None,
            })
            .collect();
        Self {
            scene,
            trails,
            recent,
            feed,
            laid_out: false,
            first: None,
            ranges,
            near: None,
        }
    }

    /// Flat ground: grid lines on Z = 0, darker soil on the soil-coloured background of
    /// the views, a point wide.
    fn flat_ground(
        &self,
        rec: &RecordingStream,
        [cx, cy]: [f64; 2],
        half: f64,
        spacing: f64,
    ) -> anyhow::Result<()> {
        let (xs, ys) = (grid(cx, half, spacing), grid(cy, half, spacing));
        let (xa, xb) = (xs[0], xs[xs.len() - 1]);
        let (ya, yb) = (ys[0], ys[ys.len() - 1]);
        let mut lines: Vec<Vec<[f32; 3]>> = Vec::new();
        lines.extend(xs.iter().map(|&x| vec![[x, ya, 0.0], [x, yb, 0.0]]));
        lines.extend(ys.iter().map(|&y| vec![[xa, y, 0.0], [xb, y, 0.0]]));
        rec.log_static(
            "world/ground",
            &rerun::LineStrips3D::new(lines)
                .with_colors([[95, 72, 48]])
                .with_radii([-0.75f32]),
        )?;
        Ok(())
    }

    /// Geometry and series styles: logged once, static.
    pub fn setup(&mut self, rec: &RecordingStream) -> anyhow::Result<()> {
        rec.set_log_time_enabled(false);
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        let ([cx, cy], half, spacing) = self.scene.ground;
        if let Some(relief) = &self.scene.relief {
            let place = crate::terrain::Placement {
                start: self.scene.start,
                reach: self.scene.reach,
            };
            let range = crate::terrain::log(rec, relief, [cx, cy], half, spacing, &place)?;
            self.near = range.map(|r| Near::new(NEAR_HALF, r));
        } else {
            self.flat_ground(rec, [cx, cy], half, spacing)?;
        }
        for (i, u) in self.scene.units.iter().enumerate() {
            self.setup_unit(rec, u, i == 0)?;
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
            // The points that hold the y-range open: too small to see, and without a
            // name, so that the legend leaves them out.
            rec.log_static(
                p.range_path(),
                &rerun::SeriesPoints::new()
                    .with_names(["", ""])
                    .with_colors([[0, 0, 0, 0], [0, 0, 0, 0]])
                    .with_marker_sizes([0.0f32, 0.0]),
            )?;
        }
        Ok(())
    }

    fn setup_unit(&self, rec: &RecordingStream, u: &UnitGeom, leader: bool) -> anyhow::Result<()> {
        let top = u.outline.body_centre.z + u.outline.body_half.z;
        if let Some(h) = &u.outline.hinged {
            // The front half-frame, in its own frame at the hinge; the hinge pin.
            let centre = h.body_centre - h.hinge;
            rec.log_static(
                format!("{}/front/body", u.path),
                &rerun::Boxes3D::from_centers_and_half_sizes([f32s(&centre)], [f32s(&h.body_half)])
                    .with_colors([u.colour])
                    .with_fill_mode(rerun::FillMode::Solid),
            )?;
            let pin = vec![vec![[0.0f32, 0.0, -0.4], [0.0, 0.0, 0.6]]];
            let look = Look::new(0.08, [200, 200, 200]);
            strips(rec, format!("{}/front/hinge", u.path), pin, look, None)?;
            if leader {
                // Cab over the front frame's rear part, bonnet ahead of it.
                cab_and_bonnet(
                    rec,
                    &format!("{}/front", u.path),
                    centre,
                    h.body_half,
                    u.colour,
                )?;
            }
        } else if leader {
            cab_and_bonnet(
                rec,
                &u.path,
                u.outline.body_centre,
                u.outline.body_half,
                u.colour,
            )?;
        }
        rec.log_static(
            format!("{}/body", u.path),
            &rerun::Boxes3D::from_centers_and_half_sizes(
                [f32s(&u.outline.body_centre)],
                [f32s(&u.outline.body_half)],
            )
            .with_colors([u.colour])
            .with_fill_mode(rerun::FillMode::Solid),
        )?;
        // The name above the unit, light text on the label's dark background.
        let above = Vector3::new(u.outline.body_centre.x, 0.0, u.roof() + 0.3);
        label(rec, format!("{}/label", u.path), above, &u.name)?;
        let cm = format!("{}/cm", u.path);
        points(rec, cm, vec![[0.0f32; 3]], Look::new(0.12, [20, 20, 20]))?;
        let (front, back) = (
            u.outline.body_centre.x + u.outline.body_half.x,
            u.outline.body_centre.x - u.outline.body_half.x,
        );
        let mut hitches = Vec::new();
        let mut bars = Vec::new();
        for (h, edge) in [(u.outline.front_hitch, front), (u.outline.rear_hitch, back)] {
            if let Some(h) = h {
                hitches.push(f32s(&h));
                bars.push(vec![[edge as f32, 0.0, h.z as f32], f32s(&h)]);
            }
        }
        if !hitches.is_empty() {
            let path = format!("{}/hitches", u.path);
            points(rec, path, hitches, Look::new(0.1, [220, 30, 30]))?;
            let path = format!("{}/drawbars", u.path);
            strips(rec, path, bars, Look::new(0.06, [60, 60, 60]), None)?;
        }
        if let Some((c, width)) = u.outline.tool {
            let half = 0.5 * width as f32;
            let (x, z) = (c.x as f32, c.z as f32 + 0.05);
            let line = vec![vec![[x, -half, z], [x, half, z]]];
            let path = format!("{}/tool", u.path);
            strips(rec, path, line, Look::new(0.05, [120, 60, 20]), None)?;
            // Its label at its right end, clear of the unit's name.
            let end = Vector3::new(c.x, -0.5 * width - 0.6, top.min(1.0));
            label(
                rec,
                format!("{}/tool_label", u.path),
                end,
                &format!("tool {width:.1} m"),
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
            let path = format!("{}/spokes", w.path);
            strips(rec, path, spokes, Look::new(0.03, [250, 210, 30]), None)?;
            if w.steered {
                // Where the wheel points: a line over the tyre along its rolling
                // direction (in a frame that steers but does not spin), and one along
                // the body beside it, so that a steer angle of a few degrees shows.
                let z = w.radius as f32 + 0.08;
                let ahead = vec![vec![[-0.6f32, 0.0, z], [2.4, 0.0, z]]];
                let path = format!("{}/steer{}/heading", u.path, w.name);
                strips(rec, path, ahead, Look::new(0.05, [250, 210, 30]), None)?;
                let c = w.centre;
                let body = vec![vec![
                    [c.x as f32 - 0.6, c.y as f32, c.z as f32 + z],
                    [c.x as f32 + 2.4, c.y as f32, c.z as f32 + z],
                ]];
                let path = format!("{}/steer{}_body_axis", u.path, w.name);
                strips(rec, path, body, Look::new(0.025, [235, 235, 235]), None)?;
            }
        }
        Ok(())
    }

    /// One output row: poses, forces, trails, every series and the status text; after
    /// the first, the layout. `wall` is the wall time [s] at which the run handed the
    /// row over, for the real-time factor.
    pub fn row(
        &mut self,
        rec: &RecordingStream,
        step: u64,
        row: &Row,
        wall: f64,
    ) -> anyhow::Result<()> {
        let samples = &row.samples;
        anyhow::ensure!(
            samples.len() == self.scene.units.len(),
            "{} samples for a train of {} units",
            samples.len(),
            self.scene.units.len()
        );
        rec.set_time_sequence("step", step as i64);
        rec.set_duration_secs("sim_time", samples[0].t);
        let t = samples[0].t;
        let scene = Arc::clone(&self.scene);
        for (k, (u, s)) in scene.units.iter().zip(samples).enumerate() {
            pose(rec, u, s, t)?;
            let tracks = wheels(rec, &scene, u, s, t)?;
            if let (Some(f), Some(h)) = (&s.hitch_force, &u.outline.front_hitch) {
                let ahead = &scene.units[k.saturating_sub(1)];
                hitch_force(rec, &scene, u, ahead, s, f, h)?;
            }
            let trails = &mut self.trails[k];
            trails[0].push(rec, s.position)?;
            for (trail, p) in trails[1..].iter_mut().zip(&tracks) {
                trail.push(rec, *p)?;
            }
            self.recent[k].push(rec, s.position, &tracks)?;
        }
        if let (Some(near), Some(relief)) = (&mut self.near, &scene.relief) {
            let p = &samples[0].position;
            near.push(rec, relief, p.x, p.y)?;
        }
        let first = *self.first.get_or_insert((t, wall));
        self.series(rec, &scene, row, t)?;
        rec.log(
            "status",
            &rerun::TextDocument::from_markdown(status(&scene, row, wall, first)),
        )?;
        if !self.laid_out {
            // Sent once the first row is out of rerun's batcher, so that the timeline
            // it names has data when the viewer reads it: no "timeline not found". A
            // viewer that does not take it in time gets the layout after it anyway.
            let _ = rec.flush_with_timeout(std::time::Duration::from_secs(2));
            send_blueprint(rec, &scene, self.feed)?;
            self.laid_out = true;
        }
        Ok(())
    }

    /// Every plot series' value of this row, and each panel's y-range when it grew.
    fn series(
        &mut self,
        rec: &RecordingStream,
        scene: &Scene,
        row: &Row,
        t: f64,
    ) -> anyhow::Result<()> {
        for (p, range) in scene.panels.iter().zip(&mut self.ranges) {
            for s in &p.series {
                let v = match &s.value {
                    Value::Column(c) => row[*c],
                    Value::EnergyChange(c) => row[*c] - row.e0,
                    Value::PerE0(c) => row[*c] / row.e0,
                    Value::Sum(cs) => cs.iter().map(|c| row[*c]).sum(),
                    Value::Steer { unit, wheel } => scene.units[*unit].wheel_steer(*wheel, t),
                } * s.scale;
                rec.log(s.path.as_str(), &rerun::Scalars::single(v))?;
                if v.is_finite() {
                    range.data = (range.data.0.min(v), range.data.1.max(v));
                }
            }
            // The range points are logged again only when the range they hold grows by
            // more than a hundredth: rarely, once the start's transients are over.
            let (lo, hi) = p.y_range(range.data.0, range.data.1);
            let slack = 0.01 * (hi - lo);
            let grown = range
                .held
                .is_none_or(|(a, b)| lo < a - slack || hi > b + slack);
            if range.data.0.is_finite() && grown {
                rec.log(p.range_path(), &rerun::Scalars::new([lo, hi]))?;
                range.held = Some((lo, hi));
            }
        }
        Ok(())
    }
}

/// The status panel: time, speed, steering input, drawbar pull and real-time factor,
/// and the scales of the force arrows.
fn status(scene: &Scene, row: &Row, wall: f64, first: (f64, f64)) -> String {
    let s = &row.samples;
    let t = s[0].t;
    let lead = &scene.units[0];
    let speed = s[0].velocity.xy().norm();
    let input = lead.steer_input;
    let angle = s[0].steer.unwrap_or(0.0);
    // The pull on the tractor's drawbar: the first trailer's hitch force along the
    // tractor's heading, reversed (positive when the train is pulled).
    let forward = s[0].rotation() * Vector3::x();
    let pull = s
        .get(1)
        .and_then(|u| u.hitch_force)
        .map(|f| format!("{:.2} kN", -f.dot(&forward) * 1e-3))
        .unwrap_or_else(|| "—".into());
    let elapsed = wall - first.1;
    let rtf = if elapsed > 0.05 {
        format!("{:.1}×", (t - first.0) / elapsed)
    } else {
        "—".into()
    };
    format!(
        "**t** {t:.2} s · **speed** {speed:.3} m/s · **{}** {angle:.4} rad ({:.2}°) · \
         **drawbar pull** {pull} · **real time** {rtf}\n\n\
         Arrows: hitch force 1 m = {:.0} kN (red), tyre load 1 m = {:.0} kN (blue).",
        input.symbol(),
        angle.to_degrees(),
        1e-3 / HITCH_FORCE_SCALE,
        1e-3 / TYRE_LOAD_SCALE,
    )
}

/// A tractor's cab (dark glass) over the rear part of its body box and its bonnet
/// ahead of it, static children of `frame`; `centre` and `half` are the body box's.
fn cab_and_bonnet(
    rec: &RecordingStream,
    frame: &str,
    centre: Vector3<f64>,
    half: Vector3<f64>,
    colour: [u8; 3],
) -> anyhow::Result<()> {
    let top = centre.z + half.z;
    let rear = centre.x - half.x;
    let length = 2.0 * half.x;
    let cab_half = Vector3::new(0.22 * length, half.y.min(0.85), 0.7);
    let cab = Vector3::new(rear + 0.3 * length, centre.y, top + cab_half.z);
    let bonnet_half = Vector3::new(0.25 * length, half.y.min(0.5), 0.3);
    let bonnet = Vector3::new(
        cab.x + cab_half.x + bonnet_half.x,
        centre.y,
        top + bonnet_half.z,
    );
    rec.log_static(
        format!("{frame}/cab"),
        &rerun::Boxes3D::from_centers_and_half_sizes([f32s(&cab)], [f32s(&cab_half)])
            .with_colors([[45, 60, 75]])
            .with_fill_mode(rerun::FillMode::Solid),
    )?;
    let roof = Vector3::new(cab.x, cab.y, cab.z + cab_half.z + 0.04);
    let roof_half = Vector3::new(cab_half.x + 0.08, cab_half.y + 0.08, 0.04);
    rec.log_static(
        format!("{frame}/cab_roof"),
        &rerun::Boxes3D::from_centers_and_half_sizes([f32s(&roof)], [f32s(&roof_half)])
            .with_colors([colour])
            .with_fill_mode(rerun::FillMode::Solid),
    )?;
    rec.log_static(
        format!("{frame}/bonnet"),
        &rerun::Boxes3D::from_centers_and_half_sizes([f32s(&bonnet)], [f32s(&bonnet_half)])
            .with_colors([colour])
            .with_fill_mode(rerun::FillMode::Solid),
    )?;
    Ok(())
}

/// A static text label at a body-frame point: a tiny light point carrying it.
fn label(rec: &RecordingStream, path: String, at: Vector3<f64>, text: &str) -> anyhow::Result<()> {
    let p = rerun::Points3D::new([f32s(&at)])
        .with_radii([-0.5f32])
        .with_colors([LABEL])
        .with_labels([text])
        .with_show_labels(true);
    Ok(rec.log_static(path, &p)?)
}

/// How a static part is drawn: its radius [m] and colour.
#[derive(Clone, Copy)]
struct Look {
    radius: f32,
    colour: [u8; 3],
}

impl Look {
    const fn new(radius: f32, colour: [u8; 3]) -> Self {
        Self { radius, colour }
    }
}

/// Static points at `path`.
fn points(
    rec: &RecordingStream,
    path: String,
    at: Vec<[f32; 3]>,
    look: Look,
) -> anyhow::Result<()> {
    let p = rerun::Points3D::new(at)
        .with_radii([look.radius])
        .with_colors([look.colour]);
    Ok(rec.log_static(path, &p)?)
}

/// Static line strips at `path`, with an optional label.
fn strips(
    rec: &RecordingStream,
    path: String,
    lines: Vec<Vec<[f32; 3]>>,
    look: Look,
    label: Option<&str>,
) -> anyhow::Result<()> {
    let mut l = rerun::LineStrips3D::new(lines)
        .with_radii([look.radius])
        .with_colors([look.colour]);
    if let Some(label) = label {
        l = l.with_labels([label]);
    }
    Ok(rec.log_static(path, &l)?)
}
