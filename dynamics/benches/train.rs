//! Speed of the engine: one RK4 step of the paper's train, and the 60 s harmonic
//! steering scenario at the default step (numbers recorded in BENCHMARKS.md).

use criterion::{criterion_group, criterion_main, Criterion};
use dynamics::initial::{start_states, Start};
use dynamics::integrator::{Controller, Tolerance};
use dynamics::machine::presets;
use dynamics::steering::Steering;
use dynamics::{ForceSwitches, Method, Train};

fn harmonic_train(extra: usize) -> Train {
    let steering = Steering::Harmonic {
        amplitude: 0.1,
        omega: 0.5,
        phase: 0.0,
        offset: 0.0,
    };
    let units = presets::paper_train(steering, 3.0, extra);
    let start = Start {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
        speed: 3.0,
        equilibrium: false,
    };
    let forces = ForceSwitches::default();
    let y = start_states(&units, &start, &forces).unwrap();
    Train::new(units, forces, y, Method::Rk4, 0.0).unwrap()
}

fn bench(c: &mut Criterion) {
    let tol = Tolerance::default();
    let ctl = Controller {
        h_min: 1e-9,
        h_max: 1.0,
    };
    let mut train = harmonic_train(0);
    c.bench_function("rk4 step, 3 units, h = 10 ms", |b| {
        b.iter(|| train.step(0.01, &tol, &ctl).unwrap())
    });
    let mut train5 = harmonic_train(2);
    c.bench_function("rk4 step, 5 units, h = 10 ms", |b| {
        b.iter(|| train5.step(0.01, &tol, &ctl).unwrap())
    });
    let mut group = c.benchmark_group("scenario");
    group.sample_size(10);
    group.bench_function("harmonic steering 60 s, rk4 h = 10 ms", |b| {
        b.iter(|| {
            let mut t = harmonic_train(0);
            for i in 1..=6000 {
                t.step(0.01, &tol, &ctl).unwrap();
                t.set_time(i as f64 * 0.01);
            }
            t
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
