//! Tyres that slip (docs/model.md §12): the force a tyre passes to the ground in its
//! tangent plane, from the contact point's slip, beside the ground model. A unit whose
//! wheels carry a [`SlipTyre`] is in slip contact (`forces/slip.rs` applies these laws);
//! without, it rolls by the constraints of `unit`. The laws:
//!
//! - `slip.rs`: the slip ratio κ and slip angle α from the contact's velocities;
//! - `relaxation.rs`: first-order relaxation of the slips, well posed at low speed;
//! - `linear.rs`: linear stiffnesses, saturated on the friction ellipse;
//! - `magic.rs`: Pacejka's Magic Formula, with combined slip;
//! - `soil.rs`: traction on soil, ASABE D497 (Brixius 1987).
//!
//! Each law is a pure function of its inputs, checked against its closed form.

mod linear;
mod magic;
mod relaxation;
mod slip;
mod soil;

pub use linear::LinearTyre;
pub use magic::{MagicCurve, MagicFormula};
pub use relaxation::relaxation_rate;
pub use slip::{Slip, SLIP_SPEED_FLOOR};
pub use soil::{travel_reduction, Soil, Traction, TyreSize, CONE_INDEX_RANGE};

use crate::error::ParamError;
use crate::scalar::Scalar;
use serde::{Deserialize, Serialize};

/// The tyre's force in its contact's tangent plane [N]: along its heading h (`fx`,
/// driving positive) and along l = n × h (`fy`, to the wheel's left).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlaneForce<T = f64> {
    pub fx: T,
    pub fy: T,
}

/// A tyre law: the tangential force from the slips and the normal load.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TyreLaw {
    Linear(LinearTyre),
    Magic(MagicFormula),
}

impl TyreLaw {
    /// The force at slips `slip` under load `load` [N] (zero off the ground).
    pub fn force<T: Scalar>(&self, slip: Slip<T>, load: T) -> PlaneForce<T> {
        match self {
            TyreLaw::Linear(t) => t.force(slip, load),
            TyreLaw::Magic(t) => t.force(slip, load),
        }
    }

    /// The parameters checked, each error naming its key under `at`.
    pub fn check(&self, at: &str) -> Result<(), ParamError> {
        match self {
            TyreLaw::Linear(t) => t.check(at),
            TyreLaw::Magic(t) => t.check(at),
        }
    }
}

/// The tyre of a wheel in slip contact (docs/model.md §12): its law in the tangent plane,
/// its relaxation length, and its size where a driven wheel meets soil (ASABE D497).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlipTyre {
    pub law: TyreLaw,
    /// Relaxation length σ [m] of both slips; 0 is no lag (the force sees the slip).
    pub relaxation_length: f64,
    /// Section width, diameter and section height, for traction on soil.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<TyreSize>,
}

/// The slip ratio beyond which a wheel has spun (or locked) out of control: the run
/// stops there, naming the wheel (|κ| = 5, a wheel turning six times its rolling speed).
pub const SPIN_OUT: f64 = 5.0;

impl SlipTyre {
    /// The law, the relaxation length (finite, ≥ 0) and the size, errors naming their
    /// keys under `at` (the law's beside the others: `<at>.cornering_stiffness`).
    pub fn check(&self, at: &str) -> Result<(), ParamError> {
        self.law.check(at)?;
        let s = self.relaxation_length;
        if !(s.is_finite() && s >= 0.0) {
            return Err(ParamError::new(
                format!("{at}.relaxation_length"),
                format!("must be finite and ≥ 0, not {s}"),
            ));
        }
        match &self.size {
            Some(size) => size.check(&format!("{at}.size")),
            None => Ok(()),
        }
    }
}

/// A finite value above zero, or an error naming `key`.
pub(crate) fn positive(key: String, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(
            key,
            format!("must be finite and > 0, not {value}"),
        ))
    }
}
