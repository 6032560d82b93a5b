//! The state vector of one unit: coordinates, independent speeds, the governor's
//! integral, wheel spin angles (dependent, integrated for display) and the work done
//! by each non-conservative force channel (integrated powers for the energy audit).

use crate::forces::Powers;
use crate::unit::{channels, Unit, UnitModel};
use std::ops::Range;

/// Where each part of a unit's state sits in its flat state vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub coords: usize,
    pub speeds: usize,
    pub governor: bool,
    pub wheels: usize,
    /// Number of velocity channels (see `unit/channels.rs`).
    pub channels: usize,
}

impl Layout {
    pub fn of(unit: &UnitModel) -> Self {
        let wheels = unit.chassis().wheels.len();
        Self {
            coords: unit.coords(),
            speeds: unit.speeds(),
            governor: unit.drive().is_some(),
            wheels,
            channels: channels::count(wheels, unit.draft().is_some(), unit.hinged().is_some()),
        }
    }

    /// Coordinates q.
    pub fn q(&self) -> Range<usize> {
        0..self.coords
    }

    /// Independent speeds u.
    pub fn u(&self) -> Range<usize> {
        self.coords..self.coords + self.speeds
    }

    /// Index of the governor's integral ξ, if the unit drives.
    pub fn governor(&self) -> Option<usize> {
        self.governor.then_some(self.u().end)
    }

    /// Wheel spin angles relative to the chassis.
    pub fn spin(&self) -> Range<usize> {
        let s = self.u().end + usize::from(self.governor);
        s..s + self.wheels
    }

    /// Work of each power channel, in [`Powers`] order.
    pub fn work(&self) -> Range<usize> {
        let s = self.spin().end;
        s..s + Powers::COUNT
    }

    /// Length of the state vector.
    pub fn len(&self) -> usize {
        self.work().end
    }

    /// Whether the state is empty (never: every unit has coordinates).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether component i takes part in step-size control. Spin angles are for display
    /// only and grow without bound; they do not.
    pub fn controls_error(&self, i: usize) -> bool {
        !self.spin().contains(&i)
    }
}
