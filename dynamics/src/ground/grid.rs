//! A height field on a regular grid (ESRI ASCII grid semantics), interpolated by
//! Catmull–Rom bicubic convolution (Keys 1981, cubic convolution with a = −1/2) in each
//! axis (docs/model.md §11).
//!
//! Samples sit at the cell centres: column i at X = xllcorner + (i + ½) cellsize, and the
//! file's row 0 is the north row, Y = yllcorner + (nrows − ½) cellsize. The tensor-product
//! Catmull–Rom spline is C¹ (value and gradient continuous across cell edges, so normals
//! and tyre forces do not jump) and reproduces polynomials up to degree two in each axis,
//! so a grid sampled from a plane gives the plane exactly. A point needs the 4 × 4
//! samples around its cell: the covered region is one sample in from every edge, and a
//! NODATA sample in the stencil is an error, never an extrapolation.

use super::{GroundError, Surface};
use crate::scalar::Scalar;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Most samples a grid may hold (2²², 32 MiB of f64: 2 km × 2 km at 1 m).
pub const MAX_GRID_SAMPLES: usize = 1 << 22;

/// A grid's header and samples, as in the .asc file (row 0 north).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridData {
    pub ncols: usize,
    pub nrows: usize,
    /// South-west corner of the south-west cell [m].
    pub xllcorner: f64,
    pub yllcorner: f64,
    /// Sample spacing [m].
    pub cellsize: f64,
    /// The value that marks a missing sample, if any.
    pub nodata: Option<f64>,
    /// Heights [m], nrows rows of ncols, north row first.
    pub values: Vec<f64>,
}

/// A height field ready to evaluate (its samples shared, not copied, between units).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(try_from = "GridData", into = "GridData")]
pub struct Grid {
    data: Arc<GridData>,
}

impl PartialEq for Grid {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.data, &other.data) || self.data == other.data
    }
}

impl TryFrom<GridData> for Grid {
    type Error = GroundError;
    fn try_from(d: GridData) -> Result<Self, GroundError> {
        Grid::new(d)
    }
}

impl From<Grid> for GridData {
    fn from(g: Grid) -> Self {
        (*g.data).clone()
    }
}

/// Catmull–Rom weights of the samples at offsets −1, 0, 1, 2 for a point at t ∈ [0, 1]
/// of the cell, and their derivatives in t.
#[inline]
fn weights<T: Scalar>(t: T) -> ([T; 4], [T; 4]) {
    let h = T::c(0.5);
    let (t2, t3) = (t * t, t * t * t);
    let w = [
        h * (t2 + t2 - t - t3),
        h * (T::c(2.0) - T::c(5.0) * t2 + T::c(3.0) * t3),
        h * (t + T::c(4.0) * t2 - T::c(3.0) * t3),
        h * (t3 - t2),
    ];
    let d = [
        h * (T::c(4.0) * t - T::one() - T::c(3.0) * t2),
        h * (T::c(9.0) * t2 - T::c(10.0) * t),
        h * (T::one() + T::c(8.0) * t - T::c(9.0) * t2),
        h * (T::c(3.0) * t2 - t - t),
    ];
    (w, d)
}

/// Second derivatives in t of the Catmull–Rom weights.
#[inline]
fn second(t: f64) -> [f64; 4] {
    [2.0 - 3.0 * t, 9.0 * t - 5.0, 4.0 - 9.0 * t, 3.0 * t - 1.0]
}

impl Grid {
    /// A grid from its data: at least 4 × 4 samples, at most [`MAX_GRID_SAMPLES`], a
    /// positive finite cell size, finite corner and values.
    pub fn new(d: GridData) -> Result<Self, GroundError> {
        let bad = |s: String| Err(GroundError::Grid(s));
        if d.ncols < 4 || d.nrows < 4 {
            return bad(format!(
                "{} × {} samples: bicubic interpolation needs at least 4 × 4",
                d.ncols, d.nrows
            ));
        }
        match d.ncols.checked_mul(d.nrows) {
            Some(n) if n <= MAX_GRID_SAMPLES => {}
            _ => {
                return bad(format!(
                    "{} × {} samples, more than the {MAX_GRID_SAMPLES} allowed",
                    d.ncols, d.nrows
                ))
            }
        }
        if !(d.cellsize.is_finite() && d.cellsize > 0.0) {
            return bad(format!("cellsize {} must be positive", d.cellsize));
        }
        if !(d.xllcorner.is_finite() && d.yllcorner.is_finite()) {
            return bad("the corner must be finite".into());
        }
        if d.values.len() != d.ncols * d.nrows {
            return bad(format!(
                "{} values for {} × {} samples",
                d.values.len(),
                d.ncols,
                d.nrows
            ));
        }
        if let Some(k) = d.values.iter().position(|v| !v.is_finite()) {
            return bad(format!(
                "sample {} of row {} (from the north) is {}",
                k % d.ncols,
                k / d.ncols,
                d.values[k]
            ));
        }
        Ok(Self { data: Arc::new(d) })
    }

    pub fn data(&self) -> &GridData {
        &self.data
    }

    /// Sample of column i, row j counted from the south.
    #[inline]
    fn at(&self, i: usize, j: usize) -> f64 {
        let d = &*self.data;
        d.values[(d.nrows - 1 - j) * d.ncols + i]
    }

