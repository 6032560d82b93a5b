//! Physics checks of docs/model.md §8 and issue #2, each against something independent of
//! the engine: a hand-computed moment balance, the analytic turning radii, energy
//! conservation, central differences, and a tight reference solution.

use dynamics::presets::{self, HARMONIC};
use dynamics::*;
use nalgebra::Vector3;

fn start(speed: f64, equilibrium: bool) -> Start {
    Start {
        x: 0.0,
        y: 0.0,
        heading: 0.3,
        speed,
        equilibrium,
    }
}

fn train(units: Vec<UnitModel>, forces: ForceSwitches, start: Start, method: Method) -> Train {
    let y = start_states(&units, &start, &forces).expect("initial state");
    Train::new(units, forces, y, method, 0.0).expect("train")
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

fn total_energy(s: &[UnitSample]) -> f64 {
    s.iter().map(UnitSample::energy).sum()
}

fn chassis(u: &UnitModel) -> &Chassis {
    u.chassis()
}

// ---- 2. Static rest -------------------------------------------------------------

/// Axle loads from the moment balance of each unit about its hitches in the
/// equilibrium pose, back to front, using only geometry and the weights.
fn check_static_rest(units: Vec<UnitModel>) {
    let forces = ForceSwitches::CONSERVATIVE;
    let mut tr = train(units.clone(), forces, start(0.0, true), Method::Rk4);
    let s = tr.samples().unwrap();
    let weight: f64 = units.iter().map(|u| chassis(u).mass).sum::<f64>() * GRAVITY;
    let loads: f64 = s.iter().flat_map(|u| u.wheels.iter().map(|w| w.load)).sum();
    assert!(
        ((loads - weight) / weight).abs() < 1e-9,
        "loads {loads} weight {weight}"
    );

    // World points of each unit in its equilibrium pose.
    let world =
        |i: usize, body: &Vector3<f64>| -> Vector3<f64> { s[i].position + s[i].rotation() * body };
    let heading = Vector3::new(s[0].angles.z.cos(), s[0].angles.z.sin(), 0.0);
    let along = |a: Vector3<f64>, b: Vector3<f64>| (a - b).dot(&heading);
    let axle_load = |i: usize| s[i].wheels.iter().map(|w| w.load).sum::<f64>();
    // Downward load on the rear hitch of unit i from the units behind.
    let mut behind = 0.0;
    for i in (1..units.len()).rev() {
        let t = units[i].as_trailer().expect("a trailer behind the tractor");
        let m_g = t.chassis.mass * GRAVITY;
        let h = world(i, &t.front_hitch);
        let mut moment = m_g * along(s[i].position, h);
        if let Some(r) = &t.rear_hitch {
            moment += behind * along(world(i, r), h);
        }
        let expected = moment / along(world(i, &t.axle), h);
        let got = axle_load(i);
        assert!(
            ((got - expected) / expected).abs() < 1e-9,
            "unit {i}: axle {got} expected {expected}"
        );
        behind = m_g + behind - expected;
    }
    let t = units[0].as_tractor().expect("a tractor ahead");
    let b = world(0, &t.rear_axle);
    let a = world(0, &t.front_axle);
    let m_g = t.chassis.mass * GRAVITY;
    let d = world(0, &t.rear_hitch.unwrap());
    let front = (m_g * along(s[0].position, b) + behind * along(d, b)) / along(a, b);
    let rear = m_g + behind - front;
    eprintln!("tractor axles: front {front:.3} rear {rear:.3} (hitch load {behind:.3})");
    let got_front: f64 = s[0].wheels[..2].iter().map(|w| w.load).sum();
    let got_rear: f64 = s[0].wheels[2..].iter().map(|w| w.load).sum();
    assert!(
        ((got_front - front) / front).abs() < 1e-9,
        "front {got_front} vs {front}"
    );
    assert!(
        ((got_rear - rear) / rear).abs() < 1e-9,
        "rear {got_rear} vs {rear}"
    );
    // At rest the train stays at rest: accelerations vanish at the equilibrium.
    let later = run(&mut tr, 0.01, 1.0, 100);
    let last = later.last().unwrap();
    for u in last {
        assert!(
            u.velocity.norm() < 1e-9,
            "drifts from rest: {:?}",
            u.velocity
        );
    }
}

#[test]
fn static_rest_paper_train() {
    check_static_rest(presets::paper_train(Steering::STRAIGHT, 0.0, 0));
}

#[test]
fn static_rest_five_units() {
    check_static_rest(presets::paper_train(Steering::STRAIGHT, 0.0, 2));
}

// ---- 3. Steady turn --------------------------------------------------------------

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

fn check_steady_turn(extra: usize) {
    let psi = 0.2;
    let units = presets::paper_train(Steering::Constant { angle: psi }, 1.0, extra);
    let mut tr = train(
        units.clone(),
        ForceSwitches::default(),
        start(1.0, true),
        Method::Rk4,
    );
    let samples = run(&mut tr, 0.01, 150.0, 100);
    // Axle midpoint of each unit in world coordinates at three late instants.
    let axle = |i: usize, s: &UnitSample| -> Vector3<f64> {
        let body = units[i]
            .as_tractor()
            .map_or_else(|| units[i].as_trailer().unwrap().axle, |t| t.rear_axle);
        s.position + s.rotation() * body
    };
    let n = samples.len();
    let picks = [n - 31, n - 16, n - 1];
    // docs/model.md §8: R0 = l / tan ψ; R_i = sqrt(R_{i-1}² + M_{i-1}² − L_i²).
    let t = units[0].as_tractor().expect("a tractor ahead");
    let mut expected = t.wheelbase() / psi.tan();
    let mut m_prev = t.rear_axle.x - t.rear_hitch.unwrap().x;
    for i in 0..units.len() {
        if let Some(tr) = units[i].as_trailer() {
            let l = tr.front_hitch.x - tr.axle.x;
            expected = (expected * expected + m_prev * m_prev - l * l).sqrt();
            m_prev = tr.rear_hitch.map_or(0.0, |r| tr.axle.x - r.x);
        }
        let p: Vec<Vector3<f64>> = picks.iter().map(|&k| axle(i, &samples[k][i])).collect();
        let r = circumradius(p[0], p[1], p[2]);
        eprintln!("unit {i}: radius {r:.6} expected {expected:.6}");
        assert!(
            ((r - expected) / expected).abs() < 1e-3,
            "unit {i}: radius {r:.5} expected {expected:.5}"
        );
    }
}

#[test]
fn steady_turn_radii() {
    check_steady_turn(0);
}

#[test]
fn steady_turn_radii_five_units() {
    check_steady_turn(2);
}

// ---- 4. Energy -------------------------------------------------------------------

fn check_energy(extra: usize) {
    // Conservative: ψ constant, drive, damping, resistance, draft off.
    let units = presets::paper_train(Steering::Constant { angle: 0.1 }, 3.0, extra);
    let forces = ForceSwitches::CONSERVATIVE;
    let mut tr = train(units, forces, start(3.0, true), Method::Rk4);
    let s = run(&mut tr, 0.001, 20.0, 1000);
    let e0 = total_energy(&s[0]);
    let k0: f64 = s[0].iter().map(|u| u.kinetic).sum();
    let worst = s
        .iter()
        .map(|r| (total_energy(r) - e0).abs() / k0)
        .fold(0.0, f64::max);
    eprintln!("conservative drift {worst:e} (K0 {k0:.1} J)");
    for row in &s {
        let drift = (total_energy(row) - e0).abs() / k0;
        assert!(drift < 1e-6, "t = {}: relative drift {drift:e}", row[0].t);
    }
    // Everything on with harmonic steering: E(t) − E(0) equals the integrated power.
    let units = presets::paper_train(HARMONIC, 3.0, extra);
    let mut tr = train(
        units,
        ForceSwitches::default(),
        start(3.0, true),
        Method::Rk4,
    );
    let s = run(&mut tr, 0.001, 20.0, 1000);
    let e0 = total_energy(&s[0]);
    let k0: f64 = s[0].iter().map(|u| u.kinetic).sum();
    let mut dissipated: f64 = 0.0;
    let worst = s
        .iter()
        .map(|r| (total_energy(r) - e0 - r.iter().map(|u| u.work.total()).sum::<f64>()).abs() / k0)
        .fold(0.0, f64::max);
    eprintln!("balance gap {worst:e}");
    for row in &s {
        let work: f64 = row.iter().map(|u| u.work.total()).sum();
        let gap = (total_energy(row) - e0 - work).abs() / k0;
        assert!(gap < 1e-6, "t = {}: balance gap {gap:e}", row[0].t);
        dissipated = row
            .iter()
            .map(|u| {
                u.work[PowerChannel::Resistance]
                    + u.work[PowerChannel::Damping]
                    + u.work[PowerChannel::Draft]
            })
            .sum();
    }
    // The balance is not trivially closed: losses are large against the gap tolerance.
    assert!(dissipated.abs() > 0.1 * k0, "dissipated {dissipated}");
    let steer: f64 = s
        .last()
        .unwrap()
        .iter()
        .map(|u| u.work[PowerChannel::Steering])
        .sum();
    assert!(steer.abs() > 0.0);
}

#[test]
fn energy_conservation_and_balance() {
    check_energy(0);
}

#[test]
fn energy_conservation_and_balance_five_units() {
    check_energy(2);
}

// ---- 5. Constraints --------------------------------------------------------------

/// N1–N3 and the hitch, recomputed from the outputs: each residual relative to the
/// speed, below 1e-12.
#[test]
fn constraint_residuals_stay_at_rounding() {
    let units = presets::paper_train(HARMONIC, 3.0, 1);
    let mut tr = train(
        units.clone(),
        ForceSwitches::default(),
        start(3.0, false),
        Method::Rk4,
    );
    let samples = run(&mut tr, 0.005, 10.0, 20);
    for s in &samples {
        let speed = s[0].velocity.norm();
        let mut prev_hitch: Option<Vector3<f64>> = None;
        for (i, (u, unit)) in s.iter().zip(&units).enumerate() {
            let r = u.rotation();
            let w = r * u.omega_body;
            let vel = |body: &Vector3<f64>| u.velocity + w.cross(&(r * body));
            let pos = |body: &Vector3<f64>| u.position + r * body;
            let ey = r * Vector3::y();
            if let Some(t) = unit.as_tractor() {
                let n1 = vel(&t.rear_axle).dot(&ey) / speed;
                let psi = u.steer.unwrap();
                let n = r * Vector3::new(-psi.sin(), psi.cos(), 0.0);
                let n2 = vel(&t.front_axle).dot(&n) / speed;
                assert!(
                    n1.abs() < 1e-12 && n2.abs() < 1e-12,
                    "t {}: N1 {n1:e} N2 {n2:e}",
                    u.t
                );
                prev_hitch = t.rear_hitch.map(|h| pos(&h));
            } else {
                let t = unit.as_trailer().unwrap();
                let n3 = vel(&t.axle).dot(&ey) / speed;
                assert!(n3.abs() < 1e-12, "t {}: N3 of unit {i}: {n3:e}", u.t);
                let gap = (pos(&t.front_hitch) - prev_hitch.unwrap()).norm();
                assert!(gap < 1e-12, "hitch {i} gap {gap:e}");
                prev_hitch = t.rear_hitch.map(|h| pos(&h));
            }
            // Rolling (eq. 15): reported wheel speed = (v_centre · h) / Z_centre.
            for (wheel, ws) in unit.chassis().wheels.iter().zip(&u.wheels) {
                let c = pos(&wheel.centre);
                let heading = if wheel.steer == Steer::None {
                    r * Vector3::x()
                } else {
                    let mu = unit.as_tractor().unwrap().ackermann_ratio();
                    let (d, _) = wheel.steer.angle_rate(u.steer.unwrap(), 0.0, mu);
                    r * Vector3::new(d.cos(), d.sin(), 0.0)
                };
                let rolling = vel(&wheel.centre).dot(&heading) / c.z;
                assert!((rolling - ws.speed).abs() < 1e-12 * rolling.abs().max(1.0));
            }
        }
    }
}

// ---- 6. Order of RK4 -------------------------------------------------------------

#[test]
fn rk4_converges_with_order_four() {
    let units = presets::paper_train(HARMONIC, 3.0, 0);
    let forces = ForceSwitches::default();
    let duration = 4.0;
    let final_pos = |method: Method, h: f64| -> Vec<Vector3<f64>> {
        let mut tr = train(units.clone(), forces, start(3.0, true), method);
        match method {
            Method::Rk4 => {
                run(&mut tr, h, duration, 1_000_000);
            }
            Method::Dopri5 => {
                let schedule = Schedule {
                    method,
                    duration,
                    step: 1e-3,
                    output_interval: duration,
                    tolerance: Tolerance {
                        rtol: 1e-12,
                        atol: 1e-12,
                    },
                    max_step: 0.05,
                    coupling: dynamics::Coupling::Exact,
                };
                tr.run(schedule, |_, _| {}).unwrap();
            }
        }
        tr.samples().unwrap().iter().map(|s| s.position).collect()
    };
    let reference = final_pos(Method::Dopri5, 0.0);
    let err = |h: f64| -> f64 {
        final_pos(Method::Rk4, h)
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max)
    };
    let (e1, e2, e3) = (err(0.04), err(0.02), err(0.01));
    let (p1, p2) = ((e1 / e2).log2(), (e2 / e3).log2());
    eprintln!("RK4 errors {e1:e} {e2:e} {e3:e}, orders {p1:.3} {p2:.3}");
    assert!(e3 < 1e-7, "errors {e1:e} {e2:e} {e3:e}");
    assert!(
        (3.6..4.5).contains(&p1) && (3.6..4.5).contains(&p2),
        "observed orders {p1} {p2} (errors {e1:e} {e2:e} {e3:e})"
    );
}

