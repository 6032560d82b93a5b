//! The single run of issue #11: the 60 s harmonic scenario, tractor + hopper + seeder, in
//! process, RK4 at fixed steps and Dormand–Prince 5(4) at several tolerances: wall time,
//! real-time factor, right-hand sides, time per right-hand side, and the largest CM
//! position error at 60 s against Dormand–Prince at rtol = atol = 1e-10.
//!
//! `cargo bench --workspace --bench engine` prints the table (numbers in BENCHMARKS.md);
//! `<exe> profile N` runs N RK4 steps of h = 10 ms and nothing else (for callgrind/perf);
//! `<exe> ground` prints the cost per right-hand side of the same train on a plane, a
//! grid, a rough surface and a rough plane against flat ground (RK4, 10 ms, 20 s).
//! `<exe> slip` prints the same run started in static equilibrium, rolling and with every
//! tyre in slip contact (`presets::on_slipping_tyres`), at several integrator settings.
//! `<exe> params` prints the units and start states as JSON, and `<exe> csv` prints the CM of every unit every 0.05 s of the tight reference run (the
//! peer in bench/ is checked against it).

use dynamics::presets::{self, harmonic_train};
use dynamics::{
    Decision, ForceSwitches, GridData, Ground, IsoClass, Method, Planner, Schedule, Start,
    Tolerance, Train, Walker, World,
};
use nalgebra::Vector3;
use std::time::Instant;

/// Time this thread has spent on a CPU [s] (Linux: /proc/thread-self/schedstat), so that
/// a run on a shared machine is timed without the time it waited for a core.
fn on_cpu() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// One run's figures.
struct Run {
    positions: Vec<Vector3<f64>>,
    wall: f64,
    cpu: f64,
    steps: u64,
    rhs: u64,
}

/// Walks the train through the schedule, counting right-hand sides; rows inside a step
/// come from the dense output (interpolated states).
struct Counting<'a, F> {
    train: &'a mut Train,
    rhs: u64,
    rows: &'a mut F,
}

impl<F: FnMut(f64, &[dynamics::UnitSample])> Walker for Counting<'_, F> {
    type Error = dynamics::DynamicsError;
    fn step(&mut self, h: f64, planner: &Planner) -> Result<Decision, Self::Error> {
        self.rhs += self.train.members()[0].step_stages().len() as u64;
        self.train.advance(h, planner)
    }
    fn committed(&mut self, t: f64, _: f64, _: &Planner) -> Result<(), Self::Error> {
        self.train.set_time(t);
        Ok(())
    }
    fn row(&mut self, t: f64, dense: bool) -> Result<(), Self::Error> {
        let samples = if dense {
            self.train.samples_at(t)?
        } else {
            self.train.samples()?
        };
        (self.rows)(t, &samples);
        Ok(())
    }
}

/// A 60 s run; `rows(t, samples)` is called at every output instant.
fn run(
    method: Method,
    step: f64,
    tol: f64,
    output_interval: f64,
    rows: impl FnMut(f64, &[dynamics::UnitSample]),
) -> Run {
    run_train(
        harmonic_train(0, method),
        method,
        step,
        tol,
        output_interval,
        rows,
    )
}

