//! The ground as it is, for other ground than flat: a shaded mesh of its surface over the
//! region the run can reach, coloured by elevation, with the grid lines draped on it and
//! a colour scale beside it. The heights are the physics' own (`dynamics::Ground`).

use dynamics::Ground;
use rerun::RecordingStream;

/// Most mesh vertices along a side: a mesh of at most 301 × 301 vertices (a few MB in
/// the recording, logged once).
const MAX_SIDE: usize = 300;
/// The elevation colours, low to high: dark green, green, ochre, brown, light grey.
const PALETTE: [[f64; 3]; 5] = [
    [40.0, 100.0, 60.0],
    [110.0, 160.0, 80.0],
    [205.0, 185.0, 110.0],
    [150.0, 105.0, 70.0],
    [225.0, 225.0, 220.0],
];
/// Height of the drawn tracks and grid lines above the surface [m]: above the mesh's
/// triangles, which cut through the surface's bumps by the chords' sagitta.
pub(crate) const LIFT: f64 = 0.05;

/// The colour of elevation `t` in [0, 1] along [`PALETTE`].
pub(crate) fn colour(t: f64) -> [u8; 3] {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (PALETTE.len() - 1) as f64;
    let k = (s.floor() as usize).min(PALETTE.len() - 2);
    let f = s - k as f64;
    let (a, b) = (PALETTE[k], PALETTE[k + 1]);
    std::array::from_fn(|i| (a[i] + f * (b[i] - a[i])).round() as u8)
}

/// The surface sampled on a square lattice: its vertices (`None` where the ground has
/// no height) and the lattice's shape.
pub(crate) struct Surface {
    pub x0: f64,
    pub y0: f64,
    pub spacing: f64,
    pub nx: usize,
    pub ny: usize,
    pub heights: Vec<Option<f64>>,
}

impl Surface {
    /// The ground over the square of half-size `half` about `centre`, cut to a grid's
    /// extent, at the finest spacing that keeps [`MAX_SIDE`] (and no finer than half a
    /// grid's cell).
    pub(crate) fn sample(ground: &Ground, centre: [f64; 2], half: f64) -> Surface {
        let (mut lo, mut hi) = (
            [centre[0] - half, centre[1] - half],
            [centre[0] + half, centre[1] + half],
        );
        let mut finest = 0.0;
        if let Ground::Grid { grid, .. } = ground {
            let d = grid.data();
            let c = d.cellsize;
            let extent = [
                [d.xllcorner, d.xllcorner + d.ncols as f64 * c],
                [d.yllcorner, d.yllcorner + d.nrows as f64 * c],
            ];
            for k in 0..2 {
                lo[k] = lo[k].max(extent[k][0]);
                hi[k] = hi[k].min(extent[k][1]);
            }
            finest = 0.5 * c;
        }
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
        let spacing = (span / MAX_SIDE as f64).max(finest);
        let count =
            |k: usize| (((hi[k] - lo[k]) / spacing).floor() as usize).clamp(1, MAX_SIDE) + 1;
        let (nx, ny) = (count(0), count(1));
        let mut heights = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = (lo[0] + i as f64 * spacing, lo[1] + j as f64 * spacing);
                heights.push(ground.height(x, y).ok().filter(|z| z.is_finite()));
            }
        }
        Surface {
            x0: lo[0],
            y0: lo[1],
            spacing,
            nx,
            ny,
            heights,
        }
    }

    /// The ground over the square of half-size `half` about `centre`, `side` + 1
    /// vertices a side (a grid's extent not cut: vertices off it have no height).
    pub(crate) fn sample_at(ground: &Ground, centre: [f64; 2], half: f64, side: usize) -> Surface {
        let spacing = 2.0 * half / side as f64;
        let (x0, y0) = (centre[0] - half, centre[1] - half);
        let n = side + 1;
        let heights = (0..n * n)
            .map(|k| {
                let (x, y) = (x0 + (k % n) as f64 * spacing, y0 + (k / n) as f64 * spacing);
                ground.height(x, y).ok().filter(|z| z.is_finite())
            })
            .collect();
        Surface {
            x0,
            y0,
            spacing,
            nx: n,
            ny: n,
            heights,
        }
    }

    /// The lowest and highest height sampled.
    pub(crate) fn range(&self) -> Option<(f64, f64)> {
        let mut it = self.heights.iter().flatten();
        let first = *it.next()?;
        Some(it.fold((first, first), |(a, b), &z| (a.min(z), b.max(z))))
    }

    /// Two triangles per lattice cell whose four corners all have a height.
    pub(crate) fn triangles(&self) -> Vec<[u32; 3]> {
        let at = |i: usize, j: usize| j * self.nx + i;
        let mut out = Vec::new();
        for j in 0..self.ny - 1 {
            for i in 0..self.nx - 1 {
                let c = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                if c.iter().all(|&k| self.heights[k].is_some()) {
                    let c = c.map(|k| k as u32);
                    out.push([c[0], c[1], c[2]]);
                    out.push([c[0], c[2], c[3]]);
                }
            }
        }
        out
    }
}

