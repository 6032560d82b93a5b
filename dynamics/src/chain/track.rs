//! The motion of a hitch over one macro step (docs/model.md §6, "Macro-step coupling"):
//! knots at the sub-step ends of the unit ahead, each with position, velocity and
//! acceleration, and the quintic Hermite interpolant through them, so the r, v and a
//! the unit behind reads at any instant belong to one smooth motion (v = ṙ, a = v̇).

use crate::error::DynamicsError;
use crate::unit::HitchMotion;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The hitch point at one instant [s, m, m/s, m/s²], world frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Knot {
    pub t: f64,
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub accel: Vector3<f64>,
}

impl Knot {
    pub fn motion(&self) -> HitchMotion {
        HitchMotion {
            position: self.position,
            velocity: self.velocity,
        }
    }
}

/// A hitch's motion over a macro step: knots in increasing time, the first at the
/// step's start and the last at its end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Track {
    knots: Vec<Knot>,
}

impl Track {
    /// A track through `knots`: at least two, finite, strictly increasing in time.
    pub fn new(knots: Vec<Knot>) -> Result<Self, DynamicsError> {
        let bad = |why: &str| Err(DynamicsError::Chain(format!("a hitch track {why}")));
        if knots.len() < 2 {
            return bad("needs at least two knots");
        }
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !knots.iter().all(|k| {
            k.t.is_finite() && finite(&k.position) && finite(&k.velocity) && finite(&k.accel)
        }) {
            return bad("holds a value that is not finite");
        }
        if knots.windows(2).any(|w| w[1].t <= w[0].t) {
            return bad("whose times do not increase");
        }
        Ok(Self { knots })
    }

    pub fn knots(&self) -> &[Knot] {
        &self.knots
    }

    pub fn first(&self) -> &Knot {
        &self.knots[0]
    }

    pub fn last(&self) -> &Knot {
        &self.knots[self.knots.len() - 1]
    }

    /// Hitch motion and acceleration at `t`, within the track (clamped to its ends).
    /// At a knot's time the knot itself, bit for bit.
    pub fn at(&self, t: f64) -> (HitchMotion, Vector3<f64>) {
        let k = &self.knots;
        // The segment [k[i], k[i+1]] holding t.
        let i = k.partition_point(|x| x.t <= t).clamp(1, k.len() - 1) - 1;
        let (a, b) = (&k[i], &k[i + 1]);
        if t <= a.t {
            return (a.motion(), a.accel);
        }
        if t >= b.t {
            return (b.motion(), b.accel);
        }
        let dt = b.t - a.t;
        let s = (t - a.t) / dt;
        let mut out = Knot {
            t,
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            accel: Vector3::zeros(),
        };
        for j in 0..3 {
            let (p, v, acc) = hermite5(
                [a.position[j], a.velocity[j], a.accel[j]],
                [b.position[j], b.velocity[j], b.accel[j]],
                dt,
                s,
            );
            out.position[j] = p;
            out.velocity[j] = v;
            out.accel[j] = acc;
        }
        (out.motion(), out.accel)
    }
}

/// The quintic through (p, v, a) at both ends of an interval of length `dt`, at
/// s = (t − t0)/dt: p(s) = p0 + dt v0 s + ½ dt² a0 s² + c3 s³ + c4 s⁴ + c5 s⁵, with
/// c3..c5 from the three end conditions at s = 1. Returns (p, ṗ, p̈).
fn hermite5(x0: [f64; 3], x1: [f64; 3], dt: f64, s: f64) -> (f64, f64, f64) {
    let [p0, v0, a0] = x0;
    let [p1, v1, a1] = x1;
    // Remainders of position, velocity (× dt) and acceleration (× dt²) at s = 1.
    let d = p1 - p0 - dt * v0 - 0.5 * dt * dt * a0;
    let e = dt * (v1 - v0 - dt * a0);
    let f = dt * dt * (a1 - a0);
    let c3 = 10.0 * d - 4.0 * e + 0.5 * f;
    let c4 = -15.0 * d + 7.0 * e - f;
    let c5 = 6.0 * d - 3.0 * e + 0.5 * f;
    let p = p0 + s * (dt * v0 + s * (0.5 * dt * dt * a0 + s * (c3 + s * (c4 + s * c5))));
    let v = (dt * v0 + s * (dt * dt * a0 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5)))) / dt;
    let a = (dt * dt * a0 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5))) / (dt * dt);
    (p, v, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn knot(t: f64, f: impl Fn(f64) -> [f64; 3]) -> Knot {
        let [p, v, a] = f(t);
        Knot {
            t,
            position: Vector3::new(p, 2.0 * p, -p),
            velocity: Vector3::new(v, 2.0 * v, -v),
            accel: Vector3::new(a, 2.0 * a, -a),
        }
    }

    /// A quintic is reproduced exactly (to rounding) by the quintic Hermite interpolant.
    #[test]
    fn reproduces_a_quintic() {
        let f = |t: f64| {
            [
                1.0 + t - 2.0 * t.powi(3) + 0.5 * t.powi(5),
                1.0 - 6.0 * t * t + 2.5 * t.powi(4),
                -12.0 * t + 10.0 * t.powi(3),
            ]
        };
        let track = Track::new(vec![knot(0.2, f), knot(0.5, f), knot(0.7, f)]).unwrap();
        for t in [0.2, 0.25, 0.4, 0.5, 0.61, 0.7] {
            let (m, a) = track.at(t);
            let [p, v, acc] = f(t);
            assert!((m.position.x - p).abs() < 1e-13, "p at {t}");
            assert!((m.velocity.y - 2.0 * v).abs() < 1e-12, "v at {t}");
            assert!((a.z + acc).abs() < 1e-11, "a at {t}");
        }
    }

    /// Sixth order in position on a smooth motion: halving the knot spacing divides
    /// the largest error by about 2⁶ (the interpolation error of a quintic Hermite).
    #[test]
    fn converges_at_sixth_order() {
        let f = |t: f64| [t.sin(), t.cos(), -t.sin()];
        let err = |n: usize| {
            let knots = (0..=n).map(|i| knot(i as f64 / n as f64, f)).collect();
            let track = Track::new(knots).unwrap();
            (0..1000)
                .map(|j| {
                    let t = j as f64 / 1000.0;
                    (track.at(t).0.position.x - t.sin()).abs()
                })
                .fold(0.0, f64::max)
        };
        let ratio = err(4) / err(8);
        assert!((50.0..80.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn knots_are_returned_bit_for_bit_and_bad_tracks_refused() {
        let f = |t: f64| [t.exp(), t.exp(), t.exp()];
        let (a, b) = (knot(0.1, f), knot(0.3, f));
        let track = Track::new(vec![a, b]).unwrap();
        assert_eq!(track.at(0.3).0, b.motion());
        assert_eq!(track.at(0.1).1, a.accel);
        assert!(Track::new(vec![a]).is_err());
        assert!(Track::new(vec![b, a]).is_err());
        let mut nan = b;
        nan.accel.x = f64::NAN;
        assert!(Track::new(vec![a, nan]).is_err());
    }
}
