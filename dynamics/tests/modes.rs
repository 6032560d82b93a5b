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
    let an = modes::analyse(
        &units,
        forces,
        &World::default(),
        3.0,
        modes::About::Straight,
        &names(1),
    )
    .unwrap();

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
    let an = modes::analyse(
        &units,
        forces,
        &World::default(),
        v,
        modes::About::Straight,
        &names(2),
    )
    .unwrap();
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
    // Named units: one name each, or the analysis says so.
    let e = modes::analyse(
        &units,
        forces,
        &World::default(),
        v,
        modes::About::Straight,
        &names(1),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("1 names for 2 units"), "{e}");
}

/// A run of `units` from the steady straight run at `speed`, perturbed along `mode` by
/// `size` metres of its largest displacement, for `duration` s at RK4 steps of `h`: the
/// mode's coordinate η(t) = w^H (y(t) − y₀) each step (w the left eigenvector).
fn free_response(
    an: &modes::Analysis,
    mode: &modes::Mode,
    forces: ForceSwitches,
    size: f64,
    duration: f64,
    h: f64,
) -> Vec<(f64, nalgebra::Complex<f64>)> {
    let steady = &an.steady;
    let y0 = &steady.y;
    let y: Vec<f64> = (y0.iter().zip(&mode.shape))
        .map(|(y, v)| y + size * v.re)
        .collect();
    let eq = Tangent::new(&steady.units, forces, &World::default()).unwrap();
    let split: Vec<Vec<f64>> = (0..steady.units.len())
        .map(|i| {
            let end = if i + 1 < steady.units.len() {
                eq.offset(i + 1)
            } else {
                eq.len()
            };
            y[eq.offset(i)..end].to_vec()
        })
        .collect();
    let mut train = Train::new(steady.units.clone(), forces, split, Method::Rk4, 0.0).unwrap();
    let (tol, c) = (
        Tolerance::default(),
        Controller {
            h_min: 1e-9,
            h_max: 1.0,
        },
    );
    let eta = |train: &Train| {
        let y: Vec<f64> = (0..steady.units.len())
            .flat_map(|i| train.state(i).to_vec())
            .collect();
        (steady.read.iter())
            .map(|&i| mode.left[i].conj() * (y[i] - y0[i]))
            .sum::<nalgebra::Complex<f64>>()
    };
    let mut out = vec![(0.0, eta(&train))];
    let n = (duration / h).round() as usize;
    for k in 1..=n {
        train.step(h, &tol, &c).unwrap();
        train.set_time(k as f64 * h);
        out.push((k as f64 * h, eta(&train)));
    }
    out
}

/// λ fitted to η(t) = η₀ e^{λt}: least-squares lines through ln |η| (the real part) and
/// the unwrapped phase of η (the imaginary part).
fn fit(eta: &[(f64, nalgebra::Complex<f64>)]) -> nalgebra::Complex<f64> {
    let mut phase = Vec::with_capacity(eta.len());
    let mut last: f64 = eta[0].1.arg();
    let mut turns = 0.0;
    for (_, e) in eta {
        let a = e.arg();
        if a - last > std::f64::consts::PI {
            turns -= std::f64::consts::TAU;
        } else if last - a > std::f64::consts::PI {
            turns += std::f64::consts::TAU;
        }
        last = a;
        phase.push(a + turns);
    }
    let line = |ys: &[f64]| {
        let n = ys.len() as f64;
        let (st, sy) = (eta.iter().map(|p| p.0).sum::<f64>(), ys.iter().sum::<f64>());
        let stt: f64 = eta.iter().map(|p| p.0 * p.0).sum();
        let sty: f64 = eta.iter().zip(ys).map(|(p, y)| p.0 * y).sum();
        (n * sty - st * sy) / (n * stt - st * st)
    };
    let logs: Vec<f64> = eta.iter().map(|p| p.1.norm().ln()).collect();
    nalgebra::Complex::new(line(&logs), line(&phase))
}

