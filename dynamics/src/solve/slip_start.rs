//! The start of a train in slip contact (docs/model.md §12): the start of the same train
//! rolling, carried over (`carried_over`). Each unit in slip contact moves as it would
//! roll: its body speeds from the rolling motion, each wheel's spin at its rolling rate.
//! Then the tyres' relaxed slips are set so that they carry, from the first instant, the
//! torques on the wheels and the side forces the rolling constraints carried
//! (`balanced`).

use super::integrator::Method;
use super::layout::Layout;
use crate::chain::Train;
use crate::error::DynamicsError;
use crate::forces::ForceSwitches;
use crate::ground::World;
use crate::unit::{HitchMotion, MotionInput, Unit, UnitModel};
use nalgebra::{DMatrix, DVector};

/// The slip states of `units` from `rolling`, the start states of the same units
/// rolling (each unit's [`UnitModel::rolling`]).
pub(super) fn carried_over(
    units: &[UnitModel],
    rolling: Vec<Vec<f64>>,
    world: &World,
) -> Vec<Vec<f64>> {
    let mut front: Option<HitchMotion> = None;
    let mut out = Vec::with_capacity(units.len());
    for (unit, y) in units.iter().zip(rolling) {
        let plain = unit.rolling();
        let lr = Layout::of(&plain);
        let m = plain.motion(&MotionInput {
            t: 0.0,
            q: &y[lr.q()],
            u: &y[lr.u()],
            front,
            ground: &world.ground,
            contacts: None,
            spins: None,
        });
        front = m.rear_hitch;
        let ls = Layout::of(unit);
        if !ls.slip {
            out.push(y);
            continue;
        }
        let mut s = vec![0.0; ls.len()];
        s[ls.q()].copy_from_slice(&y[lr.q()]);
        unit.slip_speeds(&m, &mut s[ls.u()]);
        if let (Some(a), Some(b)) = (ls.governor(), lr.governor()) {
            s[a] = y[b];
        }
        for (d, w) in s[ls.rates()].iter_mut().zip(&m.wheels) {
            *d = w.spin;
        }
        out.push(s);
    }
    out
}

/// Newton iterations of [`balanced`] at most, the change of the slips at which it stops,
/// and the step of its finite differences.
const ITERATIONS: usize = 30;
const CONVERGED: f64 = 1e-12;
const DIFFERENCE: f64 = 1e-7;

/// One unknown of the balanced start.
#[derive(Clone, Copy)]
enum Unknown {
    /// Unit `unit`'s wheel `wheel`: its spin.
    Spin { unit: usize, wheel: usize },
    /// Unit `unit`'s speed `speed` (an index into its u) that slip contact frees.
    Freed { unit: usize, speed: usize },
    /// Unit `unit`'s coordinate `coord` (heave, roll, pitch: the static equilibrium's).
    Coord { unit: usize, coord: usize },
}

