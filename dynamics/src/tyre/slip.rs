//! The slips of a tyre (docs/model.md §12): at the contact point P of a wheel with centre
//! C, heading h in the tangent plane and lateral direction l = n × h,
//!
//!   κ = −(v_P · h) / max(|v_C · h|, ε),   α = −atan2(v_P · l, max(|v_C · h|, ε)),
//!
//! v_P = v_C + Ω × (P − C) the contact point's velocity (Ω the wheel's angular velocity,
//! the chassis's and its spin about the axle). Rolling is v_P = 0 in the tangent plane:
//! κ = α = 0. A driven wheel that spins has κ > 0, a braked one κ < 0 (κ = −1 locked);
//! a wheel whose centre moves to its right has α > 0, so that the force it gets, C_α α
//! along l, pushes it back to its left.

use crate::scalar::Scalar;
use nalgebra::Vector3;

/// The least forward speed that the slips are divided by [m/s]: below it they are
/// taken as at this speed, where the relaxation's state holds them (docs/model.md §12).
pub const SLIP_SPEED_FLOOR: f64 = 0.1;

/// The slip ratio κ [-] and slip angle α [rad] of one tyre.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Slip<T = f64> {
    pub kappa: T,
    pub alpha: T,
}

impl<T: Scalar> Slip<T> {
    /// The slips of a contact: `contact` the contact point's velocity v_P, `centre` the
    /// wheel centre's v_C, `heading` h and `lateral` l, unit vectors of the tangent plane.
    pub fn of(
        contact: &Vector3<T>,
        centre: &Vector3<T>,
        heading: &Vector3<T>,
        lateral: &Vector3<T>,
    ) -> Slip<T> {
        let forward = centre.dot(heading).abs().max(T::c(SLIP_SPEED_FLOOR));
        Slip {
            kappa: -contact.dot(heading) / forward,
            alpha: -contact.dot(lateral).atan2(forward),
        }
    }

    /// The contact point's velocity of a wheel of radius `radius` spinning at `spin`
    /// [rad/s] about its axle `axle` (a = l for a wheel upright on the tangent plane),
    /// its centre at height `radius` above its contact along the normal `normal`, with
    /// the chassis's angular velocity `omega`: v_P = v_C + (Ω + ω a) × (−r n).
    pub fn contact_velocity(
        centre: &Vector3<T>,
        omega: &Vector3<T>,
        spin: T,
        axle: &Vector3<T>,
        normal: &Vector3<T>,
        radius: T,
    ) -> Vector3<T> {
        centre + (omega + axle * spin).cross(&(-normal * radius))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        (Vector3::x(), Vector3::y(), Vector3::z())
    }

    /// A wheel rolling at v = ω r has no slip; braked to a stop it has κ = −1; spun at
    /// twice its rolling speed, κ = 1 (all at 3 m/s, 0.8 m radius).
    #[test]
    fn rolling_locked_and_spinning_wheels() {
        let (h, l, n) = frame();
        let (v, r) = (3.0, 0.8);
        let centre = Vector3::new(v, 0.0, 0.0);
        let at = |spin: f64| {
            let vp = Slip::contact_velocity(&centre, &Vector3::zeros(), spin, &l, &n, r);
            Slip::of(&vp, &centre, &h, &l)
        };
        assert_eq!(at(v / r), Slip::default());
        assert_eq!(at(0.0).kappa, -1.0);
        assert!((at(2.0 * v / r).kappa - 1.0).abs() < 1e-15);
    }

    /// A wheel rolling at its rolling speed whose centre moves at an angle β to its
    /// right of its heading has the slip angle β (the contact point moves as the centre
    /// does across the wheel), and no slip ratio.
    #[test]
    fn a_wheel_moving_across_its_heading_has_that_slip_angle() {
        let (h, l, n) = frame();
        let (v, r, beta) = (4.0, 0.9, 0.07f64);
        let centre = Vector3::new(v * beta.cos(), -v * beta.sin(), 0.0);
        let spin = v * beta.cos() / r;
        let vp = Slip::contact_velocity(&centre, &Vector3::zeros(), spin, &l, &n, r);
        let s = Slip::of(&vp, &centre, &h, &l);
        assert!((s.alpha - beta).abs() < 1e-15, "{}", s.alpha);
        assert!(s.kappa.abs() < 1e-15);
    }

    /// At a standstill the slips are divided by the floor speed, not by zero.
    #[test]
    fn a_wheel_at_rest_has_finite_slips() {
        let (h, l, _) = frame();
        let s = Slip::of(&Vector3::new(0.01, 0.02, 0.0), &Vector3::zeros(), &h, &l);
        assert!((s.kappa + 0.1).abs() < 1e-15);
        assert!((s.alpha + (0.02f64).atan2(SLIP_SPEED_FLOOR)).abs() < 1e-15);
    }
}
