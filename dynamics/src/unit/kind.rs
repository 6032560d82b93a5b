//! A unit as a scenario names it: its kind (the `kind` key of a `[[unit]]`) with the
//! measured description of that kind ([`TractorSpec`], [`TrailerSpec`]). A new kind of
//! unit is a variant here, so the scenario reader needs no change.

use super::spec::{ArticulatedSpec, TractorSpec, TrailerSpec};
use super::steering::{SteerInput, Steering};
use super::UnitModel;
use crate::error::ParamError;
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};

/// A unit's description, tagged by its kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum UnitSpec {
    Tractor(TractorSpec),
    Articulated(ArticulatedSpec),
    Trailer(TrailerSpec),
}

/// What a unit is built against: its place, the tractor's steering and set speed, and
/// the height of the hitch of the unit ahead [m].
#[derive(Clone, Copy, Debug)]
pub struct Placement<'a> {
    pub index: usize,
    pub steering: &'a Steering,
    pub set_speed: f64,
    pub front_hitch_height: Option<f64>,
}

impl UnitSpec {
    /// Every kind a scenario may name.
    pub const KINDS: [&'static str; 3] = ["tractor", "articulated", "trailer"];

    /// The description of a unit of kind `kind` (one of [`UnitSpec::KINDS`]), read from
    /// a deserializer that holds its fields without the `kind` tag. Unlike the tagged
    /// form, errors keep the deserializer's positions (serde buffers a tagged enum).
    pub fn deserialize_kind<'de, D: Deserializer<'de>>(
        kind: &str,
        d: D,
    ) -> Result<UnitSpec, D::Error> {
        match kind {
            "tractor" => TractorSpec::deserialize(d).map(UnitSpec::Tractor),
            "articulated" => ArticulatedSpec::deserialize(d).map(UnitSpec::Articulated),
            "trailer" => TrailerSpec::deserialize(d).map(UnitSpec::Trailer),
            k => Err(D::Error::custom(format!(
                "unknown kind `{k}` ({})",
                Self::KINDS.join(" or ")
            ))),
        }
    }

    /// The angle the steering law prescribes to a unit of kind `kind`, if it leads.
    pub fn steered_by(kind: &str) -> Option<SteerInput> {
        match kind {
            "tractor" => Some(SteerInput::Psi),
            "articulated" => Some(SteerInput::Theta),
            _ => None,
        }
    }

    /// Its kind, as a scenario names it.
    pub fn kind(&self) -> &'static str {
        match self {
            UnitSpec::Tractor(_) => "tractor",
            UnitSpec::Articulated(_) => "articulated",
            UnitSpec::Trailer(_) => "trailer",
        }
    }

    /// Whether this kind leads a train (the first unit must, no other may).
    pub fn leads(&self) -> bool {
        matches!(self, UnitSpec::Tractor(_) | UnitSpec::Articulated(_))
    }

    /// Height above the ground of the hitch the next unit hangs on [m], if any.
    pub fn rear_hitch_height(&self) -> Option<f64> {
        match self {
            UnitSpec::Tractor(t) => Some(t.hitch_height),
            UnitSpec::Articulated(t) => Some(t.hitch_height),
            UnitSpec::Trailer(t) => t.rear_hitch_height,
        }
    }

    /// What is wrong with this description, if anything; keys as a scenario writes them
    /// (`rear_tyre.radius`).
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            UnitSpec::Tractor(t) => t.validate(),
            UnitSpec::Articulated(t) => t.validate(),
            UnitSpec::Trailer(t) => t.validate(),
        }
    }

    /// The key of the tyre of wheel `wheel` of the built model (`front_tyre` for the
    /// tractor's wheels 11 and 12, `rear_tyre` for 21 and 22, `tyre` on a trailer).
    pub fn tyre_key(&self, wheel: usize) -> &'static str {
        match self {
            UnitSpec::Tractor(_) | UnitSpec::Articulated(_) if wheel < 2 => "front_tyre",
            UnitSpec::Tractor(_) | UnitSpec::Articulated(_) => "rear_tyre",
            UnitSpec::Trailer(_) => "tyre",
        }
    }

    /// The body-frame model at its place in the train, after [`UnitSpec::validate`].
    /// Checks what the description alone cannot tell (keys that go together, a hitch to
    /// hang on).
    pub fn build(&self, at: &Placement) -> Result<UnitModel, ParamError> {
        self.validate()?;
        match self {
            UnitSpec::Tractor(t) => Ok(t.build(at.steering.clone(), at.set_speed)),
            UnitSpec::Articulated(t) => Ok(t.build(at.steering.clone(), at.set_speed)),
            UnitSpec::Trailer(t) => {
                let front = at
                    .front_hitch_height
                    .ok_or_else(|| ParamError::new("", "the unit ahead has no rear hitch"))?;
                if t.rear_hitch_behind_axle.is_some() != t.rear_hitch_height.is_some() {
                    return Err(ParamError::new(
                        "rear_hitch_height",
                        "rear_hitch_behind_axle and rear_hitch_height go together",
                    ));
                }
                Ok(t.build(front, at.index))
            }
        }
    }
}
