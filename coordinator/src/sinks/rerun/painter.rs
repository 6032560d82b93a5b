//! Logs a run into one recording stream: the static scene once (geometry, series
//! styles, the layout), then each row (poses, forces, trails, every series).

use super::blueprint::send_blueprint;
use super::scene::{Scene, UnitGeom, Value, HITCH_FORCE_SCALE, TYRE_LOAD_SCALE};
use crate::sinks::Row;
use nalgebra::{Matrix3, Vector3};
use rerun::RecordingStream;
use std::sync::Arc;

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

/// The grid lines' coordinates along one axis: every multiple of `spacing` from
/// below `centre − half` to above `centre + half`.
fn grid(centre: f64, half: f64, spacing: f64) -> Vec<f32> {
    let k0 = ((centre - half) / spacing).floor() as i64;
    let k1 = ((centre + half) / spacing).ceil() as i64;
    (k0..=k1).map(|k| (k as f64 * spacing) as f32).collect()
}

/// Distance between the points kept of a trail [m].
const TRAIL_SPACING: f64 = 0.5;
/// Points per logged piece of a trail.
const TRAIL_PIECE: usize = 32;
/// Pieces kept per trail; older ones are replaced (1 km at the spacing above).
const TRAIL_PIECES: usize = 64;

/// A line strip kept bounded: a point every [`TRAIL_SPACING`], logged in pieces of
/// [`TRAIL_PIECE`] points (only the growing piece is re-sent), the oldest replaced.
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
        // Piece k goes to slot k mod TRAIL_PIECES: it replaces the piece logged there
        // TRAIL_PIECES pieces ago, so the trail keeps its length and the recording a
        // fixed set of entity paths however long the run (each path costs memory).
        rec.log(
            format!("{}/{}", self.path, self.piece % TRAIL_PIECES),
            &rerun::LineStrips3D::new([self.points.clone()])
                .with_colors([self.colour])
                .with_radii([self.radius]),
        )?;
        if self.points.len() == TRAIL_PIECE {
            let tail = self.points[TRAIL_PIECE - 1];
            self.points.clear();
            self.points.push(tail);
            self.piece += 1;
        }
        Ok(())
    }
}

/// Logs a run into one recording stream: the static scene once, then each row. One
/// painter per stream, each on its own thread (rerun's time is per thread).
pub(super) struct Painter {
    scene: Arc<Scene>,
    /// Per unit: the CM trail, then one track per wheel.
    trails: Vec<Vec<Trail>>,
}

impl Painter {
    pub fn new(scene: Arc<Scene>) -> Self {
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
        Self { scene, trails }
    }

    /// Geometry, series styles and the layout: logged once, static.
    pub fn setup(&self, rec: &RecordingStream) -> anyhow::Result<()> {
        rec.set_log_time_enabled(false);
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        let ([cx, cy], half, spacing) = self.scene.ground;
        let (xs, ys) = (grid(cx, half, spacing), grid(cy, half, spacing));
        let (xa, xb) = (xs[0], xs[xs.len() - 1]);
        let (ya, yb) = (ys[0], ys[ys.len() - 1]);
        let mut lines: Vec<Vec<[f32; 3]>> = Vec::new();
        lines.extend(xs.iter().map(|&x| vec![[x, ya, 0.0], [x, yb, 0.0]]));
        lines.extend(ys.iter().map(|&y| vec![[xa, y, 0.0], [xb, y, 0.0]]));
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
        if let Some(h) = &u.outline.hinged {
            // The front half-frame, in its own frame at the hinge; the hinge pin.
            rec.log_static(
                format!("{}/front/body", u.path),
                &rerun::Boxes3D::from_centers_and_half_sizes(
                    [f32s(&(h.body_centre - h.hinge))],
                    [f32s(&h.body_half)],
                )
                .with_colors([u.colour])
                .with_fill_mode(rerun::FillMode::Solid),
            )?;
            let pin = vec![vec![[0.0f32, 0.0, -0.4], [0.0, 0.0, 0.6]]];
            let look = Look::new(0.08, [200, 200, 200]);
            strips(
                rec,
                format!("{}/front/hinge", u.path),
                pin,
                look,
                Some("hinge"),
            )?;
        }
        rec.log_static(
            format!("{}/body", u.path),
            &rerun::Boxes3D::from_centers_and_half_sizes(
                [f32s(&u.outline.body_centre)],
                [f32s(&u.outline.body_half)],
            )
            .with_colors([u.colour])
            .with_fill_mode(rerun::FillMode::Solid)
            .with_labels([u.name.as_str()]),
        )?;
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
            strips(
                rec,
                path,
                line,
                Look::new(0.05, [120, 60, 20]),
                Some("tool line"),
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
        }
        Ok(())
    }

    /// One output row: poses, forces, trails and every series.
    pub fn row(&mut self, rec: &RecordingStream, step: u64, row: &Row) -> anyhow::Result<()> {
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
        for ((u, s), trails) in scene.units.iter().zip(samples).zip(&mut self.trails) {
            let r = s.rotation();
            rec.log(
                u.path.as_str(),
                &rerun::Transform3D::from_translation_mat3x3(f32s(&s.position), mat3(&r)),
            )?;
            if let Some((hinge, rz)) = u.hinged_pose(t) {
                rec.log(
                    format!("{}/front", u.path),
                    &rerun::Transform3D::from_translation_mat3x3(f32s(&hinge), mat3(&rz)),
                )?;
            }
            let mut contacts = Vec::with_capacity(u.wheels.len());
            let mut loads = Vec::with_capacity(u.wheels.len());
            let wheels = u.wheels.iter().zip(&s.wheels).zip(&mut trails[1..]);
            for (i, ((w, ws), track)) in wheels.enumerate() {
                let delta = u.wheel_steer(i, t);
                let centre = u.wheel_centre(i, t);
                rec.log(
                    w.path.as_str(),
                    &rerun::Transform3D::from_translation_mat3x3(
                        f32s(&centre),
                        mat3(&wheel_rotation(delta, ws.angle)),
                    ),
                )?;
                let mut contact = s.position + r * centre;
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
            if let (Some(f), Some(h)) = (&s.hitch_force, &u.outline.front_hitch) {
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
        for p in &scene.panels {
            for s in &p.series {
                let v = match &s.value {
                    Value::Column(c) => row[*c],
                    Value::EnergyChange(c) => row[*c] - row.e0,
                    Value::Sum(cs) => cs.iter().map(|c| row[*c]).sum(),
                    Value::Steer { unit, wheel } => scene.units[*unit].wheel_steer(*wheel, t),
                };
                rec.log(s.path.as_str(), &rerun::Scalars::single(v))?;
            }
        }
        Ok(())
    }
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

#[cfg(test)]
mod tests {
    use super::*;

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
