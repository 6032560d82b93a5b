//! The train on the ground (docs/model.md §11), each check against something independent
//! of the engine: the flat run in a rotated frame, a hand-written Newton–Euler statics
//! of a body on its tyre springs, energy conservation, and the flat engine's own bits.

use dynamics::presets::{self, HARMONIC};
use dynamics::*;
use nalgebra::{Matrix3, Rotation3, Vector3};

const G: f64 = GRAVITY;

fn start(speed: f64, equilibrium: bool) -> Start {
    Start {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
        speed,
        equilibrium,
    }
}

/// R = R_Y(β) R_X(α) R_Z(γ) (docs/model.md §1), written out here.
fn krylov(a: &Vector3<f64>) -> Matrix3<f64> {
    let r = |axis, angle| *Rotation3::from_axis_angle(&axis, angle).matrix();
    r(Vector3::y_axis(), a.y) * r(Vector3::x_axis(), a.x) * r(Vector3::z_axis(), a.z)
}

/// The Krylov angles of a rotation: row 1 of R is (cos α sin γ, cos α cos γ, −sin α),
/// R₀₂ = sin β cos α and R₂₂ = cos β cos α.
fn angles_of(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        (-r[(1, 2)]).asin(),
        r[(0, 2)].atan2(r[(2, 2)]),
        r[(1, 0)].atan2(r[(1, 1)]),
    )
}

/// A rotation taking world Z onto the plane's normal n.
fn plane_frame(n: &Vector3<f64>) -> Matrix3<f64> {
    krylov(&Vector3::new((-n.y).asin(), n.x.atan2(n.z), 0.0))
}

/// Samples of a fixed-step RK4 run, every `every` steps.
fn run(tr: &mut Train, h: f64, duration: f64, every: usize) -> Vec<Vec<UnitSample>> {
    let c = Controller {
        h_min: 1e-9,
        h_max: 1.0,
    };
    let n = (duration / h).round() as usize;
    let mut out = vec![tr.samples().unwrap()];
    for i in 1..=n {
        tr.step(h, &Tolerance::default(), &c).unwrap();
        tr.set_time(i as f64 * h);
        if i % every == 0 {
            out.push(tr.samples().unwrap());
        }
    }
    out
}

fn train_in(units: Vec<UnitModel>, forces: ForceSwitches, start: Start, world: World) -> Train {
    let y = start_states_in(&units, &start, &forces, &world).expect("start");
    Train::new(units, forces, y, Method::Rk4, 0.0)
        .unwrap()
        .in_world(world)
}

/// Every number of a sample, for bitwise comparison.
fn numbers(u: &UnitSample) -> Vec<f64> {
    let mut v = vec![u.t, u.roll, u.pitch, u.drive_force, u.kinetic, u.potential];
    v.push(u.spring);
    for x in [
        u.position,
        u.angles,
        u.velocity,
        u.velocity_body,
        u.omega_body,
    ] {
        v.extend(x.iter());
    }
    for w in &u.wheels {
        v.extend([w.speed, w.load, w.angle]);
    }
    v.extend(u.hitch_force.iter().flat_map(|h| h.iter().copied()));
    v.extend(u.powers.to_array());
    v.extend(u.work.to_array());
    v
}

#[test]
fn flat_ground_is_the_default_bit_for_bit() {
    let units = presets::paper_train(HARMONIC, 3.0, 0);
    let forces = ForceSwitches::default();
    let mut default = presets::harmonic_train(0, Method::Rk4);
    let explicit = World::on(Ground::Flat);
    let mut flat = train_in(units, forces, start(3.0, false), explicit);
    let (a, b) = (
        run(&mut default, 0.01, 3.0, 10),
        run(&mut flat, 0.01, 3.0, 10),
    );
    let mut compared = 0;
    for (ra, rb) in a.iter().zip(&b) {
        for (ua, ub) in ra.iter().zip(rb) {
            for (x, y) in numbers(ua).iter().zip(numbers(ub)) {
                assert_eq!(x.to_bits(), y.to_bits(), "t = {}", ua.t);
                compared += 1;
            }
        }
    }
    assert!(compared > 1000);
}

