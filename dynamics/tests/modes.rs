//! The train linearised (docs/model.md §13): its exact Jacobian against independent
//! finite differences of the same equations; its modes against the closed forms of the
//! two-degree-of-freedom bounce and pitch and of a towed trailer's yaw, against the free
//! response of time-domain runs, and its stability against the runs'.

use dynamics::presets::{self, HARMONIC};
use dynamics::tyre;
use dynamics::*;

/// A train's state after `duration` s of a run from its start, and the time: a state in
/// motion, tyres deflected, every force at work.
fn running(units: Vec<UnitModel>, start: &Start, duration: f64) -> (Vec<UnitModel>, f64, Vec<f64>) {
    let forces = ForceSwitches::default();
    let y = start_states(&units, start, &forces).expect("start");
    let mut train = Train::new(units.clone(), forces, y, Method::Rk4, 0.0).expect("train");
    let h = 0.002;
    let (tol, c) = (
        Tolerance::default(),
        Controller {
            h_min: 1e-9,
            h_max: 1.0,
        },
    );
    let n = (duration / h).round() as usize;
    for i in 1..=n {
        train.step(h, &tol, &c).expect("step");
        train.set_time(i as f64 * h);
    }
    let y = (0..units.len())
        .flat_map(|i| train.state(i).to_vec())
        .collect();
    (units, train.time(), y)
}

const START: Start = Start {
    x: 0.0,
    y: 0.0,
    heading: 0.0,
    speed: 3.0,
    equilibrium: true,
};

/// The exact Jacobian's columns against central differences of f with step
/// h_j = 10⁻⁵ max(1, |y_j|): truncation O(h²) ≈ 10⁻¹⁰ and roundoff ≈ 10⁻¹⁶ |f| / h ≈
/// 10⁻¹¹ |f| (at 10⁻⁶ the roundoff of a hitch row reached 2·10⁻⁶, at 10⁻⁴ and 10⁻⁵ the
/// two steps agree to 10⁻⁷), below the tolerance: 10⁻⁶ of the column's largest entry (a
/// column that vanishes, such as a cyclic coordinate's, against 10⁻⁶ of the whole
/// Jacobian's).
fn jacobian_matches_differences(units: Vec<UnitModel>, duration: f64) {
    let (units, t, y) = running(units, &START, duration);
    let world = World::default();
    let mut eq = Tangent::new(&units, ForceSwitches::default(), &world).unwrap();
    let n = eq.len();
    assert_eq!(n, y.len());
    let all: Vec<usize> = (0..n).collect();
    let jac = eq.jacobian(t, &y, &all).unwrap();
    let scale = jac.amax();
    assert!(scale > 0.0);
    let mut worst: f64 = 0.0;
    for j in 0..n {
        let h = 1e-5 * y[j].abs().max(1.0);
        let mut yp = y.clone();
        yp[j] += h;
        let fp = eq.rates(t, &yp).unwrap();
        yp[j] = y[j] - h;
        let fm = eq.rates(t, &yp).unwrap();
        let col = jac.column(j);
        let reference = col.amax().max(1e-6 * scale);
        for i in 0..n {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let e = (col[i] - fd).abs() / reference;
            worst = worst.max(e);
            assert!(
                e < 1e-6,
                "∂f_{i}/∂y_{j}: exact {} against differences {fd} ({e:.2e} of {reference:.3e})",
                col[i]
            );
        }
    }
    eprintln!("{n} states: worst relative difference {worst:.2e}");
}

#[test]
fn the_jacobian_of_the_rolling_train_is_its_derivative() {
    jacobian_matches_differences(presets::paper_train(HARMONIC, 3.0, 0), 1.0);
}

#[test]
fn the_jacobian_of_the_train_on_slipping_tyres_is_its_derivative() {
    let forces = ForceSwitches::default();
    let units = presets::on_slipping_tyres(presets::paper_train(HARMONIC, 3.0, 0), &START, &forces);
    jacobian_matches_differences(units, 1.0);
}

#[test]
fn the_jacobian_of_the_articulated_train_is_its_derivative() {
    jacobian_matches_differences(
        presets::articulated_train(Steering::Constant { angle: 0.1 }, 3.0),
        1.0,
    );
}

fn names(n: usize) -> Vec<String> {
    ["tractor", "hopper", "seeder"]
        .iter()
        .take(n)
        .map(|s| s.to_string())
        .collect()
}

