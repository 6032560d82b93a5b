//! Krylov angles (docs/model.md §1): R = R_Y(β) · R_X(α) · R_Z(γ), body → world.
//!
//! γ is the heading; α and β tilt the body about world axes. The paper's matrix (11)
//! is Rᵀ.

use crate::scalar::{self, Scalar};
use nalgebra::{Matrix3, Vector3};

/// Orientation angles in the paper's order of storage: (α, β, γ).
pub type Angles<T> = Vector3<T>;

/// The rotation body → world, R = R_Y(β) R_X(α) R_Z(γ).
#[inline(always)]
pub fn rotation<T: Scalar>(a: &Angles<T>) -> Matrix3<T> {
    let (sa, ca) = a.x.sin_cos();
    let (sb, cb) = a.y.sin_cos();
    let (sg, cg) = a.z.sin_cos();
    let (o, z) = (T::one(), T::zero());
    let ry = Matrix3::new(cb, z, sb, z, o, z, -sb, z, cb);
    let rx = Matrix3::new(o, z, z, z, ca, -sa, z, sa, ca);
    let rz = Matrix3::new(cg, -sg, z, sg, cg, z, z, z, o);
    scalar::mat_mul(&scalar::mat_mul(&ry, &rx), &rz)
}

/// Body angular velocity from angle rates (docs/model.md §1):
/// ω_x = α̇ cos γ + β̇ cos α sin γ, ω_y = −α̇ sin γ + β̇ cos α cos γ, ω_z = γ̇ − β̇ sin α.
pub(crate) fn body_rate<T: Scalar>(a: &Angles<T>, rates: &Vector3<T>) -> Vector3<T> {
    let (sa, ca) = a.x.sin_cos();
    let (sg, cg) = a.z.sin_cos();
    let (da, db, dg) = (rates.x, rates.y, rates.z);
    Vector3::new(
        da * cg + db * ca * sg,
        -da * sg + db * ca * cg,
        dg - db * sa,
    )
}

/// Angle rates (α̇, β̇, γ̇) from body angular velocity: the inverse of [`body_rate`].
/// Singular at α = ±90°; callers check [`is_regular`] first.
#[inline(always)]
pub fn angle_rates<T: Scalar>(a: &Angles<T>, w: &Vector3<T>) -> Vector3<T> {
    let (sa, ca) = a.x.sin_cos();
    let (sg, cg) = a.z.sin_cos();
    let da = w.x * cg - w.y * sg;
    let db = (w.x * sg + w.y * cg) / ca;
    Vector3::new(da, db, w.z + db * sa)
}

/// Smallest |cos α| accepted before the angle rates are declared singular.
pub const MIN_COS_ALPHA: f64 = 1e-6;

/// Whether the Krylov angle rates are defined at these angles (α away from ±90°).
pub fn is_regular(a: &Angles<f64>) -> bool {
    a.x.cos().abs() > MIN_COS_ALPHA
}

/// Body roll and pitch derived from R (yaw–pitch–roll reading of the same rotation):
/// pitch = −asin(R₃₁), roll = atan2(R₃₂, R₃₃). Unlike α and β these are about body axes.
pub fn roll_pitch(r: &Matrix3<f64>) -> (f64, f64) {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    (roll, pitch)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The paper's matrix (11), world → body, typed in from the paper with the
    /// obvious misprint t₃₂ → t₂₃ in its third row corrected.
    fn paper_matrix_11(a: f64, b: f64, g: f64) -> Matrix3<f64> {
        let (sa, ca) = a.sin_cos();
        let (sb, cb) = b.sin_cos();
        let (sg, cg) = g.sin_cos();
        Matrix3::new(
            cb * cg + sa * sb * sg,
            ca * sg,
            -sb * cg + sa * cb * sg,
            sa * sb * cg - cb * sg,
            ca * cg,
            sa * cb * cg + sb * sg,
            ca * sb,
            -sa,
            ca * cb,
        )
    }

    const CASES: [(f64, f64, f64); 4] = [
        (0.1, -0.2, 0.7),
        (-0.4, 0.3, -2.5),
        (0.0, 0.0, 3.0),
        (1.2, -1.1, 0.05),
    ];

    #[test]
    fn rotation_is_transpose_of_paper_matrix_11() {
        for (a, b, g) in CASES {
            let r = rotation(&Vector3::new(a, b, g));
            assert_relative_eq!(r.transpose(), paper_matrix_11(a, b, g), epsilon = 1e-15);
            assert_relative_eq!(r * r.transpose(), Matrix3::identity(), epsilon = 1e-15);
            assert_relative_eq!(r.determinant(), 1.0, epsilon = 1e-15);
        }
    }

    #[test]
    fn angle_rates_invert_body_rate() {
        for (a, b, g) in CASES {
            let ang = Vector3::new(a, b, g);
            let rates = Vector3::new(0.3, -0.7, 1.1);
            let w = body_rate(&ang, &rates);
            assert_relative_eq!(angle_rates(&ang, &w), rates, epsilon = 1e-13);
        }
    }

    /// ω from the definition Ṙ = R [ω]×, with Ṙ from central differences of R along the
    /// angle rates: independent of the closed-form map in `body_rate`.
    #[test]
    fn body_rate_matches_rotation_derivative() {
        for (a, b, g) in CASES {
            let ang = Vector3::new(a, b, g);
            let rates = Vector3::new(0.3, -0.7, 1.1);
            let dt = 1e-6;
            let rdot = (rotation(&(ang + rates * dt)) - rotation(&(ang - rates * dt))) / (2.0 * dt);
            let skew = rotation(&ang).transpose() * rdot;
            let w = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
            // Central differences: truncation O(dt²) ≈ 1e-12, rounding ≈ 1e-10.
            assert_relative_eq!(w, body_rate(&ang, &rates), epsilon = 1e-8);
        }
    }

    #[test]
    fn roll_pitch_of_pure_rotations() {
        // Pure heading: no roll, no pitch whatever the heading.
        let (roll, pitch) = roll_pitch(&rotation(&Vector3::new(0.0, 0.0, 2.0)));
        assert!(roll.abs() < 1e-15 && pitch.abs() < 1e-15);
        // At zero heading α is roll about x and β pitch about y.
        let (roll, pitch) = roll_pitch(&rotation(&Vector3::new(0.2, 0.0, 0.0)));
        assert_relative_eq!(roll, 0.2, epsilon = 1e-15);
        assert!(pitch.abs() < 1e-15);
        let (roll, pitch) = roll_pitch(&rotation(&Vector3::new(0.0, 0.3, 0.0)));
        assert_relative_eq!(pitch, 0.3, epsilon = 1e-15);
        assert!(roll.abs() < 1e-15);
    }
}
