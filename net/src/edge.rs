//! The conversions between `dynamics` values and their `proto` wire forms, one place
//! each. A struct's fields are listed once, in one table that yields both directions,
//! so the two cannot drift apart; every conversion is bit-exact (floats are copied).

use dynamics::{
    ErrorSum, HitchLoad, HitchMotion, Knot, MemberState, Powers, TractionSample, TyreSample,
    UnitSample, WheelSample,
};
use nalgebra::{Matrix3, Vector3};

/// Why a wire form is not a valid dynamics value.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// A count that does not fit this platform's `usize`.
    #[error("count {0} does not fit in usize")]
    Count(u64),
    /// A unit configuration that is not a document of the expected shape.
    #[error("unit configuration: {0}")]
    Config(String),
}

/// A value of `dynamics` with a wire form in `proto`.
pub trait Wire: Sized {
    /// The wire form.
    type Form;
    fn to_wire(&self) -> Self::Form;
    /// Back from the wire: the value sent, to the bit, or an error (never a panic).
    fn from_wire(form: Self::Form) -> Result<Self, WireError>;
}

impl Wire for f64 {
    type Form = f64;
    fn to_wire(&self) -> f64 {
        *self
    }
    fn from_wire(form: f64) -> Result<Self, WireError> {
        Ok(form)
    }
}

impl Wire for usize {
    type Form = u64;
    fn to_wire(&self) -> u64 {
        *self as u64
    }
    fn from_wire(form: u64) -> Result<Self, WireError> {
        usize::try_from(form).map_err(|_| WireError::Count(form))
    }
}

impl Wire for Vector3<f64> {
    type Form = [f64; 3];
    fn to_wire(&self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
    fn from_wire(form: [f64; 3]) -> Result<Self, WireError> {
        Ok(Vector3::from(form))
    }
}

/// Row by row.
impl Wire for Matrix3<f64> {
    type Form = [[f64; 3]; 3];
    fn to_wire(&self) -> [[f64; 3]; 3] {
        std::array::from_fn(|i| std::array::from_fn(|j| self[(i, j)]))
    }
    fn from_wire(form: [[f64; 3]; 3]) -> Result<Self, WireError> {
        Ok(Matrix3::from_fn(|i, j| form[i][j]))
    }
}

/// In the order of `Powers::NAMES`.
impl Wire for Powers {
    type Form = [f64; proto::POWER_CHANNELS];
    fn to_wire(&self) -> Self::Form {
        self.to_array()
    }
    fn from_wire(form: Self::Form) -> Result<Self, WireError> {
        Ok(Powers::from_slice(&form))
    }
}

const _: () = assert!(Powers::COUNT == proto::POWER_CHANNELS);

impl<T: Wire> Wire for Option<T> {
    type Form = Option<T::Form>;
    fn to_wire(&self) -> Self::Form {
        self.as_ref().map(T::to_wire)
    }
    fn from_wire(form: Self::Form) -> Result<Self, WireError> {
        form.map(T::from_wire).transpose()
    }
}

impl<T: Wire> Wire for Vec<T> {
    type Form = Vec<T::Form>;
    fn to_wire(&self) -> Self::Form {
        self.iter().map(T::to_wire).collect()
    }
    fn from_wire(form: Self::Form) -> Result<Self, WireError> {
        form.into_iter().map(T::from_wire).collect()
    }
}

/// The field table of a struct and its wire form (same field names): both directions.
macro_rules! wire_struct {
    ($value:ty => $form:path { $($field:ident),* $(,)? }) => {
        impl Wire for $value {
            type Form = $form;
            fn to_wire(&self) -> $form {
                $form { $($field: self.$field.to_wire()),* }
            }
            fn from_wire(form: $form) -> Result<Self, WireError> {
                Ok(Self { $($field: Wire::from_wire(form.$field)?),* })
            }
        }
    };
}

wire_struct!(HitchMotion => proto::HitchMotion { position, velocity });
wire_struct!(HitchLoad => proto::HitchLoad { f0, k });
wire_struct!(ErrorSum => proto::ErrorSum { sum_sq, n });
wire_struct!(MemberState => proto::Saved { state, rate, t, memory });
wire_struct!(Knot => proto::Knot { t, position, velocity, accel });
wire_struct!(WheelSample => proto::WheelSample { speed, load, angle, tyre });
wire_struct!(TyreSample => proto::TyreSample { kappa, alpha, fx, fy });
wire_struct!(TractionSample => proto::TractionSample { slip, efficiency });
wire_struct!(UnitSample => proto::Sample {
    t,
    position,
    angles,
    roll,
    pitch,
    velocity,
    velocity_body,
    omega_body,
    wheels,
    hitch_force,
    steer,
    drive_force,
    kinetic,
    potential,
    spring,
    powers,
    work,
    crab,
    traction,
});

#[cfg(test)]
mod tests;
