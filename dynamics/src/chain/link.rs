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

use crate::error::DynamicsError;
use crate::forces::{self, Applied, Context, ForceSwitches};
use crate::forces::{PowerChannel, Powers};
use crate::ground::{self, Contact, World};
use crate::krylov;
use crate::sample::{UnitSample, WheelSample};
use crate::scalar::{gemm, gemm_tn};
use crate::solve::Layout;
use crate::unit::{
    channels, HitchLoad, HitchMotion, Motion, MotionInput, Unit, UnitModel, Wheel, DIRECTIONS,
    MAX_COORDS,
};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use num_dual::{Derivative, DualSVec64};

type Dual = DualSVec64<DIRECTIONS>;
type Dirs = SVector<f64, DIRECTIONS>;
type Jac = SMatrix<f64, 3, DIRECTIONS>;
type Square = SMatrix<f64, DIRECTIONS, DIRECTIONS>;

/// A unit with its force laws and the working storage of one evaluation.
#[derive(Clone, Debug)]
pub struct Link {
    unit: UnitModel,
    forces: ForceSwitches,
    world: World,
    layout: Layout,
    ev: Evaluation,
}

/// Everything computed at one state, kept between the passes.
#[derive(Clone, Debug)]
struct Evaluation {
    t: f64,
    motion: Option<Motion<f64>>,
    /// Direction values at this state: (u | v_D | 0).
    w: Dirs,
    /// Per channel: velocity, momentum, u-free velocity.
    v: Vec<Vector3<f64>>,
    p: Vec<Vector3<f64>>,
    v_free: Vec<Vector3<f64>>,
    /// Per channel: ∂V/∂w and ∂Π/∂w (the last column of ∂Π/∂w is the velocity-product term).
    jv: Vec<Jac>,
    jp: Vec<Jac>,
    /// Rear hitch: a_E = E w with w = (u̇ | a_D | 1).
    e: Jac,
    qdot: Vec<f64>,
    /// Applied forces Φ per channel, tyre loads, drive and powers.
    applied: Applied,
    /// Each wheel's contact with the ground (empty on flat ground).
    contacts: Vec<Contact>,
    /// After the backward pass: u̇ = x_f − x_c a_D (padded to DIRECTIONS) and the front load.
    x_f: Dirs,
    x_c: SMatrix<f64, DIRECTIONS, 3>,
    front_load: Option<HitchLoad>,
    /// The rear subtrain's load folded in by the backward pass.
    rear_load: Option<HitchLoad>,
    /// After the solve.
    udot: Dirs,
    hitch_force: Option<Vector3<f64>>,
}

impl Link {
    /// A unit on flat ground under vertical gravity.
    pub fn new(unit: UnitModel, forces: ForceSwitches) -> Self {
        Self::in_world(unit, forces, World::default())
    }

    /// A unit in `world`: on its ground, under its gravity.
    pub fn in_world(unit: UnitModel, forces: ForceSwitches, world: World) -> Self {
        let layout = Layout::of(&unit);
        let nch = layout.channels;
        let nw = unit.chassis().wheels.len();
        let z = Vector3::zeros();
        let ev = Evaluation {
            t: 0.0,
            motion: None,
            w: Dirs::zeros(),
            v: vec![z; nch],
            p: vec![z; nch],
            v_free: vec![z; nch],
            jv: vec![Jac::zeros(); nch],
            jp: vec![Jac::zeros(); nch],
            e: Jac::zeros(),
            qdot: vec![0.0; unit.coords()],
            applied: Applied::new(nch, nw),
            contacts: Vec::with_capacity(if world.ground.is_flat() { 0 } else { nw }),
            x_f: Dirs::zeros(),
            x_c: SMatrix::zeros(),
            front_load: None,
            rear_load: None,
            udot: Dirs::zeros(),
            hitch_force: None,
        };
        Self {
            unit,
            forces,
            world,
            layout,
            ev,
        }
    }

    /// The ground and gravity this unit runs in.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Moves the unit into `world` (before its first evaluation).
    pub(crate) fn set_world(&mut self, world: World) {
        *self = Self::in_world(self.unit.clone(), self.forces, world);
    }

    pub fn unit(&self) -> &UnitModel {
        &self.unit
    }

    /// The unit, to set a live steering value between evaluations.
    pub(crate) fn unit_mut(&mut self) -> &mut UnitModel {
        &mut self.unit
    }

