//! The tyre's load at each wheel centre: spring and damping, N = max(0, c (r0 − d) − k ḋ)
//! (docs/model.md §4, §11), d the centre's distance from the ground along the normal;
//! vertical on flat ground (d = Z), along ∇d elsewhere; the damping power (N − N_el) ḋ.

use super::PowerChannel;
use super::{with_slope, Applied, Context, ForceLaw};
use crate::scalar::Scalar;
use crate::unit::channels;
use nalgebra::Vector3;

/// Vertical tyre force on every wheel.
pub(crate) struct TyreLoad;

impl ForceLaw for TyreLoad {
    fn apply<T: Scalar>(&self, cx: &Context<T>, out: &mut Applied<T>) {
        let damped = cx.switches.tyre_damping;
        if !cx.contacts.is_empty() {
            for ((w, wheel, wm), k) in cx.wheels().zip(cx.contacts) {
                // ḋ = ∇d · v; the force −∂(½ c δ²)/∂C = c δ ∇d and its damping along ∇d.
                let direction = k.direction.map(T::c);
                let climb = direction.dot(&wm.velocity);
                let distance = with_slope(k.distance, wm.clearance);
                let (load, elastic) = wheel.tyre_force(distance, climb, damped);
                out.loads[w] = (load, elastic);
                out.phi[channels::wheel_centre(w)] = direction * load;
                out.powers[PowerChannel::Damping] += (load - elastic) * climb;
            }
            return;
        }
        for (w, wheel, wm) in cx.wheels() {
            let climb = wm.velocity.z;
            let (load, elastic) = wheel.tyre_force(wm.centre.z, climb, damped);
            out.loads[w] = (load, elastic);
            out.phi[channels::wheel_centre(w)] = Vector3::new(T::zero(), T::zero(), load);
            out.powers[PowerChannel::Damping] += (load - elastic) * climb;
        }
    }
}
