//! An inclined plane through the origin: H = X tan σ_g + Y tan σ_c (docs/model.md §11),
//! σ_g the grade along world X and σ_c the cross slope along world Y, in degrees.

use super::{trig, GroundError, Surface};
use crate::scalar::Scalar;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The steepest slope a plane may have [°]: beyond it a tyre's load along the normal is
/// less than the force along the slope, and the point contact model is out of its range.
pub const MAX_SLOPE_DEG: f64 = 45.0;

/// A plane z = a X + b Y with a = tan σ_g, b = tan σ_c; its normal is constant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PlaneSpec", into = "PlaneSpec")]
pub struct Plane {
    spec: PlaneSpec,
    /// Slopes a = ∂H/∂X, b = ∂H/∂Y.
    a: f64,
    b: f64,
    /// Unit normal (−a, −b, 1)/√(1 + a² + b²) and its z component.
    normal: Vector3<f64>,
}

/// A plane as configured: grade and cross slope in degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    /// Grade σ_g: the rise along world X [°].
    pub grade: f64,
    /// Cross slope σ_c: the rise along world Y [°].
    pub cross: f64,
}

impl TryFrom<PlaneSpec> for Plane {
    type Error = GroundError;
    fn try_from(s: PlaneSpec) -> Result<Self, GroundError> {
        Plane::new(s.grade, s.cross)
    }
}

impl From<Plane> for PlaneSpec {
    fn from(p: Plane) -> Self {
        p.spec
    }
}

fn check(which: &'static str, degrees: f64) -> Result<(), GroundError> {
    if degrees.is_finite() && degrees.abs() < MAX_SLOPE_DEG {
        Ok(())
    } else {
        Err(GroundError::Slope {
            which,
            degrees,
            limit: MAX_SLOPE_DEG,
        })
    }
}

impl Plane {
    /// A plane of grade σ_g along X and cross slope σ_c along Y [°]. Refuses either, or
    /// the steepest slope atan √(tan²σ_g + tan²σ_c), at or beyond 45°.
    pub fn new(grade: f64, cross: f64) -> Result<Self, GroundError> {
        check("grade", grade)?;
        check("cross slope", cross)?;
        // tan by the ground's own sine and cosine: the same bits on every node.
        let tan = |deg: f64| {
            let (s, c) = trig::sin_cos(deg.to_radians());
            s / c
        };
        let (a, b) = (tan(grade), tan(cross));
        let steepest = (a * a + b * b).sqrt().atan().to_degrees();
        check("steepest slope (fall line)", steepest)?;
        let k = 1.0 / (1.0 + a * a + b * b).sqrt();
        Ok(Self {
            spec: PlaneSpec { grade, cross },
            a,
            b,
            normal: Vector3::new(-a * k, -b * k, k),
        })
    }

    /// The plane whose fall line (the direction of steepest descent) points at azimuth
    /// `direction` [°, from +X towards +Y] and falls by `angle` [°] along it:
    /// H = −tan(angle) (X cos φ + Y sin φ).
    pub fn fall_line(direction: f64, angle: f64) -> Result<Self, GroundError> {
        check("fall line angle", angle)?;
        if !direction.is_finite() {
            return Err(GroundError::Slope {
                which: "fall line direction",
                degrees: direction,
                limit: f64::INFINITY,
            });
        }
        let t = angle.to_radians().tan();
        let (s, c) = direction.to_radians().sin_cos();
        Self::new((-t * c).atan().to_degrees(), (-t * s).atan().to_degrees())
    }

    /// The configured grade and cross slope [°].
    pub fn spec(&self) -> PlaneSpec {
        self.spec
    }

    /// Slopes (∂H/∂X, ∂H/∂Y) = (tan σ_g, tan σ_c).
    pub fn slopes(&self) -> (f64, f64) {
        (self.a, self.b)
    }

    /// The plane's constant unit normal.
    pub fn normal(&self) -> Vector3<f64> {
        self.normal
    }

    /// Signed distance of a point from the plane along its normal, n·C (the plane passes
    /// through the origin): exact, no iteration.
    #[inline]
    pub(crate) fn distance<T: Scalar>(&self, c: &Vector3<T>) -> T {
        let n = &self.normal;
        (c.z - (T::c(self.a) * c.x + T::c(self.b) * c.y)) * T::c(n.z)
    }
}

impl Surface for Plane {
    /// Height and its gradient at (x, y): (a x + b y, a, b).
    #[inline]
    fn surface<T: Scalar>(&self, x: T, y: T) -> [T; 3] {
        let (a, b) = (T::c(self.a), T::c(self.b));
        [a * x + b * y, a, b]
    }

    /// Height, gradient and Hessian (H, H_X, H_Y, H_XX, H_XY, H_YY) at (x, y).
    #[inline]
    fn surface2(&self, x: f64, y: f64) -> [f64; 6] {
        [self.a * x + self.b * y, self.a, self.b, 0.0, 0.0, 0.0]
    }
}
