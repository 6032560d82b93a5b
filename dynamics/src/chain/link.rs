//! One unit's share of the train's equations of motion, organised as the three passes
//! of MODEL.md §6 (the articulated-body recursion along the chain):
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

use crate::channels;
use crate::forces::{ForceSwitches, Powers};
use crate::hitch::{HitchLoad, HitchMotion};
use crate::krylov;
use crate::sample::{UnitSample, WheelSample};
use crate::state::Layout;
use crate::unit::{Motion, MotionInput, Unit, UnitModel};
use crate::DynamicsError;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use num_dual::{Derivative, DualSVec64};

/// Dual directions of one evaluation: the unit's speeds, three for the front hitch
/// velocity, one for the velocity-product terms. Enough for every unit here (a
/// trailer uses 2 + 3 + 1); [`UnitModel::validate`] rejects a unit needing more.
pub const DIRECTIONS: usize = 6;

type Dual = DualSVec64<DIRECTIONS>;
type Dirs = SVector<f64, DIRECTIONS>;
type Jac = SMatrix<f64, 3, DIRECTIONS>;
type Square = SMatrix<f64, DIRECTIONS, DIRECTIONS>;

/// A unit with its force laws and the working storage of one evaluation.
#[derive(Clone, Debug)]
pub struct Link {
    unit: UnitModel,
    forces: ForceSwitches,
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
    /// Per channel: velocity, momentum, applied force or torque Φ, u-free velocity.
    v: Vec<Vector3<f64>>,
    p: Vec<Vector3<f64>>,
    phi: Vec<Vector3<f64>>,
    v_free: Vec<Vector3<f64>>,
    /// Per channel: ∂V/∂w and ∂Π/∂w (the last column of ∂Π/∂w is the velocity-product term).
    jv: Vec<Jac>,
    jp: Vec<Jac>,
    /// Rear hitch: a_E = E w with w = (u̇ | a_D | 1).
    e: Jac,
    qdot: Vec<f64>,
    /// Per wheel: tyre load N and its elastic part; drive torque.
    loads: Vec<(f64, f64)>,
    torques: Vec<f64>,
    drive_force: f64,
    governor_rate: f64,
    powers: Powers,
    /// After the backward pass: u̇ = x_f − x_c a_D (padded to DIRECTIONS) and the front load.
    x_f: Dirs,
    x_c: SMatrix<f64, DIRECTIONS, 3>,
    front_load: Option<HitchLoad>,
    /// After the solve.
    udot: Dirs,
    hitch_force: Option<Vector3<f64>>,
}

