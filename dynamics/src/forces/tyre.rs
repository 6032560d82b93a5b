//! The tyre's vertical load at each wheel centre: spring and damping,
//! N = max(0, c (r0 − Z) − k Ż) (docs/model.md §4); the damping power (N − N_el) Ż.

use super::PowerChannel;
use super::{Applied, Context, ForceLaw};
use crate::unit::channels;
use nalgebra::Vector3;

/// Vertical tyre force on every wheel.
pub(crate) struct TyreLoad;

impl ForceLaw for TyreLoad {
    fn apply(&self, cx: &Context, out: &mut Applied) {
        let damped = cx.switches.tyre_damping;
        for (w, wheel, wm) in cx.wheels() {
            let climb = wm.velocity.z;
            let (load, elastic) = wheel.tyre_force(wm.centre.z, climb, damped);
            out.loads[w] = (load, elastic);
            out.phi[channels::wheel_centre(w)] = Vector3::new(0.0, 0.0, load);
            out.powers[PowerChannel::Damping] += (load - elastic) * climb;
        }
    }
}
