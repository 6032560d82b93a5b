//! Which applied force laws act (MODEL.md §4). Each can be switched off in a scenario;
//! a coasting train (drive off) is a valid case.

use serde::{Deserialize, Serialize};

/// Gravitational acceleration [m/s²] along −Z (MODEL.md §1).
pub const GRAVITY: f64 = 9.81;

/// On/off switches of the force laws. Tyre springs always act.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForceSwitches {
    pub gravity: bool,
    pub tyre_damping: bool,
    pub rolling_resistance: bool,
    pub drive: bool,
    pub draft: bool,
}

impl Default for ForceSwitches {
    fn default() -> Self {
        Self {
            gravity: true,
            tyre_damping: true,
            rolling_resistance: true,
            drive: true,
            draft: true,
        }
    }
}

impl ForceSwitches {
    /// Only the conservative forces: gravity and tyre springs.
    pub const CONSERVATIVE: ForceSwitches = ForceSwitches {
        gravity: true,
        tyre_damping: false,
        rolling_resistance: false,
        drive: false,
        draft: false,
    };

    /// Gravity, scaled by the switch.
    pub fn g(&self) -> f64 {
        if self.gravity {
            GRAVITY
        } else {
            0.0
        }
    }
}

/// Power of each non-conservative channel [W]; integrated into work by the state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Powers {
    pub drive: f64,
    pub damping: f64,
    pub resistance: f64,
    pub draft: f64,
    /// Power fed in through the time-varying steering constraint.
    pub steering: f64,
}

impl Powers {
    pub const COUNT: usize = 5;
    pub const NAMES: [&'static str; 5] = ["drive", "damping", "resistance", "draft", "steering"];

    pub fn to_array(self) -> [f64; 5] {
        [
            self.drive,
            self.damping,
            self.resistance,
            self.draft,
            self.steering,
        ]
    }

    pub fn from_slice(s: &[f64]) -> Self {
        Self {
            drive: s[0],
            damping: s[1],
            resistance: s[2],
            draft: s[3],
            steering: s[4],
        }
    }

    pub fn total(&self) -> f64 {
        self.to_array().iter().sum()
    }
}
