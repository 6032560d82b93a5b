//! One unit's share of the train's equations of motion, organised as the three passes
//! of docs/model.md §6 (the articulated-body recursion along the chain):
//!
//! 1. [`Link::forward`]: from the front hitch motion, evaluate the unit's kinematics and
//!    partial velocities (by dual numbers) and return the rear hitch motion;
//! 2. [`Link::backward`]: from the rear subtrain's load F_E = F0 − K a_E, eliminate
//!    the unit's own accelerations and return the load it and the subtrain put on the
//!    front hitch;
//! 3. [`Link::solve`]: from the front hitch acceleration, solve u̇ and return the rear
//!    hitch acceleration.
//!
//! The single-process train and a distributed node call exactly these functions, so
//! both produce the same numbers.
//!
//! Every channel's velocity V and momentum Π are affine in the *directions*
//! w = (u | v_D | 1): their dual parts give ∂/∂u, ∂/∂v_D and, in the last direction,
//! the velocity-product term. Accelerations are then Π̇ = P w with w = (u̇ | a_D | 1).
//!
//! In slip contact each wheel's spin Ω_i is a speed too, held in the dual evaluation:
//! it moves the wheel's angular velocity alone, by Ω_i a_i, whose momentum is I_w Ω_i a_i.
//! Its row, I_w Ω̇_i + b_i · ẇ + ρ_i = 0 with b_i = Pᵀ a_i and ρ_i = a_i · (Π̇_b − Φ), is
//! eliminated first: the others lose b_i b_iᵀ / I_w and b_i ρ_i / I_w (docs/model.md §12).
//!
//! The passes are generic over the [`Outer`] scalar: `Link<f64>` runs, `Link<Dual64>`
//! carries one directional derivative of the whole evaluation, the train's Jacobian
//! column by column, exactly (docs/model.md §13).

use crate::error::DynamicsError;
use crate::forces::{self, Applied, Context, ForceSwitches};
use crate::forces::{PowerChannel, Powers};
use crate::ground::{self, Contact, World};
use crate::krylov;
use crate::sample::{TractionSample, TyreSample, UnitSample, WheelSample};
use crate::scalar::{gemm, gemm_tn, Outer, Scalar};
use crate::solve::Layout;
use crate::tyre::{travel_reduction, SPIN_OUT};
use crate::unit::{
    channels, HitchLoad, HitchMotion, Motion, MotionInput, Unit, UnitModel, Wheel, DIRECTIONS,
    MAX_COORDS,
};
use contacts::find_contacts;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

type Dirs<T, const N: usize> = SVector<T, N>;
type Jac<T, const N: usize> = SMatrix<T, 3, N>;
type Square<T, const N: usize> = SMatrix<T, N, N>;

/// Dual directions of a rolling unit (a trailer's 2 + 3 + 1): its evaluation is as fast
/// as before slip contact, which needs up to [`DIRECTIONS`].
const ROLLING_DIRECTIONS: usize = 6;

/// A unit with its force laws and the working storage of one evaluation, in the scalar
/// `T` (`f64` to run, a dual number to differentiate).
#[derive(Clone, Debug)]
pub struct Link<T: Outer = f64> {
    parts: Parts,
    ev: Ev<T>,
}

/// The unit and what it runs in: what an evaluation reads beside its own storage.
#[derive(Clone, Debug)]
struct Parts {
    unit: UnitModel,
    forces: ForceSwitches,
    world: World,
    layout: Layout,
}

/// The evaluation's storage, its dual numbers as wide as the unit needs: a rolling unit
/// takes [`ROLLING_DIRECTIONS`], one in slip contact [`DIRECTIONS`].
#[derive(Clone, Debug)]
enum Ev<T: Outer> {
    Rolling(Box<Evaluation<T, ROLLING_DIRECTIONS>>),
    Slipping(Box<Evaluation<T, DIRECTIONS>>),
}

/// Calls `$e` with `$ev` the evaluation, whichever its width.
macro_rules! each {
    ($ev:expr, $v:ident => $e:expr) => {
        match $ev {
            Ev::Rolling($v) => $e,
            Ev::Slipping($v) => $e,
        }
    };
}

