//! Rolling resistance at each wheel centre: f N against the motion along the wheel's
//! heading, its sign smoothed near standstill (docs/model.md §4).

use super::PowerChannel;
use super::{Applied, Context, ForceLaw};
use crate::unit::channels;

/// Rolling resistance on every wheel, from the tyre load of this evaluation.
pub(crate) struct RollingResistance;

impl ForceLaw for RollingResistance {
    fn apply(&self, cx: &Context, out: &mut Applied) {
        if !cx.switches.rolling_resistance {
            return;
        }
        for (w, wheel, wm) in cx.wheels() {
            let r = wheel.resistance(out.loads[w].0, &wm.heading, &wm.velocity);
            out.powers[PowerChannel::Resistance] += r.dot(&wm.velocity);
            out.phi[channels::wheel_centre(w)] += r;
        }
    }
}