/// The eigenvalue of `a` nearest λ, and its distance relative to |λ|.
fn nearest(a: &modes::Analysis, re: f64, im: f64) -> (&modes::Mode, f64) {
    let lambda = nalgebra::Complex::new(re, im);
    let d = |m: &modes::Mode| (m.eigenvalue() - lambda).norm() / lambda.norm();
    let m = (a.modes.iter())
        .min_by(|x, y| d(x).total_cmp(&d(y)))
        .expect("modes");
    (m, d(m))
}

/// A lone tractor coasting on four equal tyres without damping, resistance or wheel
/// inertia, its CM at the height of the wheel centres, 1.2 m behind the front axle and
/// 1.8 m ahead of the rear: bounce and pitch couple through the stiffnesses' moment
/// 2c (b − a). The two-degree-of-freedom closed form (heave z and pitch β of a rigid body
/// on vertical springs): M = diag(m, I_yy), K the Hessian of the potential at the static
/// pose, which this test finds itself (force and moment balance, β₀ ≈ 8 mrad), and
/// det(K − ω² M) = 0 a quadratic in ω². Tolerance 10⁻⁸ of the frequency: the two are the
/// same linear system, up to roundoff of the pose (they agree to 2·10⁻¹⁵).
#[test]
fn a_rigid_tractor_bounces_and_pitches_as_the_two_degree_of_freedom_model() {
    let (m, iyy, ixx) = (10_000.0, 20_000.0, 8_000.0);
    let (a, b, r0, c, track) = (1.2, 1.8, 0.9, 400e3, 2.0);
    let tyre = TyreSpec {
        radius: r0,
        stiffness: c,
        damping: 0.0,
        rolling_resistance: 0.0,
        axial_inertia: 0.0,
        transverse_inertia: Some(0.0),
    };
    let spec = TractorSpec {
        mass: m,
        inertia: [ixx, iyy, 25_000.0],
        wheelbase: a + b,
        cm_ahead_of_rear_axle: b,
        cm_height: r0,
        track,
        hitch_behind_rear_axle: 1.0,
        hitch_height: 0.5,
        front_tyre: tyre.clone(),
        rear_tyre: tyre,
        ..presets::jd_8345r()
    };
    let units = vec![spec.build(Steering::Constant { angle: 0.0 }, 3.0)];
    let forces = ForceSwitches {
        tyre_damping: false,
        rolling_resistance: false,
        drive: false,
        ..ForceSwitches::default()
    };
    let an = modes::analyse(&units, forces, &World::default(), 3.0, &names(1)).unwrap();

    // The static pose: 2 c Σ_axles D = m g and Σ_axles p_x cos β c D = 0, with
    // D = r0 − z + p_x sin β the deflection of a wheel at p_x (front +a, rear −b).
    let g = GRAVITY;
    let px = [a, -b];
    let (mut z, mut beta) = (r0 - m * g / (4.0 * c), 0.0f64);
    for _ in 0..50 {
        let d = |p: f64| r0 - z + p * beta.sin();
        let f1: f64 = px.iter().map(|&p| 2.0 * c * d(p)).sum::<f64>() - m * g;
        let f2: f64 = px.iter().map(|&p| p * beta.cos() * c * d(p)).sum();
        let j11: f64 = -4.0 * c;
        let j12: f64 = px.iter().map(|&p| 2.0 * c * p * beta.cos()).sum();
        let j21: f64 = px.iter().map(|&p| -p * beta.cos() * c).sum();
        let j22: f64 = (px.iter())
            .map(|&p| -p * beta.sin() * c * d(p) + p * beta.cos() * c * p * beta.cos())
            .sum();
        let det = j11 * j22 - j12 * j21;
        z -= (j22 * f1 - j12 * f2) / det;
        beta -= (-j21 * f1 + j11 * f2) / det;
    }
    // The Hessian of V = Σ ½ c D² + m g z at the pose (two wheels per axle).
    let d = |p: f64| r0 - z + p * beta.sin();
    let kzz = 4.0 * c;
    let kzb: f64 = px.iter().map(|&p| -2.0 * c * p * beta.cos()).sum();
    let kbb: f64 = (px.iter())
        .map(|&p| 2.0 * c * ((p * beta.cos()).powi(2) - d(p) * p * beta.sin()))
        .sum();
    let (qa, qb, qc) = (m * iyy, -(kzz * iyy + kbb * m), kzz * kbb - kzb * kzb);
    let root = (qb * qb - 4.0 * qa * qc).sqrt();
    let omegas = [
        ((-qb - root) / (2.0 * qa)).sqrt(),
        ((-qb + root) / (2.0 * qa)).sqrt(),
    ];
    for (omega, want) in [(omegas[0], "bounce"), (omegas[1], "pitch")] {
        let (mode, gap) = nearest(&an, 0.0, omega);
        eprintln!(
            "{want}: ω = {omega:.9} rad/s, engine {:.9} ({gap:.1e}), {}",
            mode.im, mode.name
        );
        assert!(
            gap < 1e-8,
            "{want}: ω = {omega} rad/s, the engine's nearest {:?}",
            mode.eigenvalue()
        );
        assert!(mode.name.contains(want), "{want} named {}", mode.name);
    }
}