/// Where the scale lies: beside the path's start, on the far side of the field view's
/// camera, along the heading.
pub(crate) struct Placement {
    /// The tractor's start (X, Y, heading) and how far the run can take it [m].
    pub start: [f64; 3],
    pub reach: f64,
}

/// The vertices of a mesh of the surface `s`: positions, normals and elevation colours
/// between `low` and `high`.
type Vertices = (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<[u8; 3]>);

fn vertices(ground: &Ground, s: &Surface, low: f64, high: f64) -> Vertices {
    let rise = (high - low).max(1e-6);
    let mut positions = Vec::with_capacity(s.heights.len());
    let mut normals = Vec::with_capacity(s.heights.len());
    let mut colours = Vec::with_capacity(s.heights.len());
    for j in 0..s.ny {
        for i in 0..s.nx {
            let (x, y) = (s.x0 + i as f64 * s.spacing, s.y0 + j as f64 * s.spacing);
            let z = s.heights[j * s.nx + i];
            positions.push([x as f32, y as f32, z.unwrap_or(low) as f32]);
            let n = ground.normal(x, y).unwrap_or(nalgebra::Vector3::z());
            normals.push([n.x as f32, n.y as f32, n.z as f32]);
            colours.push(colour(z.map_or(0.0, |z| (z - low) / rise)));
        }
    }
    (positions, normals, colours)
}

/// The mesh of a surface, coloured between `low` and `high`.
fn mesh(ground: &Ground, s: &Surface, low: f64, high: f64) -> rerun::Mesh3D {
    let (positions, normals, colours) = vertices(ground, s, low, high);
    rerun::Mesh3D::new(positions)
        .with_vertex_normals(normals)
        .with_vertex_colors(colours)
        .with_triangle_indices(s.triangles())
}

/// Log the ground mesh, its draped grid lines (every `lines` metres) and its scale;
/// returns the elevation range the colours span (none if the region has no height).
pub(crate) fn log(
    rec: &RecordingStream,
    ground: &Ground,
    centre: [f64; 2],
    half: f64,
    lines: f64,
    place: &Placement,
) -> anyhow::Result<Option<(f64, f64)>> {
    let s = Surface::sample(ground, centre, half);
    let Some((low, high)) = s.range() else {
        return Ok(None);
    };
    rec.log_static("world/ground", &mesh(ground, &s, low, high))?;
    rec.log_static("world/ground_lines", &draped_lines(ground, &s, lines))?;
    scale(rec, place, low, high)?;
    Ok(Some((low, high)))
}

/// The ground near the tractor, finer than the field's mesh, for the view that follows
/// the train: re-logged whenever the tractor has moved a tenth of its size.
pub(crate) struct Near {
    /// Half-size of the patch [m] and the colours' elevation range.
    half: f64,
    range: (f64, f64),
    last: Option<[f64; 2]>,
}

