//! The start off flat ground (docs/model.md §11): the train set on the surface along its
//! normal, Kane's static conditions for the equilibrium there, and B's start velocity
//! in the tangent plane.
//!
//! On a slope the potential's minimum over heave, roll and pitch with the plan position
//! held (`equilibrium.rs`) puts the reactions along world X and Y; the train's are the
//! lateral no-slip reactions along each axle (N1–N3) and, on a grade, a brake along the
//! tractor's heading. So the equilibrium is completed by Newton's method on Kane's
//! generalised active forces at rest, F_k = −∂U/∂q · q̇_k = 0, for every independent speed
//! of the train but the tractor's forward speed (held by the brake), q̇_k the rates of all
//! coordinates when speed k alone is one.

use super::rest::{at_rest, check, potential};
use crate::error::DynamicsError;
use crate::forces::{ForceSwitches, GRAVITY};
use crate::ground::{Ground, Surface, World};
use crate::krylov;
use crate::unit::{HitchMotion, MotionInput, Unit, UnitModel};
use nalgebra::{DMatrix, DVector, Vector3};
use num_dual::Dual64;

/// Krylov angles (α, β) that turn body z onto the unit normal n (with γ the heading):
/// R e_z = R_Y(β) R_X(α) e_z = (sin β cos α, −sin α, cos β cos α).
fn tilt(n: &Vector3<f64>) -> (f64, f64) {
    ((-n.y).asin(), n.x.atan2(n.z))
}

/// The normal below `what` at (x, y), or the error naming it.
fn normal_at(ground: &Ground, x: f64, y: f64, what: &str) -> Result<Vector3<f64>, DynamicsError> {
    ground
        .normal(x, y)
        .map_err(|e| DynamicsError::StartOffGround {
            what: what.into(),
            x,
            y,
            reason: e.to_string(),
        })
}

/// The start pose on the ground: every unit's body z along the ground's normal below its
/// reference point (the leader's CM, each trailer's front hitch), the leader raised or
/// lowered until its most deflected tyre just touches. On a plane this is the flat
/// undeformed pose turned onto the plane, tyres just touching.
pub(crate) fn on_ground(
    units: &[UnitModel],
    (x, y, heading): (f64, f64, f64),
    world: &World,
) -> Result<Vec<Vec<f64>>, DynamicsError> {
    let ground = &world.ground;
    let mut q: Vec<Vec<f64>> = units
        .iter()
        .map(|u| u.undeformed_coords(x, y, heading))
        .collect();
    let n = normal_at(ground, x, y, "the tractor's CM")?;
    let (a, b) = tilt(&n);
    let lift = q[0][2];
    q[0][2] = ground.surface(x, y)[0] + lift / n.z;
    q[0][3] = a;
    q[0][4] = b;
    // Trailers in turn, each tilted to the normal below its front hitch.
    for i in 1..units.len() {
        let mut hitch = None;
        at_rest(&units[..i], &q[..i], ground, |_, m| hitch = m.rear_hitch);
        let p = hitch
            .expect("check_chain: every unit ahead has a rear hitch")
            .position;
        let what = format!("the front hitch of unit {i}");
        let (a, b) = tilt(&normal_at(ground, p.x, p.y, &what)?);
        q[i][0] = a;
        q[i][1] = b;
    }
    // The leader's tyres just touching: its largest deflection r0 − d to zero.
    for _ in 0..8 {
        let mut worst = f64::MIN;
        at_rest(&units[..1], &q[..1], ground, |unit, m| {
            for (w, wm) in unit.chassis().wheels.iter().zip(&m.wheels) {
                worst = worst.max(w.radius - wm.clearance);
            }
        });
        q[0][2] += worst / n.z;
        if worst.abs() < 1e-12 {
            break;
        }
    }
    Ok(q)
}

/// Rates of every unit's coordinates at rest at q when speed `j` of unit `i` alone is one.
fn direction(
    units: &[UnitModel],
    q: &[Vec<f64>],
    ground: &Ground,
    i: usize,
    j: usize,
) -> Vec<Vec<f64>> {
    let mut front: Option<HitchMotion<f64>> = None;
    let mut out = Vec::with_capacity(units.len());
    for (k, (unit, qk)) in units.iter().zip(q).enumerate() {
        let mut u = vec![0.0; unit.speeds()];
        if k == i {
            u[j] = 1.0;
        }
        let m = unit.motion(&MotionInput {
            t: 0.0,
            q: qk,
            u: &u,
            front,
            ground,
            contacts: None,
            spins: None,
        });
        out.push(m.qdot.clone());
        front = m.rear_hitch;
    }
    out
}

