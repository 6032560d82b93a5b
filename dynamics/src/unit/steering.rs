//! Steering input ψ(t): the equivalent single-front-wheel angle (docs/model.md §2), and the
//! Ackermann angles of the individual front wheels.

use crate::error::ParamError;
use crate::scalar::Scalar;
use serde::{Deserialize, Serialize};

/// A steering law ψ(t) in radians, t in seconds. (Scenario files spell it with a `law`
/// key; the wire uses serde's default external tagging, which bincode can read.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Steering {
    /// ψ = angle.
    Constant { angle: f64 },
    /// ψ = offset + amplitude · sin(omega · t + phase).
    Harmonic {
        amplitude: f64,
        omega: f64,
        phase: f64,
        offset: f64,
    },
    /// Piecewise-linear through (t, ψ) points, held constant outside the table.
    Table { points: Vec<[f64; 2]> },
    /// ψ = angle, set from outside at each step boundary and held over the step (ψ̇ = 0):
    /// a live input, or a held table replaying one (the coordinator sets it).
    Live { angle: f64 },
}

impl Steering {
    /// Straight ahead.
    pub const STRAIGHT: Steering = Steering::Constant { angle: 0.0 };

    /// Set the angle of a [`Steering::Live`] law; false (and no change) for any other.
    pub fn set_live(&mut self, value: f64) -> bool {
        match self {
            Steering::Live { angle } => {
                *angle = value;
                true
            }
            _ => false,
        }
    }

    /// ψ(t).
    pub fn angle<T: Scalar>(&self, t: T) -> T {
        match self {
            Steering::Constant { angle } | Steering::Live { angle } => T::c(*angle),
            Steering::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            } => T::c(*offset) + T::c(*amplitude) * (T::c(*omega) * t + T::c(*phase)).sin(),
            Steering::Table { points } => {
                let (i, j) = segment(points, t.to_subset().unwrap_or(0.0));
                let ([t0, p0], [t1, p1]) = (points[i], points[j]);
                if i == j {
                    T::c(p0)
                } else {
                    T::c(p0) + (t - T::c(t0)) * T::c((p1 - p0) / (t1 - t0))
                }
            }
        }
    }

    /// ψ̇(t). For a table the slope of the segment (ψ̈ is then zero between breakpoints).
    pub fn rate<T: Scalar>(&self, t: T) -> T {
        match self {
            Steering::Constant { .. } | Steering::Live { .. } => T::zero(),
            Steering::Harmonic {
                amplitude,
                omega,
                phase,
                ..
            } => T::c(amplitude * omega) * (T::c(*omega) * t + T::c(*phase)).cos(),
            Steering::Table { points } => {
                let (i, j) = segment(points, t.to_subset().unwrap_or(0.0));
                let ([t0, p0], [t1, p1]) = (points[i], points[j]);
                if i == j {
                    T::zero()
                } else {
                    T::c((p1 - p0) / (t1 - t0))
                }
            }
        }
    }

    /// The largest |ψ| the law ever reaches, for validation.
    pub fn max_abs_angle(&self) -> f64 {
        match self {
            Steering::Constant { angle } | Steering::Live { angle } => angle.abs(),
            Steering::Harmonic {
                amplitude, offset, ..
            } => offset.abs() + amplitude.abs(),
            Steering::Table { points } => points.iter().map(|p| p[1].abs()).fold(0.0, f64::max),
        }
    }

    /// What is wrong with the law as a steering angle ψ, if anything; keys under
    /// `steering.` (`steering.angle`, `steering.amplitude`, `steering.points`, ...).
    pub fn validate(&self) -> Result<(), ParamError> {
        self.validate_within(MAX_STEER, "ψ")
    }

    /// What is wrong with the law as an angle named `symbol` whose magnitude must stay
    /// below `limit` [rad] (ψ below 60°, the articulation angle θ below 45°).
    pub fn validate_within(&self, limit: f64, symbol: &str) -> Result<(), ParamError> {
        let bad =
            |key: &str, reason: String| Err(ParamError::new(format!("steering.{key}"), reason));
        let non_finite = "steering values must be finite numbers".to_string();
        let limit_key = match self {
            Steering::Constant { angle } | Steering::Live { angle } => {
                if !angle.is_finite() {
                    return bad("angle", non_finite);
                }
                "angle"
            }
            Steering::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                let values = [
                    ("amplitude", amplitude),
                    ("omega", omega),
                    ("phase", phase),
                    ("offset", offset),
                ];
                if let Some((k, _)) = values.iter().find(|(_, x)| !x.is_finite()) {
                    return bad(k, non_finite);
                }
                "amplitude"
            }
            Steering::Table { points } => {
                if points.is_empty() {
                    return bad("points", "a steering table needs at least one point".into());
                }
                if points.windows(2).any(|w| w[1][0] <= w[0][0]) {
                    return bad(
                        "points",
                        "steering table times must increase strictly".into(),
                    );
                }
                if !points.iter().flatten().all(|x| x.is_finite()) {
                    return bad("points", non_finite);
                }
                "points"
            }
        };
        let max = self.max_abs_angle();
        if max >= limit {
            return bad(
                limit_key,
                format!(
                    "|{symbol}| reaches {:.1}°, the limit is below {:.0}°",
                    max.to_degrees(),
                    limit.to_degrees()
                ),
            );
        }
        Ok(())
    }
}