/// A linear tyre of cornering stiffness `c_alpha` [N/rad], no relaxation.
fn cornering(c_alpha: f64) -> tyre::SlipTyre {
    tyre::SlipTyre {
        law: tyre::TyreLaw::Linear(tyre::LinearTyre {
            longitudinal_stiffness: 50e3,
            cornering_stiffness: c_alpha,
            mu_x: 0.8,
            mu_y: 0.8,
        }),
        relaxation_length: 0.0,
        size: None,
    }
}

/// A single-axle trailer on linear tyres (C_α = 20 kN/rad each, no relaxation) behind a
/// rolling tractor ten thousand times the paper's mass, inertia and tyre stiffness, so
/// that the hitch runs on a straight line at constant speed, level with the trailer's CM.
/// Its yaw about the hitch is the one-degree-of-freedom model I_H θ̈ + (C L²/v) θ̇ + C L θ
/// = 0, with C the axle's cornering stiffness, L the hitch's distance from the axle and
/// I_H = J_z + Σ I_t + m c² the yaw inertia about the hitch (c its distance from the CM).
/// At 10 m/s: ω_n = 2.55 rad/s, ζ = 0.38. The engine's λ agrees to 3·10⁻⁴ (1.5·10⁻⁴ at
/// 20 m/s: the gap falls as 1/v, a damping the closed form leaves out, from the slip the
/// trailer's roll on its tyres adds; stiffening the tyres tenfold took it from 2.4·10⁻³
/// to this). Tolerance 10⁻³ of λ and of ζ.
#[test]
fn a_towed_trailer_yaws_as_the_one_degree_of_freedom_model() {
    let heavy = 1e4;
    let mut tractor = presets::jd_8345r();
    tractor.hitch_height = 0.395;
    tractor.mass *= heavy;
    tractor.inertia = tractor.inertia.map(|j| j * heavy);
    for t in [&mut tractor.front_tyre, &mut tractor.rear_tyre] {
        t.stiffness *= heavy;
        t.damping *= heavy;
        t.axial_inertia *= heavy;
    }
    let (m, jz, l, cm_ahead, it) = (2000.0, 6000.0, 3.0, 0.5, 0.5);
    let trailer = TrailerSpec {
        mass: m,
        inertia: [1500.0, 3000.0, jz],
        hitch_to_axle: l,
        cm_ahead_of_axle: cm_ahead,
        cm_height: 0.4,
        wheel_y: vec![0.9, -0.9],
        tyre: TyreSpec {
            radius: 0.4,
            stiffness: 2e6,
            damping: 2e3,
            rolling_resistance: 0.0,
            axial_inertia: 0.1,
            transverse_inertia: Some(it),
        },
        rear_hitch_behind_axle: None,
        rear_hitch_height: None,
        draft: None,
    };
    let c_alpha = 20e3;
    let units = vec![
        tractor.build(Steering::Constant { angle: 0.0 }, 10.0),
        trailer
            .build(tractor.hitch_height, 1)
            .with_tyres(|_| Some(cornering(c_alpha))),
    ];
    let forces = ForceSwitches {
        rolling_resistance: false,
        drive: false,
        ..ForceSwitches::default()
    };
    let v = 10.0;
    let an = modes::analyse(&units, forces, &World::default(), v, &names(2)).unwrap();
    let (c, arm) = (2.0 * c_alpha, l - cm_ahead);
    let ih = jz + 2.0 * it + m * arm * arm;
    let wn = (c * l / ih).sqrt();
    let zeta = c * l * l / (v * ih) / (2.0 * wn);
    let (re, im) = (-zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
    let (mode, gap) = nearest(&an, re, im);
    eprintln!(
        "yaw: λ = {re:.6} + {im:.6}i (ζ {zeta:.4}), engine {:.6} + {:.6}i (ζ {:.4}), {gap:.1e}, {}",
        mode.re, mode.im, mode.damping, mode.name
    );
    assert!(
        gap < 1e-3,
        "the trailer's yaw: λ = {re} + {im}i, engine {:?}",
        mode.eigenvalue()
    );
    assert!((mode.damping - zeta).abs() < 1e-3 * zeta);
    assert_eq!(mode.name, "yaw of hopper");
}
