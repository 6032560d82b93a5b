//! Physics checks of the articulated tractor (docs/model.md §8, issue #8), each against
//! something independent of the engine: a hand moment balance of the two half-frames,
//! the analytic turning radii, the energy balance with the articulation's work, the
//! equivalent rigid tractor, and the constraints recomputed from the outputs.

use dynamics::presets::{self, HARMONIC};
use dynamics::*;
use nalgebra::{Matrix3, Vector3};

fn start(speed: f64, equilibrium: bool) -> Start {
    Start {
        x: 0.0,
        y: 0.0,
        heading: 0.3,
        speed,
        equilibrium,
    }
}

fn train(units: Vec<UnitModel>, forces: ForceSwitches, start: Start) -> Train {
    let y = start_states(&units, &start, &forces).expect("initial state");
    Train::new(units, forces, y, Method::Rk4, 0.0).expect("train")
}

/// Runs fixed steps of h for `duration`, returning the samples every `every` steps.
fn run(train: &mut Train, h: f64, duration: f64, every: usize) -> Vec<Vec<UnitSample>> {
    let tol = Tolerance::default();
    let c = Controller {
        h_min: 1e-9,
        h_max: 1.0,
    };
    let n = (duration / h).round() as usize;
    let mut out = vec![train.samples().unwrap()];
    for i in 1..=n {
        train.step(h, &tol, &c).unwrap();
        train.set_time(i as f64 * h);
        if i % every == 0 {
            out.push(train.samples().unwrap());
        }
    }
    out
}

fn artic(u: &UnitModel) -> &Articulated {
    u.as_articulated().expect("an articulated tractor ahead")
}

