//! The unit's configuration on the wire: a self-describing TOML document of the dynamics
//! types themselves, rather than a mirror of every model struct in `proto`. A renamed,
//! missing or extra field fails decoding with an error that names it. TOML writes each
//! f64 in its shortest round-trip form and reads it correctly rounded, so the model
//! arrives to the bit (docs/protocol.md, "Configuration").

use crate::edge::WireError;
use dynamics::{ForceSwitches, MemberCoupling, Method, Tolerance, UnitModel, World};
use serde::{Deserialize, Serialize};

/// What a node needs to know about its unit besides its state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitConfig {
    pub method: Method,
    /// Error tolerances of adaptive methods.
    pub tolerance: Tolerance,
    pub forces: ForceSwitches,
    pub unit: UnitModel,
    /// Exact, or macro with the macro step and the unit's own sub-steps.
    pub coupling: MemberCoupling,
    /// The ground and gravity (flat by default), a grid's samples included: a node on
    /// another machine needs nothing but its binary and an endpoint.
    #[serde(default)]
    pub world: World,
}

impl UnitConfig {
    /// The document that travels in `proto::Configure::unit`.
    pub fn to_document(&self) -> Result<String, WireError> {
        toml::to_string(self).map_err(|e| WireError::Config(e.to_string()))
    }

    /// Read a document written by [`UnitConfig::to_document`].
    pub fn from_document(text: &str) -> Result<Self, WireError> {
        toml::from_str(text).map_err(|e| WireError::Config(e.to_string()))
    }
}
