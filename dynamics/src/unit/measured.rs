//! What a measured value of a machine description must be (docs/model.md §7): finite,
//! of the right sign, and within a size any machine has. Errors name the scenario key.

use crate::error::{shown, ParamError};

/// The largest length a description may give [m]: far beyond any machine, well within
/// where the kinematics' numbers stay exact enough.
const MAX_LENGTH: f64 = 100.0;

/// The largest amount of anything else a description may give (kg, kg·m², N/m, N·s/m,
/// W, N·m, gains, draft coefficients): beyond any machine, far from overflow.
const MAX_AMOUNT: f64 = 1e12;

/// What a measured value must be: a finite number, and above zero or at least zero.
#[derive(Clone, Copy)]
pub(super) enum Must {
    Finite,
    NonNegative,
    Positive,
}

/// What a value measures, which bounds its size.
#[derive(Clone, Copy)]
pub(super) enum Size {
    Length,
    Amount,
}

/// Checks `value` of `key` (as the scenario writes it, `prefix.key`).
pub(super) fn check(
    prefix: &str,
    key: &str,
    value: f64,
    must: Must,
    size: Size,
) -> Result<(), ParamError> {
    let (ok, what) = match must {
        Must::Finite => (value.is_finite(), "a finite number"),
        Must::NonNegative => (value.is_finite() && value >= 0.0, "a finite number ≥ 0"),
        Must::Positive => (value.is_finite() && value > 0.0, "a positive number"),
    };
    let (limit, unit) = match size {
        Size::Length => (MAX_LENGTH, " m"),
        Size::Amount => (MAX_AMOUNT, ""),
    };
    let key = || {
        if prefix.is_empty() {
            key.to_string()
        } else {
            format!("{prefix}.{key}")
        }
    };
    if !ok {
        return Err(ParamError::new(
            key(),
            format!("{} must be {what}", shown(value)),
        ));
    }
    if value.abs() > limit {
        return Err(ParamError::new(
            key(),
            format!(
                "{} is beyond any machine: at most {}{unit} in size",
                shown(value),
                shown(limit)
            ),
        ));
    }
    Ok(())
}

/// Checks each (key, value, rule, size) in turn.
pub(super) fn check_all(
    prefix: &str,
    checks: &[(&str, f64, Must, Size)],
) -> Result<(), ParamError> {
    checks
        .iter()
        .try_for_each(|&(k, v, must, size)| check(prefix, k, v, must, size))
}

/// Mass and principal moments of inertia: positive amounts.
pub(super) fn check_body(mass: f64, inertia: &[f64; 3]) -> Result<(), ParamError> {
    check_body_at("", mass, inertia)
}

/// [`check_body`] for keys under `prefix` (`rear_frame.mass`).
pub(super) fn check_body_at(prefix: &str, mass: f64, inertia: &[f64; 3]) -> Result<(), ParamError> {
    check(prefix, "mass", mass, Must::Positive, Size::Amount)?;
    for (axis, j) in ["x", "y", "z"].iter().zip(inertia) {
        check(prefix, "inertia", *j, Must::Positive, Size::Amount).map_err(|e| ParamError {
            reason: format!("J{axis}: {}", e.reason),
            ..e
        })?;
    }
    Ok(())
}