/// The start balanced (docs/model.md §12): each wheel's spin, each unit's speeds that the
/// rolling constraints held (a tractor's lateral and yaw speeds, a trailer's yaw) and its
/// heave, roll and pitch, such that no speed of a unit in slip contact accelerates but
/// the tractor's forward one (the governor's), with every tyre's relaxed slips at the
/// slips of that motion (so they hold too). The tyres then carry from the first instant
/// the torques on the wheels, drive and rolling resistance, and the side forces that the
/// constraints carried: a slope's, a pull at an angle; and the pose is the one in which
/// they push at the ground, not at the axles. Newton's method with a Jacobian of finite
/// differences of the train's rates. (A start on undeformed tyres has no load to balance:
/// it is the carried-over one.)
pub(super) fn balanced(
    units: &[UnitModel],
    forces: &ForceSwitches,
    world: &World,
    states: Vec<Vec<f64>>,
) -> Result<Vec<Vec<f64>>, DynamicsError> {
    let mut unknowns = Vec::new();
    for (i, unit) in units.iter().enumerate() {
        if !unit.chassis().slips() {
            continue;
        }
        let wheels = unit.chassis().wheels.len();
        unknowns.extend((0..wheels).map(|w| Unknown::Spin { unit: i, wheel: w }));
        let freed = unit.freed_speeds();
        unknowns.extend(freed.iter().map(|&k| Unknown::Freed { unit: i, speed: k }));
        let coords = unit.free_coords();
        unknowns.extend(coords.iter().map(|&k| Unknown::Coord { unit: i, coord: k }));
    }
    let n = unknowns.len();
    let (mut states, mut r) = residual(units, forces, world, states)?;
    for _ in 0..ITERATIONS {
        let mut jacobian = DMatrix::zeros(n, n);
        for (k, &x) in unknowns.iter().enumerate() {
            let mut trial = states.clone();
            shift(units, &mut trial, x, DIFFERENCE);
            let (_, rk) = residual(units, forces, world, trial)?;
            for j in 0..n {
                jacobian[(j, k)] = (rk[j] - r[j]) / DIFFERENCE;
            }
        }
        let step = jacobian
            .lu()
            .solve(&(-DVector::from_vec(r.clone())))
            .ok_or_else(|| unbalanced("its Jacobian is singular"))?;
        // Halved until the residual falls (or the step is negligible): Newton's full step
        // may leave the region where the tyres hold.
        let norm = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
        let mut scale = 1.0;
        loop {
            let mut trial = states.clone();
            for (k, &x) in unknowns.iter().enumerate() {
                shift(units, &mut trial, x, scale * step[k]);
            }
            let tried = residual(units, forces, world, trial);
            match tried {
                Ok((next, rn)) if norm(&rn) < norm(&r) => {
                    (states, r) = (next, rn);
                    break;
                }
                _ if scale * step.amax() < CONVERGED => {
                    tried?;
                    break;
                }
                _ => scale *= 0.5,
            }
        }
        if scale * step.amax() < CONVERGED {
            return Ok(states);
        }
    }
    Err(unbalanced(&format!(
        "Newton's method did not converge in {ITERATIONS} iterations (does the torque or \
         the side force on a tyre ask more than its grip?)"
    )))
}

fn unbalanced(why: &str) -> DynamicsError {
    DynamicsError::Equilibrium(format!(
        "the tyres' slips at the start do not balance: {why}"
    ))
}

/// The train's rates at `states`, every relaxed slip first set to its kinematic slip:
/// those states, and what must vanish (per slip unit, each wheel's spin acceleration,
/// then the accelerations of its speeds but a leader's forward one), as many as the
/// unknowns.
fn residual(
    units: &[UnitModel],
    forces: &ForceSwitches,
    world: &World,
    mut states: Vec<Vec<f64>>,
) -> Result<(Vec<Vec<f64>>, Vec<f64>), DynamicsError> {
    let evaluated = |states: &[Vec<f64>]| -> Result<Train, DynamicsError> {
        let mut train = Train::new(units.to_vec(), *forces, states.to_vec(), Method::Rk4, 0.0)?
            .in_world(world.clone());
        train.evaluate()?;
        Ok(train)
    };
    let train = evaluated(&states)?;
    for ((unit, member), y) in units.iter().zip(train.members()).zip(&mut states) {
        let at = Layout::of(unit).relaxed().start;
        for (w, k) in member.link().tyres().iter().enumerate() {
            y[at + 2 * w] = k.slip.kappa;
            y[at + 2 * w + 1] = k.slip.alpha;
        }
    }
    let train = evaluated(&states)?;
    let mut r = Vec::new();
    for (unit, member) in units.iter().zip(train.members()) {
        let l = Layout::of(unit);
        if let Some(rate) = member.saved().rate.filter(|_| l.slip) {
            r.extend_from_slice(&rate[l.rates()]);
            let first = usize::from(unit.is_leader());
            r.extend_from_slice(&rate[l.u().start + first..l.u().end]);
        }
    }
    Ok((states, r))
}

/// Moves unknown `x` of `states` by `delta`.
fn shift(units: &[UnitModel], states: &mut [Vec<f64>], x: Unknown, delta: f64) {
    match x {
        Unknown::Spin { unit, wheel } => {
            states[unit][Layout::of(&units[unit]).rates().start + wheel] += delta;
        }
        Unknown::Freed { unit, speed } => {
            states[unit][Layout::of(&units[unit]).u().start + speed] += delta;
        }
        Unknown::Coord { unit, coord } => {
            states[unit][Layout::of(&units[unit]).q().start + coord] += delta;
        }
    }
}
