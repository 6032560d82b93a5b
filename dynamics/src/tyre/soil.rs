//! Traction on soil: ASABE D497 (Brixius 1987), docs/model.md §12. For a tyre of width b,
//! diameter d and section height h, deflected by δ under load W on soil of cone index CI,
//! the mobility number
//!
//!   B_n = (CI b d / W) (1 + 5 δ/h) / (1 + 3 b/d)
//!
//! gives, at slip s, the gross traction GT/W = 0.88 (1 − e^(−0.1 B_n)) (1 − e^(−7.5 s)) +
//! 0.04, the motion resistance MR/W = 1/B_n + 0.04 + 0.5 s/√B_n, the net traction
//! NT = GT − MR and the tractive efficiency TE = (NT/GT)(1 − s).

use super::positive;
use crate::error::ParamError;
use crate::scalar::Scalar;
use serde::{Deserialize, Serialize};

/// The soil: its cone index CI [Pa].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Soil {
    pub cone_index: f64,
}

/// The cone indices the equations are meant for [Pa]: from very soft soil to a firm
/// field (D497 was fitted on agricultural soils; a road is not soil).
pub const CONE_INDEX_RANGE: (f64, f64) = (50e3, 5e6);

impl Soil {
    /// The cone index in [`CONE_INDEX_RANGE`], or an error naming `key`.
    pub fn check(&self, key: &str) -> Result<(), ParamError> {
        let (lo, hi) = CONE_INDEX_RANGE;
        if self.cone_index.is_finite() && (lo..=hi).contains(&self.cone_index) {
            Ok(())
        } else {
            Err(ParamError::new(
                key,
                format!(
                    "a cone index of {} Pa is outside the {lo}–{hi} Pa that ASABE D497 is meant for",
                    self.cone_index
                ),
            ))
        }
    }
}

/// A tyre's size for D497 [m]: section width b, overall diameter d, section height h.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TyreSize {
    pub width: f64,
    pub diameter: f64,
    pub section_height: f64,
}

impl TyreSize {
    /// Each size finite and above zero, the width and the section height below the
    /// diameter, errors naming their keys under `at`.
    pub fn check(&self, at: &str) -> Result<(), ParamError> {
        positive(format!("{at}.width"), self.width)?;
        positive(format!("{at}.diameter"), self.diameter)?;
        positive(format!("{at}.section_height"), self.section_height)?;
        for (name, v) in [
            ("width", self.width),
            ("section_height", self.section_height),
        ] {
            if v >= self.diameter {
                return Err(ParamError::new(
                    format!("{at}.{name}"),
                    format!("{v} m is not less than the diameter, {} m", self.diameter),
                ));
            }
        }
        Ok(())
    }
}

/// D497's slip, the travel reduction s = 1 − v/(ω r), from the slip ratio κ = (ω r − v)/v:
/// s = κ/(1 + κ) for κ ≥ 0; below zero s = κ (the mirrored extension's own slip, so that
/// s stays finite as the wheel locks).
pub fn travel_reduction<T: Scalar>(kappa: T) -> T {
    if kappa >= T::zero() {
        kappa / (T::one() + kappa)
    } else {
        kappa
    }
}

/// A driven tyre's traction on soil at one slip [N], and its efficiency [-].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Traction<T = f64> {
    pub mobility: T,
    pub gross: T,
    pub resistance: T,
    pub net: T,
    pub efficiency: T,
}

