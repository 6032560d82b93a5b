//! Linear tyre stiffnesses saturated on the friction ellipse (docs/model.md §12):
//! F_x = C_κ κ and F_y = C_α α, scaled back together, direction kept, onto
//! (F_x / μ_x N)² + (F_y / μ_y N)² ≤ 1 when they would leave it.

use super::{positive, PlaneForce, Slip};
use crate::error::ParamError;
use crate::scalar::Scalar;
use serde::{Deserialize, Serialize};

/// A tyre of linear stiffnesses and an elliptic friction limit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearTyre {
    /// Longitudinal stiffness C_κ [N] (per unit slip ratio).
    pub longitudinal_stiffness: f64,
    /// Cornering stiffness C_α [N/rad].
    pub cornering_stiffness: f64,
    /// Friction coefficients along the heading and across it [-].
    pub mu_x: f64,
    pub mu_y: f64,
}

impl LinearTyre {
    /// The force at slips `s` under load `load` [N]: none off the ground.
    pub fn force<T: Scalar>(&self, s: Slip<T>, load: T) -> PlaneForce<T> {
        if load <= T::zero() {
            return PlaneForce {
                fx: T::zero(),
                fy: T::zero(),
            };
        }
        let fx = T::c(self.longitudinal_stiffness) * s.kappa;
        let fy = T::c(self.cornering_stiffness) * s.alpha;
        let (ux, uy) = (fx / (T::c(self.mu_x) * load), fy / (T::c(self.mu_y) * load));
        let e = ux * ux + uy * uy;
        let scale = if e > T::one() {
            T::one() / e.sqrt()
        } else {
            T::one()
        };
        PlaneForce {
            fx: fx * scale,
            fy: fy * scale,
        }
    }

    /// Every parameter finite and above zero, an error naming its key under `at`.
    pub fn check(&self, at: &str) -> Result<(), ParamError> {
        positive(
            format!("{at}.longitudinal_stiffness"),
            self.longitudinal_stiffness,
        )?;
        positive(
            format!("{at}.cornering_stiffness"),
            self.cornering_stiffness,
        )?;
        positive(format!("{at}.mu_x"), self.mu_x)?;
        positive(format!("{at}.mu_y"), self.mu_y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tyre() -> LinearTyre {
        LinearTyre {
            longitudinal_stiffness: 300e3,
            cornering_stiffness: 150e3,
            mu_x: 0.9,
            mu_y: 0.8,
        }
    }

    /// Inside the ellipse the force is the stiffnesses times the slips, exactly.
    #[test]
    fn small_slips_give_the_stiffnesses() {
        let f = tyre().force(
            Slip {
                kappa: 0.01,
                alpha: -0.02,
            },
            20e3,
        );
        assert_eq!((f.fx, f.fy), (3000.0, -3000.0));
    }

    /// Past the ellipse the force lies on it, in the direction of the linear force.
    #[test]
    fn large_slips_saturate_on_the_friction_ellipse() {
        let t = tyre();
        let n = 20e3;
        for (kappa, alpha) in [(0.5, 0.0), (0.0, -0.6), (0.2, 0.3), (-1.0, 0.1)] {
            let f = t.force(Slip { kappa, alpha }, n);
            let e = (f.fx / (t.mu_x * n)).powi(2) + (f.fy / (t.mu_y * n)).powi(2);
            assert!((e - 1.0).abs() < 1e-12, "ellipse {e} at ({kappa}, {alpha})");
            let (lx, ly) = (
                t.longitudinal_stiffness * kappa,
                t.cornering_stiffness * alpha,
            );
            assert!(
                (f.fx * ly - f.fy * lx).abs() < 1e-6 * lx.hypot(ly) * n,
                "direction"
            );
        }
        assert_eq!(
            t.force(
                Slip {
                    kappa: 0.3,
                    alpha: 0.1
                },
                0.0
            ),
            PlaneForce { fx: 0.0, fy: 0.0 }
        );
    }

    #[test]
    fn parameters_out_of_range_are_named() {
        let mut t = tyre();
        t.mu_y = 0.0;
        let e = t.check("unit.hopper.tyres").unwrap_err();
        assert_eq!(e.key, "unit.hopper.tyres.mu_y");
        t.mu_y = 0.8;
        t.cornering_stiffness = f64::NAN;
        assert_eq!(t.check("t").unwrap_err().key, "t.cornering_stiffness");
    }
}
