//! What each coordinate and speed of a unit moves, in the words of vehicle dynamics: how
//! a mode of the train is named after its dominant motions (docs/model.md §13).

use serde::{Deserialize, Serialize};

/// A rigid-body motion of a unit, about or along its body axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dof {
    /// Along the heading (x).
    Surge,
    /// Sideways (y).
    Sway,
    /// Vertical (z).
    Bounce,
    /// About the heading (x).
    Roll,
    /// About the axle (y).
    Pitch,
    /// About the vertical (z).
    Yaw,
}

impl Dof {
    /// The word in a mode's name.
    pub fn name(self) -> &'static str {
        match self {
            Dof::Surge => "surge",
            Dof::Sway => "sway",
            Dof::Bounce => "bounce",
            Dof::Roll => "roll",
            Dof::Pitch => "pitch",
            Dof::Yaw => "yaw",
        }
    }

    /// Whether it is a rotation (its amplitude is an angle).
    pub fn turns(self) -> bool {
        matches!(self, Dof::Roll | Dof::Pitch | Dof::Yaw)
    }
}

/// The rolling kinds' speeds (the steered and the articulated tractor): v_Bx, v_Bz, ω_x, ω_y.
pub(crate) const LEADER_ROLLING: &[Dof] = &[Dof::Surge, Dof::Bounce, Dof::Roll, Dof::Pitch];
/// A free body's speeds in slip contact: v_B and ω, body axes.
pub(crate) const FREE_BODY: &[Dof] = &[
    Dof::Surge,
    Dof::Sway,
    Dof::Bounce,
    Dof::Roll,
    Dof::Pitch,
    Dof::Yaw,
];
/// A leader's coordinates (X, Y, Z, α, β, γ): plan position, heave, Krylov angles.
pub(crate) const LEADER_COORDS: &[Option<Dof>] = &[
    Some(Dof::Surge),
    Some(Dof::Sway),
    Some(Dof::Bounce),
    Some(Dof::Roll),
    Some(Dof::Pitch),
    Some(Dof::Yaw),
];
/// A trailer's coordinates (α, β, γ) and speeds (ω_x, ω_y and, in slip contact, ω_z).
pub(crate) const TRAILER_COORDS: &[Option<Dof>] =
    &[Some(Dof::Roll), Some(Dof::Pitch), Some(Dof::Yaw)];
pub(crate) const TRAILER_SPEEDS: &[Dof] = &[Dof::Roll, Dof::Pitch, Dof::Yaw];