impl<T: Scalar> Traction<T> {
    /// D497's traction of `tyre` deflected by `deflection` [m] under `load` [N] on
    /// `soil`, at slip `slip` (≥ 0: driven). No load, no traction.
    pub fn of(soil: &Soil, tyre: &TyreSize, deflection: T, load: T, slip: T) -> Traction<T> {
        let c = T::c;
        if load <= T::zero() {
            return Traction {
                mobility: c(f64::INFINITY),
                gross: T::zero(),
                resistance: T::zero(),
                net: T::zero(),
                efficiency: T::zero(),
            };
        }
        let (b, d, h) = (tyre.width, tyre.diameter, tyre.section_height);
        let bn = c(soil.cone_index * b * d) / load * (c(1.0) + c(5.0) * deflection / c(h))
            / c(1.0 + 3.0 * b / d);
        // Below zero slip (a driven wheel overrun or braked) the slip factor is mirrored,
        // 1 − e^(−7.5 s) → −(1 − e^(7.5 s)), and the resistance grows with |s|: bounded and
        // smooth through zero, (a) since D497 covers s ≥ 0 alone.
        let factor = (c(1.0) - (c(-7.5) * slip.abs()).exp()).copysign(slip);
        let gross = load * (c(0.88) * (c(1.0) - (c(-0.1) * bn).exp()) * factor + c(0.04));
        let resistance = load * (c(1.0) / bn + c(0.04) + c(0.5) * slip.abs() / bn.sqrt());
        let net = gross - resistance;
        Traction {
            mobility: bn,
            gross,
            resistance,
            net,
            efficiency: if gross > T::zero() {
                net / gross * (c(1.0) - slip)
            } else {
                T::zero()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An 8345R rear tyre, 710/70R42 (width 0.71 m, diameter 2.15 m, section height
    /// 0.497 m), 4 cm deflected under 45 kN on soil of cone index 600 kPa.
    fn case(slip: f64) -> Traction {
        let tyre = TyreSize {
            width: 0.71,
            diameter: 2.15,
            section_height: 0.497,
        };
        Traction::of(&Soil { cone_index: 600e3 }, &tyre, 0.04, 45e3, slip)
    }

    /// The mobility number by hand: 600e3 · 0.71 · 2.15 / 45e3 · (1 + 5 · 0.04/0.497) /
    /// (1 + 3 · 0.71/2.15) = 20.353 · 1.40241 / 1.99070 = 14.339.
    #[test]
    fn the_mobility_number_of_a_tractor_tyre() {
        let bn = case(0.1).mobility;
        let hand =
            600e3 * 0.71 * 2.15 / 45e3 * (1.0 + 5.0 * 0.04 / 0.497) / (1.0 + 3.0 * 0.71 / 2.15);
        assert!((bn - hand).abs() < 1e-12 * hand);
        assert!((bn - 14.339).abs() < 1e-3, "{bn}");
    }

    /// The limits of the equations: no slip, gross traction 0.04 W and a net pull of
    /// −W/B_n (the motion resistance's rolling part); full slip, gross traction
    /// 0.88 (1 − e^(−0.1 B_n)) + 0.04 of W; net traction rising then falling with slip,
    /// the efficiency peaking in between, at a slip of a few per cent to 20 %.
    #[test]
    fn traction_against_slip_has_its_limits_and_its_peak_efficiency() {
        let w = 45e3;
        let t0 = case(0.0);
        assert!((t0.gross - 0.04 * w).abs() < 1e-9);
        assert!((t0.net + w / t0.mobility).abs() < 1e-9);
        let t1 = case(50.0);
        let full = 0.88 * (1.0 - (-0.1 * t1.mobility).exp()) + 0.04;
        assert!((t1.gross / w - full).abs() < 1e-12);
        let slips: Vec<f64> = (0..=100).map(|k| k as f64 * 0.005).collect();
        let eff: Vec<f64> = slips.iter().map(|&s| case(s).efficiency).collect();
        let (best, _) =
            eff.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |b, (k, &e)| if e > b.1 { (k, e) } else { b },
            );
        assert!(
            (0.03..=0.2).contains(&slips[best]),
            "peak efficiency at slip {}",
            slips[best]
        );
        assert!(eff[best] > 0.5 && eff[best] < 0.9, "{}", eff[best]);
    }

    #[test]
    fn soil_and_sizes_out_of_range_are_named() {
        assert_eq!(
            Soil { cone_index: 1e3 }
                .check("ground.soil.cone_index")
                .unwrap_err()
                .key,
            "ground.soil.cone_index"
        );
        assert!(Soil {
            cone_index: f64::NAN
        }
        .check("ci")
        .is_err());
        let t = TyreSize {
            width: 2.5,
            diameter: 2.15,
            section_height: 0.5,
        };
        assert_eq!(t.check("tyre").unwrap_err().key, "tyre.width");
        let t = TyreSize {
            width: 0.7,
            diameter: 2.15,
            section_height: -0.5,
        };
        assert_eq!(t.check("tyre").unwrap_err().key, "tyre.section_height");
    }
}