/// Everything computed at one state, kept between the passes (N dual directions).
#[derive(Clone, Debug)]
struct Evaluation<T: Outer, const N: usize> {
    t: T,
    motion: Option<Motion<T>>,
    /// Direction values at this state: (u | v_D | 0).
    w: Dirs<T, N>,
    /// Per channel: velocity, momentum, u-free velocity.
    v: Vec<Vector3<T>>,
    p: Vec<Vector3<T>>,
    v_free: Vec<Vector3<T>>,
    /// Per channel: ∂V/∂w and ∂Π/∂w (the last column of ∂Π/∂w is the velocity-product term).
    jv: Vec<Jac<T, N>>,
    jp: Vec<Jac<T, N>>,
    /// Rear hitch: a_E = E w with w = (u̇ | a_D | 1).
    e: Jac<T, N>,
    qdot: Vec<T>,
    /// Applied forces Φ per channel, tyre loads, drive and powers.
    applied: Applied<T>,
    /// Each wheel's contact with the ground (empty on flat ground).
    contacts: Vec<Contact>,
    /// After the backward pass: u̇ = x_f − x_c a_D (padded to N) and the front load.
    x_f: Dirs<T, N>,
    x_c: SMatrix<T, N, 3>,
    front_load: Option<HitchLoad<T>>,
    /// The rear subtrain's load folded in by the backward pass.
    rear_load: Option<HitchLoad<T>>,
    /// In slip contact, each wheel's spin row: b_i over the directions, and ρ_i.
    spin_rows: Vec<(Dirs<T, N>, T)>,
    /// After the solve.
    udot: Dirs<T, N>,
    hitch_force: Option<Vector3<T>>,
}

impl Link {
    /// A unit on flat ground under vertical gravity.
    pub fn new(unit: UnitModel, forces: ForceSwitches) -> Self {
        Self::in_world(unit, forces, World::default())
    }

    /// A unit in `world`: on its ground, under its gravity.
    pub fn in_world(unit: UnitModel, forces: ForceSwitches, world: World) -> Self {
        Self::of(unit, forces, world)
    }

    /// Each tyre in slip contact at the last evaluation (empty when the unit rolls).
    pub(crate) fn tyres(&self) -> &[crate::forces::TyreContact] {
        each!(&self.ev, ev => &ev.applied.tyres)
    }

    /// Observables at the last evaluated state `y` (after [`Link::solve`]).
    pub fn observe(&self, y: &[f64]) -> UnitSample {
        each!(&self.ev, ev => ev.observe(&self.parts, y))
    }
}

impl<T: Outer> Link<T> {
    /// A unit in `world`, evaluated in the scalar `T`.
    pub(crate) fn of(unit: UnitModel, forces: ForceSwitches, world: World) -> Self {
        let layout = Layout::of(&unit);
        let ev = if layout.slip {
            Ev::Slipping(Box::new(Evaluation::new(&unit, &layout, &world)))
        } else {
            Ev::Rolling(Box::new(Evaluation::new(&unit, &layout, &world)))
        };
        Self {
            parts: Parts {
                unit,
                forces,
                world,
                layout,
            },
            ev,
        }
    }

    /// The ground and gravity this unit runs in.
    pub fn world(&self) -> &World {
        &self.parts.world
    }

    /// Moves the unit into `world` (before its first evaluation).
    pub(crate) fn set_world(&mut self, world: World) {
        *self = Self::of(self.parts.unit.clone(), self.parts.forces, world);
    }

    pub fn unit(&self) -> &UnitModel {
        &self.parts.unit
    }

    /// The unit, to set a live steering value between evaluations.
    pub(crate) fn unit_mut(&mut self) -> &mut UnitModel {
        &mut self.parts.unit
    }

    pub fn forces(&self) -> &ForceSwitches {
        &self.parts.forces
    }

    pub fn layout(&self) -> &Layout {
        &self.parts.layout
    }

    /// Pass 1 at time `t` and unit state `y`: kinematics, partial velocities, applied
    /// forces. Returns the motion of the rear hitch for the unit behind.
    pub fn forward(
        &mut self,
        t: f64,
        y: &[T],
        front: Option<&HitchMotion<T>>,
    ) -> Result<Option<HitchMotion<T>>, DynamicsError> {
        each!(&mut self.ev, ev => ev.forward(&self.parts, t, y, front))
    }

