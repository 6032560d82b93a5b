//! What every kind of ground is: a height field Z = H(X, Y) with its derivatives. The
//! plane, the grid and the roughness implement it, and so does [`Ground`](super::Ground),
//! their sum; a new kind is one more implementation and one more variant of `Ground`.

use super::GroundError;
use crate::scalar::Scalar;

/// A height field over the plan, evaluated unchecked where [`Surface::covers`] says it
/// has a height (elsewhere a grid answers with its nearest cell's polynomial).
pub trait Surface {
    /// Whether the surface has a height at (x, y); everywhere by default.
    fn covers(&self, x: f64, y: f64) -> Result<(), GroundError> {
        let _ = (x, y);
        Ok(())
    }

    /// Height H and its gradient (H_X, H_Y) at (x, y), in any scalar, so that dual
    /// numbers differentiate through it exactly.
    fn surface<T: Scalar>(&self, x: T, y: T) -> [T; 3];

    /// Height, gradient and Hessian (H, H_X, H_Y, H_XX, H_XY, H_YY) at (x, y), f64: what a
    /// run's contacts expand around.
    fn surface2(&self, x: f64, y: f64) -> [f64; 6];
}