// ---- 7. Harmonic steering --------------------------------------------------------

#[test]
fn harmonic_steering_response() {
    let mut tr = presets::harmonic_train(0, Method::Rk4);
    let samples = run(&mut tr, 0.01, 60.0, 2);
    let steady: Vec<&Vec<UnitSample>> = samples.iter().filter(|s| s[0].t >= 15.0).collect();
    let t: Vec<f64> = steady.iter().map(|s| s[0].t).collect();
    for w in 0..4 {
        let x: Vec<f64> = steady.iter().map(|s| s[0].wheels[w].speed).collect();
        let p = period(&t, &x).expect("wheel speed oscillates");
        eprintln!(
            "wheel {w}: period {p:.4} p-p {:.4} rpm",
            peak_to_peak(&x) * 60.0 / std::f64::consts::TAU
        );
        let expect = 4.0 * std::f64::consts::PI;
        assert!(
            ((p - expect) / expect).abs() < 0.02,
            "wheel {w}: period {p}"
        );
    }
    let lateral: Vec<f64> = (0..3)
        .map(|u| peak_to_peak(&steady.iter().map(|s| s[u].velocity.y).collect::<Vec<_>>()))
        .collect();
    eprintln!("v_y p-p {lateral:?}");
    assert!(
        lateral[0] > lateral[1] && lateral[1] > lateral[2],
        "v_y fluctuation {lateral:?}"
    );
    // v_z: a start-up transient from tyre deflection that decays.
    for u in 0..3 {
        let early = peak_to_peak(
            &samples
                .iter()
                .filter(|s| s[0].t < 5.0)
                .map(|s| s[u].velocity.z)
                .collect::<Vec<_>>(),
        );
        let late = peak_to_peak(
            &samples
                .iter()
                .filter(|s| s[0].t > 40.0)
                .map(|s| s[u].velocity.z)
                .collect::<Vec<_>>(),
        );
        eprintln!("unit {u}: v_z p-p early {early:.4} late {late:.5}");
        assert!(
            late < 0.1 * early,
            "unit {u}: v_z early {early} late {late}"
        );
    }
}

