//! What a train runs in: the ground, and gravity's direction.

use super::Ground;
use crate::tyre::Soil;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The ground and gravity. The default is flat ground with gravity g = 9.81 m/s² along
/// −Z, computed exactly as before either existed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    pub ground: Ground,
    /// Gravitational acceleration as a world vector [m/s²]; `None` is (0, 0, −g) by the
    /// flat model's own expressions. Another direction serves to check that a run on a
    /// plane is the flat run in a rotated frame (docs/model.md §11).
    pub gravity: Option<Vector3<f64>>,
    /// The field's soil, where driven wheels in slip contact pull by ASABE D497
    /// (docs/model.md §12); `None`: no soil model, every tyre by its law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soil: Option<Soil>,
}

impl World {
    /// Default gravity on this ground.
    pub fn on(ground: Ground) -> Self {
        Self {
            ground,
            gravity: None,
            soil: None,
        }
    }

    /// This world with gravity `g` [m/s², world vector].
    pub fn with_gravity(mut self, g: Vector3<f64>) -> Self {
        self.gravity = Some(g);
        self
    }

    /// Whether this is the flat model with vertical gravity (today's code paths).
    pub fn is_default(&self) -> bool {
        self.ground.is_flat() && self.gravity.is_none()
    }
}
