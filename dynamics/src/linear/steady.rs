//! The steady straight run at a speed (docs/model.md §13): the state in which every rate
//! the equations read vanishes, found by Newton's method on the exact Jacobian. The plan
//! position, the wheels' angles and the work integrals run on; no force reads them. The
//! steady turn is `turn.rs`'s.

use super::tangent::Tangent;
use crate::error::DynamicsError;
use crate::forces::ForceSwitches;
use crate::ground::World;
use crate::solve::{start_states_in, Start};
use crate::unit::{Steering, Unit, UnitModel};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Newton's iterations at most, and the residual that ends them, relative to the largest
/// rate the start has (a steady state to roundoff).
pub(super) const MAX_ITERATIONS: usize = 50;
pub(super) const TOLERANCE: f64 = 1e-12;

/// The steady motion the train is linearised about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum About {
    /// Straight running, the leader steered straight.
    #[default]
    Straight,
    /// The steady turn at the leader's constant steering.
    Turn,
}

/// A train in steady motion: its units as set for it, the state and how well it holds.
#[derive(Clone, Debug)]
pub struct Steady {
    pub about: About,
    /// The units: the leader steered as the motion has it and governed to the speed.
    pub units: Vec<UnitModel>,
    /// The train's state, every unit's in turn (Krylov angles, as a run takes it).
    pub y: Vec<f64>,
    /// The states the linearised equations keep: those some rate reads (the others'
    /// columns are zero), in a turn less the leader's heading (the others' relative to
    /// it), in heading-outermost angles (`turn.rs`).
    pub read: Vec<usize>,
    /// In a turn, the yaw rate Ω every unit turns at [rad/s] (zero straight).
    pub yaw_rate: f64,
    /// The largest rate among `read` at `y` and Newton's iterations to it.
    pub residual: f64,
    pub iterations: usize,
}

/// The units as the steady straight run at `speed` takes them: the leader's steering
/// constant at zero and its governor set to `speed`.
pub fn straight_units(units: &[UnitModel], speed: f64) -> Vec<UnitModel> {
    let mut units = units.to_vec();
    if let Some(s) = units[0].steering_mut() {
        *s = Steering::Constant { angle: 0.0 };
    }
    governed(&mut units, speed);
    units
}

/// The leader's governor set to `speed`.
pub(super) fn governed(units: &mut [UnitModel], speed: f64) {
    match &mut units[0] {
        UnitModel::Tractor(t) => t.drive.set_speed = speed,
        UnitModel::Articulated(t) => t.drive.set_speed = speed,
        UnitModel::Trailer(_) => {}
    }
}

/// The steady straight run of `units` at `speed` [m/s] under `forces` in `world`, from the
/// equilibrium start at that speed. The heading of the leader is held (turning the whole
/// train is a symmetry: the Jacobian is singular along it), so Newton's step is the least
/// squares one; the residual is that of every read rate.
pub fn straight(
    units: &[UnitModel],
    forces: ForceSwitches,
    world: &World,
    speed: f64,
) -> Result<Steady, DynamicsError> {
    if !world.ground.is_flat() {
        return Err(DynamicsError::Modes(
            "the steady straight run needs level ground (a plane tilts the run, a grid or \
             rough ground has no steady state)"
                .into(),
        ));
    }
    let units = straight_units(units, speed);
    let start = Start {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
        speed,
        equilibrium: true,
    };
    let mut y: Vec<f64> = start_states_in(&units, &start, &forces, world)?
        .into_iter()
        .flatten()
        .collect();
    let mut eq = Tangent::new(&units, forces, world)?;
    let all: Vec<usize> = (0..eq.len()).collect();
    let jac = eq.jacobian(0.0, &y, &all)?;
    let read: Vec<usize> = all
        .iter()
        .copied()
        .filter(|&j| jac.column(j).iter().any(|&x| x != 0.0))
        .collect();
    let heading = units[0].heading_coord();
    let unknowns: Vec<usize> = read.iter().copied().filter(|&j| j != heading).collect();
    let rates = |eq: &mut Tangent, y: &[f64]| -> Result<DVector<f64>, DynamicsError> {
        let f = eq.rates(0.0, y)?;
        Ok(DVector::from_iterator(
            read.len(),
            read.iter().map(|&i| f[i]),
        ))
    };
    let mut f = rates(&mut eq, &y)?;
    let scale = f.amax().max(1.0);
    let mut iterations = 0;
    while f.amax() > TOLERANCE * scale {
        if iterations == MAX_ITERATIONS {
            return Err(DynamicsError::Modes(format!(
                "no steady straight run at {speed} m/s: after {MAX_ITERATIONS} Newton steps \
                 a rate is still {:.3e}",
                f.amax()
            )));
        }
        let j = eq.jacobian(0.0, &y, &unknowns)?;
        let rows = DMatrix::from_fn(read.len(), unknowns.len(), |a, b| j[(read[a], b)]);
        let step = rows
            .svd(true, true)
            .solve(&f, 1e-14)
            .map_err(|e| DynamicsError::Modes(format!("steady run: {e}")))?;
        for (k, &i) in unknowns.iter().enumerate() {
            y[i] -= step[k];
        }
        f = rates(&mut eq, &y)?;
        iterations += 1;
    }
    // A governor at its power or torque limit holds a lower speed than it is set to.
    let held = y[units[0].coords()];
    held_speed(&units, forces, held, speed, "straight run")?;
    Ok(Steady {
        about: About::Straight,
        yaw_rate: 0.0,
        units,
        y,
        read,
        residual: f.amax(),
        iterations,
    })
}

/// Whether the governor holds `speed` (it held `held`): one at its power or torque limit
/// holds a lower speed than it is set to.
pub(super) fn held_speed(
    units: &[UnitModel],
    forces: ForceSwitches,
    held: f64,
    speed: f64,
    what: &str,
) -> Result<(), DynamicsError> {
    let governed = forces.drive && units[0].drive().is_some();
    if governed && (held - speed).abs() > 1e-6 * speed.max(1.0) {
        return Err(DynamicsError::Modes(format!(
            "no steady {what} at {speed} m/s: the drive is at its limit and the train \
             holds {held:.4} m/s (a lighter load, draft off, or more power runs faster)"
        )));
    }
    Ok(())
}
