//! A unit's rigid chassis with its wheels, and the check of its parameters.

use super::wheel::Wheel;
use crate::error::ParamError;
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// A rigid chassis: mass and inertia include the wheels' masses (docs/model.md §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Chassis {
    /// Total mass m of chassis and wheels [kg].
    pub mass: f64,
    /// Inertia tensor J about the CM, body axes [kg·m²].
    pub inertia: Matrix3<f64>,
    /// The wheels, centres in body coordinates relative to the CM.
    pub wheels: Vec<Wheel>,
}

impl Chassis {
    /// What is wrong with these parameters, if anything.
    pub fn validate(&self) -> Result<(), ParamError> {
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(ParamError::new(
                "mass",
                format!("{} must be a positive number", self.mass),
            ));
        }
        let j = &self.inertia;
        if !j.iter().all(|x| x.is_finite()) || (j - j.transpose()).norm() > 1e-9 * j.norm() {
            return Err(ParamError::new(
                "inertia",
                "must be a finite symmetric tensor",
            ));
        }
        if j.cholesky().is_none() {
            return Err(ParamError::new("inertia", "must be positive definite"));
        }
        if self.wheels.is_empty() {
            return Err(ParamError::new("wheels", "a unit needs at least one wheel"));
        }
        self.wheels.iter().try_for_each(Wheel::validate)?;
        if self.slips() && self.wheels.iter().any(|w| w.tyre.is_none()) {
            return Err(ParamError::new(
                "tyres",
                "a unit's wheels either all slip or all roll",
            ));
        }
        Ok(())
    }

    /// Whether the unit is in slip contact: its wheels carry tyre laws instead of the
    /// rolling constraints (docs/model.md §12).
    pub fn slips(&self) -> bool {
        self.wheels.iter().any(|w| w.tyre.is_some())
    }

    /// The wheels by axle, front first: wheel indices whose centres lie within 1 cm of
    /// each other along the body x, in chassis order (for figures drawn per axle).
    pub fn axles(&self) -> Vec<Vec<usize>> {
        let mut axles: Vec<(f64, Vec<usize>)> = Vec::new();
        for (i, w) in self.wheels.iter().enumerate() {
            match axles
                .iter_mut()
                .find(|(x, _)| (x - w.centre.x).abs() < 0.01)
            {
                Some((_, a)) => a.push(i),
                None => axles.push((w.centre.x, vec![i])),
            }
        }
        axles.sort_by(|a, b| b.0.total_cmp(&a.0));
        axles.into_iter().map(|(_, a)| a).collect()
    }
}
