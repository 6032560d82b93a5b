//! Where a steering value held over each step comes from: a held table replaying a live
//! run, here; the live input key, in the application that serves it.

use scenario::{HeldSteering, Scenario};

/// The value in force from each step boundary on.
pub trait HeldSource {
    /// The value from step boundary t on [rad].
    fn value(&mut self, t: f64) -> f64;
}

/// A held table (`law = "table"`, `hold = true`).
pub struct HeldTable(HeldSteering);

impl HeldSource for HeldTable {
    fn value(&mut self, t: f64) -> f64 {
        self.0.table_value(t).unwrap_or(0.0)
    }
}

/// The held table of a scenario, if its steering is one.
pub fn held_table(scenario: &Scenario) -> Option<HeldTable> {
    match &scenario.held {
        Some(h @ HeldSteering::Table { .. }) => Some(HeldTable(h.clone())),
        _ => None,
    }
}
