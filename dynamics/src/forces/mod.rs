//! The applied force laws (docs/model.md §4), one file per law behind [`ForceLaw`].
//!
//! Each law reads the unit's motion and state and adds its forces and torques Φ to
//! the velocity channels (see `unit/channels.rs`), its power to its [`PowerChannel`].
//! The laws are generic over the scalar: `f64` for a run, a dual number for the exact
//! Jacobian of the train's equations (docs/model.md §13). A new law is one file here
//! plus one line in [`apply`]. Each law can be switched off in a scenario; a coasting
//! train (drive off) is a valid case.

mod draft;
mod drive;
mod gravity;
mod power;
mod resistance;
mod slip;
mod tyre;

use crate::ground::{Contact, World};
use crate::scalar::Scalar;
use crate::tyre::{Soil, TyreSize};
use crate::unit::{Motion, Unit, UnitModel, Wheel, WheelMotion};
use nalgebra::Vector3;
pub use power::{PowerChannel, Powers};
use serde::{Deserialize, Serialize};
pub use slip::TyreContact;

/// Gravitational acceleration [m/s²] along −Z (docs/model.md §1).
pub const GRAVITY: f64 = 9.81;

/// On/off switches of the force laws. Tyre springs always act.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForceSwitches {
    pub gravity: bool,
    pub tyre_damping: bool,
    pub rolling_resistance: bool,
    pub drive: bool,
    pub draft: bool,
}

impl Default for ForceSwitches {
    fn default() -> Self {
        Self {
            gravity: true,
            tyre_damping: true,
            rolling_resistance: true,
            drive: true,
            draft: true,
        }
    }
}

impl ForceSwitches {
    /// Only the conservative forces: gravity and tyre springs.
    pub const CONSERVATIVE: ForceSwitches = ForceSwitches {
        gravity: true,
        tyre_damping: false,
        rolling_resistance: false,
        drive: false,
        draft: false,
    };

    /// Gravity, scaled by the switch.
    pub fn g(&self) -> f64 {
        if self.gravity {
            GRAVITY
        } else {
            0.0
        }
    }
}

/// What a law reads: the unit, its motion and state at this evaluation.
pub(crate) struct Context<'a, T> {
    pub unit: &'a UnitModel,
    pub motion: &'a Motion<T>,
    /// The governed forward speed (the unit's first independent speed) [m/s] and the
    /// governor's integral ξ, if the unit drives.
    pub speed: T,
    pub integral: Option<T>,
    pub switches: &'a ForceSwitches,
    /// The ground and gravity.
    pub world: &'a World,
    /// Each wheel's contact with the ground, in wheel order, then the tool point's; empty
    /// on flat ground (whose laws keep their flat expressions).
    pub contacts: &'a [Contact],
    /// In slip contact, each tyre's relaxed slips κ′, α′ from the state (else empty).
    pub relaxed: &'a [T],
}

impl<T: Scalar> Context<'_, T> {
    /// Each wheel with its index and motion, in wheel order.
    pub fn wheels(&self) -> impl Iterator<Item = (usize, &Wheel, &WheelMotion<T>)> {
        let wheels = self.unit.chassis().wheels.iter().zip(&self.motion.wheels);
        wheels.enumerate().map(|(w, (wheel, wm))| (w, wheel, wm))
    }

    /// The soil and the tyre's size where a wheel pulls on soil by ASABE D497: a driven
    /// wheel in slip contact whose tyre has a size, on a field with a cone index.
    pub fn on_soil<'w>(&'w self, wheel: &'w Wheel) -> Option<(&'w Soil, &'w TyreSize)> {
        on_soil(self.world, wheel)
    }
}

/// [`Context::on_soil`] in `world`.
fn on_soil<'w>(world: &'w World, wheel: &'w Wheel) -> Option<(&'w Soil, &'w TyreSize)> {
    let size = wheel.tyre.as_ref()?.size.as_ref()?;
    Some((world.soil.as_ref()?, size)).filter(|_| wheel.driven)
}

/// What the laws produce at one evaluation.
#[derive(Clone, Debug)]
pub(crate) struct Applied<T = f64> {
    /// Force or torque Φ per velocity channel.
    pub phi: Vec<Vector3<T>>,
    /// Per wheel: tyre load N and its elastic part N_el [N].
    pub loads: Vec<(T, T)>,
    /// Per wheel: drive torque about the axle [N·m].
    pub torques: Vec<T>,
    /// Traction force commanded by the governor [N] and the rate of its integral ξ.
    pub drive_force: T,
    pub governor_rate: T,
    pub powers: Powers<T>,
    /// Per wheel in slip contact: its slips, tyre force and relaxation rates (empty
    /// when the unit rolls).
    pub tyres: Vec<TyreContact<T>>,
}

impl<T: Scalar> Applied<T> {
    /// Storage for a unit of `channels` channels and `wheels` wheels, rolling or in slip
    /// contact (`slip`).
    pub fn new(channels: usize, wheels: usize, slip: bool) -> Self {
        Self {
            tyres: vec![TyreContact::zero(); if slip { wheels } else { 0 }],
            phi: vec![Vector3::zeros(); channels],
            loads: vec![(T::zero(), T::zero()); wheels],
            torques: vec![T::zero(); wheels],
            drive_force: T::zero(),
            governor_rate: T::zero(),
            powers: Powers::zero(),
        }
    }
}

/// One applied force law.
pub(crate) trait ForceLaw {
    /// Add this law's forces, torques and power to `out`.
    fn apply<T: Scalar>(&self, cx: &Context<T>, out: &mut Applied<T>);
}

/// Every law at one evaluation, from zero forces and powers, in the order listed: each
/// accumulator of [`Applied`] sees its additions in this order and, within a law, in
/// wheel order.
pub(crate) fn apply<T: Scalar>(cx: &Context<T>, out: &mut Applied<T>) {
    out.phi.fill(Vector3::zeros());
    out.powers = Powers::zero();
    gravity::Gravity.apply(cx, out);
    drive::DriveTorque.apply(cx, out);
    tyre::TyreLoad.apply(cx, out);
    slip::TyreSlip.apply(cx, out);
    resistance::RollingResistance.apply(cx, out);
    draft::ToolDraft.apply(cx, out);
}

/// `value` with the slope of `of`: a quantity read off the ground's contact at the real
/// state (the same bits as before), differentiated as the kinematics' own (`of`).
pub(crate) fn with_slope<T: Scalar>(value: f64, of: T) -> T {
    T::c(value) + (of - T::c(of.re()))
}