/// The flat run with gravity Qᵀ g and the plane run, started from the flat run's static
/// equilibrium mapped by Q (positions Q C, rotations Q R; body-frame speeds unchanged),
/// every force on. Only the integrated angles differ in kind (Krylov angles of R against
/// Q R), so the two RK4 solutions differ by their truncation errors, O(h⁴) (measured
/// 1e-14 relative at h = 2 ms). Started on undeformed tyres they differ by 1e-8: the
/// tyre law's kink max(0, ·) at first contact costs RK4 its order, and the two runs
/// cross it inside a step differently. Tolerance 1e-9 relative to each quantity's scale.
fn rotation_check(ground: Ground, n: Vector3<f64>) {
    rotation_check_of(presets::paper_train(HARMONIC, 3.0, 0), ground, n);
}

fn rotation_check_of(units: Vec<UnitModel>, ground: Ground, n: Vector3<f64>) {
    let q = plane_frame(&n);
    let forces = ForceSwitches::default();
    let flat_world = World::default().with_gravity(q.transpose() * Vector3::new(0.0, 0.0, -G));
    let y_flat = start_states_in(&units, &start(3.0, true), &forces, &flat_world).unwrap();
    let y_plane: Vec<Vec<f64>> = units
        .iter()
        .zip(&y_flat)
        .map(|(u, y)| {
            let l = Layout::of(u);
            let mut y = y.clone();
            let qs = &mut y[l.q()];
            let k = qs.len() - 3;
            let r = krylov(&Vector3::new(qs[k], qs[k + 1], qs[k + 2]));
            let a = angles_of(&(q * r));
            if k == 3 {
                let c = q * Vector3::new(qs[0], qs[1], qs[2]);
                qs[..3].copy_from_slice(c.as_slice());
            }
            qs[k..].copy_from_slice(a.as_slice());
            y
        })
        .collect();
    let mut flat = Train::new(units.clone(), forces, y_flat, Method::Rk4, 0.0)
        .unwrap()
        .in_world(flat_world);
    let mut plane = Train::new(units, forces, y_plane, Method::Rk4, 0.0)
        .unwrap()
        .in_world(World::on(ground));
    let (a, b) = (
        run(&mut flat, 0.002, 4.0, 50),
        run(&mut plane, 0.002, 4.0, 50),
    );
    let mut worst = [0.0f64; 6];
    let scale = |v: &mut f64, x: f64| *v = v.max(x.abs());
    let mut scales = [0.0f64; 6];
    for (ra, rb) in a.iter().zip(&b) {
        for (f, p) in ra.iter().zip(rb) {
            let pairs: [(Vec<f64>, Vec<f64>); 6] = [
                (
                    (q * f.position).as_slice().into(),
                    p.position.as_slice().into(),
                ),
                (
                    (q * f.velocity).as_slice().into(),
                    p.velocity.as_slice().into(),
                ),
                (
                    f.omega_body.as_slice().into(),
                    p.omega_body.as_slice().into(),
                ),
                (
                    f.wheels.iter().flat_map(|w| [w.load, w.speed]).collect(),
                    p.wheels.iter().flat_map(|w| [w.load, w.speed]).collect(),
                ),
                (
                    vec![f.kinetic, f.potential, f.spring, f.energy(), f.work.total()],
                    vec![p.kinetic, p.potential, p.spring, p.energy(), p.work.total()],
                ),
                (
                    f.hitch_force.map_or(vec![], |h| (q * h).as_slice().into()),
                    p.hitch_force.map_or(vec![], |h| h.as_slice().into()),
                ),
            ];
            for (k, (x, y)) in pairs.iter().enumerate() {
                for (x, y) in x.iter().zip(y) {
                    scale(&mut worst[k], x - y);
                    scale(&mut scales[k], *x);
                }
            }
        }
    }
    let names = ["position", "velocity", "ω", "wheels", "energy", "hitch"];
    for k in 0..6 {
        let rel = worst[k] / scales[k];
        eprintln!("{}: {rel:e} of {:e}", names[k], scales[k]);
        assert!(rel < 1e-9, "{}: {rel:e} relative", names[k]);
    }
    // The plane run is not the flat one: it climbs, and its gravity is vertical.
    let last = b.last().unwrap();
    assert!((last[0].position - a.last().unwrap()[0].position).norm() > 0.1);
}