/// |ψ| must stay below 60° (docs/model.md check list; tan ψ stays moderate). π/3 lies
/// between two doubles: `FRAC_PI_3` is the upper, and what most programs compute for 60°
/// (`math.pi / 3`, `60.0.to_radians()`) the lower. The limit is the lower, so that every
/// written form of 60° is at it and refused.
pub const MAX_STEER: f64 = 1.047_197_551_196_597_6;

/// |θ| must stay below 45° (docs/model.md §2): beyond the 42° a tractor of the class
/// articulates, and far from where N2a's denominator l_f + l_r cos θ would vanish.
pub const MAX_ARTICULATION: f64 = std::f64::consts::FRAC_PI_4;

/// The angle a steering law prescribes: a steered tractor's ψ, an articulated
/// tractor's θ (a scenario's `[steering] input`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SteerInput {
    Psi,
    Theta,
}

impl SteerInput {
    /// As a scenario names it.
    pub fn name(self) -> &'static str {
        match self {
            SteerInput::Psi => "psi",
            SteerInput::Theta => "theta",
        }
    }

    /// As docs/model.md writes it.
    pub fn symbol(self) -> &'static str {
        match self {
            SteerInput::Psi => "ψ",
            SteerInput::Theta => "θ",
        }
    }

    /// The magnitude it must stay below [rad].
    pub fn limit(self) -> f64 {
        match self {
            SteerInput::Psi => MAX_STEER,
            SteerInput::Theta => MAX_ARTICULATION,
        }
    }

    /// What is wrong with `law` as this angle, if anything; keys under `steering.`.
    pub fn validate(self, law: &Steering) -> Result<(), ParamError> {
        law.validate_within(self.limit(), self.symbol())
    }
}

/// Indices of the table points bracketing t (equal at either end of the table).
fn segment(points: &[[f64; 2]], t: f64) -> (usize, usize) {
    let n = points.len();
    if t <= points[0][0] {
        return (0, 0);
    }
    if t >= points[n - 1][0] {
        return (n - 1, n - 1);
    }
    let j = points.partition_point(|p| p[0] <= t);
    (j - 1, j)
}

/// Which individual front-wheel angle a wheel takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Steer {
    /// Unsteered wheel.
    None,
    /// Inner/outer Ackermann angle of the left front wheel (paper's 11).
    AckermannLeft,
    /// Ackermann angle of the right front wheel (paper's 12).
    AckermannRight,
}