/// R_Z(θ).
fn rot_z(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// A front-frame point (straight pose, rear body coordinates) at articulation θ,
/// written from docs/model.md §2 alone: H + R_Z(θ)(p0 − H).
fn swung(t: &Articulated, p0: &Vector3<f64>, theta: f64) -> Vector3<f64> {
    t.hinge + rot_z(theta) * (p0 - t.hinge)
}

// ---- Static rest ----------------------------------------------------------------

/// Downward load of the trailers on the tractor's drawbar at rest, from each trailer's
/// moment balance about its front hitch, back to front.
fn drawbar_load(units: &[UnitModel], s: &[UnitSample]) -> f64 {
    let world = |i: usize, b: &Vector3<f64>| s[i].position + s[i].rotation() * b;
    let heading = |i: usize| {
        let g = s[i].angles.z;
        Vector3::new(g.cos(), g.sin(), 0.0)
    };
    let mut behind = 0.0;
    for i in (1..units.len()).rev() {
        let t = units[i].as_trailer().expect("a trailer behind the tractor");
        let along = |a: Vector3<f64>, b: Vector3<f64>| (a - b).dot(&heading(i));
        let m_g = t.chassis.mass * GRAVITY;
        let h = world(i, &t.front_hitch);
        let mut moment = m_g * along(s[i].position, h);
        if let Some(r) = &t.rear_hitch {
            moment += behind * along(world(i, r), h);
        }
        let axle = moment / along(world(i, &t.axle), h);
        behind = m_g + behind - axle;
    }
    behind
}

/// Straight (θ = 0): the axle loads from the moment balance about B of both half-frames'
/// weights, each at its own CM, and the drawbar load.
#[test]
fn static_rest_straight_axle_loads() {
    let units = presets::articulated_train(Steering::STRAIGHT, 0.0);
    let mut tr = train(units.clone(), ForceSwitches::CONSERVATIVE, start(0.0, true));
    let s = tr.samples().unwrap();
    let weight: f64 = units.iter().map(|u| u.mass()).sum::<f64>() * GRAVITY;
    let loads: f64 = s.iter().flat_map(|u| u.wheels.iter().map(|w| w.load)).sum();
    eprintln!("loads {loads:.6} weight {weight:.6}");
    assert!(((loads - weight) / weight).abs() < 1e-9);
    let t = artic(&units[0]);
    let world = |b: &Vector3<f64>| s[0].position + s[0].rotation() * b;
    let g = s[0].angles.z;
    let along =
        |a: Vector3<f64>, b: Vector3<f64>| (a - b).dot(&Vector3::new(g.cos(), g.sin(), 0.0));
    let b = world(&t.rear_axle);
    let behind = drawbar_load(&units, &s);
    let (m_r, m_f) = (t.chassis.mass * GRAVITY, t.front.mass * GRAVITY);
    let moment = m_r * along(s[0].position, b)
        + m_f * along(world(&t.front.cm), b)
        + behind * along(world(&t.rear_hitch.unwrap()), b);
    let front = moment / along(world(&t.front_axle), b);
    let rear = m_r + m_f + behind - front;
    let got_front: f64 = s[0].wheels[..2].iter().map(|w| w.load).sum();
    let got_rear: f64 = s[0].wheels[2..].iter().map(|w| w.load).sum();
    eprintln!("front {got_front:.6} vs {front:.6}, rear {got_rear:.6} vs {rear:.6}");
    assert!(((got_front - front) / front).abs() < 1e-9);
    assert!(((got_rear - rear) / rear).abs() < 1e-9);
}

/// Articulated (θ = 0.3): vertical forces and both horizontal moments about B balance,
/// with the front wheels and the front CM where the hinge has swung them.
#[test]
fn static_rest_articulated_moment_balance() {
    let theta = 0.3;
    let units = presets::articulated_train(Steering::Constant { angle: theta }, 0.0);
    let mut tr = train(units.clone(), ForceSwitches::CONSERVATIVE, start(0.0, true));
    let s = tr.samples().unwrap();
    let weight: f64 = units.iter().map(|u| u.mass()).sum::<f64>() * GRAVITY;
    let loads: f64 = s.iter().flat_map(|u| u.wheels.iter().map(|w| w.load)).sum();
    assert!(((loads - weight) / weight).abs() < 1e-9);
    let t = artic(&units[0]);
    let world = |b: &Vector3<f64>| s[0].position + s[0].rotation() * b;
    let b = world(&t.rear_axle);
    let behind = drawbar_load(&units, &s);
    // Moment about B of the vertical forces (plan components of r × F_z e_z).
    let moment = |p: Vector3<f64>, fz: f64| Vector3::new((p - b).y * fz, -(p - b).x * fz, 0.0);
    let mut sum = moment(s[0].position, -t.chassis.mass * GRAVITY)
        + moment(
            world(&swung(t, &t.front.cm, theta)),
            -t.front.mass * GRAVITY,
        )
        + moment(world(&t.rear_hitch.unwrap()), -behind);
    for (i, (w, ws)) in t.chassis.wheels.iter().zip(&s[0].wheels).enumerate() {
        let c = if i < 2 {
            swung(t, &w.centre, theta)
        } else {
            w.centre
        };
        sum += moment(world(&c), ws.load);
    }
    let scale = t.mass() * GRAVITY * (t.front_axle.x - t.rear_axle.x);
    eprintln!("moment residual {:.3e} of {scale:.3e}", sum.norm());
    assert!(sum.norm() < 1e-9 * scale, "moment residual {}", sum.norm());
    // The turned front half-frame loads its two wheels unequally (not a trivial pose).
    assert!((s[0].wheels[0].load - s[0].wheels[1].load).abs() > 1.0);
}

// ---- Steady turn -----------------------------------------------------------------

/// Radius of the circle through three points (plan view).
fn circumradius(a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>) -> f64 {
    let (ab, bc, ca) = (
        (a - b).xy().norm(),
        (b - c).xy().norm(),
        (c - a).xy().norm(),
    );
    let area2 = ((b - a).xy().perp(&(c - a).xy())).abs();
    ab * bc * ca / (2.0 * area2)
}

/// docs/model.md §8: R_B = (l_f + l_r cos θ)/sin θ, R_A = (l_r + l_f cos θ)/sin θ, each
/// following axle R_i = √(R_{i−1}² + M_{i−1}² − L_i²); 1e-3 relative (pitch effects and
/// what is left of the trailers' settling after 150 s at 1 m/s).
#[test]
fn steady_turn_radii() {
    let theta = 0.25;
    // The hinge off the middle, so that R_A and R_B differ.
    let mut units = presets::articulated_train(Steering::Constant { angle: theta }, 1.0);
    let spec = ArticulatedSpec {
        hinge_ahead_of_rear_axle: 1.4,
        ..presets::jd_9r()
    };
    units[0] = spec.build(Steering::Constant { angle: theta }, 1.0);
    let mut tr = train(units.clone(), ForceSwitches::default(), start(1.0, true));
    let samples = run(&mut tr, 0.01, 150.0, 100);
    let n = samples.len();
    let picks = [n - 31, n - 16, n - 1];
    let radius = |i: usize, body: &dyn Fn(&UnitSample) -> Vector3<f64>| {
        let p: Vec<Vector3<f64>> = picks
            .iter()
            .map(|&k| {
                let s = &samples[k][i];
                s.position + s.rotation() * body(s)
            })
            .collect();
        circumradius(p[0], p[1], p[2])
    };
    let t = artic(&units[0]);
    let (l_r, l_f) = (t.hinge.x - t.rear_axle.x, t.front_axle.x - t.hinge.x);
    let (s, c) = theta.sin_cos();
    let r_b = (l_f + l_r * c) / s;
    let r_a = (l_r + l_f * c) / s;
    let got_b = radius(0, &|_| t.rear_axle);
    let got_a = radius(0, &|_| swung(t, &t.front_axle, theta));
    eprintln!("R_B {got_b:.6} expected {r_b:.6}; R_A {got_a:.6} expected {r_a:.6}");
    assert!((r_a - r_b).abs() > 0.1, "a check that tells A from B");
    assert!(((got_b - r_b) / r_b).abs() < 1e-3);
    assert!(((got_a - r_a) / r_a).abs() < 1e-3);
    let mut expected = r_b;
    let mut m_prev = t.rear_axle.x - t.rear_hitch.unwrap().x;
    for (i, unit) in units.iter().enumerate().skip(1) {
        let tr = unit.as_trailer().unwrap();
        let l = tr.front_hitch.x - tr.axle.x;
        expected = (expected * expected + m_prev * m_prev - l * l).sqrt();
        m_prev = tr.rear_hitch.map_or(0.0, |r| tr.axle.x - r.x);
        let got = radius(i, &|_| tr.axle);
        eprintln!("unit {i}: radius {got:.6} expected {expected:.6}");
        assert!(((got - expected) / expected).abs() < 1e-3);
    }
}

// ---- Energy ----------------------------------------------------------------------

fn energy(s: &[UnitSample]) -> f64 {
    s.iter().map(UnitSample::energy).sum()
}

/// With every dissipation and the drive off, E(t) − E(0) equals the work of the
/// articulation torque (the steering channel), to RK4's error at h = 1 ms: 1e-8 of the
/// kinetic energy (measured ≈ 4e-14; the motion is slow against the step). At constant
/// θ that work stays at rounding and E is conserved.
#[test]
fn energy_balance_with_articulation_work() {
    for (law, moving) in [(Steering::Constant { angle: 0.2 }, false), (HARMONIC, true)] {
        let units = presets::articulated_train(law.clone(), 3.0);
        let mut tr = train(units, ForceSwitches::CONSERVATIVE, start(3.0, true));
        let s = run(&mut tr, 0.001, 20.0, 500);
        let e0 = energy(&s[0]);
        let k0: f64 = s[0].iter().map(|u| u.kinetic).sum();
        let mut worst: f64 = 0.0;
        let mut steering: f64 = 0.0;
        for row in &s {
            let work: f64 = row.iter().map(|u| u.work.total()).sum();
            steering = row.iter().map(|u| u.work[PowerChannel::Steering]).sum();
            assert!((work - steering).abs() <= 1e-12 * k0, "only θ does work");
            worst = worst.max((energy(row) - e0 - work).abs() / k0);
        }
        eprintln!("{law:?}: balance gap {worst:e} of K0 {k0:.1} J, steering work {steering:.3} J");
        assert!(worst < 1e-8, "balance gap {worst:e}");
        if moving {
            // Not trivially closed: the articulation's work is a thousand times the
            // gap's tolerance.
            let peak = s
                .iter()
                .map(|r| {
                    r.iter()
                        .map(|u| u.work[PowerChannel::Steering])
                        .sum::<f64>()
                        .abs()
                })
                .fold(0.0, f64::max);
            assert!(peak > 1e-5 * k0, "steering work peak {peak}");
        } else {
            assert!(steering.abs() < 1e-9 * k0, "steering work {steering}");
        }
    }
}

// ---- Equivalence with the steered tractor at θ ≡ 0 ---------------------------------

/// The steered tractor whose single body has the mass, CM and inertia (parallel axes)
/// of the two half-frames together, with the same wheels, drawbar and governor.
fn equivalent(t: &Articulated) -> Tractor {
    let (m_r, m_f) = (t.chassis.mass, t.front.mass);
    let m = m_r + m_f;
    let cm = t.front.cm * (m_f / m);
    let shift = |j: &Matrix3<f64>, mass: f64, d: Vector3<f64>| {
        j + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * mass
    };
    let inertia =
        shift(&t.chassis.inertia, m_r, -cm) + shift(&t.front.inertia, m_f, t.front.cm - cm);
    let mut wheels = t.chassis.wheels.clone();
    for w in &mut wheels {
        w.centre -= cm;
    }
    Tractor {
        chassis: Chassis {
            mass: m,
            inertia,
            wheels,
        },
        rear_axle: t.rear_axle - cm,
        front_axle: t.front_axle - cm,
        rear_hitch: t.rear_hitch.map(|d| d - cm),
        steering: Steering::STRAIGHT,
        drive: t.drive.clone(),
    }
}

/// At θ ≡ 0 the articulated tractor is one rigid body: with its equivalent steered
/// tractor at ψ ≡ 0 (and the same trailers) it moves alike. Both start from their own
/// undeformed start; positions agree to 1e-8 m over 10 s and 30 m of travel (measured
/// ≈ 2e-9 m: rounding of two differently summed mass matrices, amplified by the
/// tyres' stiff modes), the energies to 1e-9 relative.
#[test]
fn straight_articulated_moves_as_its_rigid_equivalent() {
    let units = presets::articulated_train(Steering::STRAIGHT, 3.0);
    let t = artic(&units[0]);
    // The common CM in the articulated tractor's body frame.
    let cm = t.front.cm * (t.front.mass / t.mass());
    let mut other = units.clone();
    other[0] = UnitModel::Tractor(equivalent(t));
    // Everything on, a disturbed start: undeformed tyres, so every mode moves. The
    // rigid tractor's coordinates are its CM's, placed where the common CM stands.
    let s0 = start(3.0, false);
    let (sh, ch) = s0.heading.sin_cos();
    let s1 = Start {
        x: s0.x + ch * cm.x - sh * cm.y,
        y: s0.y + sh * cm.x + ch * cm.y,
        ..s0
    };
    let mut a = train(units, ForceSwitches::default(), s0);
    let mut b = train(other, ForceSwitches::default(), s1);
    let (sa, sb) = (run(&mut a, 0.01, 10.0, 50), run(&mut b, 0.01, 10.0, 50));
    let mut worst: f64 = 0.0;
    for (ra, rb) in sa.iter().zip(&sb) {
        // The rear CM of one and the common CM of the other: the rear CM is the common
        // CM less R·cm.
        let rear = rb[0].position - rb[0].rotation() * cm;
        worst = worst.max((ra[0].position - rear).norm());
        for (ua, ub) in ra.iter().zip(rb).skip(1) {
            worst = worst.max((ua.position - ub.position).norm());
        }
        let (ea, eb) = (energy(ra), energy(rb));
        assert!((ea - eb).abs() < 1e-9 * ea.abs(), "energy {ea} vs {eb}");
        for (wa, wb) in ra[0].wheels.iter().zip(&rb[0].wheels) {
            assert!((wa.load - wb.load).abs() < 1e-6 * wb.load.abs().max(1.0));
        }
    }
    eprintln!("largest position difference {worst:e} m");
    assert!(worst < 1e-8, "positions differ by {worst:e} m");
    // The run is not trivial: the train moved and bounced.
    let last = &sa.last().unwrap()[0];
    assert!((last.position - sa[0][0].position).norm() > 20.0);
}

// ---- Constraints -------------------------------------------------------------------

/// N1 and N2a (and rolling, for the front wheels swung with θ) recomputed from the
/// outputs under harmonic θ: each residual relative to the speed below 1e-12.
#[test]
fn constraint_residuals_stay_at_rounding() {
    let units = presets::articulated_train(HARMONIC, 3.0);
    let t = artic(&units[0]).clone();
    let mut tr = train(units, ForceSwitches::default(), start(3.0, false));
    let samples = run(&mut tr, 0.005, 10.0, 20);
    let mut worst: f64 = 0.0;
    for s in &samples {
        let u = &s[0];
        let speed = u.velocity.norm();
        let (theta, rate) = (t.steering.angle(u.t), t.steering.rate(u.t));
        let r = u.rotation();
        let w = r * u.omega_body;
        // A point fixed in the rear frame, and one of the front frame (docs/model.md §2:
        // ω_front = ω_rear + θ̇ e_z), both from the outputs.
        let rear_vel = |b: &Vector3<f64>| u.velocity + w.cross(&(r * b));
        let front_vel = |p0: &Vector3<f64>| {
            let arm = swung(&t, p0, theta) - t.hinge;
            rear_vel(&t.hinge) + (w + r * Vector3::z() * rate).cross(&(r * arm))
        };
        let n1 = rear_vel(&t.rear_axle).dot(&(r * Vector3::y())) / speed;
        let n2a = front_vel(&t.front_axle).dot(&(r * rot_z(theta) * Vector3::y())) / speed;
        worst = worst.max(n1.abs()).max(n2a.abs());
        assert!(
            n1.abs() < 1e-12 && n2a.abs() < 1e-12,
            "t {}: N1 {n1:e} N2a {n2a:e}",
            u.t
        );
        for (i, (wheel, ws)) in t.chassis.wheels.iter().zip(&u.wheels).enumerate() {
            let (c, v, h) = if i < 2 {
                let c = u.position + r * swung(&t, &wheel.centre, theta);
                (c, front_vel(&wheel.centre), r * rot_z(theta) * Vector3::x())
            } else {
                let c = u.position + r * wheel.centre;
                (c, rear_vel(&wheel.centre), r * Vector3::x())
            };
            let rolling = v.dot(&h) / c.z;
            assert!((rolling - ws.speed).abs() < 1e-12 * rolling.abs().max(1.0));
        }
    }
    eprintln!("largest N1/N2a residual {worst:e}");
}

// ---- Drive on either axle --------------------------------------------------------

/// Rear, front or both axles driven, every force on under harmonic θ: the governor
/// holds the set speed against resistance and draft (within 2 %), and E(t) − E(0)
/// equals the work of drive, damping, resistance, draft and articulation to RK4's error
/// (1e-6 of the kinetic energy, as the steered tractor's check).
#[test]
fn drive_on_either_axle_or_both() {
    for driven in [Driven::Rear, Driven::Front, Driven::Both] {
        let mut units = presets::articulated_train(HARMONIC, 3.0);
        units[0] = ArticulatedSpec {
            driven,
            ..presets::jd_9r()
        }
        .build(HARMONIC, 3.0);
        let driven_wheels: Vec<bool> = units[0].chassis().wheels.iter().map(|w| w.driven).collect();
        let expect = match driven {
            Driven::Rear => [false, false, true, true],
            Driven::Front => [true, true, false, false],
            Driven::Both => [true; 4],
        };
        assert_eq!(driven_wheels, expect);
        let mut tr = train(units, ForceSwitches::default(), start(3.0, true));
        let s = run(&mut tr, 0.002, 10.0, 250);
        let e0 = energy(&s[0]);
        let k0: f64 = s[0].iter().map(|u| u.kinetic).sum();
        let mut worst: f64 = 0.0;
        for row in &s {
            let work: f64 = row.iter().map(|u| u.work.total()).sum();
            worst = worst.max((energy(row) - e0 - work).abs() / k0);
        }
        let last = &s.last().unwrap()[0];
        let speed = last.velocity_body.x;
        let drive = last.work[PowerChannel::Drive];
        eprintln!(
            "{driven:?}: balance gap {worst:e}, speed {speed:.4} m/s, drive work {drive:.0} J"
        );
        assert!(worst < 1e-6, "{driven:?}: balance gap {worst:e}");
        assert!(
            (last.velocity.norm() - 3.0).abs() < 0.06,
            "{driven:?}: speed {}",
            last.velocity.norm()
        );
        // The drive did real work against the losses.
        assert!(drive > 0.5 * k0, "{driven:?}: drive work {drive}");
    }
}