    pub fn forces(&self) -> &ForceSwitches {
        &self.forces
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Index of the first front-hitch direction, and of the velocity-product direction.
    fn directions(&self) -> (usize, usize) {
        let nu = self.layout.speeds;
        (nu, nu + if self.unit.is_leader() { 0 } else { 3 })
    }

    /// Pass 1 at time `t` and unit state `y`: kinematics, partial velocities, applied
    /// forces. Returns the motion of the rear hitch for the unit behind.
    pub fn forward(
        &mut self,
        t: f64,
        y: &[f64],
        front: Option<&HitchMotion>,
    ) -> Result<Option<HitchMotion>, DynamicsError> {
        let l = &self.layout;
        let (q, u) = (&y[l.q()], &y[l.u()]);
        if front.is_some() == self.unit.is_leader() {
            return Err(DynamicsError::Chain(
                "a tractor takes no front hitch and a trailer needs one".into(),
            ));
        }
        if !y.iter().all(|x| x.is_finite()) {
            return Err(DynamicsError::NonFinite { t });
        }
        let angles = self.unit.angles(q);
        if !krylov::is_regular(&angles) {
            return Err(DynamicsError::Singular { t, alpha: angles.x });
        }
        let (d_front, d_b) = self.directions();
        let ev = &mut self.ev;
        ev.t = t;
        ev.w = Dirs::zeros();
        for (k, &x) in u.iter().enumerate() {
            ev.w[k] = x;
        }
        if let Some(f) = front {
            for i in 0..3 {
                ev.w[d_front + i] = f.velocity[i];
            }
        }
        let ground = &self.world.ground;
        let input = |ground, contacts| MotionInput {
            t,
            q,
            u,
            front: front.copied(),
            ground,
            contacts,
        };
        let first = if ground.is_flat() {
            ground
        } else {
            &ground::FLAT
        };
        let mut motion = self.unit.motion(&input(first, None::<&[Contact]>));
        // Off flat ground: every wheel's contact, where the ground covers it, found once
        // at the centres (which the ground does not move: a flat evaluation gives them),
        // then the kinematics at this state expands around them.
        ev.contacts.clear();
        if !ground.is_flat() {
            find_contacts(&self.unit, ground, &motion, t, &mut ev.contacts)?;
            motion = self.unit.motion(&input(ground, Some(&ev.contacts[..])));
        }
        // The rolling rate v / d and the drive's lever need every wheel centre above ground.
        let mut wheels = self.unit.chassis().wheels.iter().zip(&motion.wheels);
        if let Some((w, wm)) = wheels.find(|(_, wm)| !Wheel::centre_above_ground(wm.clearance)) {
            return Err(DynamicsError::Grounded {
                t,
                wheel: w.name.clone(),
                height: wm.clearance,
            });
        }
        ev.qdot.copy_from_slice(&motion.qdot);

        // Partial velocities in one evaluation with a vector of dual parts: one
        // direction per independent speed, one per component of the front hitch
        // velocity, and one along (q̇, 1, v_D) with u and v_D held fixed, whose dual part
        // is the velocity-product term.
        let seed = |re: f64, dirs: &[(usize, f64)]| {
            let mut e = Dirs::zeros();
            for &(k, v) in dirs {
                e[k] = v;
            }
            Dual::new(re, Derivative::some(e))
        };
        let mut qd = [Dual::from_re(0.0); MAX_COORDS];
        for (k, (&x, &d)) in q.iter().zip(&motion.qdot).enumerate() {
            qd[k] = seed(x, &[(d_b, d)]);
        }
        let mut ud = [Dual::from_re(0.0); DIRECTIONS];
        for (k, &x) in u.iter().enumerate() {
            ud[k] = seed(x, &[(k, 1.0)]);
        }
        let (qd, ud) = (&qd[..q.len()], &ud[..u.len()]);
        let front_d = front.map(|f| HitchMotion {
            position: Vector3::from_fn(|i, _| seed(f.position[i], &[(d_b, f.velocity[i])])),
            velocity: Vector3::from_fn(|i, _| seed(f.velocity[i], &[(d_front + i, 1.0)])),
        });
        let m = self.unit.motion(&MotionInput {
            t: seed(t, &[(d_b, 1.0)]),
            q: qd,
            u: ud,
            front: front_d,
            ground,
            contacts: (!ground.is_flat()).then_some(&ev.contacts[..]),
        });
        let eps = |x: &Dual| x.eps.0.unwrap_or_else(Dirs::zeros);
        let rows = |v: &Vector3<Dual>| {
            Jac::from_rows(&[
                eps(&v[0]).transpose(),
                eps(&v[1]).transpose(),
                eps(&v[2]).transpose(),
            ])
        };
        channels::for_each(&self.unit, &m, |c, v, p| {
            ev.v[c] = v.map(|x| x.re);
            ev.p[c] = p.map(|x| x.re);
            ev.jv[c] = rows(v);
            ev.jp[c] = rows(p);
        });
        let mut wv = ev.w;
        wv[d_b] = 0.0;
        for c in 0..ev.v.len() {
            ev.v_free[c] = ev.v[c] - gemm(&ev.jv[c], &wv);
        }
        ev.e = m
            .rear_hitch
            .as_ref()
            .map_or(Jac::zeros(), |r| rows(&r.velocity));

        self.apply_forces(y, &motion);
        let rear = motion.rear_hitch;
        self.ev.motion = Some(motion);
        Ok(rear)
    }

    /// Applied forces Φ per channel, tyre loads, drive, and the powers (docs/model.md §4).
    fn apply_forces(&mut self, y: &[f64], m: &Motion<f64>) {
        let cx = Context {
            unit: &self.unit,
            motion: m,
            speed: y[self.layout.u().start],
            integral: self.layout.governor().map(|g| y[g]),
            switches: &self.forces,
            world: &self.world,
            contacts: &self.ev.contacts,
        };
        forces::apply(&cx, &mut self.ev.applied);
    }

    /// Pass 2: fold the rear subtrain's load (none for the last unit) into this unit and
    /// eliminate its accelerations. Returns the load on the front hitch (none for the
    /// tractor): F0_D = ĥ − Ĉᵀ M̂⁻¹ f̂, K_D = D̂ − Ĉᵀ M̂⁻¹ Ĉ.
    pub fn backward(
        &mut self,
        rear: Option<&HitchLoad>,
    ) -> Result<Option<HitchLoad>, DynamicsError> {
        let (nu, d_b) = (self.layout.speeds, self.directions().1);
        let ev = &mut self.ev;
        ev.rear_load = rear.copied();
        // Kane's rows over all directions: G ẇ + r with G = Σ ∂Vᵀ ∂Π, r = Σ ∂Vᵀ (Π̇_b − Φ);
        // the u rows read M u̇ + C a_D + g = E_uᵀ F_E, the v_D rows give the front force.
        let mut g = Square::zeros();
        let mut r = Dirs::zeros();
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
        if let Some(load) = rear {
            // F_E = F0 − K (E_u u̇ + E_D a_D + e_b).
            g += gemm(&gemm_tn(&ev.e, &load.k), &ev.e);
            let e_b: Vector3<f64> = ev.e.column(d_b).into_owned();
            r -= gemm_tn(&ev.e, &(load.f0 - gemm(&load.k, &e_b)));
        }
        // Pad M̂ with the identity beyond the unit's speeds: the solution is zero there.
        let mut m = Square::identity();
        let mut rhs = SMatrix::<f64, DIRECTIONS, 4>::zeros();
        for i in 0..nu {
            for j in 0..nu {
                m[(i, j)] = 0.5 * (g[(i, j)] + g[(j, i)]);
            }
            rhs[(i, 0)] = -r[i];
            if !self.unit.is_leader() {
                for j in 0..3 {
                    rhs[(i, 1 + j)] = g[(i, nu + j)];
                }
            }
        }
        let chol = m.cholesky().ok_or(DynamicsError::MassMatrix { t: ev.t })?;
        let x = chol.solve(&rhs);
        ev.x_f = x.column(0).into_owned();
        ev.x_c = x.fixed_columns::<3>(1).into_owned();
        ev.front_load = if self.unit.is_leader() {
            None
        } else {
            let c_hat: SMatrix<f64, DIRECTIONS, 3> = rhs.fixed_columns::<3>(1).into_owned();
            let d_hat: Matrix3<f64> = g.fixed_view::<3, 3>(nu, nu).into_owned();
            let h_hat: Vector3<f64> = -r.fixed_rows::<3>(nu);
            let k = d_hat - gemm_tn(&c_hat, &ev.x_c);
            Some(HitchLoad {
                f0: h_hat - gemm_tn(&c_hat, &ev.x_f),
                k: 0.5 * (k + k.transpose()),
            })
        };
        Ok(ev.front_load)
    }

    /// Pass 3: with the front hitch acceleration (none for the tractor) solve u̇, write
    /// the unit's state rates into `dy`, and return the rear hitch acceleration.
    pub fn solve(&mut self, a_front: Option<&Vector3<f64>>, dy: &mut [f64]) -> Vector3<f64> {
        let (d_front, d_b) = self.directions();
        let nu = self.layout.speeds;
        let ev = &mut self.ev;
        let a_d = a_front.copied().unwrap_or_else(Vector3::zeros);
        ev.udot = ev.x_f - gemm(&ev.x_c, &a_d);
        ev.hitch_force = ev.front_load.map(|l| l.force(&a_d));
        // Accelerations along the directions: w = (u̇ | a_D | 1).
        let mut w = Dirs::zeros();
        for k in 0..nu {
            w[k] = ev.udot[k];
        }
        if a_front.is_some() {
            for i in 0..3 {
                w[d_front + i] = a_d[i];
            }
        }
        w[d_b] = 1.0;
        let a_rear = gemm(&ev.e, &w);
        // Power through the steering constraint: Σ V_free · (Π̇ − Φ) (docs/model.md §5).
        let mut steering: f64 = (0..ev.v.len())
            .map(|c| ev.v_free[c].dot(&(gemm(&ev.jp[c], &w) - ev.applied.phi[c])))
            .sum();
        // Where the steering input moves the rear hitch itself (an articulated tractor),
        // the subtrain's force there works on that free part too: − v_E,free · F_E.
        let m = ev.motion.as_ref().expect("solve follows forward");
        if let (true, Some(load), Some(r)) = (
            self.unit.steers_rear_hitch(),
            ev.rear_load,
            m.rear_hitch.as_ref(),
        ) {
            let mut wv = ev.w;
            wv[d_b] = 0.0;
            steering -= (r.velocity - gemm(&ev.e, &wv)).dot(&load.force(&a_rear));
        }
        ev.applied.powers[PowerChannel::Steering] = steering;

        let l = &self.layout;
        dy[l.q()].copy_from_slice(&ev.qdot);
        dy[l.u()].copy_from_slice(&ev.udot.as_slice()[..nu]);
        if let Some(g) = l.governor() {
            dy[g] = ev.applied.governor_rate;
        }
        for (d, w) in dy[l.spin()].iter_mut().zip(&m.wheels) {
            *d = w.spin;
        }
        dy[l.work()].copy_from_slice(&ev.applied.powers.to_array());
        a_rear
    }

    /// Observables at the last evaluated state `y` (after [`Link::solve`]).
    pub fn observe(&self, y: &[f64]) -> UnitSample {
        let ev = &self.ev;
        let m = ev.motion.as_ref().expect("observe follows an evaluation");
        let chassis = self.unit.chassis();
        let l = &self.layout;
        let angles = self.unit.angles(&y[l.q()]);
        let (roll, pitch) = krylov::roll_pitch(&m.rotation);
        let kinetic = 0.5 * ev.v.iter().zip(&ev.p).map(|(v, p)| v.dot(p)).sum::<f64>();
        let potential = match &self.world.gravity {
            None => channels::potential(&self.unit, m, self.forces.g()),
            Some(g) => channels::potential_along(
                &self.unit,
                m,
                &(g * f64::from(u8::from(self.forces.gravity))),
            ),
        };
        let spring: f64 = chassis
            .wheels
            .iter()
            .zip(&m.wheels)
            .map(|(w, wm)| w.spring_energy(wm.clearance))
            .sum();
        UnitSample {
            t: ev.t,
            position: m.cm,
            angles,
            roll,
            pitch,
            velocity: m.v_cm,
            velocity_body: m.rotation.transpose() * m.v_cm,
            omega_body: m.omega_body,
            wheels: m
                .wheels
                .iter()
                .zip(&ev.applied.loads)
                .zip(&y[l.spin()])
                .map(|((w, &(load, _)), &angle)| WheelSample {
                    speed: w.rolling,
                    load,
                    angle,
                })
                .collect(),
            hitch_force: ev.hitch_force,
            steer: self.unit.steer_input(ev.t),
            drive_force: ev.applied.drive_force,
            kinetic,
            potential,
            spring,
            powers: ev.applied.powers,
            work: Powers::from_slice(&y[l.work()]),
        }
    }
}

/// Every wheel's contact with the ground, then the tool point's, into `out`; a point the
/// ground does not cover stops the run, naming it.
fn find_contacts(
    unit: &UnitModel,
    ground: &ground::Ground,
    motion: &Motion<f64>,
    t: f64,
    out: &mut Vec<Contact>,
) -> Result<(), DynamicsError> {
    let at = |what: String, p: &Vector3<f64>| {
        ground::contact(ground, p).map_err(|e| DynamicsError::OffGround {
            t,
            what,
            x: p.x,
            y: p.y,
            z: p.z,
            reason: e.to_string(),
        })
    };
    for (w, wm) in unit.chassis().wheels.iter().zip(&motion.wheels) {
        out.push(at(format!("wheel {}", w.name), &wm.centre)?);
    }
    if let Some(tool) = &motion.tool {
        out.push(at("the tool line".into(), &tool.position)?);
    }
    Ok(())
}

#[cfg(test)]
mod tests;
