//! The bodies of one row in the recording: each unit's pose, its wheels steered and
//! spun, the tyre-load arrows, and the force on its front hitch.

use super::scene::{Scene, UnitGeom, HITCH_FORCE_SCALE, TYRE_LOAD_SCALE};
use crate::terrain::LIFT;
use crate::trails::{f32s, seed_rows, SEED_ROWS};
use dynamics::UnitSample;
use nalgebra::{Matrix3, Vector3};
use rerun::RecordingStream;

/// The tyre-load arrows' colour (white: no unit's colour), and the lifted wheels' rings'.
const TYRE_LOAD: [u8; 3] = [240, 240, 240];
const LIFT_OFF: [u8; 3] = [230, 30, 30];
/// How far above the higher roof of the two bodies a hitch-force arrow is drawn [m]:
/// clear of the units' names, which sit just above their roofs.
const HITCH_ARROW_LIFT: f64 = 3.0;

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

/// A unit's body pose, and its front half-frame's if it is hinged.
pub(super) fn pose(
    rec: &RecordingStream,
    u: &UnitGeom,
    s: &UnitSample,
    t: f64,
) -> anyhow::Result<()> {
    rec.log(
        u.path.as_str(),
        &rerun::Transform3D::from_translation_mat3x3(f32s(&s.position), mat3(&s.rotation())),
    )?;
    if let Some((hinge, rz)) = u.hinged_pose(t) {
        rec.log(
            format!("{}/front", u.path),
            &rerun::Transform3D::from_translation_mat3x3(f32s(&hinge), mat3(&rz)),
        )?;
    }
    Ok(())
}

/// A unit's wheels (steer and spin), their load arrows; the points its tracks and seed
/// rows pass through now, one per wheel then one per seed row, just above the ground.
pub(super) fn wheels(
    rec: &RecordingStream,
    scene: &Scene,
    u: &UnitGeom,
    s: &UnitSample,
    t: f64,
) -> anyhow::Result<Vec<Vector3<f64>>> {
    let r = s.rotation();
    let mut tips = Vec::with_capacity(u.wheels.len());
    let mut loads = Vec::with_capacity(u.wheels.len());
    let mut load_labels = Vec::with_capacity(u.wheels.len());
    let mut lifted: Vec<Vec<[f32; 3]>> = Vec::new();
    let mut lifted_at = Vec::new();
    let mut lifted_names = Vec::new();
    let mut tracks = Vec::with_capacity(u.wheels.len() + SEED_ROWS);
    // Tracks and seed rows above the ground: a little more on relief, whose mesh's
    // triangles cut through the surface's bumps.
    let (lift, seed_lift) = if scene.relief.is_some() {
        (LIFT, LIFT + 0.01)
    } else {
        (0.02, 0.03)
    };
    for (i, (w, ws)) in u.wheels.iter().zip(&s.wheels).enumerate() {
        let delta = u.wheel_steer(i, t);
        let centre = u.wheel_centre(i, t);
        rec.log(
            w.path.as_str(),
            &rerun::Transform3D::from_translation_mat3x3(
                f32s(&centre),
                mat3(&wheel_rotation(delta, ws.angle)),
            ),
        )?;
        if w.steered {
            rec.log(
                format!("{}/steer{}", u.path, w.name),
                &rerun::Transform3D::from_translation_mat3x3(
                    f32s(&centre),
                    mat3(&wheel_rotation(delta, 0.0)),
                ),
            )?;
        }
        if ws.load == 0.0 {
            // A ring about the lifted wheel, in its plane, and a label above it.
            let (forward, up) = (
                r * wheel_rotation(delta, 0.0) * Vector3::x(),
                r * Vector3::z(),
            );
            let middle = s.position + r * centre;
            let radius = 1.2 * w.radius;
            lifted.push(
                (0..=32)
                    .map(|k| {
                        let a = k as f64 * std::f64::consts::TAU / 32.0;
                        f32s(&(middle + radius * (a.cos() * forward + a.sin() * up)))
                    })
                    .collect(),
            );
            lifted_at.push(f32s(&(middle + (radius + 0.3) * up)));
            lifted_names.push(format!("lift-off {}", w.name));
        }
        let mut contact = s.position + r * centre;
        let ground = scene.height(contact.x, contact.y);
        contact.z = ground;
        // Load arrows point down onto the top of the tyre, from above it.
        let length = ws.load * TYRE_LOAD_SCALE;
        let tip = contact + Vector3::new(0.0, 0.0, 2.0 * w.radius + 0.15);
        tips.push(f32s(&(tip + Vector3::new(0.0, 0.0, length))));
        loads.push([0.0, 0.0, -length as f32]);
        load_labels.push(format!("{:.1} kN", ws.load * 1e-3));
        contact.z = ground + lift;
        tracks.push(contact);
    }
    if let Some((c, width)) = u.outline.tool {
        for row_at in seed_rows(c, width) {
            let mut p = s.position + r * row_at;
            p.z = scene.height(p.x, p.y) + seed_lift;
            tracks.push(p);
        }
    }
    rec.log(
        format!("world/forces/{}/tyre_loads", u.name),
        &rerun::Arrows3D::from_vectors(loads)
            .with_origins(tips)
            .with_colors([TYRE_LOAD])
            .with_radii([0.05])
            .with_labels(load_labels)
            .with_show_labels(false),
    )?;
    // Logged every row, empty while every wheel carries load (so that a ring goes).
    rec.log(
        format!("world/forces/{}/lift_off", u.name),
        &rerun::LineStrips3D::new(lifted)
            .with_colors([LIFT_OFF])
            .with_radii([0.06]),
    )?;
    rec.log(
        format!("world/forces/{}/lift_off_label", u.name),
        &rerun::Points3D::new(lifted_at)
            .with_colors([LIFT_OFF])
            .with_radii([0.08])
            .with_labels(lifted_names)
            .with_show_labels(true),
    )?;
    Ok(tracks)
}

/// The force on a unit's front hitch `h` (body coordinates), drawn above the bodies it
/// joins and their names (and the ground under the hitch), on a stem from the hitch point.
pub(super) fn hitch_force(
    rec: &RecordingStream,
    scene: &Scene,
    u: &UnitGeom,
    ahead: &UnitGeom,
    s: &UnitSample,
    f: &Vector3<f64>,
    h: &Vector3<f64>,
) -> anyhow::Result<()> {
    let lift = u.roof().max(ahead.roof()) + HITCH_ARROW_LIFT;
    let at = s.position + s.rotation() * h;
    let up = Vector3::new(at.x, at.y, scene.height(at.x, at.y) + lift);
    rec.log(
        format!("world/forces/{}/hitch", u.name),
        &rerun::Arrows3D::from_vectors([f32s(&(f * HITCH_FORCE_SCALE))])
            .with_origins([f32s(&up)])
            .with_colors([[255, 60, 60]])
            .with_radii([0.08])
            .with_labels([format!("{:.1} kN", f.norm() * 1e-3)]),
    )?;
    rec.log(
        format!("world/forces/{}/hitch_stem", u.name),
        &rerun::LineStrips3D::new([[f32s(&at), f32s(&up)]])
            .with_colors([[255, 60, 60]])
            .with_radii([0.02]),
    )?;
    Ok(())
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
