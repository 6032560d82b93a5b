//! The train linearised about its steady straight run (docs/model.md §13): the exact
//! Jacobian of its equations of motion (`tangent.rs`), the steady run (`steady.rs`), the
//! modes with their names (`modes.rs`, `names.rs`) and the critical speeds
//! (`critical.rs`).

mod critical;
mod modes;
mod names;
mod steady;
mod tangent;
mod turn;

pub use critical::{sweep, CriticalSpeed, Skipped, SpeedSweep};
pub use modes::{analyse, Analysis, Mode};
pub use steady::{straight, straight_units, About, Steady};
pub use tangent::Tangent;
pub use turn::turn;
