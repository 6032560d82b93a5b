//! The tangential force of each tyre in slip contact (docs/model.md §12). At the contact
//! point P = C − d n the contact's velocity gives the slips κ and α, relaxed over the
//! length σ; the wheel's law gives the force from them, and a driven wheel on soil pulls
//! by ASABE D497 instead, its motion resistance at the centre. The force at P is the
//! force at C and its moment (P − C) × F on the wheel; its power F · v_P is the slip
//! channel's: dissipated, but for what the relaxation's lag and D497's offset of 0.04 W
//! at zero slip return for a moment.

use super::{Applied, Context, ForceLaw, PowerChannel};
use crate::scalar::Scalar;
use crate::tyre::{
    relaxation_rate, travel_reduction, PlaneForce, Slip, SlipTyre, Soil, Traction, TyreSize,
};
use crate::unit::{channels, SIGN_SMOOTHING_SPEED};
use nalgebra::Vector3;

/// One tyre in slip contact at one evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TyreContact<T = f64> {
    /// The slips of the contact's motion.
    pub slip: Slip<T>,
    /// The force at P along the tangent plane's heading and to its left [N].
    pub force: PlaneForce<T>,
    /// On soil (a driven wheel): D497's traction at the relaxed slip.
    pub soil: Option<Traction<T>>,
    /// The rates of the relaxed slips κ′ and α′.
    pub rates: [T; 2],
    /// The centre's speed along the tangent plane's heading, v_C · h [m/s].
    pub forward: T,
}

impl<T: Scalar> TyreContact<T> {
    /// No slip, no force.
    pub fn zero() -> Self {
        let z = T::zero();
        TyreContact {
            slip: Slip { kappa: z, alpha: z },
            force: PlaneForce { fx: z, fy: z },
            soil: None,
            rates: [z; 2],
            forward: z,
        }
    }
}

impl Default for TyreContact {
    fn default() -> Self {
        Self::zero()
    }
}

/// The force at the contact of `tyre` at relaxed slips `relaxed` under load `load`,
/// deflected by `deflection` [m]: its law's, or on soil (`soil`, a driven wheel) D497's
/// gross traction along the heading, with the traction itself.
fn tangential<T: Scalar>(
    tyre: &SlipTyre,
    soil: Option<(&Soil, &TyreSize)>,
    relaxed: Slip<T>,
    load: T,
    deflection: T,
) -> (PlaneForce<T>, Option<Traction<T>>) {
    let mut force = tyre.law.force(relaxed, load);
    let traction = soil.map(|(soil, size)| {
        let t = Traction::of(
            soil,
            size,
            deflection,
            load,
            travel_reduction(relaxed.kappa),
        );
        force.fx = t.gross;
        t
    });
    (force, traction)
}

/// The tangential tyre forces of a unit in slip contact.
pub(crate) struct TyreSlip;

impl ForceLaw for TyreSlip {
    fn apply<T: Scalar>(&self, cx: &Context<T>, out: &mut Applied<T>) {
        if out.tyres.is_empty() {
            return;
        }
        for (w, wheel, wm) in cx.wheels() {
            let Some(tyre) = &wheel.tyre else { continue };
            // The contact's frame: n, the heading in the tangent plane h, and l = n × h.
            let n = cx
                .contacts
                .get(w)
                .map_or_else(Vector3::z, |k| k.normal)
                .map(T::c);
            let h = (wm.heading - n * n.dot(&wm.heading)).normalize();
            let l = n.cross(&h);
            let arm = -n * wm.clearance;
            let v_p = wm.velocity + wm.omega.cross(&arm);
            let slip = Slip::of(&v_p, &wm.velocity, &h, &l);
            let forward = wm.velocity.dot(&h);
            let sigma = tyre.relaxation_length;
            let (relaxed, rates) = if sigma > 0.0 {
                let d = Slip {
                    kappa: cx.relaxed[2 * w],
                    alpha: cx.relaxed[2 * w + 1],
                };
                let rates = [
                    relaxation_rate(d.kappa, slip.kappa, forward, sigma),
                    relaxation_rate(d.alpha, slip.alpha, forward, sigma),
                ];
                (d, rates)
            } else {
                (slip, [T::zero(); 2])
            };
            let load = out.loads[w].0;
            let deflection = (T::c(wheel.radius) - wm.clearance).max(T::zero());
            let (force, soil) = tangential(tyre, cx.on_soil(wheel), relaxed, load, deflection);
            let f = h * force.fx + l * force.fy;
            out.phi[channels::wheel_centre(w)] += f;
            out.phi[channels::wheel_spin(w)] += arm.cross(&f);
            out.powers[PowerChannel::Slip] += f.dot(&v_p);
            // D497's motion resistance against the motion, at the centre.
            if let Some(t) = &soil {
                let r = h * (-t.resistance * (forward / T::c(SIGN_SMOOTHING_SPEED)).tanh());
                out.phi[channels::wheel_centre(w)] += r;
                out.powers[PowerChannel::Resistance] += r.dot(&wm.velocity);
            }
            out.tyres[w] = TyreContact {
                slip,
                force,
                soil,
                rates,
                forward,
            };
        }
    }
}
