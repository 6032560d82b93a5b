//! Speed of the linearised train (docs/model.md §13): a 30-speed analysis of the paper's
//! 3-unit train, on rolling and on slipping tyres, and its parts at one speed (the steady
//! run, the Jacobian, the eigenvalues); numbers recorded in BENCHMARKS.md.

use criterion::{criterion_group, criterion_main, Criterion};
use dynamics::presets::{self, HARMONIC};
use dynamics::{modes, ForceSwitches, Start, Tangent, World};

const START: Start = Start {
    x: 0.0,
    y: 0.0,
    heading: 0.0,
    speed: 3.0,
    equilibrium: true,
};

fn bench(c: &mut Criterion) {
    let forces = ForceSwitches::default();
    let world = World::default();
    let names: Vec<String> = ["tractor", "hopper", "seeder"].map(String::from).to_vec();
    let rolling = presets::paper_train(HARMONIC, 3.0, 0);
    let slipping = presets::on_slipping_tyres(rolling.clone(), &START, &forces);
    // 30 speeds the 8345R holds with the drill's draft (it tops out at 3.69 m/s).
    let speeds: Vec<f64> = (0..30).map(|k| 0.5 + 0.1 * k as f64).collect();
    let mut group = c.benchmark_group("modes");
    group.sample_size(10);
    for (label, units) in [("rolling", &rolling), ("slipping", &slipping)] {
        group.bench_function(format!("30 speeds, 3 units, {label}"), |b| {
            b.iter(|| {
                modes::sweep(
                    units,
                    forces,
                    &world,
                    &speeds,
                    modes::About::Straight,
                    &names,
                    1e-3,
                )
                .unwrap()
            })
        });
        group.bench_function(format!("steady run at 3 m/s, {label}"), |b| {
            b.iter(|| modes::straight(units, forces, &world, 3.0).unwrap())
        });
        let steady = modes::straight(units, forces, &world, 3.0).unwrap();
        let mut eq = Tangent::new(&steady.units, forces, &world).unwrap();
        group.bench_function(format!("Jacobian at 3 m/s, {label}"), |b| {
            b.iter(|| eq.jacobian(0.0, &steady.y, &steady.read).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
