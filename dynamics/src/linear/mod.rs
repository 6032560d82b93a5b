//! The train linearised about its steady straight run (docs/model.md §13): the exact
//! Jacobian of its equations of motion (`tangent.rs`), the steady run (`steady.rs`), the
//! modes with their names (`modes.rs`, `names.rs`) and the critical speeds
//! (`critical.rs`).

mod critical;
mod modes;
mod names;
mod steady;
mod tangent;

pub use critical::{sweep, CriticalSpeed};
pub use modes::{analyse, Analysis, Mode};
pub use steady::{straight, straight_units, Steady};
pub use tangent::Tangent;