    /// (x, y) in sample units from the south-west sample.
    #[inline]
    fn index(&self, x: f64, y: f64) -> (f64, f64) {
        let d = &*self.data;
        (
            (x - d.xllcorner) / d.cellsize - 0.5,
            (y - d.yllcorner) / d.cellsize - 0.5,
        )
    }

    /// The cell of a coordinate in sample units, clamped to those with a full stencil.
    #[inline]
    fn cell(u: f64, n: usize) -> usize {
        (u.floor().max(1.0) as usize).min(n - 3)
    }

    /// Whether the grid can give the height at (x, y): its stencil inside the grid and
    /// free of NODATA.
    pub fn covers(&self, x: f64, y: f64) -> Result<(), GroundError> {
        let d = &*self.data;
        let (u, v) = self.index(x, y);
        let (umax, vmax) = ((d.ncols - 2) as f64, (d.nrows - 2) as f64);
        if !(u >= 1.0 && u <= umax && v >= 1.0 && v <= vmax) {
            let (x0, y0) = (
                d.xllcorner + 1.5 * d.cellsize,
                d.yllcorner + 1.5 * d.cellsize,
            );
            let (x1, y1) = (
                x0 + (umax - 1.0) * d.cellsize,
                y0 + (vmax - 1.0) * d.cellsize,
            );
            return Err(GroundError::Uncovered {
                x,
                y,
                reason: format!(
                    "off the grid (interpolated for X in [{x0}, {x1}] m, Y in [{y0}, {y1}] m)"
                ),
            });
        }
        if let Some(nd) = d.nodata {
            let (i, j) = (Self::cell(u, d.ncols), Self::cell(v, d.nrows));
            for jj in j - 1..j + 3 {
                for ii in i - 1..i + 3 {
                    if self.at(ii, jj) == nd {
                        return Err(GroundError::Uncovered {
                            x,
                            y,
                            reason: format!(
                                "next to a NODATA sample (row {} from the north, column {ii})",
                                d.nrows - 1 - jj
                            ),
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Height and gradient in cell (i, j) at local coordinates (tx, ty).
    #[inline]
    pub(crate) fn in_cell<T: Scalar>(&self, i: usize, j: usize, tx: T, ty: T) -> [T; 3] {
        let inv = T::c(1.0 / self.data.cellsize);
        let ((wx, dx), (wy, dy)) = (weights(tx), weights(ty));
        let mut out = [T::zero(); 3];
        for b in 0..4 {
            let (mut h, mut hx) = (T::zero(), T::zero());
            for a in 0..4 {
                let p = T::c(self.at(i + a - 1, j + b - 1));
                h += wx[a] * p;
                hx += dx[a] * p;
            }
            out[0] += wy[b] * h;
            out[1] += wy[b] * hx;
            out[2] += dy[b] * h;
        }
        out[1] *= inv;
        out[2] *= inv;
        out
    }
}

impl Surface for Grid {
    fn covers(&self, x: f64, y: f64) -> Result<(), GroundError> {
        Self::covers(self, x, y)
    }

    /// Height and gradient at (x, y); the caller has checked [`Grid::covers`] (elsewhere
    /// the nearest covered cell's polynomial is used).
    #[inline]
    fn surface<T: Scalar>(&self, x: T, y: T) -> [T; 3] {
        let d = &*self.data;
        let inv = 1.0 / d.cellsize;
        let u = (x - T::c(d.xllcorner)) * T::c(inv) - T::c(0.5);
        let v = (y - T::c(d.yllcorner)) * T::c(inv) - T::c(0.5);
        let (i, j) = (Self::cell(u.re(), d.ncols), Self::cell(v.re(), d.nrows));
        self.in_cell(i, j, u - T::c(i as f64), v - T::c(j as f64))
    }

    /// Height, gradient and Hessian (H, H_X, H_Y, H_XX, H_XY, H_YY) at (x, y), f64.
    #[inline]
    fn surface2(&self, x: f64, y: f64) -> [f64; 6] {
        let d = &*self.data;
        let (u, v) = self.index(x, y);
        let (i, j) = (Self::cell(u, d.ncols), Self::cell(v, d.nrows));
        let (tx, ty) = (u - i as f64, v - j as f64);
        let ((wx, dx), (wy, dy)) = (weights(tx), weights(ty));
        let (ddx, ddy) = (second(tx), second(ty));
        let mut o = [0.0; 6];
        for b in 0..4 {
            let (mut h, mut hx, mut hxx) = (0.0, 0.0, 0.0);
            for a in 0..4 {
                let p = self.at(i + a - 1, j + b - 1);
                h += wx[a] * p;
                hx += dx[a] * p;
                hxx += ddx[a] * p;
            }
            o[0] += wy[b] * h;
            o[1] += wy[b] * hx;
            o[2] += dy[b] * h;
            o[3] += wy[b] * hxx;
            o[4] += dy[b] * hx;
            o[5] += ddy[b] * h;
        }
        let inv = 1.0 / d.cellsize;
        let inv2 = inv * inv;
        [
            o[0],
            o[1] * inv,
            o[2] * inv,
            o[3] * inv2,
            o[4] * inv2,
            o[5] * inv2,
        ]
    }
}