    /// Pass 2: fold the rear subtrain's load (none for the last unit) into this unit and
    /// eliminate its accelerations. Returns the load on the front hitch (none for the
    /// tractor): F0_D = ĥ − Ĉᵀ M̂⁻¹ f̂, K_D = D̂ − Ĉᵀ M̂⁻¹ Ĉ.
    pub fn backward(
        &mut self,
        rear: Option<&HitchLoad<T>>,
    ) -> Result<Option<HitchLoad<T>>, DynamicsError> {
        each!(&mut self.ev, ev => ev.backward(&self.parts, rear))
    }

    /// Pass 3: with the front hitch acceleration (none for the tractor) solve u̇, write
    /// the unit's state rates into `dy`, and return the rear hitch acceleration.
    pub fn solve(&mut self, a_front: Option<&Vector3<T>>, dy: &mut [T]) -> Vector3<T> {
        each!(&mut self.ev, ev => ev.solve(&self.parts, a_front, dy))
    }
}

impl Parts {
    /// Index of the first front-hitch direction, and of the velocity-product direction.
    fn directions(&self) -> (usize, usize) {
        let nu = self.layout.speeds;
        (nu, nu + if self.unit.is_leader() { 0 } else { 3 })
    }
}

impl<T: Outer, const N: usize> Evaluation<T, N> {
    /// Storage for `unit`'s evaluations in `world`.
    fn new(unit: &UnitModel, layout: &Layout, world: &World) -> Self {
        let nch = layout.channels;
        let nw = unit.chassis().wheels.len();
        let z = Vector3::zeros();
        Evaluation {
            t: T::zero(),
            motion: None,
            w: Dirs::zeros(),
            v: vec![z; nch],
            p: vec![z; nch],
            v_free: vec![z; nch],
            jv: vec![Jac::zeros(); nch],
            jp: vec![Jac::zeros(); nch],
            e: Jac::zeros(),
            qdot: vec![T::zero(); unit.coords()],
            applied: Applied::new(nch, nw, layout.slip),
            contacts: Vec::with_capacity(if world.ground.is_flat() { 0 } else { nw }),
            x_f: Dirs::zeros(),
            x_c: SMatrix::zeros(),
            front_load: None,
            rear_load: None,
            spin_rows: vec![(Dirs::zeros(), T::zero()); if layout.slip { nw } else { 0 }],
            udot: Dirs::zeros(),
            hitch_force: None,
        }
    }

