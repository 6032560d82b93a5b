//! The train linearised (docs/model.md §13): its exact Jacobian against independent
//! finite differences of the same equations.

use dynamics::presets::{self, HARMONIC};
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