#[test]
fn a_plane_is_a_rotation() {
    let p = Plane::new(6.0, 10.0).unwrap();
    rotation_check(Ground::plane(6.0, 10.0).unwrap(), p.normal());
}

#[test]
fn a_plane_is_a_rotation_for_the_articulated_train() {
    // Two half-frames, each with its own weight (the gravity vector on the hinged body).
    let p = Plane::fall_line(200.0, 9.0).unwrap();
    let ground = Ground::Plane {
        plane: p.clone(),
        roughness: None,
    };
    rotation_check_of(
        presets::articulated_train(HARMONIC, 3.0),
        ground,
        p.normal(),
    );
}

#[test]
fn a_grid_that_samples_a_plane_is_the_plane() {
    // The grid holds the plane's heights at its sample points; Catmull–Rom reproduces
    // them between (to rounding), so the run is the rotated flat run as the plane's.
    let p = Plane::new(-4.0, 7.0).unwrap();
    let (a, b) = p.slopes();
    let (x0, y0, h, nc, nr) = (-30.0, -12.0, 0.5, 100, 48);
    let values = (0..nr)
        .flat_map(|r| {
            (0..nc).map(move |c| {
                let x = x0 + (c as f64 + 0.5) * h;
                let y = y0 + ((nr - r) as f64 - 0.5) * h;
                a * x + b * y
            })
        })
        .collect();
    let grid = Ground::grid(GridData {
        ncols: nc,
        nrows: nr,
        xllcorner: x0,
        yllcorner: y0,
        cellsize: h,
        nodata: None,
        values,
    })
    .unwrap();
    rotation_check(grid, p.normal());
}

#[test]
fn plane_and_its_grid_start_alike_in_equilibrium() {
    // The whole start (pose on the ground, both equilibrium stages) on the plane and on
    // a grid sampling it: the same state to 1e-9 (Newton converges to its tolerance).
    let units = presets::paper_train(HARMONIC, 3.0, 0);
    let forces = ForceSwitches::default();
    let plane = Ground::plane(3.0, -5.0).unwrap();
    let (a, b) = Plane::new(3.0, -5.0).unwrap().slopes();
    let values = (0..40)
        .flat_map(|r| {
            (0..60).map(move |c| a * (c as f64 - 40.0 + 0.5) + b * ((40 - r) as f64 - 20.0 - 0.5))
        })
        .collect();
    let grid = Ground::grid(GridData {
        ncols: 60,
        nrows: 40,
        xllcorner: -40.0,
        yllcorner: -20.0,
        cellsize: 1.0,
        nodata: None,
        values,
    })
    .unwrap();
    let s = start(2.0, true);
    let yp = start_states_in(&units, &s, &forces, &World::on(plane)).unwrap();
    let yg = start_states_in(&units, &s, &forces, &World::on(grid)).unwrap();
    for (p, g) in yp.iter().zip(&yg) {
        for (x, y) in p.iter().zip(g) {
            assert!((x - y).abs() < 1e-9 * x.abs().max(1.0), "{x} against {y}");
        }
    }
}

/// Largest |E(t) − E(0)| / K(0) of a conservative run (ψ constant; drive, damping,
/// resistance and draft off) from the static equilibrium at 3 m/s, RK4 at 1 ms.
fn energy_drift(world: World, duration: f64) -> f64 {
    let units = presets::paper_train(Steering::Constant { angle: 0.1 }, 3.0, 0);
    let mut tr = train_in(units, ForceSwitches::CONSERVATIVE, start(3.0, true), world);
    let s = run(&mut tr, 0.001, duration, 500);
    let energy = |r: &[UnitSample]| r.iter().map(UnitSample::energy).sum::<f64>();
    let (e0, k0) = (energy(&s[0]), s[0].iter().map(|u| u.kinetic).sum::<f64>());
    s.iter()
        .map(|r| (energy(r) - e0).abs() / k0)
        .fold(0.0, f64::max)
}