/// [`run`] of `train`.
fn run_train(
    mut train: Train,
    method: Method,
    step: f64,
    tol: f64,
    output_interval: f64,
    mut rows: impl FnMut(f64, &[dynamics::UnitSample]),
) -> Run {
    let mut planner = Planner::new(Schedule {
        method,
        duration: 60.0,
        step,
        output_interval,
        tolerance: Tolerance {
            rtol: tol,
            atol: tol,
        },
        max_step: 0.05,
        coupling: dynamics::Coupling::Exact,
    });
    let cpu = on_cpu();
    let began = Instant::now();
    let mut counting = Counting {
        train: &mut train,
        rhs: 0,
        rows: &mut rows,
    };
    dynamics::walk(&mut planner, &mut counting).unwrap();
    let rhs = counting.rhs;
    let wall = began.elapsed().as_secs_f64();
    let cpu = on_cpu() - cpu;
    let positions = train
        .samples()
        .unwrap()
        .iter()
        .map(|s| s.position)
        .collect();
    Run {
        positions,
        wall,
        cpu,
        steps: planner.steps(),
        rhs,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("profile") => {
            let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(6000);
            let tol = Tolerance::default();
            let ctl = dynamics::Controller {
                h_min: 1e-9,
                h_max: 1.0,
            };
            let mut train = harmonic_train(0, Method::Rk4);
            for i in 1..=n {
                train.step(0.01, &tol, &ctl).unwrap();
                train.set_time(i as f64 * 0.01);
            }
            println!("{:?}", train.samples().unwrap()[2].position);
        }
        Some("params") => {
            // The units and start states of the run, for the peer in bench/.
            let train = harmonic_train(0, Method::Rk4);
            let units: Vec<_> = train.members().iter().map(|m| m.link().unit()).collect();
            let states: Vec<_> = (0..units.len()).map(|i| train.state(i)).collect();
            println!(
                "{}",
                serde_json::json!({ "units": units, "states": states })
            );
        }
        Some("csv") => {
            println!("t,x0,y0,z0,x1,y1,z1,x2,y2,z2");
            run(Method::Dopri5, 1e-3, 1e-10, 0.05, |t, s| {
                let cols: Vec<String> = s
                    .iter()
                    .flat_map(|s| {
                        s.position
                            .iter()
                            .map(|x| format!("{x:.12e}"))
                            .collect::<Vec<_>>()
                    })
                    .collect();
                println!("{t:.6},{}", cols.join(","));
            });
        }
        Some("ground") => ground_table(),
        Some("slip") => slip_table(),
        _ => table(),
    }
}

/// Time on CPU per right-hand side [µs] of a 20 s RK4 run at 10 ms: best of five.
fn per_rhs(world: &World) -> f64 {
    let tol = Tolerance::default();
    let ctl = dynamics::Controller {
        h_min: 1e-9,
        h_max: 1.0,
    };
    let n = 2000;
    (0..5)
        .map(|_| {
            let mut train = presets::harmonic_train_in(0, Method::Rk4, world.clone());
            let cpu = on_cpu();
            for i in 1..=n {
                train.step(0.01, &tol, &ctl).unwrap();
                train.set_time(i as f64 * 0.01);
            }
            (on_cpu() - cpu) / (4 * n) as f64 * 1e6
        })
        .fold(f64::INFINITY, f64::min)
}

fn ground_table() {
    // A grid over the run's path (X −25…75 m, Y −15…35 m, 0.5 m) sampling class C roughness.
    let rough = Ground::rough(IsoClass::C, 1);
    let (nc, nr, h) = (200, 100, 0.5);
    let values = (0..nr)
        .flat_map(|r| {
            let rough = &rough;
            (0..nc).map(move |c| {
                let x = -25.0 + (c as f64 + 0.5) * h;
                let y = -15.0 + ((nr - r) as f64 - 0.5) * h;
                rough.height(x, y).unwrap()
            })
        })
        .collect();
    let grid = Ground::grid(GridData {
        ncols: nc,
        nrows: nr,
        xllcorner: -25.0,
        yllcorner: -15.0,
        cellsize: h,
        nodata: None,
        values,
    })
    .unwrap();
    let plane = Ground::plane(3.0, 5.0).unwrap();
    let cases = [
        ("flat", Ground::Flat),
        ("plane 3°, 5°", plane.clone()),
        ("grid 200 × 100 (class C samples)", grid),
        ("rough class C", rough),
        (
            "plane + rough class C",
            plane.with_roughness(IsoClass::C, 1),
        ),
    ];
    println!("| ground | per RHS on CPU [µs] | against flat |");
    println!("|---|---|---|");
    let mut flat = f64::NAN;
    for (name, g) in cases {
        let t = per_rhs(&World::on(g));
        if flat.is_nan() {
            flat = t;
        }
        println!("| {name} | {t:.2} | {:.2}× |", t / flat);
    }
}

