//! The macro-step coupling (docs/model.md §6) against the exact coupling of the same
//! train and sub-step: its error shrinks as H → 0 at the order its load forecast
//! claims (1 held, 2 extrapolated), it stays bounded at large H, and an adaptive
//! sub-stepping unit lands on every macro step.

use dynamics::presets::{self, HARMONIC};
use dynamics::*;
use nalgebra::Vector3;

const H_SUB: f64 = 0.005;

fn start() -> Start {
    Start {
        x: 0.0,
        y: 0.0,
        heading: 0.3,
        speed: 3.0,
        equilibrium: true,
    }
}

fn sub_steps(big_h: f64, load: LoadForecast) -> SubSteps {
    SubSteps {
        macro_step: big_h,
        load,
        step: H_SUB,
        max_step: big_h,
        tolerance: Tolerance {
            rtol: 1e-9,
            atol: 1e-9,
        },
    }
}

/// CM positions of every unit every `every` seconds over `duration`, in exact coupling
/// (RK4, H_SUB) or in macro steps of `big_h`.
fn positions(
    sub: Option<SubSteps>,
    method: Method,
    duration: f64,
    every: f64,
) -> Vec<Vec<Vector3<f64>>> {
    let units = presets::paper_train(HARMONIC, 3.0, 0);
    let forces = ForceSwitches::default();
    let y = start_states(&units, &start(), &forces).expect("initial state");
    let coupling = sub.map_or(MemberCoupling::Exact, MemberCoupling::Macro);
    let mut tr = Train::coupled(units, forces, y, method, 0.0, coupling).expect("train");
    let step = sub.map_or(H_SUB, |s| s.macro_step);
    let n = (duration / step).round() as usize;
    let stride = (every / step).round() as usize;
    let tol = Tolerance::default();
    let c = Controller {
        h_min: 1e-9,
        h_max: 1.0,
    };
    let mut out = Vec::new();
    tr.samples().unwrap();
    for i in 1..=n {
        match sub {
            Some(s) => tr.step_alone(s.macro_step).unwrap(),
            None => tr.step(step, &tol, &c).unwrap(),
        };
        tr.set_time(i as f64 * step);
        if i % stride == 0 {
            out.push(tr.samples().unwrap().iter().map(|s| s.position).collect());
        }
    }
    out
}

/// Largest CM distance between two runs sampled at the same instants.
fn largest_gap(a: &[Vec<Vector3<f64>>], b: &[Vec<Vector3<f64>>]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).norm()))
        .fold(0.0, f64::max)
}

/// The coupling error against the exact coupling with the same RK4 sub-step, over 4 s
/// of harmonic steering, for H = 80, 40, 20 ms: the observed order log2(e(2H)/e(H))
/// must be near the claimed one (within 0.6: the error is not yet fully asymptotic
/// at 80 ms, and the sub-step's own error is common to both runs and cancels).
#[test]
fn macro_coupling_converges_at_its_order() {
    let (duration, every) = (4.0, 0.08);
    let exact = positions(None, Method::Rk4, duration, every);
    for (load, order) in [(LoadForecast::Linear, 2.0), (LoadForecast::Hold, 1.0)] {
        let e: Vec<f64> = [0.08, 0.04, 0.02]
            .iter()
            .map(|&big_h| {
                let sub = sub_steps(big_h, load);
                largest_gap(&positions(Some(sub), Method::Rk4, duration, every), &exact)
            })
            .collect();
        let (p1, p2) = ((e[0] / e[1]).log2(), (e[1] / e[2]).log2());
        println!("{load:?}: errors {e:?}, orders {p1:.2} {p2:.2}");
        assert!(e[2] < e[1] && e[1] < e[0], "{load:?}: errors {e:?}");
        assert!(
            (p2 - order).abs() < 0.6,
            "{load:?}: order {p2:.2}, not {order}"
        );
        assert!(e[2] < 5e-3, "{load:?}: {:.3e} m at H = 20 ms", e[2]);
    }
}

/// At a large macro step (100 ms, 20 sub-steps) the extrapolated coupling stays
/// stable: after 20 s the gap to the exact run is still within a few centimetres and
/// no larger over the last 10 s than over the first 10 s allows for growth.
#[test]
fn macro_coupling_is_stable_at_large_steps() {
    let (duration, every) = (20.0, 0.1);
    let exact = positions(None, Method::Rk4, duration, every);
    let sub = sub_steps(0.1, LoadForecast::Linear);
    let run = positions(Some(sub), Method::Rk4, duration, every);
    let half = exact.len() / 2;
    let first = largest_gap(&run[..half], &exact[..half]);
    let second = largest_gap(&run[half..], &exact[half..]);
    println!("H = 100 ms: gap {first:.3e} m over 0–10 s, {second:.3e} m over 10–20 s");
    assert!(first < 0.1 && second < 0.1, "{first:.3e} {second:.3e}");
    assert!(
        second < 3.0 * first,
        "growing: {first:.3e} then {second:.3e}"
    );
}

/// Adaptive sub-steps: each unit runs its own Dormand–Prince controller within every
/// macro step and lands on its end; the result stays close to the exact RK4 run (the
/// coupling error of H = 20 ms dominates; 5 mm bounds it as above).
#[test]
fn adaptive_sub_steps_land_on_every_macro_step() {
    let (duration, every) = (4.0, 0.08);
    let exact = positions(None, Method::Rk4, duration, every);
    let sub = sub_steps(0.02, LoadForecast::Linear);
    let run = positions(Some(sub), Method::Dopri5, duration, every);
    let gap = largest_gap(&run, &exact);
    println!("adaptive sub-steps, H = 20 ms: gap {gap:.3e} m");
    assert!(gap < 5e-3, "{gap:.3e} m");
}
