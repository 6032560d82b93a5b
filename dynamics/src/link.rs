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

use crate::channels;
use crate::forces::{ForceSwitches, Powers};
use crate::hitch::{HitchLoad, HitchMotion};
use crate::krylov;
use crate::sample::{UnitSample, WheelSample};
use crate::state::Layout;
use crate::unit::{Motion, MotionInput, Unit, UnitModel};
use crate::DynamicsError;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use num_dual::Dual64;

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
    front_velocity: Vector3<f64>,
    u: DVector<f64>,
    /// Channel values, u-free part V − J_u u − J_D v_D, and applied forces Φ.
    v: DVector<f64>,
    /// Channel momenta Π.
    p: DVector<f64>,
    v_free: DVector<f64>,
    phi: DVector<f64>,
    /// ∂V/∂u, ∂V/∂v_D, ∂Π/∂u, ∂Π/∂v_D and the velocity-product part of Π̇.
    ju: DMatrix<f64>,
    jd: DMatrix<f64>,
    pu: DMatrix<f64>,
    pd: DMatrix<f64>,
    pb: DVector<f64>,
    /// Rear hitch: a_E = E_u u̇ + E_D a_D + e_b.
    eu: DMatrix<f64>,
    ed: Matrix3<f64>,
    eb: Vector3<f64>,
    qdot: Vec<f64>,
    /// Per wheel: tyre load N, its elastic part, drive torque.
    loads: Vec<(f64, f64)>,
    torques: Vec<f64>,
    drive_force: f64,
    governor_rate: f64,
    powers: Powers,
    /// After the backward pass: u̇ = x_f − x_c a_D and the front load.
    x_f: DVector<f64>,
    x_c: DMatrix<f64>,
    front_load: Option<HitchLoad>,
    /// After the solve.
    udot: DVector<f64>,
    hitch_force: Option<Vector3<f64>>,
}