impl Near {
    /// A patch of half-size `half` [m], coloured as the field's mesh (`range`).
    pub(crate) fn new(half: f64, range: (f64, f64)) -> Self {
        Near {
            half,
            range,
            last: None,
        }
    }

    /// The patch about the tractor at (x, y), if it has moved far enough.
    pub(crate) fn push(
        &mut self,
        rec: &RecordingStream,
        ground: &Ground,
        x: f64,
        y: f64,
    ) -> anyhow::Result<()> {
        if self
            .last
            .is_some_and(|[a, b]| (x - a).hypot(y - b) < 0.1 * self.half)
        {
            return Ok(());
        }
        self.last = Some([x, y]);
        let s = Surface::sample_at(ground, [x, y], self.half, NEAR_SIDE);
        if s.range().is_some() {
            let (low, high) = self.range;
            rec.log("world/recent/ground", &mesh(ground, &s, low, high))?;
        }
        Ok(())
    }
}

/// Vertices along a side of the patch near the tractor.
const NEAR_SIDE: usize = 60;

/// Grid lines every `lines` metres following the surface, a point per lattice spacing,
/// broken where the ground has no height.
fn draped_lines(ground: &Ground, s: &Surface, lines: f64) -> rerun::LineStrips3D {
    let (x1, y1) = (
        s.x0 + (s.nx - 1) as f64 * s.spacing,
        s.y0 + (s.ny - 1) as f64 * s.spacing,
    );
    let mut strips: Vec<Vec<[f32; 3]>> = Vec::new();
    let mut run = |points: &mut dyn Iterator<Item = (f64, f64)>| {
        let mut strip = Vec::new();
        for (x, y) in points {
            match ground.height(x, y) {
                Ok(z) => strip.push([x as f32, y as f32, (z + LIFT) as f32]),
                Err(_) => {
                    if strip.len() > 1 {
                        strips.push(std::mem::take(&mut strip));
                    }
                    strip.clear();
                }
            }
        }
        if strip.len() > 1 {
            strips.push(strip);
        }
    };
    let along = |a: f64, b: f64| {
        let n = ((b - a) / s.spacing).ceil().max(1.0) as usize;
        (0..=n).map(move |k| a + (b - a) * k as f64 / n as f64)
    };
    let first = |a: f64| (a / lines).ceil() as i64;
    for k in first(s.x0)..=(x1 / lines).floor() as i64 {
        let x = k as f64 * lines;
        run(&mut along(s.y0, y1).map(|y| (x, y)));
    }
    for k in first(s.y0)..=(y1 / lines).floor() as i64 {
        let y = k as f64 * lines;
        run(&mut along(s.x0, x1).map(|x| (x, y)));
    }
    rerun::LineStrips3D::new(strips)
        .with_colors([[60, 45, 30]])
        .with_radii([-0.75f32])
}

