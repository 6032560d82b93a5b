//! Gravity on each body's CM: Φ_C = (0, 0, −m g) (docs/model.md §4), or m g⃗ for a world
//! whose gravity is another vector (docs/model.md §11).

use super::{Applied, Context, ForceLaw};
use crate::scalar::Scalar;

/// Weight of the whole unit (chassis and wheels) at its CM.
pub(crate) struct Gravity;

impl ForceLaw for Gravity {
    fn apply<T: Scalar>(&self, cx: &Context<T>, out: &mut Applied<T>) {
        use crate::unit::Unit;
        if let Some(g) = cx.world.gravity {
            let g = if cx.switches.gravity { g } else { g * 0.0 };
            out.phi[0] = (g * cx.unit.chassis().mass).map(T::c);
            if let Some(body) = cx.unit.hinged() {
                let wheels = cx.unit.chassis().wheels.len();
                let c = crate::unit::channels::hinged_cm(wheels, cx.unit.draft().is_some());
                out.phi[c] = (g * body.mass).map(T::c);
            }
            return;
        }
        // Applied even when switched off (g = 0), as −m · 0: the same Φ bit for bit.
        out.phi[0].z = T::c(-cx.unit.chassis().mass * cx.switches.g());
        // A hinged half-frame's weight at its own CM.
        if let Some(body) = cx.unit.hinged() {
            let wheels = cx.unit.chassis().wheels.len();
            let c = crate::unit::channels::hinged_cm(wheels, cx.unit.draft().is_some());
            out.phi[c].z = T::c(-body.mass * cx.switches.g());
        }
    }
}