/// Each lightly damped mode (ζ < 0.3) of the paper's train at 3 m/s, on rolling tyres and
/// on slipping ones: a time-domain run of the full equations from the steady run,
/// perturbed by 1 mm along the mode, decays and turns at the predicted λ. The fit over
/// three periods (RK4 at 1 ms, far inside its accuracy at these frequencies) agrees to
/// 1 % of |λ| (the tolerance); the perturbation's nonlinear part is of order 10⁻³.
#[test]
fn the_free_response_decays_and_turns_as_the_modes_predict() {
    let forces = ForceSwitches::default();
    for units in [
        presets::paper_train(HARMONIC, 3.0, 0),
        presets::on_slipping_tyres(presets::paper_train(HARMONIC, 3.0, 0), &START, &forces),
    ] {
        let an = modes::analyse(
            &units,
            forces,
            &World::default(),
            3.0,
            modes::About::Straight,
            &names(3),
        )
        .unwrap();
        let mut checked = 0;
        for mode in an
            .modes
            .iter()
            .filter(|m| !m.neutral && m.im > 0.0 && m.damping < 0.3)
        {
            let period = std::f64::consts::TAU / mode.im;
            let eta = free_response(&an, mode, forces, 1e-3, 3.0 * period, 1e-3);
            let got = fit(&eta);
            let gap = (got - mode.eigenvalue()).norm() / mode.eigenvalue().norm();
            eprintln!(
                "{:32} λ {:9.4} {:+9.4}i, run {:9.4} {:+9.4}i ({gap:.1e})",
                mode.name, mode.re, mode.im, got.re, got.im
            );
            assert!(
                gap < 0.01,
                "{}: λ = {:?}, the run's {got:?}",
                mode.name,
                mode.eigenvalue()
            );
            checked += 1;
        }
        assert!(checked >= 5, "{checked} modes checked");
    }
}

/// The paper's tractor on slipping tyres towing a hopper whose CM sits 0.8 m behind its
/// axle: its yaw snakes above a critical speed. At 6 m/s the modes are stable and at
/// 10.5 m/s one grows; a time-domain run from the steady run, the hopper's yaw rate
/// kicked by 10⁻⁴ rad/s (a disturbance, not a mode), agrees: the articulation angle's
/// deviation (the hopper's heading less the tractor's, free of the neutral turn of the
/// whole train) over the last 5 of 25 s is below (stable) or above (unstable) that over
/// the first 5. And the critical speed the bisection finds lies between the two.
#[test]
fn the_modes_are_stable_where_the_run_is_and_not_where_it_is_not() {
    let forces = ForceSwitches::default();
    let mut hopper = presets::jd_1910();
    hopper.cm_ahead_of_axle = -0.8;
    let tractor = presets::jd_8345r();
    let units = presets::on_slipping_tyres(
        vec![
            tractor.build(Steering::Constant { angle: 0.0 }, 3.0),
            hopper.build(tractor.hitch_height, 1),
        ],
        &START,
        &forces,
    );
    let modes::SpeedSweep {
        analyses, critical, ..
    } = modes::sweep(
        &units,
        forces,
        &World::default(),
        &[6.0, 10.5],
        modes::About::Straight,
        &names(2),
        1e-3,
    )
    .unwrap();
    for an in &analyses {
        let unstable = an.modes.iter().any(|m| m.unstable());
        let mut y = an.steady.y.clone();
        let eq = Tangent::new(&an.steady.units, forces, &World::default()).unwrap();
        let (hop, yaw_rate) = (eq.offset(1), eq.offset(1) + 3 + 2);
        y[yaw_rate] += 1e-4;
        let split = vec![y[..hop].to_vec(), y[hop..].to_vec()];
        let mut train =
            Train::new(an.steady.units.clone(), forces, split, Method::Rk4, 0.0).unwrap();
        let (tol, c) = (
            Tolerance::default(),
            Controller {
                h_min: 1e-9,
                h_max: 1.0,
            },
        );
        let h = 2e-3;
        let articulation = |y: &[f64], t: &[f64]| y[2] - t[5];
        let steady = articulation(&an.steady.y[hop..], &an.steady.y[..hop]);
        let heading = |train: &Train| articulation(train.state(1), train.state(0)) - steady;
        let (mut early, mut late): (f64, f64) = (0.0, 0.0);
        for k in 1..=(25.0 / h) as usize {
            train.step(h, &tol, &c).unwrap();
            train.set_time(k as f64 * h);
            let t = k as f64 * h;
            let d = heading(&train).abs();
            if t <= 5.0 {
                early = early.max(d);
            } else if t > 20.0 {
                late = late.max(d);
            }
        }
        eprintln!(
            "{} m/s: least stable {:?}, heading deviation {early:.2e} early, {late:.2e} late",
            an.speed,
            an.least_stable().map(|m| (m.re, m.im, &m.name))
        );
        assert_eq!(unstable, late > early, "at {} m/s", an.speed);
    }
    assert!(!analyses[0].modes.iter().any(|m| m.unstable()));
    assert!(analyses[1].modes.iter().any(|m| m.unstable()));
    assert_eq!(critical.len(), 1, "{critical:?}");
    let k = &critical[0];
    assert!(
        k.onset && k.speed > 6.0 && k.speed < 10.5 && k.tolerance <= 1e-3,
        "{k:?}"
    );
    assert!(k.mode.contains("yaw"), "{k:?}");
    eprintln!("critical speed {k:?}");
}

/// The steady turn: where a run settles, and its modes as the turn vanishes.
#[path = "modes/turn.rs"]
mod turn;
