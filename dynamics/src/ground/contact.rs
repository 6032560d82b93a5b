//! Where a wheel meets the ground (docs/model.md §11): the foot of the normal from the
//! wheel centre C, its distance d (the rolling radius, the tyre's deflection r0 − d) and
//! the unit normal there.
//!
//! On a plane d = n·C exactly. On a curved surface the foot is found by
//! [`CONTACT_EVALUATIONS`] evaluations of the surface: start below C, take the foot of
//! the perpendicular from C on the tangent plane there, and repeat from that foot's plan
//! point. Each step shrinks the foot's error by the factor κ d (κ the surface's
//! curvature), and d's error is about ½ κ s² for a foot off by s (the bound is in
//! docs/model.md §11). The tyre force acts along ∇_C d, exact by dual numbers: it is then
//! the gradient of the spring energy ½ c (r0 − d)², so energy is conserved with any
//! surface, and it is the normal at the foot to the same order (the gradient of the
//! distance to a surface is the normal at the foot).

use super::{Ground, GroundError, Surface};
use crate::scalar::Scalar;
use nalgebra::{Matrix3, Vector3};
use num_dual::{Derivative, DualSVec64};

/// Surface evaluations per contact on a curved surface (one on a plane, none on flat).
pub const CONTACT_EVALUATIONS: usize = 2;

/// A contact in the scalar of the kinematics.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Foot<T> {
    /// Distance from the centre to the ground along the normal [m].
    pub distance: T,
    /// Unit normal of the ground at the contact.
    pub normal: Vector3<T>,
}

/// A wheel's contact, f64, with the direction the tyre force takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Distance d from the wheel centre to the ground along the normal [m].
    pub distance: f64,
    /// The contact point on the ground.
    pub point: Vector3<f64>,
    /// Unit normal of the ground at the contact.
    pub normal: Vector3<f64>,
    /// ∇_C d: the direction of the tyre force and of the deflection rate ḋ = ∇d·v
    /// (the normal on a plane; the normal to the contact's accuracy elsewhere).
    pub direction: Vector3<f64>,
    /// ∂n/∂C: how the normal turns as the centre moves (zero on a plane).
    pub normal_jacobian: Matrix3<f64>,
}

impl Contact {
    /// The distance at a point near the centre this contact was found for, to first
    /// order, in the scalar of the kinematics: d + ∇d · (c − c_re). Exact for first-order
    /// dual numbers at the same real point (their only use), and d itself for f64.
    #[inline]
    pub(crate) fn distance_at<T: Scalar>(&self, c: &Vector3<T>) -> T {
        let dc = c - c.map(|x| T::c(x.re()));
        T::c(self.distance) + dc.dot(&self.direction.map(T::c))
    }

    /// The normal at a nearby point, to first order: n + ∂n/∂C (c − c_re).
    #[inline]
    pub(crate) fn normal_at<T: Scalar>(&self, c: &Vector3<T>) -> Vector3<T> {
        let dc = c - c.map(|x| T::c(x.re()));
        self.normal.map(T::c) + self.normal_jacobian.map(T::c) * dc
    }
}

/// Unit normal (−H_X, −H_Y, 1)/√(1 + H_X² + H_Y²) from a surface's [H, H_X, H_Y].
#[inline]
pub(crate) fn normal_of<T: Scalar>(s: &[T; 3]) -> Vector3<T> {
    let k = T::one() / (T::one() + s[1] * s[1] + s[2] * s[2]).sqrt();
    Vector3::new(-s[1] * k, -s[2] * k, k)
}

/// The foot iteration; `visit(x, y)` sees every plan point where the surface is
/// evaluated (to check that the ground covers it), `surface(x, y)` evaluates it.
#[inline]
fn foot_visiting<T: Scalar>(
    ground: &Ground,
    c: &Vector3<T>,
    mut visit: impl FnMut(f64, f64) -> Result<(), GroundError>,
    surface: impl Fn(T, T) -> [T; 3],
) -> Result<Foot<T>, GroundError> {
    match ground {
        Ground::Flat => Ok(Foot {
            distance: c.z,
            normal: Vector3::z(),
        }),
        Ground::Plane {
            plane,
            roughness: None,
        } => Ok(Foot {
            distance: plane.distance(c),
            normal: plane.normal().map(T::c),
        }),
        _ => {
            let (mut x, mut y) = (c.x, c.y);
            let mut out = None;
            for k in 0..CONTACT_EVALUATIONS {
                visit(x.re(), y.re())?;
                let s = surface(x, y);
                let n = normal_of(&s);
                let d = n.x * (c.x - x) + n.y * (c.y - y) + n.z * (c.z - s[0]);
                if k + 1 < CONTACT_EVALUATIONS {
                    x = c.x - n.x * d;
                    y = c.y - n.y * d;
                }
                out = Some(Foot {
                    distance: d,
                    normal: n,
                });
            }
            Ok(out.expect("at least one evaluation"))
        }
    }
}

/// The foot, the caller having checked that the ground covers the points.
#[inline]
pub(crate) fn foot<T: Scalar>(ground: &Ground, c: &Vector3<T>) -> Foot<T> {
    foot_visiting(ground, c, |_, _| Ok(()), |x, y| ground.surface(x, y))
        .expect("an unchecked foot cannot fail")
}

/// The contact of a wheel centred at `c`: checked (every evaluated point covered), with
/// the tyre force's direction ∇_C d by dual numbers.
pub(crate) fn contact(ground: &Ground, c: &Vector3<f64>) -> Result<Contact, GroundError> {
    let check = |x, y| ground.covers(x, y);
    let (distance, normal, direction, normal_jacobian) = match ground {
        Ground::Flat
        | Ground::Plane {
            roughness: None, ..
        } => {
            let f = foot_visiting(ground, c, check, |x, y| ground.surface(x, y))?;
            (f.distance, f.normal, f.normal, Matrix3::zeros())
        }
        _ => {
            // One pass in dual numbers along the three components of C: the real parts
            // are the f64 contact's, the dual parts ∇d and ∂n/∂C.
            type D3 = DualSVec64<3>;
            let cd: Vector3<D3> = Vector3::from_fn(|i, _| {
                let mut e = nalgebra::SVector::<f64, 3>::zeros();
                e[i] = 1.0;
                D3::new(c[i], Derivative::some(e))
            });
            let f = foot_visiting(ground, &cd, check, |x, y| ground.surface_expanded(x, y))?;
            let eps = |x: &D3| x.eps.0.unwrap_or_default();
            let jac = Matrix3::from_rows(&[
                eps(&f.normal.x).transpose(),
                eps(&f.normal.y).transpose(),
                eps(&f.normal.z).transpose(),
            ]);
            (f.distance.re, f.normal.map(|x| x.re), eps(&f.distance), jac)
        }
    };
    Ok(Contact {
        distance,
        point: c - normal * distance,
        normal,
        direction,
        normal_jacobian,
    })
}