impl Steer {
    /// The wheel's steer angle and rate from ψ, ψ̇, with μ = b/(2l) (docs/model.md §2):
    /// tan ψ₁₁ = tan ψ / (1 − μ tan ψ), tan ψ₁₂ = tan ψ / (1 + μ tan ψ).
    pub fn angle_rate<T: Scalar>(self, psi: T, psi_dot: T, mu: f64) -> (T, T) {
        let s = match self {
            Steer::None => return (T::zero(), T::zero()),
            Steer::AckermannLeft => T::c(-mu),
            Steer::AckermannRight => T::c(mu),
        };
        let tau = psi.tan();
        let den = T::one() + s * tau;
        let angle = (tau / den).atan();
        // d/dψ atan(τ/(1 + sτ)) = (1 + τ²) / ((1 + sτ)² + τ²).
        let rate = psi_dot * (T::one() + tau * tau) / (den * den + tau * tau);
        (angle, rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    #[test]
    fn rates_are_derivatives_of_angles() {
        let laws = [
            Steering::Constant { angle: 0.2 },
            Steering::Harmonic {
                amplitude: 0.1,
                omega: 0.5,
                phase: 0.3,
                offset: 0.02,
            },
            Steering::Table {
                points: vec![[0.0, 0.0], [2.0, 0.2], [5.0, -0.1]],
            },
        ];
        for law in &laws {
            for t in [0.5, 1.7, 3.3, 4.9] {
                let d = law.angle(Dual64::from(t).derivative());
                assert!((d.eps - law.rate(t)).abs() < 1e-14, "{law:?} at {t}");
            }
        }
    }

    #[test]
    fn ackermann_matches_paper_and_differentiates() {
        let (psi, mu) = (0.3_f64, 0.316);
        let (l, _) = Steer::AckermannLeft.angle_rate(psi, 0.0, mu);
        let (r, _) = Steer::AckermannRight.angle_rate(psi, 0.0, mu);
        // cot ψ₁₁ = cot ψ − μ, cot ψ₁₂ = cot ψ + μ (the paper, section 3).
        assert!((1.0 / l.tan() - (1.0 / psi.tan() - mu)).abs() < 1e-14);
        assert!((1.0 / r.tan() - (1.0 / psi.tan() + mu)).abs() < 1e-14);
        for side in [Steer::AckermannLeft, Steer::AckermannRight] {
            let d = side.angle_rate(Dual64::from(psi).derivative(), Dual64::from(0.0), mu);
            let (_, rate) = side.angle_rate(psi, 1.0, mu);
            assert!((d.0.eps - rate).abs() < 1e-14);
        }
    }

    #[test]
    fn validation_rejects_large_and_non_finite_angles() {
        assert!(Steering::Constant { angle: 1.1 }.validate().is_err());
        assert!(Steering::Constant { angle: f64::NAN }.validate().is_err());
        assert!(Steering::Harmonic {
            amplitude: 0.9,
            omega: 1.0,
            phase: 0.0,
            offset: 0.2
        }
        .validate()
        .is_err());
        assert!(Steering::Table {
            points: vec![[0.0, 0.0], [0.0, 0.1]]
        }
        .validate()
        .is_err());
        assert!(Steering::Constant { angle: 0.5 }.validate().is_ok());
        // Each error names the offending value's key.
        let key = |law: Steering| law.validate().unwrap_err().key;
        assert_eq!(key(Steering::Constant { angle: 1.1 }), "steering.angle");
        let harmonic = |amplitude, omega| Steering::Harmonic {
            amplitude,
            omega,
            phase: 0.0,
            offset: 0.0,
        };
        assert_eq!(key(harmonic(1.2, 1.0)), "steering.amplitude");
        assert_eq!(key(harmonic(0.1, f64::INFINITY)), "steering.omega");
        let table = Steering::Table { points: vec![] };
        assert_eq!(key(table), "steering.points");
    }
}
