//! What can be wrong with a ground: its parameters, its .asc text, or a point it does
//! not cover. Every message names the value, the line or the point.

/// A ground that cannot be built, or a point it cannot answer for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GroundError {
    /// A slope at or beyond the limit, or not a number.
    #[error("ground {which}: {degrees}° is not a slope this model takes (|slope| < {limit}°)")]
    Slope {
        which: &'static str,
        degrees: f64,
        limit: f64,
    },
    /// A malformed line of an ESRI ASCII grid (1-based line number).
    #[error(".asc line {line}: {reason}")]
    Asc { line: usize, reason: String },
    /// Grid samples that do not describe a grid (sizes, spacing, values).
    #[error("ground grid: {0}")]
    Grid(String),
    /// A point whose height the grid cannot give: outside the part of the grid where the
    /// bicubic stencil exists, or with a NODATA sample in its stencil.
    #[error("ground: the point (X = {x} m, Y = {y} m) is {reason}")]
    Uncovered { x: f64, y: f64, reason: String },
}