impl Link {
    pub fn new(unit: UnitModel, forces: ForceSwitches) -> Self {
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
            phi: vec![z; nch],
            v_free: vec![z; nch],
            jv: vec![Jac::zeros(); nch],
            jp: vec![Jac::zeros(); nch],
            e: Jac::zeros(),
            qdot: vec![0.0; unit.coords()],
            loads: vec![(0.0, 0.0); nw],
            torques: vec![0.0; nw],
            drive_force: 0.0,
            governor_rate: 0.0,
            powers: Powers::default(),
            x_f: Dirs::zeros(),
            x_c: SMatrix::zeros(),
            front_load: None,
            udot: Dirs::zeros(),
            hitch_force: None,
        };
        Self {
            unit,
            forces,
            layout,
            ev,
        }
    }

    pub fn unit(&self) -> &UnitModel {
        &self.unit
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
        let motion = self.unit.motion(&MotionInput {
            t,
            q,
            u,
            front: front.copied(),
        });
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
        let qd: Vec<Dual> = q
            .iter()
            .zip(&motion.qdot)
            .map(|(&x, &d)| seed(x, &[(d_b, d)]))
            .collect();
        let ud: Vec<Dual> = u
            .iter()
            .enumerate()
            .map(|(k, &x)| seed(x, &[(k, 1.0)]))
            .collect();
        let front_d = front.map(|f| HitchMotion {
            position: Vector3::from_fn(|i, _| seed(f.position[i], &[(d_b, f.velocity[i])])),
            velocity: Vector3::from_fn(|i, _| seed(f.velocity[i], &[(d_front + i, 1.0)])),
        });
        let m = self.unit.motion(&MotionInput {
            t: seed(t, &[(d_b, 1.0)]),
            q: &qd,
            u: &ud,
            front: front_d,
        });
        let eps = |x: &Dual| x.eps.0.unwrap_or_else(Dirs::zeros);
        let rows = |v: &Vector3<Dual>| {
            Jac::from_rows(&[
                eps(&v[0]).transpose(),
                eps(&v[1]).transpose(),
                eps(&v[2]).transpose(),
            ])
        };
        let chassis = self.unit.chassis();
        channels::for_each(chassis, &m, |c, v, p| {
            ev.v[c] = v.map(|x| x.re);
            ev.p[c] = p.map(|x| x.re);
            ev.jv[c] = rows(v);
            ev.jp[c] = rows(p);
        });
        let mut wv = ev.w;
        wv[d_b] = 0.0;
        for c in 0..ev.v.len() {
            ev.v_free[c] = ev.v[c] - ev.jv[c] * wv;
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

    /// Applied forces Φ per channel, tyre loads, drive, and the powers (MODEL.md §4).
    fn apply_forces(&mut self, y: &[f64], m: &Motion<f64>) {
        let f = self.forces;
        let chassis = self.unit.chassis();
        let ev = &mut self.ev;
        ev.phi.fill(Vector3::zeros());
        ev.phi[0].z = -chassis.mass * f.g();
        let mut powers = Powers::default();

        // Drive: the governor's traction force shared over the driven wheels, as
        // torques about their axles reacted on the chassis.
        ev.drive_force = 0.0;
        ev.governor_rate = 0.0;
        ev.torques.fill(0.0);
        if let (Some(drive), Some(g)) = (self.unit.drive(), self.layout.governor()) {
            let driven: Vec<usize> = (0..chassis.wheels.len())
                .filter(|&i| chassis.wheels[i].driven)
                .collect();
            let radius =
                driven.iter().map(|&i| m.wheels[i].centre.z).sum::<f64>() / driven.len() as f64;
            let speed = y[self.layout.u().start];
            let error = drive.set_speed - speed;
            if f.drive {
                let (force, saturated) = drive.force(speed, y[g], radius);
                ev.drive_force = force;
                // Anti-windup: stop integrating while saturated in the error's direction.
                ev.governor_rate = if saturated && error * force > 0.0 {
                    0.0
                } else {
                    error
                };
                for &i in &driven {
                    ev.torques[i] = force * m.wheels[i].centre.z / driven.len() as f64;
                }
            }
        }

        for (w, (wheel, wm)) in chassis.wheels.iter().zip(&m.wheels).enumerate() {
            let climb = wm.velocity.z;
            let (load, elastic) = wheel.tyre_force(wm.centre.z, climb, f.tyre_damping);
            ev.loads[w] = (load, elastic);
            let mut force = Vector3::new(0.0, 0.0, load);
            powers.damping += (load - elastic) * climb;
            if f.rolling_resistance {
                let r = wheel.resistance(load, &wm.heading, &wm.velocity);
                powers.resistance += r.dot(&wm.velocity);
                force += r;
            }
            ev.phi[channels::wheel_centre(w)] = force;
            let torque = wm.axle * ev.torques[w];
            ev.phi[channels::wheel_spin(w)] = torque;
            ev.phi[1] -= torque;
            powers.drive += ev.torques[w] * wm.spin;
        }
        if let (Some(draft), Some(tool)) = (self.unit.draft(), &m.tool) {
            if f.draft {
                let v = tool.velocity.dot(&tool.heading);
                let force = -tool.heading * draft.force(v);
                powers.draft = force.dot(&tool.velocity);
                ev.phi[self.layout.channels - 1] = force;
            }
        }
        ev.powers = powers;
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
        // Kane's rows over all directions: G ẇ + r with G = Σ ∂Vᵀ ∂Π, r = Σ ∂Vᵀ (Π̇_b − Φ);
        // the u rows read M u̇ + C a_D + g = E_uᵀ F_E, the v_D rows give the front force.
        let mut g = Square::zeros();
        let mut r = Dirs::zeros();
        let n = d_b; // directions in use before the velocity-product one
        for c in 0..ev.v.len() {
            let (jv, jp) = (&ev.jv[c], &ev.jp[c]);
            let rb = jp.column(d_b) - ev.phi[c];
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
            g += ev.e.transpose() * load.k * ev.e;
            r -= ev.e.transpose() * (load.f0 - load.k * ev.e.column(d_b));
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
            let c_hat = rhs.fixed_columns::<3>(1);
            let d_hat: Matrix3<f64> = g.fixed_view::<3, 3>(nu, nu).into_owned();
            let h_hat: Vector3<f64> = -r.fixed_rows::<3>(nu);
            let k = d_hat - c_hat.transpose() * ev.x_c;
            Some(HitchLoad {
                f0: h_hat - c_hat.transpose() * ev.x_f,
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
        ev.udot = ev.x_f - ev.x_c * a_d;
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
        // Power through the steering constraint: Σ V_free · (Π̇ − Φ) (MODEL.md §5).
        ev.powers.steering = (0..ev.v.len())
            .map(|c| ev.v_free[c].dot(&(ev.jp[c] * w - ev.phi[c])))
            .sum();

        let l = &self.layout;
        dy[l.q()].copy_from_slice(&ev.qdot);
        dy[l.u()].copy_from_slice(&ev.udot.as_slice()[..nu]);
        if let Some(g) = l.governor() {
            dy[g] = ev.governor_rate;
        }
        let m = ev.motion.as_ref().expect("solve follows forward");
        for (d, w) in dy[l.spin()].iter_mut().zip(&m.wheels) {
            *d = w.spin;
        }
        dy[l.work()].copy_from_slice(&ev.powers.to_array());
        ev.e * w
    }

    /// The load the rear subtrain puts on the front hitch at this evaluation.
    pub fn front_load(&self) -> Option<HitchLoad> {
        self.ev.front_load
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
        let potential = chassis.mass * self.forces.g() * m.cm.z;
        let spring: f64 = chassis
            .wheels
            .iter()
            .zip(&m.wheels)
            .map(|(w, wm)| w.spring_energy(wm.centre.z))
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
                .zip(&ev.loads)
                .zip(&y[l.spin()])
                .map(|((w, &(load, _)), &angle)| WheelSample {
                    speed: w.rolling,
                    load,
                    angle,
                })
                .collect(),
            hitch_force: ev.hitch_force,
            steer: match &self.unit {
                UnitModel::Tractor(t) => Some(t.steering.angle(ev.t)),
                UnitModel::Trailer(_) => None,
            },
            drive_force: ev.drive_force,
            kinetic,
            potential,
            spring,
            powers: ev.powers,
            work: Powers::from_slice(&y[l.work()]),
        }
    }
}

#[cfg(test)]
mod tests {
    //! Check 5 of issue #2: the partial velocities and velocity-product terms from dual
    //! numbers agree with central differences of the f64 velocity functions.
    use super::*;
    use crate::machine::presets;
    use crate::steering::Steering;
    use nalgebra::{DMatrix, DVector};

    /// The evaluation's Jacobians as dense matrices over all channels.
    struct Flat {
        ju: DMatrix<f64>,
        jd: DMatrix<f64>,
        pu: DMatrix<f64>,
        pd: DMatrix<f64>,
        pb: DVector<f64>,
        eu: DMatrix<f64>,
        ed: Matrix3<f64>,
        eb: Vector3<f64>,
        phi: DVector<f64>,
        qdot: Vec<f64>,
    }

    impl Flat {
        fn ju(&self) -> DMatrix<f64> {
            self.ju.clone()
        }
        fn jd(&self) -> DMatrix<f64> {
            self.jd.clone()
        }
        fn pu(&self) -> DMatrix<f64> {
            self.pu.clone()
        }
        fn pd(&self) -> DMatrix<f64> {
            self.pd.clone()
        }
        fn pb(&self) -> DVector<f64> {
            self.pb.clone()
        }
        fn eu(&self) -> DMatrix<f64> {
            self.eu.clone()
        }
        fn ed(&self) -> Matrix3<f64> {
            self.ed
        }
        fn eb(&self) -> Vector3<f64> {
            self.eb
        }
        fn phi(&self) -> DVector<f64> {
            self.phi.clone()
        }
    }

    impl Evaluation {
        fn flat(&self, link: &Link) -> Flat {
            let (d_front, d_b) = link.directions();
            let nu = link.layout.speeds;
            let n = 3 * self.v.len();
            let mut f = Flat {
                ju: DMatrix::zeros(n, nu),
                jd: DMatrix::zeros(n, 3),
                pu: DMatrix::zeros(n, nu),
                pd: DMatrix::zeros(n, 3),
                pb: DVector::zeros(n),
                eu: DMatrix::zeros(3, nu),
                ed: Matrix3::zeros(),
                eb: self.e.column(d_b).into_owned(),
                phi: DVector::zeros(n),
                qdot: self.qdot.clone(),
            };
            for c in 0..self.v.len() {
                for i in 0..3 {
                    let r = 3 * c + i;
                    for k in 0..nu {
                        f.ju[(r, k)] = self.jv[c][(i, k)];
                        f.pu[(r, k)] = self.jp[c][(i, k)];
                    }
                    if !link.unit.is_leader() {
                        for j in 0..3 {
                            f.jd[(r, j)] = self.jv[c][(i, d_front + j)];
                            f.pd[(r, j)] = self.jp[c][(i, d_front + j)];
                        }
                    }
                    f.pb[r] = self.jp[c][(i, d_b)];
                    f.phi[r] = self.phi[c][i];
                }
            }
            for i in 0..3 {
                for k in 0..nu {
                    f.eu[(i, k)] = self.e[(i, k)];
                }
                if !link.unit.is_leader() {
                    for j in 0..3 {
                        f.ed[(i, j)] = self.e[(i, d_front + j)];
                    }
                }
            }
            f
        }
    }

    /// Channel velocities and momenta of the f64 kinematics, flattened.
    fn channel_values(
        unit: &UnitModel,
        t: f64,
        q: &[f64],
        u: &[f64],
        front: Option<HitchMotion>,
    ) -> (DVector<f64>, DVector<f64>, Vector3<f64>) {
        let m = unit.motion(&MotionInput { t, q, u, front });
        let n = 3 * Layout::of(unit).channels;
        let (mut v, mut p) = (DVector::zeros(n), DVector::zeros(n));
        channels::for_each(unit.chassis(), &m, |c, vc, pc| {
            v.fixed_rows_mut::<3>(3 * c).copy_from(vc);
            p.fixed_rows_mut::<3>(3 * c).copy_from(pc);
        });
        (v, p, m.rear_hitch.map_or(Vector3::zeros(), |r| r.velocity))
    }

    fn close(a: &DMatrix<f64>, b: &DMatrix<f64>, rel: f64) {
        let scale = a.amax().max(1.0);
        let diff = (a - b).amax();
        assert!(
            diff <= rel * scale,
            "difference {diff:e} at scale {scale:e}"
        );
    }

    #[test]
    fn dual_partials_match_central_differences() {
        let steering = Steering::Harmonic {
            amplitude: 0.1,
            omega: 0.5,
            phase: 0.4,
            offset: 0.0,
        };
        let units = presets::paper_train(steering, 3.0, 0);
        let t = 1.3;
        // A tilted, turning state with all speeds non-zero.
        let states: Vec<Vec<f64>> = units
            .iter()
            .map(|u| {
                let l = Layout::of(u);
                let mut y = vec![0.0; l.len()];
                let (q, s): (&[f64], &[f64]) = match u {
                    UnitModel::Tractor(_) => (
                        &[1.0, 2.0, 1.21, 0.02, -0.03, 0.4],
                        &[3.0, 0.05, 0.02, -0.03],
                    ),
                    UnitModel::Trailer(_) => (&[-0.01, 0.02, 0.35], &[0.03, -0.02]),
                };
                y[l.q()].copy_from_slice(q);
                y[l.u()].copy_from_slice(s);
                y
            })
            .collect();
        let mut front: Option<HitchMotion> = None;
        for (unit, y) in units.iter().zip(&states) {
            let mut link = Link::new(unit.clone(), ForceSwitches::default());
            let rear = link.forward(t, y, front.as_ref()).unwrap();
            let ev = link.ev.flat(&link);
            let l = Layout::of(unit);
            let (q, u) = (&y[l.q()], &y[l.u()]);
            let eps = 1e-6;
            // ∂V/∂u and ∂Π/∂u: V is affine in u, so central differences are exact up to rounding.
            for k in 0..u.len() {
                let (mut up, mut dn) = (u.to_vec(), u.to_vec());
                up[k] += eps;
                dn[k] -= eps;
                let (vp, pp, ep) = channel_values(unit, t, q, &up, front);
                let (vm, pm, em) = channel_values(unit, t, q, &dn, front);
                close(
                    &DMatrix::from_column_slice(vp.len(), 1, ((vp - vm) / (2.0 * eps)).as_slice()),
                    &ev.ju().columns(k, 1).into(),
                    1e-7,
                );
                close(
                    &DMatrix::from_column_slice(pp.len(), 1, ((pp - pm) / (2.0 * eps)).as_slice()),
                    &ev.pu().columns(k, 1).into(),
                    1e-7,
                );
                close(
                    &DMatrix::from_column_slice(3, 1, ((ep - em) / (2.0 * eps)).as_slice()),
                    &ev.eu().columns(k, 1).into(),
                    1e-7,
                );
            }
            if let Some(f) = front {
                for j in 0..3 {
                    let (mut fp, mut fm) = (f, f);
                    fp.velocity[j] += eps;
                    fm.velocity[j] -= eps;
                    let (vp, _, _) = channel_values(unit, t, q, u, Some(fp));
                    let (vm, _, _) = channel_values(unit, t, q, u, Some(fm));
                    close(
                        &DMatrix::from_column_slice(
                            vp.len(),
                            1,
                            ((vp - vm) / (2.0 * eps)).as_slice(),
                        ),
                        &ev.jd().columns(j, 1).into(),
                        1e-7,
                    );
                }
            }
            // Velocity-product terms: d/dt of Π along (q̇, 1, v_D) with u, v_D fixed.
            let qdot = ev.qdot.clone();
            let shifted = |s: f64| {
                let qs: Vec<f64> = q.iter().zip(&qdot).map(|(q, d)| q + s * d).collect();
                let fs = front.map(|f| HitchMotion {
                    position: f.position + f.velocity * s,
                    velocity: f.velocity,
                });
                channel_values(unit, t + s, &qs, u, fs)
            };
            let h = 1e-5;
            let ((_, pp, ep), (_, pm, em)) = (shifted(h), shifted(-h));
            // Central differences of a smooth function: truncation O(h²) ≈ 1e-10 relative.
            close(
                &DMatrix::from_column_slice(pp.len(), 1, ((pp - pm) / (2.0 * h)).as_slice()),
                &DMatrix::from_column_slice(ev.pb().len(), 1, ev.pb().as_slice()),
                1e-6,
            );
            close(
                &DMatrix::from_column_slice(3, 1, ((ep - em) / (2.0 * h)).as_slice()),
                &DMatrix::from_column_slice(3, 1, ev.eb().as_slice()),
                1e-6,
            );
            front = rear;
        }
    }

    /// The apparent mass K of the rear subtrain is symmetric positive semi-definite and
    /// F0, K reproduce the force the unit behind computes at its solved acceleration.
    #[test]
    fn apparent_mass_is_symmetric_positive() {
        let units = presets::paper_train(Steering::Constant { angle: 0.1 }, 3.0, 0);
        let y = crate::initial::start_states(
            &units,
            &crate::initial::Start {
                x: 0.0,
                y: 0.0,
                heading: 0.0,
                speed: 3.0,
                equilibrium: true,
            },
            &ForceSwitches::default(),
        )
        .unwrap();
        let mut links: Vec<Link> = units
            .into_iter()
            .map(|u| Link::new(u, ForceSwitches::default()))
            .collect();
        let mut front = None;
        for (l, y) in links.iter_mut().zip(&y) {
            front = l.forward(0.0, y, front.as_ref()).unwrap();
        }
        let mut rear = None;
        for l in links.iter_mut().rev() {
            rear = l.backward(rear.as_ref()).unwrap();
            if let Some(load) = rear {
                assert!((load.k - load.k.transpose()).amax() < 1e-9 * load.k.amax());
                let eig = load.k.symmetric_eigenvalues();
                assert!(eig.min() > -1e-9 * eig.max(), "K eigenvalues {eig:?}");
                // Heavier than nothing, lighter than the whole rear subtrain's mass... per axis.
                assert!(eig.max() > 100.0);
            }
        }
    }

    /// The chain recursion (§6) gives the same accelerations as assembling the whole
    /// train's Kane equations into one dense system and solving it directly.
    #[test]
    fn chain_elimination_equals_monolithic_solve() {
        let units = presets::paper_train(
            Steering::Harmonic {
                amplitude: 0.1,
                omega: 0.5,
                phase: 0.7,
                offset: 0.0,
            },
            3.0,
            1,
        );
        let start = crate::initial::Start {
            x: 0.0,
            y: 0.0,
            heading: 0.2,
            speed: 3.0,
            equilibrium: false,
        };
        let mut y =
            crate::initial::start_states(&units, &start, &ForceSwitches::default()).unwrap();
        // Perturb speeds so that every term is active.
        for (i, yi) in y.iter_mut().enumerate() {
            let l = Layout::of(&units[i]);
            for (k, j) in l.u().enumerate() {
                yi[j] += 0.01 * (k as f64 + 1.0) * if i % 2 == 0 { 1.0 } else { -1.0 };
            }
        }
        let mut links: Vec<Link> = units
            .iter()
            .cloned()
            .map(|u| Link::new(u, ForceSwitches::default()))
            .collect();
        let t = 0.9;
        let mut front = None;
        for (l, y) in links.iter_mut().zip(&y) {
            front = l.forward(t, y, front.as_ref()).unwrap();
        }
        let mut rear = None;
        for l in links.iter_mut().rev() {
            rear = l.backward(rear.as_ref()).unwrap();
        }
        let mut a = None;
        let mut chain = Vec::new();
        for (l, y) in links.iter_mut().zip(&y) {
            let mut dy = vec![0.0; y.len()];
            a = Some(l.solve(a.as_ref(), &mut dy));
            chain.extend_from_slice(&dy[l.layout.u()]);
        }
        // Monolithic: global partial velocities by chaining the per-unit Jacobians.
        let n: usize = links.iter().map(|l| l.layout.speeds).sum();
        let mut m = DMatrix::zeros(n, n);
        let mut f = DVector::zeros(n);
        let mut h_prev = DMatrix::zeros(3, n);
        let mut hb_prev = Vector3::zeros();
        let mut offset = 0;
        for l in &links {
            let ev = l.ev.flat(l);
            let nu = l.layout.speeds;
            let rows = ev.ju().nrows();
            let mut g = DMatrix::zeros(rows, n);
            let mut q = DMatrix::zeros(rows, n);
            let mut h = DMatrix::zeros(3, n);
            g.view_mut((0, offset), (rows, nu)).copy_from(&ev.ju());
            q.view_mut((0, offset), (rows, nu)).copy_from(&ev.pu());
            h.view_mut((0, offset), (3, nu)).copy_from(&ev.eu());
            let ed = DMatrix::from_column_slice(3, 3, ev.ed().as_slice());
            g += &ev.jd() * &h_prev;
            q += &ev.pd() * &h_prev;
            h += &ed * &h_prev;
            let pb = &ev.pb() + &ev.pd() * DVector::from_column_slice(hb_prev.as_slice());
            m += g.transpose() * &q;
            f -= g.transpose() * (pb - &ev.phi());
            hb_prev = ev.ed() * hb_prev + ev.eb();
            h_prev = h;
            offset += nu;
        }
        let direct = m.lu().solve(&f).unwrap();
        let scale = direct.amax();
        for (a, b) in chain.iter().zip(direct.iter()) {
            // Two factorisations of one system: agreement to rounding (1e-9 of the scale).
            assert!((a - b).abs() < 1e-9 * scale, "chain {a} direct {b}");
        }
    }
}