    /// [`Link::forward`].
    fn forward(
        &mut self,
        p: &Parts,
        t: f64,
        y: &[T],
        front: Option<&HitchMotion<T>>,
    ) -> Result<Option<HitchMotion<T>>, DynamicsError> {
        let l = &p.layout;
        let (q, u) = (&y[l.q()], &y[l.u()]);
        let spins = l.slip.then(|| &y[l.rates()]);
        if front.is_some() == p.unit.is_leader() {
            return Err(DynamicsError::Chain(
                "a tractor takes no front hitch and a trailer needs one".into(),
            ));
        }
        if !y.iter().all(|x| x.re().is_finite()) {
            return Err(DynamicsError::NonFinite { t });
        }
        let angles = p.unit.angles(q).map(|x| x.re());
        if !krylov::is_regular(&angles) {
            return Err(DynamicsError::Singular { t, alpha: angles.x });
        }
        let (d_front, d_b) = p.directions();
        let ev = &mut *self;
        ev.t = T::c(t);
        ev.w = Dirs::zeros();
        for (k, &x) in u.iter().enumerate() {
            ev.w[k] = x;
        }
        if let Some(f) = front {
            for i in 0..3 {
                ev.w[d_front + i] = f.velocity[i];
            }
        }
        let ground = &p.world.ground;
        let input = |ground, contacts| MotionInput {
            t: T::c(t),
            q,
            u,
            front: front.copied(),
            ground,
            contacts,
            spins,
        };
        let first = if ground.is_flat() {
            ground
        } else {
            &ground::FLAT
        };
        let mut motion = p.unit.motion(&input(first, None::<&[Contact]>));
        // Off flat ground: every wheel's contact, where the ground covers it, found once
        // at the centres (which the ground does not move: a flat evaluation gives them),
        // then the kinematics at this state expands around them.
        ev.contacts.clear();
        if !ground.is_flat() {
            find_contacts(&p.unit, ground, &motion, t, &mut ev.contacts)?;
            motion = p.unit.motion(&input(ground, Some(&ev.contacts[..])));
        }
        // The rolling rate v / d and the drive's lever need every wheel centre above ground.
        let mut wheels = p.unit.chassis().wheels.iter().zip(&motion.wheels);
        if let Some((w, wm)) = wheels.find(|(_, wm)| !Wheel::centre_above_ground(wm.clearance.re()))
        {
            return Err(DynamicsError::Grounded {
                t,
                wheel: w.name.clone(),
                height: wm.clearance.re(),
            });
        }
        ev.qdot.copy_from_slice(&motion.qdot);

        // Partial velocities in one evaluation with a vector of dual parts: one
        // direction per independent speed, one per component of the front hitch
        // velocity, and one along (q̇, 1, v_D) with u and v_D held fixed, whose dual part
        // is the velocity-product term.
        let seed = T::seed::<N>;
        let one = T::one();
        let mut qd = [seed(T::zero(), &[]); MAX_COORDS];
        for (k, (&x, &d)) in q.iter().zip(&motion.qdot).enumerate() {
            qd[k] = seed(x, &[(d_b, d)]);
        }
        let mut ud = [seed(T::zero(), &[]); N];
        for (k, &x) in u.iter().enumerate() {
            ud[k] = seed(x, &[(k, one)]);
        }
        let (qd, ud) = (&qd[..q.len()], &ud[..u.len()]);
        // The spins: speeds without a direction of their own (see the module's comment).
        let spins_d: Option<Vec<T::Dirs<N>>> =
            spins.map(|s| s.iter().map(|&x| T::held(x)).collect());
        let front_d = front.map(|f| HitchMotion {
            position: Vector3::from_fn(|i, _| seed(f.position[i], &[(d_b, f.velocity[i])])),
            velocity: Vector3::from_fn(|i, _| seed(f.velocity[i], &[(d_front + i, one)])),
        });
        let m = p.unit.motion(&MotionInput {
            t: seed(T::c(t), &[(d_b, one)]),
            q: qd,
            u: ud,
            front: front_d,
            ground,
            contacts: (!ground.is_flat()).then_some(&ev.contacts[..]),
            spins: spins_d.as_deref(),
        });
        let rows = |v: &Vector3<T::Dirs<N>>| {
            Jac::<T, N>::from_rows(&[
                T::slopes(&v[0]).transpose(),
                T::slopes(&v[1]).transpose(),
                T::slopes(&v[2]).transpose(),
            ])
        };
        channels::for_each(&p.unit, &m, |c, v, p| {
            ev.v[c] = v.map(|x| T::value(&x));
            ev.p[c] = p.map(|x| T::value(&x));
            ev.jv[c] = rows(v);
            ev.jp[c] = rows(p);
        });
        let mut wv = ev.w;
        wv[d_b] = T::zero();
        for c in 0..ev.v.len() {
            ev.v_free[c] = ev.v[c] - gemm(&ev.jv[c], &wv);
        }
        // A wheel's spin is a speed in slip contact: no part of the free velocity.
        for (i, &spin) in spins.unwrap_or_default().iter().enumerate() {
            ev.v_free[channels::wheel_spin(i)] -= motion.wheels[i].axle * spin;
        }
        ev.e = m
            .rear_hitch
            .as_ref()
            .map_or(Jac::zeros(), |r| rows(&r.velocity));

        self.apply_forces(p, y, &motion);
        // A wheel in the air spins as the drive turns it: only one on the ground slips.
        let (tyres, loads) = (&self.applied.tyres, &self.applied.loads);
        if let Some((w, k)) = (tyres.iter().enumerate())
            .find(|&(w, k)| k.slip.kappa.re().abs() > SPIN_OUT && loads[w].0.re() > 0.0)
        {
            return Err(DynamicsError::SpinOut {
                t,
                wheel: p.unit.chassis().wheels[w].name.clone(),
                kappa: k.slip.kappa.re(),
                limit: SPIN_OUT,
            });
        }
        let rear = motion.rear_hitch;
        self.motion = Some(motion);
        Ok(rear)
    }

