//! Speed of the engine: one RK4 step of the paper's train, and the 60 s harmonic
//! steering scenario at the default step (numbers recorded in BENCHMARKS.md).

use criterion::{criterion_group, criterion_main, Criterion};
use dynamics::presets::harmonic_train;
use dynamics::{Controller, Method, Tolerance};

fn bench(c: &mut Criterion) {
    let tol = Tolerance::default();
    let ctl = Controller {
        h_min: 1e-9,
        h_max: 1.0,
    };
    let mut train = harmonic_train(0, Method::Rk4);
    c.bench_function("rk4 step, 3 units, h = 10 ms", |b| {
        b.iter(|| train.step(0.01, &tol, &ctl).unwrap())
    });
    let mut train5 = harmonic_train(2, Method::Rk4);
    c.bench_function("rk4 step, 5 units, h = 10 ms", |b| {
        b.iter(|| train5.step(0.01, &tol, &ctl).unwrap())
    });
    let mut group = c.benchmark_group("scenario");
    group.sample_size(10);
    group.bench_function("harmonic steering 60 s, rk4 h = 10 ms", |b| {
        b.iter(|| {
            let mut t = harmonic_train(0, Method::Rk4);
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