impl Link {
    pub fn new(unit: UnitModel, forces: ForceSwitches) -> Self {
        let layout = Layout::of(&unit);
        let (nu, nch) = (unit.speeds(), layout.channels);
        let n = 3 * nch;
        let ev = Evaluation {
            t: 0.0,
            motion: None,
            front_velocity: Vector3::zeros(),
            u: DVector::zeros(nu),
            v: DVector::zeros(n),
            p: DVector::zeros(n),
            v_free: DVector::zeros(n),
            phi: DVector::zeros(n),
            ju: DMatrix::zeros(n, nu),
            jd: DMatrix::zeros(n, 3),
            pu: DMatrix::zeros(n, nu),
            pd: DMatrix::zeros(n, 3),
            pb: DVector::zeros(n),
            eu: DMatrix::zeros(3, nu),
            ed: Matrix3::zeros(),
            eb: Vector3::zeros(),
            qdot: vec![0.0; unit.coords()],
            loads: vec![(0.0, 0.0); unit.chassis().wheels.len()],
            torques: vec![0.0; unit.chassis().wheels.len()],
            drive_force: 0.0,
            governor_rate: 0.0,
            powers: Powers::default(),
            x_f: DVector::zeros(nu),
            x_c: DMatrix::zeros(nu, 3),
            front_load: None,
            udot: DVector::zeros(nu),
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
        let ev = &mut self.ev;
        ev.t = t;
        ev.u.copy_from_slice(u);
        ev.front_velocity = front.map_or(Vector3::zeros(), |f| f.velocity);
        let motion = self.unit.motion(&MotionInput {
            t,
            q,
            u,
            front: front.copied(),
        });
        ev.qdot.copy_from_slice(&motion.qdot);
        let chassis = self.unit.chassis();
        channels::for_each(chassis, &motion, |c, v, p| {
            ev.v.fixed_rows_mut::<3>(3 * c).copy_from(v);
            ev.p.fixed_rows_mut::<3>(3 * c).copy_from(p);
        });

        // Partial velocities: one dual evaluation per independent speed and per
        // component of the front hitch velocity; then one along (q̇, 1, v_D) for the
        // velocity-product terms (u and v_D held fixed).
        let re = |x: &[f64]| x.iter().map(|&x| Dual64::from(x)).collect::<Vec<_>>();
        let (qd, ud) = (re(q), re(u));
        let front_d = front.map(|f| HitchMotion {
            position: f.position.map(Dual64::from),
            velocity: f.velocity.map(Dual64::from),
        });
        let column = |input: MotionInput<Dual64>,
                      jv: &mut DMatrix<f64>,
                      jp: &mut DMatrix<f64>,
                      col: usize,
                      ej: &mut dyn FnMut(Vector3<f64>)| {
            let m = self.unit.motion(&input);
            channels::for_each(chassis, &m, |c, v, p| {
                for i in 0..3 {
                    jv[(3 * c + i, col)] = v[i].eps;
                    jp[(3 * c + i, col)] = p[i].eps;
                }
            });
            if let Some(r) = &m.rear_hitch {
                ej(r.velocity.map(|x| x.eps));
            }
        };
        for k in 0..u.len() {
            let mut uk = ud.clone();
            uk[k].eps = 1.0;
            let eu = &mut ev.eu;
            column(
                MotionInput {
                    t: Dual64::from(t),
                    q: &qd,
                    u: &uk,
                    front: front_d,
                },
                &mut ev.ju,
                &mut ev.pu,
                k,
                &mut |e| eu.set_column(k, &e),
            );
        }
        if let Some(f) = &front_d {
            for j in 0..3 {
                let mut fj = *f;
                fj.velocity[j].eps = 1.0;
                let ed = &mut ev.ed;
                column(
                    MotionInput {
                        t: Dual64::from(t),
                        q: &qd,
                        u: &ud,
                        front: Some(fj),
                    },
                    &mut ev.jd,
                    &mut ev.pd,
                    j,
                    &mut |e| ed.set_column(j, &e),
                );
            }
        }
        {
            let qb: Vec<Dual64> = q
                .iter()
                .zip(&motion.qdot)
                .map(|(&x, &d)| Dual64::new(x, d))
                .collect();
            let fb = front.map(|f| HitchMotion {
                position: f.position.zip_map(&f.velocity, Dual64::new),
                velocity: f.velocity.map(Dual64::from),
            });
            let m = self.unit.motion(&MotionInput {
                t: Dual64::new(t, 1.0),
                q: &qb,
                u: &ud,
                front: fb,
            });
            channels::for_each(chassis, &m, |c, _, p| {
                for i in 0..3 {
                    ev.pb[3 * c + i] = p[i].eps;
                }
            });
            ev.eb = m
                .rear_hitch
                .as_ref()
                .map_or(Vector3::zeros(), |r| r.velocity.map(|x| x.eps));
        }
        ev.v_free.copy_from(&ev.v);
        ev.v_free.gemv(-1.0, &ev.ju, &ev.u, 1.0);
        if front.is_some() {
            ev.v_free.gemv(-1.0, &ev.jd, &ev.front_velocity, 1.0);
        }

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
        ev.phi.fill(0.0);
        ev.phi[2] = -chassis.mass * f.g();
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
            let c = 3 * channels::wheel_centre(w);
            ev.phi.fixed_rows_mut::<3>(c).copy_from(&force);
            let torque = wm.axle * ev.torques[w];
            let s = 3 * channels::wheel_spin(w);
            ev.phi.fixed_rows_mut::<3>(s).copy_from(&torque);
            let mut reaction = ev.phi.fixed_rows_mut::<3>(3);
            reaction -= torque;
            powers.drive += ev.torques[w] * wm.spin;
        }
        if let (Some(draft), Some(tool)) = (self.unit.draft(), &m.tool) {
            if f.draft {
                let v = tool.velocity.dot(&tool.heading);
                let force = -tool.heading * draft.force(v);
                powers.draft = force.dot(&tool.velocity);
                let c = 3 * (self.layout.channels - 1);
                ev.phi.fixed_rows_mut::<3>(c).copy_from(&force);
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
        let ev = &mut self.ev;
        let r = &ev.pb - &ev.phi;
        // M u̇ + C a_D + g = E_uᵀ F_E (Kane's rows of this unit).
        let mut m = ev.ju.transpose() * &ev.pu;
        let mut c = ev.ju.transpose() * &ev.pd;
        let mut f = -(ev.ju.transpose() * &r);
        let mut d = ev.jd.transpose() * &ev.pd;
        let mut h = -(ev.jd.transpose() * &r);
        if let Some(load) = rear {
            let k = DMatrix::from_column_slice(3, 3, load.k.as_slice());
            let ed = DMatrix::from_column_slice(3, 3, ev.ed.as_slice());
            let rhs = DVector::from_column_slice((load.f0 - load.k * ev.eb).as_slice());
            let keu = &k * &ev.eu;
            let ked = &k * &ed;
            m += ev.eu.transpose() * &keu;
            c += ev.eu.transpose() * &ked;
            f += ev.eu.transpose() * &rhs;
            d += ed.transpose() * &ked;
            h += ed.transpose() * &rhs;
        }
        let m = (&m + m.transpose()) * 0.5;
        let chol = m.cholesky().ok_or(DynamicsError::MassMatrix { t: ev.t })?;
        ev.x_f = chol.solve(&f);
        ev.x_c = chol.solve(&c);
        ev.front_load = if self.unit.is_leader() {
            None
        } else {
            let k = &d - c.transpose() * &ev.x_c;
            let k = (&k + k.transpose()) * 0.5;
            let f0 = &h - c.transpose() * &ev.x_f;
            Some(HitchLoad {
                f0: Vector3::new(f0[0], f0[1], f0[2]),
                k: Matrix3::from_column_slice(k.as_slice()),
            })
        };
        Ok(ev.front_load)
    }

    /// Pass 3: with the front hitch acceleration (none for the tractor) solve u̇, write
    /// the unit's state rates into `dy`, and return the rear hitch acceleration.
    pub fn solve(&mut self, a_front: Option<&Vector3<f64>>, dy: &mut [f64]) -> Vector3<f64> {
        let ev = &mut self.ev;
        let a_d = a_front.copied().unwrap_or_else(Vector3::zeros);
        ev.udot = &ev.x_f - &ev.x_c * DVector::from_column_slice(a_d.as_slice());
        ev.hitch_force = ev.front_load.map(|l| l.force(&a_d));
        let a_rear = &ev.eu * &ev.udot + ev.ed * a_d + ev.eb;
        // Power through the steering constraint: Σ V_free · (Π̇ − Φ) (MODEL.md §5).
        let pdot = &ev.pu * &ev.udot + &ev.pd * DVector::from_column_slice(a_d.as_slice()) + &ev.pb;
        ev.powers.steering = ev.v_free.dot(&(pdot - &ev.phi));

        let l = &self.layout;
        dy[l.q()].copy_from_slice(&ev.qdot);
        dy[l.u()].copy_from_slice(ev.udot.as_slice());
        if let Some(g) = l.governor() {
            dy[g] = ev.governor_rate;
        }
        let m = ev.motion.as_ref().expect("solve follows forward");
        for (d, w) in dy[l.spin()].iter_mut().zip(&m.wheels) {
            *d = w.spin;
        }
        dy[l.work()].copy_from_slice(&ev.powers.to_array());
        Vector3::new(a_rear[0], a_rear[1], a_rear[2])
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
        let kinetic = 0.5 * ev.v.dot(&ev.p);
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