fn table() {
    let reference = run(Method::Dopri5, 1e-3, 1e-10, 60.0, |_, _| {});
    println!(
        "reference: dopri5 rtol = atol = 1e-10, {} steps, {:.2} s",
        reference.steps, reference.wall
    );
    println!("| method | step | steps | RHS | wall [s] | on CPU [s] | per RHS on CPU [µs] | real-time factor (wall) | (on CPU) | max CM position error at 60 s [m] |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let cases = [0.02, 0.01, 0.005]
        .map(|h| (Method::Rk4, h, 1e-6, format!("| rk4 | {h} s")))
        .into_iter()
        .chain([1e-4, 1e-6, 1e-8].map(|tol| {
            (
                Method::Dopri5,
                1e-3,
                tol,
                format!("| dopri5 rtol = atol = {tol:e} | adaptive ≤ 0.05 s"),
            )
        }));
    for (method, step, tol, label) in cases {
        let best = best_of_five(|| run(method, step, tol, 60.0, |_, _| {}));
        println!("{label} | {}", best.cells(&reference));
    }
}

/// The best of five runs by time on CPU: the machine is shared.
fn best_of_five(mut run: impl FnMut() -> Run) -> Run {
    (0..5)
        .map(|_| run())
        .min_by(|a, b| a.cpu.total_cmp(&b.cpu))
        .unwrap()
}

impl Run {
    /// The table's cells from the steps on, the error against `reference`.
    fn cells(&self, reference: &Run) -> String {
        let err = (self.positions.iter().zip(&reference.positions))
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        format!(
            "{} | {} | {:.3} | {:.3} | {:.2} | {:.0}× | {:.0}× | {err:.2e} |",
            self.steps,
            self.rhs,
            self.wall,
            self.cpu,
            self.cpu / self.rhs as f64 * 1e6,
            60.0 / self.wall,
            60.0 / self.cpu
        )
    }
}

/// The harmonic train started in static equilibrium, rolling (`slip` false) or with
/// every tyre slipping.
fn equilibrium_train(slip: bool, method: Method) -> Train {
    let start = Start {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
        speed: 3.0,
        equilibrium: true,
    };
    let forces = ForceSwitches::default();
    let mut units = presets::paper_train(presets::HARMONIC, 3.0, 0);
    if slip {
        units = presets::on_slipping_tyres(units, &start, &forces);
    }
    let y = dynamics::start_states(&units, &start, &forces).unwrap();
    Train::new(units, forces, y, method, 0.0).unwrap()
}

fn slip_table() {
    let reference = |slip| {
        run_train(
            equilibrium_train(slip, Method::Dopri5),
            Method::Dopri5,
            1e-3,
            1e-10,
            60.0,
            |_, _| {},
        )
    };
    let (rolling_ref, slip_ref) = (reference(false), reference(true));
    println!(
        "references: dopri5 rtol = atol = 1e-10, rolling {} steps, slipping {} steps",
        rolling_ref.steps, slip_ref.steps
    );
    println!("| contact | method | step | steps | RHS | wall [s] | on CPU [s] | per RHS on CPU [µs] | real-time factor (wall) | (on CPU) | max CM position error at 60 s [m] |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let rk4 = |slip: bool, h: f64| (slip, Method::Rk4, h, 1e-6, format!("| rk4 | {h} s"));
    let dopri = |slip: bool, tol: f64| {
        (
            slip,
            Method::Dopri5,
            1e-3,
            tol,
            format!("| dopri5 rtol = atol = {tol:e} | adaptive ≤ 0.05 s"),
        )
    };
    let cases = [
        rk4(false, 0.01),
        dopri(false, 1e-6),
        rk4(true, 0.01),
        rk4(true, 0.005),
        dopri(true, 1e-6),
        dopri(true, 1e-8),
    ];
    for (slip, method, step, tol, label) in cases {
        let best = best_of_five(|| {
            let train = equilibrium_train(slip, method);
            run_train(train, method, step, tol, 60.0, |_, _| {})
        });
        let (contact, reference) = match slip {
            true => ("slip", &slip_ref),
            false => ("rolling", &rolling_ref),
        };
        println!("| {contact} {label} | {}", best.cells(reference));
    }
}
