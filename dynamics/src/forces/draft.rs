//! The implement's draft at its tool line, against the unit's heading:
//! D = w (A_d + B_d s²) (docs/model.md §4); its power D · v.

use super::PowerChannel;
use super::{Applied, Context, ForceLaw};
use crate::scalar::Scalar;
use crate::unit::{Draft, Unit, SIGN_SMOOTHING_SPEED};

impl Draft {
    /// Draft force at speed v along the heading [N], sign smoothed near standstill.
    pub fn force<T: Scalar>(&self, v: T) -> T {
        let s = v * T::c(3.6);
        T::c(self.width)
            * (T::c(self.a) + T::c(self.b) * s * s)
            * (v / T::c(SIGN_SMOOTHING_SPEED)).tanh()
    }
}

/// Draft of a unit with a tool line, on the last velocity channel.
pub(crate) struct ToolDraft;

impl ForceLaw for ToolDraft {
    fn apply<T: Scalar>(&self, cx: &Context<T>, out: &mut Applied<T>) {
        let (Some(draft), Some(tool)) = (cx.unit.draft(), &cx.motion.tool) else {
            return;
        };
        if cx.switches.draft {
            let v = tool.velocity.dot(&tool.heading);
            let force = -tool.heading * draft.force(v);
            out.powers[PowerChannel::Draft] = force.dot(&tool.velocity);
            // The tool point is the last velocity channel (unit/channels.rs).
            let last = out.phi.len() - 1;
            out.phi[last] = force;
        }
    }
}
