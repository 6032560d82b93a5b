//! What crosses a spherical hitch between two units (docs/model.md §6).
//!
//! Forward: the motion of the hitch point. Backward: the force the rear subtrain
//! exerts on the unit ahead, affine in the hitch acceleration, F_D = F0 − K a_D, with K
//! the apparent mass of everything behind.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Position and velocity of a hitch point, world frame [m, m/s].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound(
    serialize = "T: nalgebra::Scalar + Serialize",
    deserialize = "T: nalgebra::Scalar + Deserialize<'de>"
))]
pub struct HitchMotion<T = f64> {
    pub position: Vector3<T>,
    pub velocity: Vector3<T>,
}

/// The rear subtrain's load on the unit ahead: F_D = F0 − K a_D [N, kg].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound(
    serialize = "T: nalgebra::Scalar + Serialize",
    deserialize = "T: nalgebra::Scalar + Deserialize<'de>"
))]
pub struct HitchLoad<T = f64> {
    /// Force at zero hitch acceleration [N].
    pub f0: Vector3<T>,
    /// Apparent mass, symmetric positive semi-definite [kg].
    pub k: Matrix3<T>,
}

impl<T: crate::scalar::Scalar> HitchLoad<T> {
    /// The force at a given hitch acceleration.
    pub fn force(&self, a: &Vector3<T>) -> Vector3<T> {
        self.f0 - crate::scalar::gemm(&self.k, a)
    }
}