/// Kane's generalised active forces at rest, −∂U/∂q · q̇_k, for the speeds k in `speeds`.
fn active_forces(
    units: &[UnitModel],
    q: &[Vec<f64>],
    speeds: &[(usize, usize)],
    forces: &ForceSwitches,
    world: &World,
) -> DVector<f64> {
    DVector::from_iterator(
        speeds.len(),
        speeds.iter().map(|&(i, j)| {
            let d = direction(units, q, &world.ground, i, j);
            let qd: Vec<Vec<Dual64>> = q
                .iter()
                .zip(&d)
                .map(|(qi, di)| {
                    qi.iter()
                        .zip(di)
                        .map(|(&x, &v)| Dual64::new(x, v))
                        .collect()
                })
                .collect();
            -potential(units, &qd, forces, world).eps
        }),
    )
}

/// The static equilibrium to Kane's conditions (module doc), from a close guess (the
/// potential's minimum with the plan position held), by Newton's method with a
/// central-difference Jacobian and a backtracking line search on |F|.
pub(crate) fn kane_equilibrium(
    units: &[UnitModel],
    guess: Vec<Vec<f64>>,
    forces: &ForceSwitches,
    world: &World,
) -> Result<Vec<Vec<f64>>, DynamicsError> {
    let free: Vec<(usize, usize)> = units
        .iter()
        .enumerate()
        .flat_map(|(i, u)| u.free_coords().iter().map(move |&j| (i, j)))
        .collect();
    let speeds: Vec<(usize, usize)> = units
        .iter()
        .enumerate()
        .flat_map(|(i, u)| {
            let first = usize::from(u.is_leader());
            (first..u.speeds()).map(move |j| (i, j))
        })
        .collect();
    if speeds.len() != free.len() {
        return Err(DynamicsError::Equilibrium(format!(
            "{} static conditions for {} free coordinates",
            speeds.len(),
            free.len()
        )));
    }
    let n = free.len();
    let weight: f64 = units.iter().map(|u| u.mass()).sum::<f64>() * GRAVITY;
    let f = |q: &[Vec<f64>]| active_forces(units, q, &speeds, forces, world);
    let mut q = guess;
    let mut r = f(&q);
    for _ in 0..60 {
        let h = 1e-7;
        let mut jac = DMatrix::zeros(n, n);
        for (c, &(i, j)) in free.iter().enumerate() {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i][j] += h;
            qm[i][j] -= h;
            jac.set_column(c, &((f(&qp) - f(&qm)) / (2.0 * h)));
        }
        let Some(step) = jac.lu().solve(&(-&r)) else {
            return Err(DynamicsError::Equilibrium(
                "the static conditions are singular on this ground".into(),
            ));
        };
        let mut scale = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            let mut trial = q.clone();
            for (k, &(i, j)) in free.iter().enumerate() {
                trial[i][j] += scale * step[k];
            }
            let rt = f(&trial);
            if rt.amax() < r.amax() || rt.amax() <= 1e-9 * weight {
                q = trial;
                r = rt;
                accepted = true;
                break;
            }
            scale *= 0.5;
        }
        if !accepted || (scale * step.amax()) < 1e-13 {
            if r.amax() < 1e-7 * weight {
                return check(units, q);
            }
            return Err(DynamicsError::Equilibrium(format!(
                "Newton on the static conditions stalled with residual {:.3e}",
                r.amax()
            )));
        }
    }
    Err(DynamicsError::Equilibrium(
        "the static conditions did not converge in 60 iterations".into(),
    ))
}

/// Start speeds off flat ground: B moves at `speed` along the ground's tangent plane
/// below the leader's CM, v_B = R (v_Bx e_x + v_Bz e_z) with v_B · n = 0; trailers
/// start with zero roll and pitch rates.
pub(crate) fn start_speeds(
    unit: &UnitModel,
    q: &[f64],
    speed: f64,
    ground: &Ground,
    u: &mut [f64],
) -> Result<(), DynamicsError> {
    if !unit.is_leader() {
        return Ok(());
    }
    let n = normal_at(ground, q[0], q[1], "the tractor's CM")?;
    let m = krylov::rotation(&unit.angles(q)).transpose() * n;
    let slope = m.x / m.z;
    let v_bx = speed / (1.0 + slope * slope).sqrt();
    u[0] = v_bx;
    u[1] = -v_bx * slope;
    Ok(())
}
