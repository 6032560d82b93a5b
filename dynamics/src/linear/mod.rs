//! The train linearised about a state (docs/model.md §13): the exact Jacobian of its
//! equations of motion, from which its modes and critical speeds follow.

mod tangent;

pub use tangent::Tangent;
