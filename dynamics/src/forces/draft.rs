//! The implement's draft at its tool line, against the unit's heading:
//! D = w (A_d + B_d s²) (docs/model.md §4); its power D · v.

use super::PowerChannel;
use super::{Applied, Context, ForceLaw};
use crate::unit::{Draft, Unit, SIGN_SMOOTHING_SPEED};

impl Draft {
    /// Draft force at speed v along the heading [N], sign smoothed near standstill.
    pub fn force(&self, v: f64) -> f64 {
        let s = v * 3.6;
        self.width * (self.a + self.b * s * s) * (v / SIGN_SMOOTHING_SPEED).tanh()
    }
}

/// Draft of a unit with a tool line, on the last velocity channel.
pub(crate) struct ToolDraft;

impl ForceLaw for ToolDraft {
    fn apply(&self, cx: &Context, out: &mut Applied) {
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
