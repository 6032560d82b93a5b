//! The tyre's load at each wheel centre: spring and damping, N = max(0, c (r0 − d) − k ḋ)
//! (docs/model.md §4, §11), d the centre's distance from the ground along the normal;
//! vertical on flat ground (d = Z), along ∇d elsewhere; the damping power (N − N_el) ḋ.

use super::PowerChannel;
use super::{Applied, Context, ForceLaw};
use crate::unit::channels;
use nalgebra::Vector3;

/// Vertical tyre force on every wheel.
pub(crate) struct TyreLoad;

impl ForceLaw for TyreLoad {
    fn apply(&self, cx: &Context, out: &mut Applied) {
        let damped = cx.switches.tyre_damping;
        if !cx.contacts.is_empty() {
            for ((w, wheel, wm), k) in cx.wheels().zip(cx.contacts) {
                // ḋ = ∇d · v; the force −∂(½ c δ²)/∂C = c δ ∇d and its damping along ∇d.
                let climb = k.direction.dot(&wm.velocity);
                let (load, elastic) = wheel.tyre_force(k.distance, climb, damped);
                out.loads[w] = (load, elastic);
                out.phi[channels::wheel_centre(w)] = k.direction * load;
                out.powers[PowerChannel::Damping] += (load - elastic) * climb;
            }
            return;
        }
        for (w, wheel, wm) in cx.wheels() {
            let climb = wm.velocity.z;
            let (load, elastic) = wheel.tyre_force(wm.centre.z, climb, damped);
            out.loads[w] = (load, elastic);
            out.phi[channels::wheel_centre(w)] = Vector3::new(0.0, 0.0, load);
            out.powers[PowerChannel::Damping] += (load - elastic) * climb;
        }
    }
}
