//! The initial state (docs/model.md §5): the static equilibrium pose, or undeformed tyres,
//! with B moving horizontally along the heading at the set speed, roll and pitch rates
//! zero, and every dependent rate from the constraints.
//!
//! The equilibrium is the minimum of the potential energy U = Σ m g Z_C + Σ ½ c
//! max(0, r0 − Z)² over the heave, roll and pitch coordinates (tractor Z, α, β; each
//! trailer α, β) with the plan position and headings held, found by Newton's method
//! with exact gradient and Hessian from hyper-dual numbers.
//!
//! Off flat ground (or under gravity along another direction) the train is first set on
//! the ground along its normal (`statics.rs`), and the equilibrium is completed there to
//! Kane's static conditions: the reactions act along the constraints, not along the
//! held coordinates (docs/model.md §11).

use super::layout::Layout;
use super::rest::{at_rest, check, potential};
use crate::error::DynamicsError;
use crate::forces::{ForceSwitches, GRAVITY};
use crate::ground::World;
use crate::unit::{Unit, UnitModel, Wheel, SIGN_SMOOTHING_SPEED};
use nalgebra::{DMatrix, DVector};
use num_dual::HyperDual64;
use serde::{Deserialize, Serialize};

/// Where and how the train starts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// Plan position of the tractor's CM [m].
    pub x: f64,
    pub y: f64,
    /// Heading γ of every unit [rad].
    pub heading: f64,
    /// Speed of B along the heading [m/s].
    pub speed: f64,
    /// Static equilibrium (true) or undeformed tyres (false, the paper's start-up).
    pub equilibrium: bool,
}

/// The fastest start or set speed a scenario may ask for [m/s] (180 km/h): beyond any
/// machine this model describes, and far from where its numbers overflow.
pub const MAX_SPEED: f64 = 50.0;

/// Undeformed pose: every unit level with its tyres just touching, trailers in line.
fn undeformed_coords(units: &[UnitModel], start: &Start) -> Vec<Vec<f64>> {
    units
        .iter()
        .map(|u| u.undeformed_coords(start.x, start.y, start.heading))
        .collect()
}

/// The complete initial state of every unit for a start (docs/model.md §5). Refuses a
/// start the physics cannot take: a tyre compressed past its radius, a governor
/// integral beyond any number.
pub fn start_states(
    units: &[UnitModel],
    start: &Start,
    forces: &ForceSwitches,
) -> Result<Vec<Vec<f64>>, DynamicsError> {
    start_states_in(units, start, forces, &World::default())
}

/// [`start_states`] in `world`: the train set on its ground at the start pose, in the
/// static equilibrium there if asked, and B moving along the ground's tangent plane.
/// Refuses a start the ground does not cover (off a grid, by NODATA).
pub fn start_states_in(
    units: &[UnitModel],
    start: &Start,
    forces: &ForceSwitches,
    world: &World,
) -> Result<Vec<Vec<f64>>, DynamicsError> {
    if units.iter().any(|u| u.chassis().slips()) {
        let rolling: Vec<UnitModel> = units.iter().map(UnitModel::rolling).collect();
        let states = start_states_in(&rolling, start, forces, world)?;
        let states = super::slip_start::carried_over(units, states, world);
        // On undeformed tyres nothing is carried yet: the train is let go onto them, as
        // it rolls, with no slip.
        if !start.equilibrium {
            return Ok(states);
        }
        return super::slip_start::balanced(units, forces, world, states);
    }
    if world.is_default() {
        let mut q = undeformed_coords(units, start);
        if start.equilibrium {
            q = static_equilibrium(units, q, forces, world)?;
        }
        check_pose(units, &q, world)?;
        return initial_states(units, q, start, forces, world);
    }
    let mut q = super::statics::on_ground(units, (start.x, start.y, start.heading), world)?;
    if start.equilibrium {
        q = static_equilibrium(units, q, forces, world)?;
        q = super::statics::kane_equilibrium(units, q, forces, world)?;
    }
    check_pose(units, &q, world)?;
    initial_states(units, q, start, forces, world)
}

/// Checks that every wheel centre of the start pose is above the ground (no tyre
/// compressed to its radius) and that the ground covers every wheel's contact.
fn check_pose(units: &[UnitModel], q: &[Vec<f64>], world: &World) -> Result<(), DynamicsError> {
    let mut found = None;
    let mut index = 0;
    let ground = &world.ground;
    at_rest(units, q, ground, |unit, m| {
        let wheels = &unit.chassis().wheels;
        for (j, (w, wm)) in wheels.iter().zip(&m.wheels).enumerate() {
            if let (None, false) = (&found, ground.is_flat()) {
                if let Err(e) = ground.contact(&wm.centre) {
                    found = Some(DynamicsError::StartOffGround {
                        what: format!("wheel {} of unit {index}", w.name),
                        x: wm.centre.x,
                        y: wm.centre.y,
                        reason: e.to_string(),
                    });
                }
            }
            if found.is_none() && !Wheel::centre_above_ground(wm.clearance) {
                found = Some(DynamicsError::Compressed {
                    unit: index,
                    wheel: j,
                    name: w.name.clone(),
                    deflection: w.radius - wm.clearance,
                    radius: w.radius,
                });
            }
        }
        index += 1;
    });
    found.map_or(Ok(()), Err)
}

