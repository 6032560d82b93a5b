//! Statics on a cross slope (docs/model.md §11): the engine's equilibrium start against
//! a Newton–Euler balance written here (forces and moments with the reactions as
//! unknowns), and each unit's balance with its tyre loads, hitch forces and the lateral
//! no-slip reaction along its body y axis.

use dynamics::presets;
use dynamics::*;
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};

const G: f64 = GRAVITY;
const CROSS: f64 = 10.0;

/// R = R_Y(β) R_X(α) R_Z(γ) (docs/model.md §1).
fn krylov(a: &Vector3<f64>) -> Matrix3<f64> {
    let r = |axis, angle| *Rotation3::from_axis_angle(&axis, angle).matrix();
    r(Vector3::y_axis(), a.y) * r(Vector3::x_axis(), a.x) * r(Vector3::z_axis(), a.z)
}

/// The plane H = Y tan σ and its normal (0, −sin σ, cos σ).
fn slope() -> (World, Vector3<f64>) {
    let s = CROSS.to_radians();
    let world = World::on(Ground::plane(0.0, CROSS).unwrap());
    (world, Vector3::new(0.0, -s.sin(), s.cos()))
}

/// The samples at the start, and each unit's CM acceleration there: v(h)/h after one
/// step of h = 1e-5 s from rest (error O(h) of the jerk, far below the tolerances).
fn at_rest(units: Vec<UnitModel>) -> (Vec<UnitSample>, Vec<Vector3<f64>>) {
    let (world, _) = slope();
    let forces = ForceSwitches::CONSERVATIVE;
    let start = Start {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
        speed: 0.0,
        equilibrium: true,
    };
    let y = start_states_in(&units, &start, &forces, &world).unwrap();
    let mut tr = Train::new(units, forces, y, Method::Rk4, 0.0)
        .unwrap()
        .in_world(world);
    let s = tr.samples().unwrap();
    let h = 1e-5;
    let c = Controller {
        h_min: 1e-9,
        h_max: 1.0,
    };
    tr.step(h, &Tolerance::default(), &c).unwrap();
    tr.set_time(h);
    let a = tr
        .samples()
        .unwrap()
        .iter()
        .map(|u| u.velocity / h)
        .collect();
    (s, a)
}