    /// Applied forces Φ per channel, tyre loads, drive, and the powers (docs/model.md §4).
    fn apply_forces(&mut self, p: &Parts, y: &[T], m: &Motion<T>) {
        let cx = Context {
            unit: &p.unit,
            motion: m,
            speed: y[p.layout.u().start],
            integral: p.layout.governor().map(|g| y[g]),
            switches: &p.forces,
            world: &p.world,
            contacts: &self.contacts,
            relaxed: &y[p.layout.relaxed()],
        };
        forces::apply(&cx, &mut self.applied);
    }

    /// [`Link::backward`].
    fn backward(
        &mut self,
        p: &Parts,
        rear: Option<&HitchLoad<T>>,
    ) -> Result<Option<HitchLoad<T>>, DynamicsError> {
        let (nu, d_b) = (p.layout.speeds, p.directions().1);
        let ev = &mut *self;
        ev.rear_load = rear.copied();
        // Kane's rows over all directions: G ẇ + r with G = Σ ∂Vᵀ ∂Π, r = Σ ∂Vᵀ (Π̇_b − Φ);
        // the u rows read M u̇ + C a_D + g = E_uᵀ F_E, the v_D rows give the front force.
        let mut g = Square::<T, N>::zeros();
        let mut r = Dirs::<T, N>::zeros();
        let n = d_b; // directions in use before the velocity-product one
        for c in 0..ev.v.len() {
            let (jv, jp) = (&ev.jv[c], &ev.jp[c]);
            let rb = jp.column(d_b) - ev.applied.phi[c];
            for a in 0..n {
                for b in 0..n {
                    g[(a, b)] +=
                        jv[(0, a)] * jp[(0, b)] + jv[(1, a)] * jp[(1, b)] + jv[(2, a)] * jp[(2, b)];
                }
                r[a] += jv[(0, a)] * rb[0] + jv[(1, a)] * rb[1] + jv[(2, a)] * rb[2];
            }
        }
        // Each wheel's spin row eliminated (slip contact): b = Pᵀ a over the directions.
        if let Some(m) = ev.motion.as_ref().filter(|_| p.layout.slip) {
            let wheels = p.unit.chassis().wheels.iter().zip(&m.wheels);
            for (i, (wheel, wm)) in wheels.enumerate() {
                let c = channels::wheel_spin(i);
                let jp = &ev.jp[c];
                let mut b = Dirs::<T, N>::zeros();
                for k in 0..n {
                    b[k] = wm.axle.dot(&jp.column(k));
                }
                let rho = wm.axle.dot(&(jp.column(d_b) - ev.applied.phi[c]));
                let inertia = T::c(wheel.axial_inertia);
                for x in 0..n {
                    for z in 0..n {
                        g[(x, z)] -= b[x] * b[z] / inertia;
                    }
                    r[x] -= b[x] * rho / inertia;
                }
                ev.spin_rows[i] = (b, rho);
            }
        }
        if let Some(load) = rear {
            // F_E = F0 − K (E_u u̇ + E_D a_D + e_b).
            g += gemm(&gemm_tn(&ev.e, &load.k), &ev.e);
            let e_b: Vector3<T> = ev.e.column(d_b).into_owned();
            r -= gemm_tn(&ev.e, &(load.f0 - gemm(&load.k, &e_b)));
        }
        // Pad M̂ with the identity beyond the unit's speeds: the solution is zero there.
        let mut m = Square::<T, N>::identity();
        let mut rhs = SMatrix::<T, N, 4>::zeros();
        for i in 0..nu {
            for j in 0..nu {
                m[(i, j)] = T::c(0.5) * (g[(i, j)] + g[(j, i)]);
            }
            rhs[(i, 0)] = -r[i];
            if !p.unit.is_leader() {
                for j in 0..3 {
                    rhs[(i, 1 + j)] = g[(i, nu + j)];
                }
            }
        }
        let chol = m
            .cholesky()
            .ok_or(DynamicsError::MassMatrix { t: ev.t.re() })?;
        let x = chol.solve(&rhs);
        ev.x_f = x.column(0).into_owned();
        ev.x_c = x.fixed_columns::<3>(1).into_owned();
        ev.front_load = if p.unit.is_leader() {
            None
        } else {
            let c_hat: SMatrix<T, N, 3> = rhs.fixed_columns::<3>(1).into_owned();
            let d_hat: Matrix3<T> = g.fixed_view::<3, 3>(nu, nu).into_owned();
            let h_hat: Vector3<T> = -r.fixed_rows::<3>(nu);
            let k = d_hat - gemm_tn(&c_hat, &ev.x_c);
            Some(HitchLoad {
                f0: h_hat - gemm_tn(&c_hat, &ev.x_f),
                k: (k + k.transpose()) * T::c(0.5),
            })
        };
        Ok(ev.front_load)
    }

