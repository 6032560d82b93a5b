//! Rolling resistance at each wheel centre: f N against the motion along the wheel's
//! heading, its sign smoothed near standstill (docs/model.md §4). A wheel in slip contact
//! spins on its own: there it is the moment −f N d a about the axle, against the spin at
//! the contact (d the rolling radius), which rolling is the same generalised force
//! (docs/model.md §12); a driven wheel on soil has D497's motion resistance instead.

use super::PowerChannel;
use super::{Applied, Context, ForceLaw};
use crate::scalar::Scalar;
use crate::unit::{channels, SIGN_SMOOTHING_SPEED};

/// Rolling resistance on every wheel, from the tyre load of this evaluation.
pub(crate) struct RollingResistance;

impl ForceLaw for RollingResistance {
    fn apply<T: Scalar>(&self, cx: &Context<T>, out: &mut Applied<T>) {
        if !cx.switches.rolling_resistance {
            return;
        }
        for (w, wheel, wm) in cx.wheels() {
            if wheel.tyre.is_some() {
                if cx.on_soil(wheel).is_none() {
                    let roll = wm.rolling * wm.clearance;
                    let m = wm.axle
                        * (T::c(-wheel.rolling_resistance)
                            * out.loads[w].0
                            * wm.clearance
                            * (roll / T::c(SIGN_SMOOTHING_SPEED)).tanh());
                    out.powers[PowerChannel::Resistance] += m.dot(&wm.omega);
                    out.phi[channels::wheel_spin(w)] += m;
                }
                continue;
            }
            let r = wheel.resistance(out.loads[w].0, &wm.heading, &wm.velocity);
            out.powers[PowerChannel::Resistance] += r.dot(&wm.velocity);
            out.phi[channels::wheel_centre(w)] += r;
        }
    }
}