/// The colour scale: a bar beside the path, along the start heading and left of it,
/// above the highest point, labelled with five heights and its title.
fn scale(rec: &RecordingStream, place: &Placement, low: f64, high: f64) -> anyhow::Result<()> {
    let [x, y, h] = place.start;
    let (f, l) = ([h.cos(), h.sin()], [-h.sin(), h.cos()]);
    let length = (0.6 * place.reach).max(20.0);
    let depth = length / 15.0;
    let side = 0.3 * place.reach + 10.0;
    let z = high + 1.0;
    // A point `a` along the heading from the start and `b` to its left.
    let at = |a: f64, b: f64| {
        [
            (x + a * f[0] + (side + b) * l[0]) as f32,
            (y + a * f[1] + (side + b) * l[1]) as f32,
            z as f32,
        ]
    };
    const STEPS: usize = 32;
    let mut positions = Vec::new();
    let mut colours = Vec::new();
    let mut triangles = Vec::new();
    for k in 0..=STEPS {
        let a = length * k as f64 / STEPS as f64;
        let c = colour(k as f64 / STEPS as f64);
        for b in [0.0, depth] {
            positions.push(at(a, b));
            colours.push(c);
        }
        if k > 0 {
            let b = 2 * k as u32;
            triangles.push([b - 2, b, b + 1]);
            triangles.push([b - 2, b + 1, b - 1]);
        }
    }
    rec.log_static(
        "world/ground_scale/bar",
        &rerun::Mesh3D::new(positions)
            .with_vertex_colors(colours)
            .with_triangle_indices(triangles),
    )?;
    // Three ticks, with the decimals that tell them apart.
    let decimals = (2.0 - (high - low).max(1e-3).log10().floor()).clamp(0.0, 4.0) as usize;
    let ticks: Vec<[f32; 3]> = (0..3)
        .map(|k| at(length * k as f64 / 2.0, -depth))
        .collect();
    let labels: Vec<String> = (0..3)
        .map(|k| format!("{:.*} m", decimals, low + (high - low) * k as f64 / 2.0))
        .collect();
    rec.log_static(
        "world/ground_scale/ticks",
        &rerun::Points3D::new(ticks)
            .with_radii([-2.0f32])
            .with_colors([[250, 250, 250]])
            .with_labels(labels)
            .with_show_labels(true),
    )?;
    let title = at(0.5 * length, 3.5 * depth);
    rec.log_static(
        "world/ground_scale/title",
        &rerun::Points3D::new([title])
            .with_radii([0.0f32])
            .with_labels(["ground elevation [m]"])
            .with_show_labels(true),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_palette_runs_from_its_first_colour_to_its_last() {
        assert_eq!(colour(0.0), [40, 100, 60]);
        assert_eq!(colour(1.0), [225, 225, 220]);
        assert_eq!(colour(0.5), [205, 185, 110]);
        assert_eq!(colour(f64::NAN), colour(0.0));
    }

    /// The mesh samples the ground where it has a height: on a plane everywhere, at the
    /// plane's heights; on a grid only inside the region it covers.
    #[test]
    fn the_surface_holds_the_grounds_heights_and_only_where_it_has_them() {
        let plane = Ground::plane(5.0, -3.0).unwrap();
        let s = Surface::sample(&plane, [10.0, 20.0], 50.0);
        assert!(s.nx <= MAX_SIDE + 1 && s.ny <= MAX_SIDE + 1);
        assert_eq!(s.triangles().len(), 2 * (s.nx - 1) * (s.ny - 1));
        let (x, y) = (s.x0 + 7.0 * s.spacing, s.y0 + 3.0 * s.spacing);
        let z = s.heights[3 * s.nx + 7].unwrap();
        assert!((z - plane.height(x, y).unwrap()).abs() < 1e-12);
        let values: Vec<f64> = (0..8 * 6).map(|k| (k % 8) as f64).collect();
        let grid = Ground::grid(dynamics::GridData {
            ncols: 8,
            nrows: 6,
            xllcorner: 0.0,
            yllcorner: 0.0,
            cellsize: 2.0,
            nodata: None,
            values,
        })
        .unwrap();
        let s = Surface::sample(&grid, [0.0, 0.0], 100.0);
        assert!(s.x0 >= 0.0 && s.y0 >= 0.0, "cut to the grid");
        let covered = s.heights.iter().filter(|h| h.is_some()).count();
        assert!(covered > 0 && covered < s.heights.len(), "{covered}");
        for (k, h) in s.heights.iter().enumerate() {
            let (i, j) = (k % s.nx, k / s.nx);
            let (x, y) = (s.x0 + i as f64 * s.spacing, s.y0 + j as f64 * s.spacing);
            assert_eq!(h.is_some(), grid.covers(x, y).is_ok(), "({x}, {y})");
        }
    }
}
