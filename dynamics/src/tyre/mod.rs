//! Tyres that slip (docs/model.md §12): the force a tyre passes to the ground in its
//! tangent plane, from the contact point's slip, beside the ground model. Today's model
//! rolls without slip (the constraints of `unit`); these laws are the slip contact's:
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
pub use soil::{Soil, Traction, TyreSize};

use crate::error::ParamError;

/// The tyre's force in its contact's tangent plane [N]: along its heading h (`fx`,
/// driving positive) and along l = n × h (`fy`, to the wheel's left).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneForce {
    pub fx: f64,
    pub fy: f64,
}

/// A tyre law: the tangential force from the slips and the normal load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TyreLaw {
    Linear(LinearTyre),
    Magic(MagicFormula),
}

impl TyreLaw {
    /// The force at slips `slip` under load `load` [N] (zero off the ground).
    pub fn force(&self, slip: Slip, load: f64) -> PlaneForce {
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