/// The tractor alone on the cross slope, by Newton–Euler: unknowns heave Z, Krylov
/// angles α, β (plan position and heading held as the engine holds them), the lateral
/// reactions λ_B at B and λ_A at A along body y (N1, N2 at ψ = 0) and a brake b along
/// body x at B; equations: the force and the moment about the CM vanish. Tyre loads
/// c (r0 − d) along n, d = n·(C + R w) the centre's distance from the plane.
#[test]
fn tractor_on_a_cross_slope_stands_on_its_springs() {
    let units = vec![presets::paper_train(Steering::STRAIGHT, 0.0, 0).remove(0)];
    let (s, _) = at_rest(units.clone());
    let t = units[0].as_tractor().unwrap().clone();
    let (_, n) = slope();
    let m = t.chassis.mass;
    let residual = |x: &DVector<f64>| -> (DVector<f64>, Vec<f64>) {
        let r = krylov(&Vector3::new(x[1], x[2], 0.0));
        let c = Vector3::new(0.0, 0.0, x[0]);
        let (ey, ex) = (r * Vector3::y(), r * Vector3::x());
        let mut f = Vector3::new(0.0, 0.0, -m * G) + (x[3] + x[4]) * ey + x[5] * ex;
        let (b, a) = (r * t.rear_axle, r * t.front_axle);
        let mut mo = b.cross(&(x[3] * ey + x[5] * ex)) + a.cross(&(x[4] * ey));
        let mut loads = Vec::new();
        for w in &t.chassis.wheels {
            let arm = r * w.centre;
            let load = w.stiffness * (w.radius - n.dot(&(c + arm)));
            f += load * n;
            mo += arm.cross(&(load * n));
            loads.push(load);
        }
        (
            DVector::from_iterator(6, f.iter().chain(mo.iter()).copied()),
            loads,
        )
    };
    let s0 = CROSS.to_radians();
    let mut x = DVector::from_vec(vec![1.25 / s0.cos(), s0, 0.0, 0.0, 0.0, 0.0]);
    for _ in 0..30 {
        let (r0, _) = residual(&x);
        let mut j = DMatrix::zeros(6, 6);
        for k in 0..6 {
            let h = if k < 3 { 1e-7 } else { 1.0 };
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k] += h;
            xm[k] -= h;
            j.set_column(k, &((residual(&xp).0 - residual(&xm).0) / (2.0 * h)));
        }
        x -= j.lu().solve(&r0).unwrap();
    }
    let (r, loads) = residual(&x);
    assert!(r.amax() < 1e-6, "Newton–Euler residual {}", r.amax());
    let weight = m * G;
    for (w, (engine, mine)) in s[0].wheels.iter().zip(&loads).enumerate() {
        // The engine's equilibrium converges to 1e-9 of the weight; 1e-8 leaves margin.
        assert!(
            (engine.load - mine).abs() < 1e-8 * weight,
            "wheel {w}: engine {} against {mine}",
            engine.load
        );
    }
    // Left (11, 21) against right (12, 22): the downhill side, right (−Y), carries more.
    let (left, right) = (loads[0] + loads[2], loads[1] + loads[3]);
    let total: f64 = loads.iter().sum();
    let correction = total / (weight * s0.cos()) - 1.0;
    eprintln!(
        "left {left:.1} N, right {right:.1} N, Σ N / (m g cos σ) − 1 = {:.4} %",
        100.0 * correction
    );
    assert!(right > left * 1.05);
    // The lateral reactions along body y, tilted with the body's roll on its springs,
    // carry part of the weight's normal component: Σ N = m g cos σ − λ (e_y · n).
    let ey = krylov(&Vector3::new(x[1], x[2], 0.0)) * Vector3::y();
    let ex = krylov(&Vector3::new(x[1], x[2], 0.0)) * Vector3::x();
    let predicted = weight * s0.cos() - (x[3] + x[4]) * ey.dot(&n) - x[5] * ex.dot(&n);
    assert!((total - predicted).abs() < 1e-8 * weight);
    assert!(
        correction.abs() > 1e-5,
        "the correction is there: {correction:e}"
    );
}

/// Σ I_w / r0² of a unit's wheels: the spin inertia an acceleration along h meets.
fn tr_spin(u: &UnitModel) -> f64 {
    let w = &u.chassis().wheels;
    w.iter()
        .map(|w| w.axial_inertia / (w.radius * w.radius))
        .sum()
}

/// Force on unit i from the unit ahead (−its own hitch force) and from the one behind.
fn hitch_forces(s: &[UnitSample], i: usize) -> Vector3<f64> {
    let ahead = s[i].hitch_force.map_or(Vector3::zeros(), |h| -h);
    let behind = s.get(i + 1).and_then(|u| u.hitch_force).unwrap_or_default();
    ahead + behind
}

