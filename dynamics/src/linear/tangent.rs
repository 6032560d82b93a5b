//! The train's right-hand side ẏ = f(t, y) over every unit's state, in one process, and
//! its exact Jacobian ∂f/∂y (docs/model.md §13): each column is one evaluation of the
//! same three passes in dual numbers, the state seeded along that column's coordinate.
//! No finite differences: the column is the derivative to roundoff.

use crate::chain::{check_chain, Link};
use crate::error::DynamicsError;
use crate::forces::ForceSwitches;
use crate::ground::World;
use crate::scalar::Outer;
use crate::unit::{HitchLoad, UnitModel};
use nalgebra::{DMatrix, Vector3};
use num_dual::Dual64;

/// A train's equations of motion, as values and as their Jacobian.
#[derive(Clone, Debug)]
pub struct Tangent {
    pub(super) values: Vec<Link>,
    pub(super) slopes: Vec<Link<Dual64>>,
    /// Where each unit's state starts in the train's state, and the total length.
    pub(super) offsets: Vec<usize>,
    len: usize,
}

impl Tangent {
    /// The equations of `units` (tractor first) under `forces` in `world`.
    pub fn new(
        units: &[UnitModel],
        forces: ForceSwitches,
        world: &World,
    ) -> Result<Self, DynamicsError> {
        check_chain(units)?;
        let values: Vec<Link> = (units.iter())
            .map(|u| Link::in_world(u.clone(), forces, world.clone()))
            .collect();
        let slopes = (units.iter())
            .map(|u| Link::of(u.clone(), forces, world.clone()))
            .collect();
        let mut offsets = Vec::with_capacity(units.len());
        let mut len = 0;
        for l in &values {
            offsets.push(len);
            len += l.layout().len();
        }
        Ok(Self {
            values,
            slopes,
            offsets,
            len,
        })
    }

    /// The length of the train's state: every unit's, tractor first.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the train has no state (never: a train has a tractor).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Where unit `i`'s state starts in the train's.
    pub fn offset(&self, i: usize) -> usize {
        self.offsets[i]
    }

    /// The units' links (their layouts, models and worlds).
    pub fn links(&self) -> &[Link] {
        &self.values
    }

    /// f(t, y) for the train's state `y`.
    pub fn rates(&mut self, t: f64, y: &[f64]) -> Result<Vec<f64>, DynamicsError> {
        let mut dy = vec![0.0; self.len];
        passes(&mut self.values, &self.offsets, t, y, &mut dy)?;
        Ok(dy)
    }

    /// The columns `columns` of ∂f/∂y at (t, y), exactly: one dual evaluation each.
    pub fn jacobian(
        &mut self,
        t: f64,
        y: &[f64],
        columns: &[usize],
    ) -> Result<DMatrix<f64>, DynamicsError> {
        let mut out = DMatrix::zeros(self.len, columns.len());
        let mut yd: Vec<Dual64> = y.iter().map(|&x| Dual64::from(x)).collect();
        let mut dy = vec![Dual64::from(0.0); self.len];
        for (c, &j) in columns.iter().enumerate() {
            yd[j].eps = 1.0;
            passes(&mut self.slopes, &self.offsets, t, &yd, &mut dy)?;
            yd[j].eps = 0.0;
            for (i, d) in dy.iter().enumerate() {
                out[(i, c)] = d.eps;
            }
        }
        Ok(out)
    }
}

/// The three passes of docs/model.md §6 along the chain, as the single-process train runs
/// them: forward from the tractor, backward from the last unit, solve from the tractor.
pub(super) fn passes<T: Outer>(
    links: &mut [Link<T>],
    offsets: &[usize],
    t: f64,
    y: &[T],
    dy: &mut [T],
) -> Result<(), DynamicsError> {
    let at = |i: usize, links: &[Link<T>]| offsets[i]..offsets[i] + links[i].layout().len();
    let mut front = None;
    for i in 0..links.len() {
        let r = at(i, links);
        front = links[i].forward(t, &y[r], front.as_ref())?;
    }
    let mut load: Option<HitchLoad<T>> = None;
    for i in (0..links.len()).rev() {
        load = links[i].backward(load.as_ref())?;
    }
    let mut a: Option<Vector3<T>> = None;
    for i in 0..links.len() {
        let r = at(i, links);
        a = Some(links[i].solve(a.as_ref(), &mut dy[r]));
    }
    Ok(())
}