#[test]
fn energy_is_conserved_on_a_plane_and_on_a_rough_surface() {
    // The flat run's bound (tests/physics.rs): 1e-6 of the initial kinetic energy. The
    // tyre force is −∂(½ c δ²)/∂C with δ from the same contact as the rolling radius, so
    // the relief changes nothing in kind: E = K + Σ m g Z + Σ ½ c δ² is conserved.
    let flat = energy_drift(World::default(), 6.0);
    let plane = energy_drift(World::on(Ground::plane(4.0, -6.0).unwrap()), 6.0);
    let rough = Ground::plane(2.0, 3.0)
        .unwrap()
        .with_roughness(IsoClass::C, 21);
    let rough = energy_drift(World::on(rough), 6.0);
    eprintln!("energy drift / K0: flat {flat:e}, plane {plane:e}, rough {rough:e}");
    for (what, d) in [("flat", flat), ("plane", plane), ("rough", rough)] {
        assert!(d < 1e-6, "{what}: drift {d:e} of K0");
    }
}

/// A grid of flat samples over X in [x0, x0 + 0.5 (nc)], Y in [−15, 15].
fn flat_grid(x0: f64, nc: usize, nodata_at: Option<(usize, usize)>) -> Ground {
    let nr = 60;
    let mut values = vec![0.0; nc * nr];
    if let Some((r, c)) = nodata_at {
        values[r * nc + c] = -9999.0;
    }
    Ground::grid(GridData {
        ncols: nc,
        nrows: nr,
        xllcorner: x0,
        yllcorner: -15.0,
        cellsize: 0.5,
        nodata: Some(-9999.0),
        values,
    })
    .unwrap()
}

#[test]
fn a_start_off_the_grid_is_refused() {
    let units = presets::paper_train(HARMONIC, 3.0, 0);
    let world = World::on(flat_grid(-5.0, 80, None));
    let e = start_states_in(&units, &start(3.0, true), &ForceSwitches::default(), &world)
        .unwrap_err()
        .to_string();
    // The seeder's wheels stand some 14 m behind the tractor, at X < −5.
    assert!(
        e.contains("off the grid") && e.contains("start pose"),
        "{e}"
    );
    assert!(e.contains("unit 2"), "{e}");
    eprintln!("{e}");
}

fn run_to_error(world: World) -> String {
    let units = presets::paper_train(HARMONIC, 3.0, 0);
    let mut tr = train_in(units, ForceSwitches::default(), start(3.0, true), world);
    let schedule = Schedule {
        method: Method::Rk4,
        duration: 10.0,
        step: 0.01,
        output_interval: 0.1,
        tolerance: Tolerance::default(),
        max_step: 0.05,
        coupling: Coupling::Exact,
    };
    tr.run(schedule, |_, _| {}).unwrap_err().to_string()
}

#[test]
fn a_wheel_leaving_the_grid_stops_the_run_and_is_named() {
    // Covered up to X = 10 − 1.5·0.5 = 9.25 m; the front wheels (1.8 m ahead of the
    // tractor's CM) get there after about 2.5 s at 3 m/s.
    let e = run_to_error(World::on(flat_grid(-30.0, 80, None)));
    eprintln!("{e}");
    assert!(e.contains("wheel 1"), "a front wheel (11 or 12): {e}");
    assert!(e.contains("off the grid") && e.contains("X = 9.2"), "{e}");
    let t: f64 = e
        .split("t = ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((2.0..3.5).contains(&t), "t = {t}");
}

#[test]
fn nodata_under_the_path_stops_the_run() {
    // A NODATA sample at X ≈ 5.25 m on the track of the tractor's left wheels (Y ≈ 1 m).
    let (row, col) = (60 - 1 - 32, (5.25f64 + 30.0) as usize * 2);
    let e = run_to_error(World::on(flat_grid(-30.0, 120, Some((row, col)))));
    eprintln!("{e}");
    assert!(e.contains("NODATA") && e.contains("wheel"), "{e}");
}
