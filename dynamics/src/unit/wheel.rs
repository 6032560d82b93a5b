//! A wheel on an elastic, dissipative tyre (docs/model.md §2–§4).
//!
//! The wheel's mass is part of its chassis; the wheel adds only its rotational inertia.
//! Rolling, its spin is not a degree of freedom: the rolling constraint (eq. 15) fixes
//! the spin rate about the axle to (v_centre · h) / Z_centre. With a tyre that slips
//! (`tyre`, docs/model.md §12) the spin is a speed of its own.

use super::steering::Steer;
use crate::error::ParamError;
use crate::scalar::{self, Scalar};
use crate::tyre::SlipTyre;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Parameters of one wheel, in the body frame of its chassis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wheel {
    /// Label used in outputs, e.g. "11" (front-left) or "31".
    pub name: String,
    /// Wheel centre, body coordinates relative to the chassis CM [m].
    pub centre: Vector3<f64>,
    /// Free (unloaded) radius r0 [m].
    pub radius: f64,
    /// Vertical tyre stiffness c [N/m].
    pub stiffness: f64,
    /// Vertical tyre damping k [N·s/m].
    pub damping: f64,
    /// Rolling-resistance coefficient f [-].
    pub rolling_resistance: f64,
    /// Axial moment of inertia I_w about the axle [kg·m²].
    pub axial_inertia: f64,
    /// Transverse moment of inertia I_t [kg·m²] (docs/model.md default I_w/2).
    pub transverse_inertia: f64,
    /// Steer angle law of this wheel.
    pub steer: Steer,
    /// Whether the drive torque acts on this wheel.
    pub driven: bool,
    /// The tyre's slip law, if the wheel is in slip contact; `None` rolls (eq. 15).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tyre: Option<SlipTyre>,
}

/// Speed below which the sign of rolling resistance and draft is smoothed [m/s]
/// (docs/model.md §4: tanh(v / 0.05 m/s)).
pub const SIGN_SMOOTHING_SPEED: f64 = 0.05;

impl Wheel {
    /// Heading h and axle direction a in body coordinates for steer angle δ:
    /// body x and y rotated about body z by δ.
    #[inline(always)]
    pub fn frame<T: Scalar>(delta: T) -> (Vector3<T>, Vector3<T>) {
        let (s, c) = delta.sin_cos();
        let z = T::zero();
        (Vector3::new(c, s, z), Vector3::new(-s, c, z))
    }

    /// Whether a wheel centre at height Z is above the ground (NaN is not): the rolling
    /// rate v / Z needs it.
    pub fn centre_above_ground(height: f64) -> bool {
        height > 0.0
    }

    /// Tyre deflection r0 − Z where the tyre touches the ground, else zero.
    pub fn deflection<T: Scalar>(&self, height: T) -> T {
        let d = T::c(self.radius) - height;
        if d > T::zero() {
            d
        } else {
            T::zero()
        }
    }

    /// Elastic tyre energy ½ c max(0, r0 − Z)² [J].
    pub fn spring_energy<T: Scalar>(&self, height: T) -> T {
        let d = self.deflection(height);
        T::c(0.5 * self.stiffness) * d * d
    }

    /// Vertical tyre force and its elastic part [N]:
    /// N = max(0, c (r0 − Z) − k Ż), N_el = c max(0, r0 − Z). Zero once the wheel lifts off.
    pub fn tyre_force<T: Scalar>(&self, height: T, climb: T, damped: bool) -> (T, T) {
        let d = T::c(self.radius) - height;
        if d <= T::zero() {
            return (T::zero(), T::zero());
        }
        let elastic = T::c(self.stiffness) * d;
        let k = T::c(if damped { self.damping } else { 0.0 });
        ((elastic - k * climb).max(T::zero()), elastic)
    }

    /// Rolling resistance at the wheel centre [N]: f N against the motion along h, the
    /// sign smoothed near standstill.
    pub fn resistance<T: Scalar>(
        &self,
        load: T,
        heading: &Vector3<T>,
        velocity: &Vector3<T>,
    ) -> Vector3<T> {
        let v = velocity.dot(heading);
        -heading * (T::c(self.rolling_resistance) * load * (v / T::c(SIGN_SMOOTHING_SPEED)).tanh())
    }

    /// Angular momentum of the spinning wheel about its centre, world axes:
    /// [I_t (1 − a aᵀ) + I_w a aᵀ] ω, independent of the spin angle (axisymmetric wheel).
    #[inline(always)]
    pub fn momentum<T: Scalar>(&self, axle: &Vector3<T>, omega: &Vector3<T>) -> Vector3<T> {
        let it = T::c(self.transverse_inertia);
        let iw = T::c(self.axial_inertia);
        scalar::scale(omega, it) + scalar::scale(axle, (iw - it) * axle.dot(omega))
    }

    /// What is wrong with these parameters, if anything.
    pub fn validate(&self) -> Result<(), ParamError> {
        let checks: [(&str, f64, bool); 6] = [
            ("radius", self.radius, self.radius > 0.0),
            ("stiffness", self.stiffness, self.stiffness > 0.0),
            ("damping", self.damping, self.damping >= 0.0),
            (
                "rolling_resistance",
                self.rolling_resistance,
                self.rolling_resistance >= 0.0,
            ),
            (
                "axial_inertia",
                self.axial_inertia,
                self.axial_inertia >= 0.0,
            ),
            (
                "transverse_inertia",
                self.transverse_inertia,
                self.transverse_inertia >= 0.0,
            ),
        ];
        for (key, value, ok) in checks {
            if !value.is_finite() || !ok {
                return Err(ParamError::new(
                    key,
                    format!("wheel {}: {value} is not physical", self.name),
                ));
            }
        }
        if let Some(tyre) = &self.tyre {
            tyre.check(&format!("tyres.{}", self.name))?;
            if self.axial_inertia <= 0.0 {
                return Err(ParamError::new(
                    "axial_inertia",
                    format!(
                        "wheel {}: a wheel in slip contact spins on its own and needs an \
                         axial inertia above zero, not {}",
                        self.name, self.axial_inertia
                    ),
                ));
            }
        }
        if !self.centre.iter().all(|x| x.is_finite()) {
            return Err(ParamError::new(
                "centre",
                format!("wheel {}: not finite", self.name),
            ));
        }
        Ok(())
    }
}
