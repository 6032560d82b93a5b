//! The static parts of each unit, logged once in its body frame: the boxes, a leading
//! tractor's cab and bonnet, the name, the CM, hitches, drawbars, tool line, tyres and
//! spokes, and a steered wheel's heading line.

use crate::scene::UnitGeom;
use crate::trails::{f32s, LABEL};
use nalgebra::Vector3;
use rerun::RecordingStream;

/// A unit's static parts, in its body frame: its box (and a hinged half-frame's), a
/// leader's cab and bonnet, its name, CM, hitches, drawbars, tool line and wheels.
pub(crate) fn unit(rec: &RecordingStream, u: &UnitGeom, leader: bool) -> anyhow::Result<()> {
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
