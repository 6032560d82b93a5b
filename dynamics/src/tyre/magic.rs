//! Pacejka's Magic Formula with combined slip (docs/model.md §12). Along each direction
//!
//!   F = D sin(C atan(B x − E (B x − atan B x))),   D = μ N,
//!
//! x the slip ratio κ or the slip angle α (Pacejka, *Tire and Vehicle Dynamics*, 3rd ed.,
//! 2012, §4.3.2), whose slope at zero, B C D, is the stiffness, and whose peak D stands at
//! the slip x_peak where B x − E (B x − atan B x) = tan(π / 2C). Combined slip by the
//! normalised slips (Pacejka & Sharp 1991): with κ_n = κ/κ_peak, α_n = α/α_peak and
//! ρ = √(κ_n² + α_n²), F_x = (κ_n/ρ) F_x0(ρ κ_peak) and F_y = (α_n/ρ) F_y0(ρ α_peak): each
//! direction its own curve at the combined slip's level, sharing it as the slips do; pure
//! slip is the pure curve exactly.

use super::{positive, PlaneForce, Slip};
use crate::error::ParamError;
use crate::scalar::Scalar;
use serde::{Deserialize, Serialize};

/// One direction's curve: B [1/slip], C, μ (so that D = μ N), E.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MagicCurve {
    pub b: f64,
    pub c: f64,
    pub mu: f64,
    pub e: f64,
}

impl MagicCurve {
    /// F/N at slip x.
    pub fn ratio<T: Scalar>(&self, x: T) -> T {
        let bx = T::c(self.b) * x;
        T::c(self.mu) * (T::c(self.c) * (bx - T::c(self.e) * (bx - bx.atan())).atan()).sin()
    }

    /// The slope of F/N at zero slip, B C μ.
    pub fn stiffness(&self) -> f64 {
        self.b * self.c * self.mu
    }

    /// The slip of the peak: φ(x) = B x − E (B x − atan B x) = tan(π/2C), φ increasing
    /// (E ≤ 1), by Newton's method from the E = 0 answer.
    pub fn peak(&self) -> f64 {
        let target = (std::f64::consts::PI / (2.0 * self.c)).tan();
        let mut x = target / self.b;
        for _ in 0..50 {
            let bx = self.b * x;
            let phi = bx - self.e * (bx - bx.atan());
            let slope = self.b * (1.0 - self.e + self.e / (1.0 + bx * bx));
            let step = (phi - target) / slope;
            x -= step;
            if step.abs() <= 1e-15 * x.abs() {
                break;
            }
        }
        x
    }

    /// B > 0, 1 < C < 2 (a curve with a peak that stays positive past it), μ > 0 and at
    /// most 3, E ≤ 1 (φ increasing), each error naming its key under `at`.
    fn check(&self, at: &str) -> Result<(), ParamError> {
        positive(format!("{at}.b"), self.b)?;
        positive(format!("{at}.mu"), self.mu)?;
        if !(self.c > 1.0 && self.c < 2.0) {
            return Err(ParamError::new(
                format!("{at}.c"),
                format!(
                    "must lie between 1 and 2 (a curve with a peak), not {}",
                    self.c
                ),
            ));
        }
        if self.mu > 3.0 {
            return Err(ParamError::new(
                format!("{at}.mu"),
                format!(
                    "{} is no friction coefficient of a tyre (at most 3)",
                    self.mu
                ),
            ));
        }
        if !(self.e.is_finite() && self.e <= 1.0) {
            return Err(ParamError::new(
                format!("{at}.e"),
                format!(
                    "must be at most 1 (beyond, the curve folds back), not {}",
                    self.e
                ),
            ));
        }
        Ok(())
    }
}

/// A Magic Formula tyre: a curve along the heading (in κ) and one across it (in α).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MagicFormula {
    pub x: MagicCurve,
    pub y: MagicCurve,
}

impl MagicFormula {
    /// The force at slips `s` under load `load` [N]: none off the ground.
    pub fn force<T: Scalar>(&self, s: Slip<T>, load: T) -> PlaneForce<T> {
        if load <= T::zero() {
            return PlaneForce {
                fx: T::zero(),
                fy: T::zero(),
            };
        }
        // At zero slip the combined form is 0/0; its limit is the stiffness times the slip,
        // zero in value but not in slope (a dual number's derivative is the stiffness).
        if s.kappa == T::zero() && s.alpha == T::zero() {
            let at = |k: f64, x: T| T::zero() + x * T::c(k) * load;
            return PlaneForce {
                fx: at(self.x.stiffness(), s.kappa),
                fy: at(self.y.stiffness(), s.alpha),
            };
        }
        let (kp, ap) = (T::c(self.x.peak()), T::c(self.y.peak()));
        let (kn, an) = (s.kappa / kp, s.alpha / ap);
        let rho = kn.hypot(an);
        PlaneForce {
            fx: kn / rho * self.x.ratio(rho * kp) * load,
            fy: an / rho * self.y.ratio(rho * ap) * load,
        }
    }