/// Static equilibrium from a starting guess of the coordinates. Returns the
/// coordinates at which the gradient of U along the free coordinates vanishes.
fn static_equilibrium(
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
    let n = free.len();
    let mut q = guess;
    let eval = |q: &[Vec<f64>], a: Option<usize>, b: Option<usize>| {
        let qd: Vec<Vec<HyperDual64>> = q
            .iter()
            .enumerate()
            .map(|(i, qi)| {
                qi.iter()
                    .enumerate()
                    .map(|(j, &x)| {
                        let e1 = f64::from(a.is_some_and(|a| free[a] == (i, j)));
                        let e2 = f64::from(b.is_some_and(|b| free[b] == (i, j)));
                        HyperDual64::new(x, e1, e2, 0.0)
                    })
                    .collect()
            })
            .collect();
        potential(units, &qd, forces, world)
    };
    let weight: f64 = units.iter().map(|u| u.mass()).sum::<f64>() * GRAVITY;
    let mut lambda = 0.0;
    for _ in 0..200 {
        let mut grad = DVector::zeros(n);
        let mut hess = DMatrix::zeros(n, n);
        for a in 0..n {
            for b in a..n {
                let v = eval(&q, Some(a), Some(b));
                hess[(a, b)] = v.eps1eps2;
                hess[(b, a)] = v.eps1eps2;
                if a == b {
                    grad[a] = v.eps1;
                }
            }
        }
        let u0 = eval(&q, None, None).re;
        // Levenberg–Marquardt safeguard where the Hessian is not positive definite
        // (tyres just touching at the start have no stiffness yet).
        let scale = hess.diagonal().amax().max(weight);
        let mut accepted = false;
        for _ in 0..60 {
            let mut h = hess.clone();
            for i in 0..n {
                h[(i, i)] += lambda * scale;
            }
            let Some(chol) = h.cholesky() else {
                lambda = (lambda * 10.0).max(1e-9);
                continue;
            };
            let step = chol.solve(&(-&grad));
            let mut trial = q.clone();
            for (k, &(i, j)) in free.iter().enumerate() {
                trial[i][j] += step[k];
            }
            let u1 = eval(&trial, None, None).re;
            if u1 <= u0 + 1e-12 * u0.abs().max(1.0) {
                let done = step.amax() < 1e-14;
                q = trial;
                lambda *= 0.1;
                if lambda < 1e-12 {
                    lambda = 0.0;
                }
                accepted = true;
                if done {
                    return check(units, q);
                }
                break;
            }
            lambda = (lambda * 10.0).max(1e-9);
        }
        if !accepted {
            // No descent left at rounding level: converged if the gradient is tiny.
            if grad.amax() < 1e-9 * weight {
                return check(units, q);
            }
            return Err(DynamicsError::Equilibrium(format!(
                "Newton stalled with residual {:.3e} N",
                grad.amax()
            )));
        }
    }
    Err(DynamicsError::Equilibrium(
        "Newton did not converge in 200 iterations".into(),
    ))
}

/// Full initial states from coordinates: speeds from the start speed and the
/// constraints, governor integral balancing the initial resistance, zero work.
fn initial_states(
    units: &[UnitModel],
    coords: Vec<Vec<f64>>,
    start: &Start,
    forces: &ForceSwitches,
    world: &World,
) -> Result<Vec<Vec<f64>>, DynamicsError> {
    let mut states = Vec::with_capacity(units.len());
    for (unit, q) in units.iter().zip(coords) {
        let l = Layout::of(unit);
        let mut y = vec![0.0; l.len()];
        if world.ground.is_flat() {
            unit.start_speeds(&q, start.speed, &mut y[l.u()]);
        } else {
            super::statics::start_speeds(unit, &q, start.speed, &world.ground, &mut y[l.u()])?;
        }
        y[l.q()].copy_from_slice(&q);
        states.push(y);
    }
    // Governor integral: the drive balances rolling resistance and draft at the start.
    if let (Some(drive), Some(gi)) = (units[0].drive(), Layout::of(&units[0]).governor()) {
        let resist = resistance(units, forces, start.speed);
        let demand = resist - drive.kp * (drive.set_speed - start.speed);
        states[0][gi] = demand / drive.ki;
        if !states[0][gi].is_finite() {
            return Err(DynamicsError::Governor {
                integral: states[0][gi],
            });
        }
    }
    Ok(states)
}

/// The train's rolling resistance and draft at a forward speed [N], as the governor's
/// start integral balances them.
fn resistance(units: &[UnitModel], forces: &ForceSwitches, speed: f64) -> f64 {
    let weight: f64 = units.iter().map(|u| u.mass()).sum::<f64>() * forces.g();
    let f_mean = units
        .iter()
        .map(|u| {
            let c = u.chassis();
            let m: f64 =
                c.wheels.iter().map(|w| w.rolling_resistance).sum::<f64>() / c.wheels.len() as f64;
            m * u.mass() / units.iter().map(|u| u.mass()).sum::<f64>()
        })
        .sum::<f64>();
    let mut resist = 0.0;
    if forces.rolling_resistance {
        resist += f_mean * weight * (speed / SIGN_SMOOTHING_SPEED).tanh();
    }
    if forces.draft {
        resist += units
            .iter()
            .filter_map(|u| u.draft())
            .map(|d| d.force(speed))
            .sum::<f64>();
    }
    resist
}
