//! The scalar type the kinematics is written over.
//!
//! Every kinematic function is generic over [`Scalar`], so the same code runs on `f64`
//! for values and on `num_dual::Dual64` for exact partial velocities (docs/model.md §5).

use nalgebra::RealField;

/// A real field usable by value: `f64` or a dual number.
pub trait Scalar: RealField + Copy {
    /// Lift a constant into the scalar type (derivative part zero).
    #[inline]
    fn c(x: f64) -> Self {
        Self::from_subset(&x)
    }
}

impl<T: RealField + Copy> Scalar for T {}
