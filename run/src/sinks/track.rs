//! The tractor's path over the ground and each trailer's lateral offset from it: how far
//! an implement runs beside the line its tractor drove (docs/model.md §11, Outputs).
//!
//! The path is the tractor CM's trace in the horizontal plane, a polyline with a point
//! whenever the CM has moved [`SPACING`] from the last, led in by a straight line along
//! the tractor's heading at the first row (the train starts in line). A trailer's offset
//! is its CM's signed distance from the nearest point of that polyline, positive to the
//! left of the direction of travel. Against the smooth path of radius R the polyline's
//! chords err by at most s²/(8R) for a spacing s: 0.1 mm at s = 0.1 m on a 12.5 m
//! radius. What it keeps is bounded: the last stretch, a few train lengths long.

use dynamics::UnitSample;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Least spacing of the kept points of the path [m].
pub const SPACING: f64 = 0.1;
/// Path kept besides twice the train's length [m].
const MARGIN: f64 = 50.0;

/// The path so far: its points, oldest first, and how long a stretch it keeps [m].
/// Saved bit for bit in a checkpoint, so that a run continued writes the same offsets.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Track {
    #[serde(with = "dynamics::exact")]
    points: Vec<(f64, f64)>,
    #[serde(with = "dynamics::exact")]
    keep: f64,
}

/// The horizontal position of a unit's CM.
fn plane(s: &UnitSample) -> Vector2<f64> {
    Vector2::new(s.position.x, s.position.y)
}

impl Track {
    /// Take one output instant's samples (the tractor first) and return each trailer's
    /// offset [m], in train order behind the tractor.
    pub fn advance(&mut self, samples: &[UnitSample]) -> Vec<f64> {
        let tractor = plane(&samples[0]);
        if self.points.is_empty() {
            self.lead_in(samples);
        } else {
            let last = self.points[self.points.len() - 1];
            if (tractor - Vector2::new(last.0, last.1)).norm() >= SPACING {
                self.points.push((tractor.x, tractor.y));
                self.trim();
            }
        }
        samples[1..]
            .iter()
            .map(|s| self.offset(plane(s), tractor))
            .collect()
    }

    /// The first row: the path starts at the tractor and reaches back along its heading
    /// for as far as it keeps, and it keeps twice the train's length and a margin.
    fn lead_in(&mut self, samples: &[UnitSample]) {
        let tractor = plane(&samples[0]);
        let length = samples
            .iter()
            .map(|s| (plane(s) - tractor).norm())
            .fold(0.0, f64::max);
        self.keep = 2.0 * length + MARGIN;
        let x = samples[0].rotation().column(0).xy();
        let heading = if x.norm() > 0.0 {
            x.normalize()
        } else {
            Vector2::x()
        };
        let back = tractor - self.keep * heading;
        self.points = vec![(back.x, back.y), (tractor.x, tractor.y)];
    }

    /// Drop the oldest points while the rest is longer than it keeps.
    fn trim(&mut self) {
        let mut length = 0.0;
        let mut first = 0;
        for k in (1..self.points.len()).rev() {
            let (a, b) = (self.points[k - 1], self.points[k]);
            length += (b.0 - a.0).hypot(b.1 - a.1);
            if length > self.keep {
                first = k - 1;
                break;
            }
        }
        if first > 0 {
            self.points.drain(..first);
        }
    }

    /// Signed distance of `p` from the polyline and on to the tractor where it stands
    /// now: positive to the left of the segment nearest to it.
    fn offset(&self, p: Vector2<f64>, tractor: Vector2<f64>) -> f64 {
        let last = self.points[self.points.len() - 1];
        let tail = (last != (tractor.x, tractor.y)).then_some((tractor.x, tractor.y));
        let mut best = (f64::INFINITY, 0.0);
        let pairs = self.points.windows(2).map(|w| (w[0], w[1]));
        for (a, b) in pairs.chain(tail.map(|t| (last, t))) {
            let (a, b) = (Vector2::new(a.0, a.1), Vector2::new(b.0, b.1));
            let ab = b - a;
            let along = ab.norm_squared();
            if along == 0.0 {
                continue;
            }
            let s = ((p - a).dot(&ab) / along).clamp(0.0, 1.0);
            let d = p - (a + s * ab);
            let distance = d.norm();
            if distance < best.0 {
                let left = ab.x * d.y - ab.y * d.x;
                best = (distance, if left < 0.0 { -distance } else { distance });
            }
        }
        best.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn sample(x: f64, y: f64, yaw: f64) -> UnitSample {
        let zero = Vector3::zeros();
        UnitSample {
            t: 0.0,
            position: Vector3::new(x, y, 1.0),
            angles: Vector3::new(0.0, 0.0, yaw),
            roll: 0.0,
            pitch: 0.0,
            velocity: zero,
            velocity_body: zero,
            omega_body: zero,
            wheels: Vec::new(),
            hitch_force: None,
            steer: None,
            drive_force: 0.0,
            kinetic: 0.0,
            potential: 0.0,
            spring: 0.0,
            powers: Default::default(),
            work: Default::default(),
            crab: None,
            traction: None,
        }
    }

    #[test]
    fn a_trailer_in_line_has_no_offset_and_one_beside_it_has_its_distance() {
        let mut t = Track::default();
        // Tractor at the origin heading +x; a trailer 5 m behind and 0.3 m to the left.
        let off = t.advance(&[sample(0.0, 0.0, 0.0), sample(-5.0, 0.0, 0.0)]);
        assert_eq!(off, vec![0.0]);
        let off = t.advance(&[sample(1.0, 0.0, 0.0), sample(-4.0, 0.3, 0.0)]);
        assert_eq!(off, vec![0.3]);
        let off = t.advance(&[sample(2.0, 0.0, 0.0), sample(-3.0, -0.2, 0.0)]);
        assert_eq!(off, vec![-0.2]);
    }

    #[test]
    fn on_a_circle_the_offset_is_the_difference_of_radii_to_the_chords_error() {
        // The tractor on a circle of radius 20 m about the origin, counter-clockwise; a
        // trailer on radius 19 m well behind it: 1 m to the left of the path, less the
        // chord's sagitta s²/(8R) at most.
        let (r, r_in) = (20.0, 19.0);
        let mut t = Track::default();
        let mut last = 0.0;
        for k in 0..=2000 {
            let a = k as f64 * 0.002;
            let tractor = sample(r * a.cos(), r * a.sin(), a + std::f64::consts::FRAC_PI_2);
            let b = a - 0.4;
            let trailer = sample(r_in * b.cos(), r_in * b.sin(), 0.0);
            last = t.advance(&[tractor, trailer])[0];
        }
        let sagitta = SPACING * SPACING / (8.0 * r);
        assert!((last - 1.0).abs() <= sagitta, "{last}");
    }

    #[test]
    fn what_it_keeps_is_bounded() {
        let mut t = Track::default();
        for k in 0..100_000 {
            let x = k as f64 * 0.05;
            t.advance(&[sample(x, 0.0, 0.0), sample(x - 4.0, 0.0, 0.0)]);
        }
        // keep = 2·4 + 50 = 58 m at 0.1 m spacing: at most 581 points and the lead-in.
        assert!(t.points.len() <= 582, "{}", t.points.len());
    }
}
