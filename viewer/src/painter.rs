//! Logs a run into one recording stream: the static scene once (geometry, series
//! styles), then each row (poses, forces, trails, every series, the status text); the
//! layout goes after the first row, once its timelines exist.

use super::blueprint::{send_blueprint, Feed};
use super::bodies::{hitch_force, pose, wheels};
use super::scene::{Panel, Scene, Series, Stroke, Value};
use crate::paper::Paper;
use crate::sink::{Mailbox, Sent};
use crate::status::{status, View};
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
    /// The steady part's extremes, for the paper panel.
    paper: Paper,
}

/// Rows of a file's series sent in one chunk per series.
pub(crate) const SERIES_BATCH: usize = 32;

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
            trails,
            recent,
            feed,
            laid_out: false,
            first: None,
            ranges,
            near: None,
            paper: Paper::new(&scene),
            scene,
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

    /// The world's axes at the start, a grid square long, east (+X, red) and north (+Y, green),
    /// and the ground grid's spacing written beside them: static.
    fn compass(&self, rec: &RecordingStream, spacing: f64) -> anyhow::Result<()> {
        let [x, y, heading] = self.scene.start;
        // Beside the start, to the right of the train and behind it, clear of the bodies.
        let (back, right) = (-8.0, -6.0);
        let (ox, oy) = (
            x + back * heading.cos() - right * heading.sin(),
            y + back * heading.sin() + right * heading.cos(),
        );
        let z = (self.scene.height(ox, oy) + 0.1) as f32;
        let (ox, oy) = (ox as f32, oy as f32);
        // As long as a grid square, so that the field view shows them.
        let a = spacing as f32;
        rec.log_static(
            "world/axes",
            &rerun::Arrows3D::from_vectors([[a, 0.0, 0.0], [0.0, a, 0.0]])
                .with_origins([[ox, oy, z], [ox, oy, z]])
                .with_colors([[230, 60, 50], [60, 200, 80]])
                .with_radii([0.02 * a])
                .with_labels(["X (east)", "Y (north)"])
                .with_show_labels(true),
        )?;
        rec.log_static(
            "world/axes/grid",
            &rerun::Points3D::new([[ox + 0.5 * a, oy - 0.6 * a, z]])
                .with_radii([-0.5f32])
                .with_colors([LABEL])
                .with_labels([format!("ground grid {spacing} m")])
                .with_show_labels(true),
        )?;
        Ok(())
    }

    /// The ground and the series' styles: logged once, static (the bodies' static parts
    /// follow the first row's poses).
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
        self.compass(rec, spacing)?;
        for p in &self.scene.panels {
            for s in &p.series {
                match s.stroke {
                    Stroke::Line(width) => rec.log_static(
                        s.path.as_str(),
                        &rerun::SeriesLines::new()
                            .with_names([s.name.as_str()])
                            .with_colors([s.colour])
                            .with_widths([width]),
                    )?,
                    Stroke::Points(marker) => rec.log_static(
                        s.path.as_str(),
                        &rerun::SeriesPoints::new()
                            .with_names([s.name.as_str()])
                            .with_colors([s.colour])
                            .with_markers([marker])
                            .with_marker_sizes([1.0f32]),
                    )?,
                }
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

    /// One output row of the file: its scene (poses, forces, trails, the status text;
    /// after the first, the layout), its series kept in `batch` and sent, one chunk per
    /// series, every [`SERIES_BATCH`] rows (and by [`Painter::flush`] at the end): a log
    /// call per series and row was most of the recording's cost.
    pub fn row(
        &mut self,
        rec: &RecordingStream,
        sent: Sent,
        batch: &mut Vec<Sent>,
    ) -> anyhow::Result<()> {
        let (step, row, wall) = (sent.0, Arc::clone(&sent.1), sent.2);
        self.check(&row)?;
        self.paper.take(&self.scene, &row);
        batch.push(sent);
        if batch.len() >= SERIES_BATCH {
            self.flush(rec, batch)?;
        }
        rec.set_time_sequence("step", step as i64);
        rec.set_duration_secs("sim_time", row.t());
        self.scene_of(rec, &row, wall, None)
    }

    /// The series of the rows kept in `batch`, sent; the batch emptied.
    pub fn flush(&mut self, rec: &RecordingStream, batch: &mut Vec<Sent>) -> anyhow::Result<()> {
        if !batch.is_empty() {
            self.series_columns(rec, batch)?;
            batch.clear();
        }
        Ok(())
    }

    /// One frame of a live viewer: every row since the last frame added to the plots (in
    /// one chunk per series), the scene and the status of the newest. `inbox` tells how
    /// far the run has gone on meanwhile, for the status.
    pub fn frame(
        &mut self,
        rec: &RecordingStream,
        rows: &[Sent],
        inbox: &Mailbox,
    ) -> anyhow::Result<()> {
        let Some((step, newest, wall)) = rows.last() else {
            return Ok(());
        };
        for (_, row, _) in rows {
            self.check(row)?;
            self.paper.take(&self.scene, row);
        }
        self.series_columns(rec, rows)?;
        rec.set_time_sequence("step", *step as i64);
        rec.set_duration_secs("sim_time", newest.t());
        let view = View {
            rows: rows.len(),
            ahead: inbox.newest().map_or(0.0, |t| t - newest.t()),
            rate: crate::sink::FRAME_RATE,
        };
        self.scene_of(rec, newest, *wall, Some(view))
    }

    /// Whether a row fits the scene: one sample per unit.
    fn check(&self, row: &Row) -> anyhow::Result<()> {
        anyhow::ensure!(
            row.samples.len() == self.scene.units.len(),
            "{} samples for a train of {} units",
            row.samples.len(),
            self.scene.units.len()
        );
        Ok(())
    }

    /// The scene of a row at the stream's current time: poses, forces, trails and the
    /// status text; after the first, the layout.
    fn scene_of(
        &mut self,
        rec: &RecordingStream,
        row: &Row,
        wall: f64,
        view: Option<View>,
    ) -> anyhow::Result<()> {
        let samples = &row.samples;
        let t = samples[0].t;
        let scene = Arc::clone(&self.scene);
        chase(rec, &samples[0])?;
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
        self.paper.log(rec, &scene, t)?;
        rec.log(
            "status",
            &rerun::TextDocument::from_markdown(status(&scene, row, wall, first, view)),
        )?;
        if !self.laid_out {
            // The bodies' static parts after the first poses, in the same flush: a
            // viewer never draws a body or a wheel before its pose (a half-built train
            // about the world's origin).
            for (i, u) in scene.units.iter().enumerate() {
                crate::parts::unit(rec, u, i == 0)?;
            }
            // Sent once the first row is out of rerun's batcher, so that the timeline
            // it names has data when the viewer reads it: no "timeline not found". A
            // viewer that does not take it in time gets the layout after it anyway.
            let _ = rec.flush_with_timeout(std::time::Duration::from_secs(2));
            send_blueprint(rec, &scene, self.feed)?;
            self.laid_out = true;
        }
        Ok(())
    }

    /// A series' value in a row, in its plotted unit.
    fn value(scene: &Scene, s: &Series, row: &Row) -> f64 {
        let t = row.t();
        (match &s.value {
            Value::Column(c) => row[*c],
            Value::EnergyChange(c) => row[*c] - row.e0,
            Value::PerE0(c) => row[*c] / row.e0,
            Value::Sum(cs) => cs.iter().map(|c| row[*c]).sum(),
            Value::Opposite(c) => -row[*c],
            Value::Steer { unit, wheel } => scene.units[*unit].wheel_steer(*wheel, t),
        }) * s.scale
    }

    /// Every plot series' values of these rows, one chunk per series at their own times
    /// and steps; each panel's y-range when it grew, at the newest row.
    fn series_columns(&mut self, rec: &RecordingStream, rows: &[Sent]) -> anyhow::Result<()> {
        let scene = Arc::clone(&self.scene);
        let times = || {
            [
                rerun::TimeColumn::new_sequence("step", rows.iter().map(|r| r.0 as i64)),
                rerun::TimeColumn::new_duration_secs("sim_time", rows.iter().map(|r| r.1.t())),
            ]
        };
        if let Some((step, newest, _)) = rows.last() {
            rec.set_time_sequence("step", *step as i64);
            rec.set_duration_secs("sim_time", newest.t());
        }
        for (p, range) in scene.panels.iter().zip(&mut self.ranges) {
            for s in &p.series {
                let values: Vec<f64> = rows.iter().map(|r| Self::value(&scene, s, &r.1)).collect();
                for &v in &values {
                    range.take(v);
                }
                rec.send_columns(
                    s.path.as_str(),
                    times(),
                    rerun::Scalars::new(values).columns_of_unit_batches()?,
                )?;
            }
            range.hold(rec, p)?;
        }
        Ok(())
    }
}

impl Range {
    /// A value of the panel's (NaN and infinities are left out).
    fn take(&mut self, v: f64) {
        if v.is_finite() {
            self.data = (self.data.0.min(v), self.data.1.max(v));
        }
    }

    /// The points that hold the panel's y-range open, logged again only when the range
    /// grows by more than a hundredth: rarely, once the start's transients are over.
    fn hold(&mut self, rec: &RecordingStream, p: &Panel) -> anyhow::Result<()> {
        let (lo, hi) = p.y_range(self.data.0, self.data.1);
        let slack = 0.01 * (hi - lo);
        let grown = self
            .held
            .is_none_or(|(a, b)| lo < a - slack || hi > b + slack);
        if self.data.0.is_finite() && grown {
            rec.log(p.range_path(), &rerun::Scalars::new([lo, hi]))?;
            self.held = Some((lo, hi));
        }
        Ok(())
    }
}

/// The chase camera's frame: at the leader's CM, turned by its heading about the world's
/// vertical (its roll and pitch left out, so that the view does not rock).
fn chase(rec: &RecordingStream, leader: &dynamics::UnitSample) -> anyhow::Result<()> {
    let x = leader.rotation() * Vector3::x();
    let heading = x.y.atan2(x.x) as f32;
    rec.log(
        "world/chase",
        &rerun::Transform3D::from_translation_rotation(
            f32s(&leader.position),
            rerun::RotationAxisAngle::new([0.0, 0.0, 1.0], rerun::Angle::from_radians(heading)),
        ),
    )?;
    Ok(())
}
