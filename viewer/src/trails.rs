//! What the painter keeps between rows: the wheel tracks and seed rows as trails in
//! fixed slots, the last metres of each as strips.

use nalgebra::Vector3;
use rerun::RecordingStream;
use std::collections::VecDeque;

pub(crate) fn f32s(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// The grid lines' coordinates along one axis: every multiple of `spacing` from
/// below `centre − half` to above `centre + half`.
pub(crate) fn grid(centre: f64, half: f64, spacing: f64) -> Vec<f32> {
    let k0 = ((centre - half) / spacing).floor() as i64;
    let k1 = ((centre + half) / spacing).ceil() as i64;
    (k0..=k1).map(|k| (k as f64 * spacing) as f32).collect()
}

/// Distance between the points kept of a trail [m].
pub(crate) const TRAIL_SPACING: f64 = 0.5;
/// Points per logged piece of a trail.
pub(crate) const TRAIL_PIECE: usize = 32;
/// Pieces kept per trail; older ones are replaced (1 km at the spacing above).
pub(crate) const TRAIL_PIECES: usize = 64;
/// Width of the field view's trails and seed rows, in UI points (negative: rerun's
/// convention for a size on screen), so that they show from high above.
pub(crate) const TRAIL_WIDTH: f32 = -1.0;
/// Points of the recent wheel tracks and seed rows drawn in the following view: the
/// last 9 m at the trail spacing.
pub(crate) const RECENT_POINTS: usize = 18;
/// Seed rows drawn behind a tool, evenly across its working width.
pub(crate) const SEED_ROWS: usize = 8;
/// Colours: wheel tracks, seed rows, labels (light on the labels' dark background).
pub(crate) const TRACK: [u8; 3] = [70, 50, 32];
pub(crate) const SEED: [u8; 3] = [215, 200, 140];
pub(crate) const LABEL: [u8; 3] = [250, 250, 250];

/// A line strip kept bounded: a point every [`TRAIL_SPACING`], logged in pieces of
/// [`TRAIL_PIECE`] points (only the growing piece is re-sent), the oldest replaced.
pub(crate) struct Trail {
    path: String,
    colour: [u8; 3],
    radius: f32,
    points: Vec<[f32; 3]>,
    piece: usize,
    last: Option<Vector3<f64>>,
}

impl Trail {
    pub(crate) fn new(path: String, colour: [u8; 3], radius: f32) -> Self {
        Self {
            path,
            colour,
            radius,
            points: Vec::with_capacity(TRAIL_PIECE),
            piece: 0,
            last: None,
        }
    }

    pub(crate) fn push(
        &mut self,
        rec: &RecordingStream,
        p: Vector3<f64>,
    ) -> rerun::RecordingStreamResult<()> {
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

/// The last [`RECENT_POINTS`] points of a unit's wheel tracks and seed rows, logged as
/// one entity whenever a point is added (the following view shows them; its camera
/// distance depends on what it holds, so they are kept short).
pub(crate) struct Recent {
    path: String,
    strips: Vec<VecDeque<[f32; 3]>>,
    colours: Vec<[u8; 3]>,
    radii: Vec<f32>,
    last: Option<Vector3<f64>>,
}

impl Recent {
    /// Strips of these colours: the seed rows' (a light colour) thinner than the tracks.
    pub(crate) fn new(path: String, colours: Vec<[u8; 3]>) -> Self {
        let radii = colours
            .iter()
            .map(|c| if *c == SEED { 0.035 } else { 0.07 })
            .collect();
        Self {
            path,
            strips: vec![VecDeque::with_capacity(RECENT_POINTS); colours.len()],
            colours,
            radii,
            last: None,
        }
    }

    /// Adds a point to each strip when the unit has moved a trail spacing (`at` is its
    /// CM), and logs them.
    pub(crate) fn push(
        &mut self,
        rec: &RecordingStream,
        at: Vector3<f64>,
        points: &[Vector3<f64>],
    ) -> rerun::RecordingStreamResult<()> {
        if self.last.is_some_and(|l| (at - l).norm() < TRAIL_SPACING) {
            return Ok(());
        }
        self.last = Some(at);
        for (strip, p) in self.strips.iter_mut().zip(points) {
            if strip.len() == RECENT_POINTS {
                strip.pop_front();
            }
            strip.push_back(f32s(p));
        }
        let strips: Vec<Vec<[f32; 3]>> = self
            .strips
            .iter()
            .map(|s| s.iter().copied().collect())
            .collect();
        rec.log(
            self.path.as_str(),
            &rerun::LineStrips3D::new(strips)
                .with_colors(self.colours.clone())
                .with_radii(self.radii.clone()),
        )
    }
}

/// Body-frame offsets across a tool of the given centre and width: [`SEED_ROWS`] rows
/// evenly spread, each in the middle of its share of the width.
pub(crate) fn seed_rows(centre: Vector3<f64>, width: f64) -> Vec<Vector3<f64>> {
    let share = width / SEED_ROWS as f64;
    (0..SEED_ROWS)
        .map(|k| {
            let y = -0.5 * width + share * (k as f64 + 0.5);
            Vector3::new(centre.x, y, 0.0)
        })
        .collect()
}
