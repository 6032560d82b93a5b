//! Accuracy against speed for the 60 s harmonic scenario: CM position error at 60 s of
//! RK4 at several steps against Dormand–Prince at rtol = atol = 1e-10, and wall time.
//! `cargo run --release -p dynamics --example accuracy` (numbers for BENCHMARKS.md).

use dynamics::presets::harmonic_train;
use dynamics::{Method, Schedule, Tolerance};
use std::time::Instant;

fn run(method: Method, step: f64, tol: f64) -> (Vec<nalgebra::Vector3<f64>>, f64, u64) {
    let mut train = harmonic_train(0, method);
    let schedule = Schedule {
        method,
        duration: 60.0,
        step,
        output_interval: 60.0,
        tolerance: Tolerance {
            rtol: tol,
            atol: tol,
        },
        max_step: 0.05,
        coupling: dynamics::Coupling::Exact,
    };
    let began = Instant::now();
    let steps = train.run(schedule, |_, _| {}).unwrap();
    let wall = began.elapsed().as_secs_f64();
    let pos = train
        .samples()
        .unwrap()
        .iter()
        .map(|s| s.position)
        .collect();
    (pos, wall, steps)
}

fn main() {
    let (reference, wall, steps) = run(Method::Dopri5, 1e-3, 1e-10);
    println!("reference: dopri5 rtol = atol = 1e-10, {steps} steps, {wall:.2} s");
    println!("| method | step | steps | wall [s] | real-time factor | max CM position error at 60 s [m] |");
    println!("|---|---|---|---|---|---|");
    let cases = [0.02, 0.01, 0.005, 0.002]
        .map(|h| (Method::Rk4, h, 1e-6, format!("| rk4 | {h} s")))
        .into_iter()
        .chain([1e-6, 1e-8].map(|tol| {
            (
                Method::Dopri5,
                1e-3,
                tol,
                format!("| dopri5 tol {tol:e} | adaptive"),
            )
        }));
    for (method, step, tol, label) in cases {
        let (pos, wall, steps) = run(method, step, tol);
        let err = pos
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        println!(
            "{label} | {steps} | {wall:.3} | {:.0}× | {err:.2e} |",
            60.0 / wall
        );
    }
}
