//! The non-conservative power channels: what each force law and the steering
//! constraint feed into the unit, and the work the state integrates (docs/model.md §5).

use serde::{Deserialize, Serialize};
use std::ops::{Index, IndexMut};

/// One channel of power. The order is the order of `timeseries.csv`'s columns and of
/// the work entries in a unit's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PowerChannel {
    /// The governor's traction torques on the driven wheels.
    Drive,
    /// Tyre damping.
    Damping,
    /// Rolling resistance.
    Resistance,
    /// Implement draft.
    Draft,
    /// Power fed in through the time-varying steering constraint.
    Steering,
    /// The tyres' tangential forces at their slipping contacts (slip contact only).
    Slip,
}

impl PowerChannel {
    /// Every channel, in column order.
    pub const ALL: [PowerChannel; 6] = [
        PowerChannel::Drive,
        PowerChannel::Damping,
        PowerChannel::Resistance,
        PowerChannel::Draft,
        PowerChannel::Steering,
        PowerChannel::Slip,
    ];

    /// The channel's name in outputs (`power.drive`, `work.drive`, ...).
    pub fn name(self) -> &'static str {
        Powers::NAMES[self as usize]
    }
}

/// Power [W] (or work [J]) of each channel, indexed by [`PowerChannel`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Powers<T = f64>([T; Powers::COUNT]);

impl Default for Powers {
    fn default() -> Self {
        Powers([0.0; Powers::COUNT])
    }
}

impl<T: crate::scalar::Scalar> Powers<T> {
    /// No power in any channel.
    pub(crate) fn zero() -> Self {
        Powers([T::zero(); Powers::COUNT])
    }

    /// The values in [`PowerChannel`] order.
    pub fn to_array(self) -> [T; Powers::COUNT] {
        self.0
    }
}

impl Powers {
    pub const COUNT: usize = PowerChannel::ALL.len();
    pub const NAMES: [&'static str; Powers::COUNT] = [
        "drive",
        "damping",
        "resistance",
        "draft",
        "steering",
        "slip",
    ];

    /// Values in [`PowerChannel`] order (the work part of a unit's state), the channels
    /// past the slice's end zero (a rolling unit has no slip work).
    pub fn from_slice(s: &[f64]) -> Self {
        let mut p = Self::default();
        let n = s.len().min(Self::COUNT);
        p.0[..n].copy_from_slice(&s[..n]);
        p
    }

    /// Sum over the channels, in channel order.
    pub fn total(&self) -> f64 {
        self.0.iter().sum()
    }
}

impl<T> Index<PowerChannel> for Powers<T> {
    type Output = T;
    fn index(&self, c: PowerChannel) -> &T {
        &self.0[c as usize]
    }
}

impl<T> IndexMut<PowerChannel> for Powers<T> {
    fn index_mut(&mut self, c: PowerChannel) -> &mut T {
        &mut self.0[c as usize]
    }
}
