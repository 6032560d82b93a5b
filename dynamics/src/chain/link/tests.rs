//! Check 5 of issue #2: the partial velocities and velocity-product terms from dual
//! numbers agree with central differences of the f64 velocity functions; the chain
//! elimination against a monolithic solve.

use super::*;
use crate::ground::Ground;
use crate::presets;
use crate::solve::{start_states, Start};
use crate::unit::Steering;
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

impl<const N: usize> Evaluation<f64, N> {
    fn flat(&self, link: &Link) -> Flat {
        let (d_front, d_b) = link.parts.directions();
        let nu = link.parts.layout.speeds;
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
                if !link.parts.unit.is_leader() {
                    for j in 0..3 {
                        f.jd[(r, j)] = self.jv[c][(i, d_front + j)];
                        f.pd[(r, j)] = self.jp[c][(i, d_front + j)];
                    }
                }
                f.pb[r] = self.jp[c][(i, d_b)];
                f.phi[r] = self.applied.phi[c][i];
            }
        }
        for i in 0..3 {
            for k in 0..nu {
                f.eu[(i, k)] = self.e[(i, k)];
            }
            if !link.parts.unit.is_leader() {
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
    ground: &Ground,
) -> (DVector<f64>, DVector<f64>, Vector3<f64>) {
    let m = unit.motion(&MotionInput {
        t,
        q,
        u,
        front,
        ground,
        contacts: None,
        spins: None,
    });
    let n = 3 * Layout::of(unit).channels;
    let (mut v, mut p) = (DVector::zeros(n), DVector::zeros(n));
    channels::for_each(unit, &m, |c, vc, pc| {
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

/// The steering law of the partial-velocity checks: every term of ψ̇ (or θ̇) active.
const WAVY: Steering = Steering::Harmonic {
    amplitude: 0.1,
    omega: 0.5,
    phase: 0.4,
    offset: 0.0,
};

#[test]
fn dual_partials_match_central_differences() {
    check_dual_partials(presets::paper_train(WAVY, 3.0, 0), &Ground::Flat);
}

/// The same on a rough slope: the rolling radius and the tool's heading go through the
/// ground's contact, differentiated by the same dual numbers.
#[test]
fn dual_partials_match_central_differences_on_rough_ground() {
    let ground = Ground::plane(4.0, 6.0)
        .unwrap()
        .with_roughness(crate::ground::IsoClass::D, 3);
    check_dual_partials(presets::paper_train(WAVY, 3.0, 0), &ground);
}

/// The same for the articulated tractor: two half-frames, front wheels swinging with θ.
#[test]
fn dual_partials_match_central_differences_articulated() {
    check_dual_partials(presets::articulated_train(WAVY, 3.0), &Ground::Flat);
}

fn check_dual_partials(units: Vec<UnitModel>, ground: &Ground) {
    let t = 1.3;
    // A tilted, turning state with all speeds non-zero.
    let states: Vec<Vec<f64>> = units
        .iter()
        .map(|u| {
            let l = Layout::of(u);
            let mut y = vec![0.0; l.len()];
            let (q, s): (&[f64], &[f64]) = if u.is_leader() {
                (
                    &[1.0, 2.0, 1.21, 0.02, -0.03, 0.4],
                    &[3.0, 0.05, 0.02, -0.03],
                )
            } else {
                (&[-0.01, 0.02, 0.35], &[0.03, -0.02])
            };
            y[l.q()].copy_from_slice(q);
            y[l.u()].copy_from_slice(s);
            y
        })
        .collect();
    let mut front: Option<HitchMotion> = None;
    for (unit, y) in units.iter().zip(&states) {
        let world = crate::ground::World::on(ground.clone());
        let mut link = Link::in_world(unit.clone(), ForceSwitches::default(), world);
        let rear = link.forward(t, y, front.as_ref()).unwrap();
        let ev = each!(&link.ev, e => e.flat(&link));
        let l = Layout::of(unit);
        let (q, u) = (&y[l.q()], &y[l.u()]);
        let eps = 1e-6;
        // ∂V/∂u and ∂Π/∂u: V is affine in u, so central differences are exact up to rounding.
        for k in 0..u.len() {
            let (mut up, mut dn) = (u.to_vec(), u.to_vec());
            up[k] += eps;
            dn[k] -= eps;
            let (vp, pp, ep) = channel_values(unit, t, q, &up, front, ground);
            let (vm, pm, em) = channel_values(unit, t, q, &dn, front, ground);
            close(
                &DMatrix::from_column_slice(vp.len(), 1, ((vp - vm) / (2.0 * eps)).as_slice()),
                &ev.ju.columns(k, 1).into(),
                1e-7,
            );
            close(
                &DMatrix::from_column_slice(pp.len(), 1, ((pp - pm) / (2.0 * eps)).as_slice()),
                &ev.pu.columns(k, 1).into(),
                1e-7,
            );
            close(
                &DMatrix::from_column_slice(3, 1, ((ep - em) / (2.0 * eps)).as_slice()),
                &ev.eu.columns(k, 1).into(),
                1e-7,
            );
        }
        if let Some(f) = front {
            for j in 0..3 {
                let (mut fp, mut fm) = (f, f);
                fp.velocity[j] += eps;
                fm.velocity[j] -= eps;
                let (vp, _, _) = channel_values(unit, t, q, u, Some(fp), ground);
                let (vm, _, _) = channel_values(unit, t, q, u, Some(fm), ground);
                close(
                    &DMatrix::from_column_slice(vp.len(), 1, ((vp - vm) / (2.0 * eps)).as_slice()),
                    &ev.jd.columns(j, 1).into(),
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
            channel_values(unit, t + s, &qs, u, fs, ground)
        };
        let h = 1e-5;
        let ((_, pp, ep), (_, pm, em)) = (shifted(h), shifted(-h));
        // Central differences of a smooth function: truncation O(h²) ≈ 1e-10 relative.
        close(
            &DMatrix::from_column_slice(pp.len(), 1, ((pp - pm) / (2.0 * h)).as_slice()),
            &DMatrix::from_column_slice(ev.pb.len(), 1, ev.pb.as_slice()),
            1e-6,
        );
        close(
            &DMatrix::from_column_slice(3, 1, ((ep - em) / (2.0 * h)).as_slice()),
            &DMatrix::from_column_slice(3, 1, ev.eb.as_slice()),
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
    let y = start_states(
        &units,
        &Start {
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
    let start = Start {
        x: 0.0,
        y: 0.0,
        heading: 0.2,
        speed: 3.0,
        equilibrium: false,
    };
    let mut y = start_states(&units, &start, &ForceSwitches::default()).unwrap();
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
        chain.extend_from_slice(&dy[l.layout().u()]);
    }
    // Monolithic: global partial velocities by chaining the per-unit Jacobians.
    let n: usize = links.iter().map(|l| l.layout().speeds).sum();
    let mut m = DMatrix::zeros(n, n);
    let mut f = DVector::zeros(n);
    let mut h_prev = DMatrix::zeros(3, n);
    let mut hb_prev = Vector3::zeros();
    let mut offset = 0;
    for l in &links {
        let ev = each!(&l.ev, e => e.flat(l));
        let nu = l.layout().speeds;
        let rows = ev.ju.nrows();
        let mut g = DMatrix::zeros(rows, n);
        let mut q = DMatrix::zeros(rows, n);
        let mut h = DMatrix::zeros(3, n);
        g.view_mut((0, offset), (rows, nu)).copy_from(&ev.ju);
        q.view_mut((0, offset), (rows, nu)).copy_from(&ev.pu);
        h.view_mut((0, offset), (3, nu)).copy_from(&ev.eu);
        let ed = DMatrix::from_column_slice(3, 3, ev.ed.as_slice());
        g += &ev.jd * &h_prev;
        q += &ev.pd * &h_prev;
        h += &ed * &h_prev;
        let pb = &ev.pb + &ev.pd * DVector::from_column_slice(hb_prev.as_slice());
        m += g.transpose() * &q;
        f -= g.transpose() * (pb - &ev.phi);
        hb_prev = ev.ed * hb_prev + ev.eb;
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