// ---- 7. Dense output -------------------------------------------------------------

/// Rows of CM positions: (t, one per unit).
type Timed = Vec<(f64, Vec<Vector3<f64>>)>;

/// CM positions at every output instant of an adaptive run, with the rows inside steps
/// from the dense output, and the number of accepted steps.
fn dense_run(rtol: f64, output_interval: f64, max_step: f64) -> (Timed, u64) {
    dense_run_of(Method::Dopri5, 1e-3, rtol, output_interval, max_step)
}

fn dense_run_of(
    method: Method,
    step: f64,
    rtol: f64,
    output_interval: f64,
    max_step: f64,
) -> (Timed, u64) {
    let units = presets::paper_train(HARMONIC, 3.0, 0);
    let mut tr = train(units, ForceSwitches::default(), start(3.0, true), method);
    let schedule = Schedule {
        method,
        duration: 2.0,
        step,
        output_interval,
        tolerance: Tolerance { rtol, atol: rtol },
        max_step,
        coupling: Coupling::Exact,
    };
    let mut rows = Vec::new();
    let steps = tr
        .run(schedule, |t, s| {
            rows.push((t, s.iter().map(|u| u.position).collect()))
        })
        .unwrap();
    (rows, steps)
}

/// The largest CM distance between two runs' rows, which must stand at the same instants.
fn largest_row_gap(rows: &Timed, reference: &Timed) -> f64 {
    assert_eq!(rows.len(), reference.len());
    let mut worst: f64 = 0.0;
    for ((t, a), (tr, b)) in rows.iter().zip(reference) {
        assert_eq!(t, tr);
        for (p, q) in a.iter().zip(b) {
            worst = worst.max((p - q).norm());
        }
    }
    worst
}

