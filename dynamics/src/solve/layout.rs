//! The state vector of one unit: coordinates, independent speeds, the governor's
//! integral, wheel spin angles (integrated for display) and the work done by each
//! non-conservative force channel (integrated powers for the energy audit); in slip
//! contact then the wheels' spin rates and each tyre's relaxed slips κ′, α′
//! (docs/model.md §12), after everything a rolling unit has, so that its state is as
//! it was.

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
    /// Whether the unit is in slip contact.
    pub slip: bool,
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
            slip: unit.chassis().slips(),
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

    /// Work of each power channel, in [`Powers`] order; a rolling unit's stops before
    /// the last, tyre slip (`PowerChannel::Slip`), which it has not.
    pub fn work(&self) -> Range<usize> {
        let s = self.spin().end;
        s..s + Powers::COUNT - usize::from(!self.slip)
    }

    /// Each wheel's spin rate relative to the chassis [rad/s] (slip contact; else empty).
    pub fn rates(&self) -> Range<usize> {
        let s = self.work().end;
        s..s + if self.slip { self.wheels } else { 0 }
    }

    /// Each tyre's relaxed slips, κ′ then α′ per wheel (slip contact; else empty).
    pub fn relaxed(&self) -> Range<usize> {
        let s = self.rates().end;
        s..s + if self.slip { 2 * self.wheels } else { 0 }
    }

    /// Length of the state vector.
    pub fn len(&self) -> usize {
        self.relaxed().end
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