/// The paper's train on the cross slope: each unit's weight, tyre loads (along n) and
/// hitch forces leave only its no-slip reaction along body y (and, on the tractor, the
/// brake along body x). The model has no brake, so the train starts to creep along the
/// tractor's heading (a ≈ 1e-5 m/s²); the hitch forces carry that creep's inertia, and
/// each unit's balance includes m a_C. Then Σ N against m g cos σ with that correction.
#[test]
fn each_unit_of_the_train_balances_its_weight_on_a_cross_slope() {
    let units = presets::paper_train(Steering::STRAIGHT, 0.0, 0);
    let (s, acc) = at_rest(units.clone());
    let (_, n) = slope();
    let g = Vector3::new(0.0, 0.0, -G);
    let weight: f64 = units.iter().map(|u| u.mass()).sum::<f64>() * G;
    let (mut total, mut normal_of_reactions, mut inertia) = (0.0, 0.0, 0.0);
    for (i, (u, su)) in units.iter().zip(&s).enumerate() {
        let r = su.rotation();
        let loads: f64 = su.wheels.iter().map(|w| w.load).sum();
        total += loads;
        inertia += u.mass() * acc[i].dot(&n);
        let f = u.mass() * (g - acc[i]) + loads * n + hitch_forces(&s, i);
        eprintln!("unit {i}: a = {:e} m/s²", acc[i].norm());
        let (ex, ey, ez) = (r * Vector3::x(), r * Vector3::y(), r * Vector3::z());
        // Newton on the static conditions stops at 1e-9 of the weight.
        let tol = 1e-8 * weight;
        assert!(
            f.dot(&ez).abs() < tol,
            "unit {i}: body-z force {:e}",
            f.dot(&ez)
        );
        // The reactions are −f: along body y, and along body x the tractor's brake and,
        // as the train creeps, the wheels' spin inertia (I_w a / r² along h).
        normal_of_reactions -= f.dot(&ey) * ey.dot(&n) + f.dot(&ex) * ex.dot(&n);
        let creep = tr_spin(u) * acc[i].norm();
        assert!(
            f.dot(&ex).abs() < tol + 2.0 * creep,
            "unit {i}: body-x {:e}",
            f.dot(&ex)
        );
    }
    let cos = CROSS.to_radians().cos();
    let correction = total / (weight * cos) - 1.0;
    eprintln!("Σ N / (m g cos σ) − 1 = {:.4} %", 100.0 * correction);
    // Along n: Σ N = m g cos σ − (the reactions' normal part) + Σ m a_C · n.
    let predicted = weight * cos - normal_of_reactions + inertia;
    assert!(
        (total - predicted).abs() < 1e-8 * weight,
        "{total} against {predicted}"
    );
    // The size the issue expects for this train at 10°: about 0.07 %.
    assert!(
        (2e-4..2e-3).contains(&correction.abs()),
        "correction {:.4} %",
        100.0 * correction
    );
}

/// The equilibrium start converges on steep planes and on rough ground: every tyre
/// loaded, and the loads' sum within 1 % of the weight's normal component (the lateral
/// reactions' share stays well below that at these slopes).
#[test]
fn the_start_stands_on_steep_and_rough_ground() {
    let cases = [
        (Ground::plane(25.0, 0.0).unwrap(), 25.0f64),
        (Ground::plane(0.0, 20.0).unwrap(), 20.0),
        (Ground::fall_line(135.0, 15.0).unwrap(), 15.0),
        (
            Ground::plane(3.0, 4.0)
                .unwrap()
                .with_roughness(IsoClass::D, 5),
            5.0,
        ),
    ];
    for (ground, slope) in cases {
        let units = presets::paper_train(Steering::STRAIGHT, 0.0, 0);
        let weight: f64 = units.iter().map(|u| u.mass()).sum::<f64>() * G;
        let start = Start {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
            speed: 0.0,
            equilibrium: true,
        };
        let forces = ForceSwitches::CONSERVATIVE;
        let world = World::on(ground);
        let y = start_states_in(&units, &start, &forces, &world).unwrap();
        let s = Train::new(units, forces, y, Method::Rk4, 0.0)
            .unwrap()
            .in_world(world)
            .samples()
            .unwrap();
        let loads: Vec<f64> = s
            .iter()
            .flat_map(|u| u.wheels.iter().map(|w| w.load))
            .collect();
        assert!(loads.iter().all(|&n| n > 0.0), "{loads:?}");
        let ratio = loads.iter().sum::<f64>() / (weight * slope.to_radians().cos());
        eprintln!("slope {slope}°: Σ N / (m g cos σ) = {ratio:.5}");
        assert!((ratio - 1.0).abs() < 0.01, "slope {slope}°: {ratio}");
    }
}