/// Output instants no longer cut the adaptive step: with rows every 10 ms and steps of up
/// to 100 ms, the run takes fewer steps than rows (about 100), and its rows from the dense output
/// (Dormand–Prince's 4th-order extension) agree with a tight run's at the same instants
/// within 1e-6 m (the run's rtol is 1e-7; the interpolant adds an error of the same order).
#[test]
fn dense_output_rows_match_a_tight_run_between_steps() {
    let (rows, steps) = dense_run(1e-7, 0.01, 0.1);
    let (reference, _) = dense_run(1e-12, 0.01, 0.01);
    assert_eq!(rows.len(), 201);
    // Steps cut at every output instant would number at least 200.
    assert!(steps < 200, "{steps} steps for 200 output intervals");
    let worst = largest_row_gap(&rows, &reference);
    println!("{steps} steps; largest CM gap {worst:.3e} m");
    assert!(worst < 1e-6, "{worst:.3e} m");
}

/// RK4 rows between step ends: an output interval of 15 ms with steps of 10 ms puts
/// two rows in three inside a step, from RK4's own cubic extension (order 3). Against a
/// tight Dormand–Prince run at the same instants the rows stay within 1e-6 m (RK4's own
/// error at this step and the cubic's, 9e-8 m measured, with a margin of ten).
#[test]
fn rk4_rows_between_steps_match_a_tight_run() {
    let (rows, steps) = dense_run_of(Method::Rk4, 0.01, 1e-7, 0.015, 0.05);
    let (reference, _) = dense_run(1e-12, 0.015, 0.01);
    assert_eq!(steps, 200);
    assert_eq!(rows.len(), 135, "0 … 1.995 s every 15 ms, and the end");
    let worst = largest_row_gap(&rows, &reference);
    println!("RK4 rows between steps: largest CM gap {worst:.3e} m");
    assert!(worst < 1e-6, "{worst:.3e} m");
}