    /// [`Link::solve`].
    fn solve(&mut self, p: &Parts, a_front: Option<&Vector3<T>>, dy: &mut [T]) -> Vector3<T> {
        let (d_front, d_b) = p.directions();
        let nu = p.layout.speeds;
        let ev = &mut *self;
        let a_d = a_front.copied().unwrap_or_else(Vector3::zeros);
        ev.udot = ev.x_f - gemm(&ev.x_c, &a_d);
        ev.hitch_force = ev.front_load.map(|l| l.force(&a_d));
        // Accelerations along the directions: w = (u̇ | a_D | 1).
        let mut w = Dirs::<T, N>::zeros();
        for k in 0..nu {
            w[k] = ev.udot[k];
        }
        if a_front.is_some() {
            for i in 0..3 {
                w[d_front + i] = a_d[i];
            }
        }
        w[d_b] = T::one();
        let a_rear = gemm(&ev.e, &w);
        let m = ev.motion.as_ref().expect("solve follows forward");
        let chassis = p.unit.chassis();
        // In slip contact, each wheel's spin acceleration from its row: b_i has no part
        // along the velocity-product direction.
        let spin_accel = |i: usize| {
            let (b, rho) = &ev.spin_rows[i];
            -(b.dot(&w) + *rho) / T::c(chassis.wheels[i].axial_inertia)
        };
        // Power through the steering constraint: Σ V_free · (Π̇ − Φ) (docs/model.md §5).
        // Summed as f64's `sum` does, from −0.
        let mut steering = (0..ev.v.len())
            .map(|c| ev.v_free[c].dot(&(gemm(&ev.jp[c], &w) - ev.applied.phi[c])))
            .fold(T::c(-0.0), |s, x| s + x);
        // A spin's acceleration moves its wheel's momentum by I_w Ω̇ a as well.
        for i in 0..ev.spin_rows.len() {
            let p = m.wheels[i].axle * (T::c(chassis.wheels[i].axial_inertia) * spin_accel(i));
            steering += ev.v_free[channels::wheel_spin(i)].dot(&p);
        }
        // Where the steering input moves the rear hitch itself (an articulated tractor),
        // the subtrain's force there works on that free part too: − v_E,free · F_E.
        if let (true, Some(load), Some(r)) = (
            p.unit.steers_rear_hitch(),
            ev.rear_load,
            m.rear_hitch.as_ref(),
        ) {
            let mut wv = ev.w;
            wv[d_b] = T::zero();
            steering -= (r.velocity - gemm(&ev.e, &wv)).dot(&load.force(&a_rear));
        }
        ev.applied.powers[PowerChannel::Steering] = steering;

        let l = &p.layout;
        dy[l.q()].copy_from_slice(&ev.qdot);
        dy[l.u()].copy_from_slice(&ev.udot.as_slice()[..nu]);
        if let Some(g) = l.governor() {
            dy[g] = ev.applied.governor_rate;
        }
        for (d, w) in dy[l.spin()].iter_mut().zip(&m.wheels) {
            *d = w.spin;
        }
        let work = l.work();
        dy[work.clone()].copy_from_slice(&ev.applied.powers.to_array()[..work.len()]);
        let rates = l.rates();
        for (i, d) in dy[rates].iter_mut().enumerate() {
            *d = spin_accel(i);
        }
        let relaxed = l.relaxed().start;
        for (i, k) in ev.applied.tyres.iter().enumerate() {
            dy[relaxed + 2 * i] = k.rates[0];
            dy[relaxed + 2 * i + 1] = k.rates[1];
        }
        a_rear
    }
}

mod contacts;
mod observe;
#[cfg(test)]
mod tests;