    /// Both curves' coefficients in their meaningful ranges, errors naming their keys
    /// (`<at>.x.b`, …).
    pub fn check(&self, at: &str) -> Result<(), ParamError> {
        self.x.check(&format!("{at}.x"))?;
        self.y.check(&format!("{at}.y"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Typical coefficients of an agricultural tyre's curves (a): longitudinal C 1.65,
    /// lateral C 1.3.
    fn tyre() -> MagicFormula {
        MagicFormula {
            x: MagicCurve {
                b: 10.0,
                c: 1.65,
                mu: 0.8,
                e: 0.3,
            },
            y: MagicCurve {
                b: 8.0,
                c: 1.3,
                mu: 0.7,
                e: -0.5,
            },
        }
    }

    /// The slope at zero is B C D; the peak is D, at the slip `peak` finds, where the
    /// curve's derivative (central differences) vanishes.
    #[test]
    fn the_curve_has_its_stiffness_and_its_peak() {
        for c in [tyre().x, tyre().y] {
            let h = 1e-7;
            let slope = (c.ratio(h) - c.ratio(-h)) / (2.0 * h);
            assert!((slope - c.b * c.c * c.mu).abs() < 1e-6 * slope, "{slope}");
            let p = c.peak();
            assert!((c.ratio(p) - c.mu).abs() < 1e-14, "peak {}", c.ratio(p));
            let d = (c.ratio(p + 1e-6) - c.ratio(p - 1e-6)) / 2e-6;
            assert!(d.abs() < 1e-6, "slope at the peak {d}");
        }
    }

    /// Pure slip is the pure curve; combined, the force's components share the slips'
    /// normalised direction and neither exceeds its own curve's peak.
    #[test]
    fn combined_slip_reduces_to_pure_slip_and_shares_the_peak() {
        let t = tyre();
        let n: f64 = 15e3;
        for k in [-0.4, -0.05, 0.02, 0.1, 0.9] {
            let f = t.force(
                Slip {
                    kappa: k,
                    alpha: 0.0,
                },
                n,
            );
            assert!((f.fx - t.x.ratio(k) * n).abs() < 1e-9 && f.fy == 0.0);
        }
        for a in [-0.3f64, 0.01, 0.2] {
            let f = t.force(
                Slip {
                    kappa: 0.0,
                    alpha: a,
                },
                n,
            );
            assert!((f.fy - t.y.ratio(a) * n).abs() < 1e-9 && f.fx == 0.0);
        }
        let (kp, ap) = (t.x.peak(), t.y.peak());
        for (k, a) in [(0.05, 0.05), (-0.2, 0.1), (0.3, -0.4)] {
            let f = t.force(Slip { kappa: k, alpha: a }, n);
            assert!(f.fx.abs() <= t.x.mu * n && f.fy.abs() <= t.y.mu * n);
            let (kn, an) = (k / kp, a / ap);
            let ratio = (f.fx / (t.x.ratio(kn.hypot(an) * kp) * n))
                / (f.fy / (t.y.ratio(kn.hypot(an) * ap) * n));
            assert!(
                (ratio - kn / an).abs() < 1e-12 * (kn / an).abs(),
                "shares the slips"
            );
            // Combined slip takes from each direction: no more than its pure force.
            assert!(
                f.fx.abs() <= t.x.ratio(k).abs() * n * (1.0 + 1e-12),
                "x at ({k}, {a})"
            );
            assert!(
                f.fy.abs() <= t.y.ratio(a).abs() * n * (1.0 + 1e-12),
                "y at ({k}, {a})"
            );
        }
        assert_eq!(t.force(Slip::default(), n), PlaneForce { fx: 0.0, fy: 0.0 });
    }

    #[test]
    fn coefficients_outside_their_ranges_are_named() {
        let mut t = tyre();
        t.y.c = 2.5;
        assert_eq!(t.check("tyres").unwrap_err().key, "tyres.y.c");
        t = tyre();
        t.x.e = 1.5;
        assert_eq!(t.check("tyres").unwrap_err().key, "tyres.x.e");
        t = tyre();
        t.x.mu = -0.1;
        assert_eq!(t.check("tyres").unwrap_err().key, "tyres.x.mu");
        t = tyre();
        t.y.b = 0.0;
        assert_eq!(t.check("tyres").unwrap_err().key, "tyres.y.b");
    }
}
