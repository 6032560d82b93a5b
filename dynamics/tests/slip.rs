//! Tyres that slip (docs/model.md §12), each check against something independent of the
//! engine's slip code: the rolling run as the stiff limit, the linear bicycle model's
//! closed form, a trailer's moment balance on a side slope, ASABE D497's equations at
//! steady pull, and the energy balance.

use dynamics::presets::{self, HARMONIC};
use dynamics::tyre::{
    self, LinearTyre, MagicCurve, MagicFormula, SlipTyre, Soil, Traction, TyreLaw, TyreSize,
};
use dynamics::*;

const START: Start = Start {
    x: 0.0,
    y: 0.0,
    heading: 0.0,
    speed: 3.0,
    equilibrium: true,
};

/// A linear tyre of stiffnesses `c_alpha`, `c_kappa` [N/rad, N], friction 0.8 (a), and
/// relaxation length `sigma`.
fn linear(c_alpha: f64, c_kappa: f64, sigma: f64) -> SlipTyre {
    SlipTyre {
        law: TyreLaw::Linear(LinearTyre {
            longitudinal_stiffness: c_kappa,
            cornering_stiffness: c_alpha,
            mu_x: 0.8,
            mu_y: 0.8,
        }),
        relaxation_length: sigma,
        size: None,
    }
}

fn train(units: Vec<UnitModel>, world: World, method: Method) -> Train {
    let forces = ForceSwitches::default();
    let y = start_states_in(&units, &START, &forces, &world).expect("start");
    Train::new(units, forces, y, method, 0.0)
        .expect("train")
        .in_world(world)
}

fn run(train: &mut Train, h: f64, duration: f64) -> Vec<Vec<UnitSample>> {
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
        out.push(train.samples().unwrap());
    }
    out
}

/// The paper's train in a steady left turn (ψ = 0.1 rad at 3 m/s), every tyre linear:
/// stiffnesses `k` × (C_α, C_κ) = (300, 500) kN and relaxation length 0.5 m / `k`; rolling
/// for `k` = ∞.
fn turning(k: Option<f64>) -> Vec<UnitModel> {
    presets::paper_train(Steering::Constant { angle: 0.1 }, 3.0, 0)
        .into_iter()
        .take(2)
        .map(|u| u.with_tyres(|_| k.map(|k| linear(300e3 * k, 500e3 * k, 0.5 / k))))
        .collect()
}

/// What a steady turn settles to: each unit's yaw rate [rad/s] and CM speed [m/s].
fn settled(s: &[UnitSample]) -> Vec<f64> {
    let yaw = s.iter().map(|u| (u.rotation() * u.omega_body).z);
    yaw.chain(s.iter().map(|u| u.velocity.norm())).collect()
}

/// The no-slip limit (docs/model.md §12): as the stiffnesses grow by k and the relaxation
/// length shrinks by k, the steady turn of the tractor and hopper converges to the
/// rolling run's at order 1, the slips being force over stiffness. Compared: the turn's
/// kinematics, yaw rates and speeds. (The hitch forces keep a floor of 10⁻⁴ to 10⁻¹
/// relative: the rolling constraints hold each axle's centre along the body's y, the
/// tyres push at the contact in the ground's plane; §12 tabulates it.) Settled after 20 s
/// to 3·10⁻⁵, below every gap. Tolerance: the observed order within 0.9–1.1 over each
/// quadrupling of k, the finest gap below 10⁻³.
#[test]
fn stiff_tyres_converge_to_the_rolling_run() {
    let (h0, duration) = (0.016, 20.0);
    let end = |units, h| {
        let mut t = train(units, World::default(), Method::Rk4);
        settled(run(&mut t, h, duration).last().expect("a row"))
    };
    let rolling = end(turning(None), h0 / 16.0);
    let mut table = Vec::new();
    for k in [1.0, 4.0, 16.0, 64.0] {
        let slip = end(turning(Some(k)), h0 / k);
        let gap = slip
            .iter()
            .zip(&rolling)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        table.push((k, gap));
    }
    for w in table.windows(2) {
        let order = (w[0].1 / w[1].1).ln() / (w[1].0 / w[0].0).ln();
        println!(
            "k {:>4}: gap {:.3e}; k {:>4}: gap {:.3e}; order {order:.3}",
            w[0].0, w[0].1, w[1].0, w[1].1
        );
        assert!(
            (0.9..=1.1).contains(&order),
            "order {order} from k = {}",
            w[0].0
        );
    }
    assert!(table[3].1 < 1e-3, "{table:?}");
}

/// A steady state's last row, after `duration` of fixed steps h.
fn steady(
    units: Vec<UnitModel>,
    start: Start,
    forces: ForceSwitches,
    world: World,
    h: f64,
    duration: f64,
) -> Vec<UnitSample> {
    let y = start_states_in(&units, &start, &forces, &world).expect("start");
    let mut t = Train::new(units, forces, y, Method::Rk4, 0.0)
        .expect("train")
        .in_world(world);
    run(&mut t, h, duration).pop().expect("a row")
}

/// The linear bicycle model (docs/model.md §12): a lone 8345R in a steady turn at a small
/// steer angle on linear tyres, front axle C_f = 100 kN/rad, rear C_r = 300 kN/rad, has
/// the yaw-rate gain r/ψ = (u/L)/(1 + K u²/L) with K = (m/L)(b/C_f − a/C_r), a and b the
/// CM's distances from the front and rear axles. Rolling resistance off: at a steer angle
/// its force along a front wheel's heading pushes sideways, which the bicycle model leaves
/// out. ψ = 0.01 rad keeps the neglected terms (Ackermann's spread of the steer angles,
/// the track's spread of the slip angles, the body's roll) to O(ψ²) ≈ 10⁻⁴ of K.
/// Tolerance: 10⁻³ relative on the gain and on K.
#[test]
fn a_tractor_on_linear_tyres_understeers_as_the_bicycle_model() {
    let (psi, u) = (0.01, 5.0);
    let spec = presets::jd_8345r();
    let (c_f, c_r) = (100e3, 300e3);
    let tractor = spec
        .build(Steering::Constant { angle: psi }, u)
        .with_tyres(|w| {
            let axle = if w.centre.x > 0.0 { c_f } else { c_r };
            Some(linear(0.5 * axle, 400e3, 0.3))
        });
    let m = tractor.mass();
    let l = spec.wheelbase;
    let (b, a) = (
        spec.cm_ahead_of_rear_axle,
        spec.wheelbase - spec.cm_ahead_of_rear_axle,
    );
    let k = m / l * (b / c_f - a / c_r);
    let forces = ForceSwitches {
        rolling_resistance: false,
        ..ForceSwitches::default()
    };
    let start = Start { speed: u, ..START };
    let s = steady(vec![tractor], start, forces, World::default(), 0.005, 30.0);
    let yaw = (s[0].rotation() * s[0].omega_body).z;
    let forward = s[0].velocity_body.x;
    let gain = yaw / psi;
    let closed = (forward / l) / (1.0 + k * forward * forward / l);
    let k_run = (forward / (l * gain) - 1.0) * l / (forward * forward);
    println!("gain {gain:.6} closed {closed:.6}; K {k_run:.6e} closed {k:.6e} rad/(m/s²)");
    assert!(
        ((gain - closed) / closed).abs() < 1e-3,
        "gain {gain} against {closed}"
    );
    assert!(((k_run - k) / k).abs() < 1e-3, "K {k_run} against {k}");
}

/// A trailer on a steady side-slope traverse (docs/model.md §12): the hopper, on linear
/// tyres of ΣC_α = 800 kN/rad behind a rolling tractor on a contour of a 10° cross slope.
/// Moments about the hitch, in the trailer's frame, give the axle's lateral force
/// m g sin σ cos α · l_CM/L (l_CM, L: the CM's and the axle's distances behind the hitch;
/// the hitch force has no moment there), so its slip angle, the crab angle of a trailer
/// that does not turn, is that over ΣC_α. Rolling resistance off: the downhill wheel
/// carries more, and f ΔN t/2 would turn the trailer downhill (3.8 % of the moment here),
/// which the closed form leaves out. Tolerance 10⁻³ relative: the closed form drops
/// products of the crab and the body's roll on its tyres towards the downhill side (with
/// the CM 1.4 m above the hitch, the weight along the heading then has a lever across
/// it), α ε ≈ 0.03 × 0.012 ≈ 4·10⁻⁴ (measured 2.3·10⁻⁴).
#[test]
fn a_trailer_on_a_side_slope_crabs_by_its_lateral_force_balance() {
    let sigma: f64 = 10f64.to_radians();
    let c_alpha = 800e3;
    let mut units = presets::paper_train(Steering::Constant { angle: 0.0 }, 3.0, 0);
    units.truncate(2);
    units[1] = units[1]
        .clone()
        .with_tyres(|_| Some(linear(0.5 * c_alpha, 600e3, 0.5)));
    let hopper = units[1].as_trailer().expect("a trailer").clone();
    let (l_cm, l) = (hopper.front_hitch.x, hopper.front_hitch.x - hopper.axle.x);
    let world = World::on(Ground::plane(0.0, 10.0).expect("a plane"));
    let forces = ForceSwitches {
        rolling_resistance: false,
        ..ForceSwitches::default()
    };
    let s = steady(units, START, forces, world, 0.005, 30.0);
    let crab = s[1].crab.expect("the hopper slips");
    let weight = hopper.chassis.mass * GRAVITY * sigma.sin() * crab.cos();
    let closed = weight * l_cm / l / c_alpha;
    println!("crab {crab:.9} rad, closed form {closed:.9} rad");
    assert!(
        ((crab - closed) / closed).abs() < 1e-3,
        "crab {crab} against {closed}"
    );
}

/// The 8345R's rear tyre, 710/70R42 (section width 0.71 m, diameter 2.15 m, section
/// height 0.497 m: the size's own numbers).
const REAR: TyreSize = TyreSize {
    width: 0.71,
    diameter: 2.15,
    section_height: 0.497,
};

/// Traction on soil at steady pull (docs/model.md §12): the 8345R and the hopper on soil
/// of cone index 600 kPa, the tractor's driven rear wheels by ASABE D497. Straight and steady,
/// the tractor's horizontal forces balance: the drawbar pull (from the equations of
/// motion, at the hitch) equals the driven wheels' net traction from D497's equations at
/// each wheel's slip s = κ/(1 + κ), load W and deflection δ = W/c from the run, less the
/// front wheels' resistance f N (their tyres' force, the spin balanced). Tolerance 10⁻⁶
/// of the pull: the governor settles at 0.3 /s, and the relaxed slips lag the slips by
/// σ/v times their rate (6·10⁻⁵ of the pull after 40 s, 10⁻¹⁰ after 80 s).
#[test]
fn net_traction_at_steady_pull_is_asabe_d497s() {
    let mut units = presets::paper_train(Steering::Constant { angle: 0.0 }, 3.0, 0);
    units.truncate(2);
    units[0] = units[0].clone().with_tyres(|w| {
        Some(SlipTyre {
            size: w.driven.then_some(REAR),
            ..linear(200e3, 400e3, 0.5)
        })
    });
    let world = World {
        soil: Some(Soil { cone_index: 600e3 }),
        ..World::default()
    };
    let tractor = units[0].clone();
    let s = steady(units, START, ForceSwitches::default(), world, 0.005, 80.0);
    let pull = -s[1].hitch_force.expect("the hopper's hitch").x;
    let mut traction = 0.0;
    for (wheel, w) in tractor.chassis().wheels.iter().zip(&s[0].wheels) {
        let kappa = w.tyre.expect("slip contact").kappa;
        traction += if wheel.driven {
            let soil = Soil { cone_index: 600e3 };
            let slip = kappa / (1.0 + kappa);
            Traction::of(&soil, &REAR, w.load / wheel.stiffness, w.load, slip).net
        } else {
            -wheel.rolling_resistance * w.load
        };
    }
    let slip = s[0].traction.expect("a tractor in slip contact");
    println!(
        "pull {pull:.6} N, D497 {traction:.6} N, wheel slip {:.4}, efficiency {:.4}",
        slip.slip, slip.efficiency
    );
    assert!(
        ((traction - pull) / pull).abs() < 1e-6,
        "{traction} against {pull}"
    );
}

/// Energy balance in slip contact (docs/model.md §5, §12): every force on, every tyre
/// slipping, E(t) − E(0) equals the work of every channel, the tyres' slip included, to
/// the rolling run's bound (10⁻⁶ of the kinetic energy, RK4 at 1 ms over 20 s,
/// dynamics/tests/physics.rs); and the slip dissipates. The harmonic train on linear
/// tyres, on Magic Formula tyres, and the articulated train (9R) on linear tyres.
#[test]
fn the_energy_balance_closes_with_the_tyres_work() {
    let magic = SlipTyre {
        law: TyreLaw::Magic(MagicFormula {
            x: MagicCurve {
                b: 10.0,
                c: 1.65,
                mu: 0.8,
                e: 0.3,
            },
            y: MagicCurve {
                b: 8.0,
                c: 1.3,
                mu: 0.7,
                e: -0.5,
            },
        }),
        relaxation_length: 0.5,
        size: None,
    };
    let trains: [(&str, Vec<UnitModel>, SlipTyre); 3] = [
        (
            "linear",
            presets::paper_train(HARMONIC, 3.0, 0),
            linear(300e3, 500e3, 0.5),
        ),
        (
            "magic formula",
            presets::paper_train(HARMONIC, 3.0, 0),
            magic,
        ),
        (
            "articulated",
            presets::articulated_train(HARMONIC, 3.0),
            linear(300e3, 500e3, 0.5),
        ),
    ];
    for (name, units, tyre) in trains {
        let units = units
            .into_iter()
            .map(|u| u.with_tyres(|_| Some(tyre)))
            .collect();
        let mut t = train(units, World::default(), Method::Rk4);
        let rows = run(&mut t, 0.001, 20.0);
        let energy = |r: &[UnitSample]| r.iter().map(UnitSample::energy).sum::<f64>();
        let work = |r: &[UnitSample]| r.iter().map(|u| u.work.total()).sum::<f64>();
        let (e0, k0) = (
            energy(&rows[0]),
            rows[0].iter().map(|u| u.kinetic).sum::<f64>(),
        );
        let worst = rows
            .iter()
            .map(|r| (energy(r) - e0 - work(r)).abs() / k0)
            .fold(0.0, f64::max);
        let slip: f64 = rows
            .last()
            .unwrap()
            .iter()
            .map(|u| u.work[PowerChannel::Slip])
            .sum();
        println!("{name}: balance gap {worst:.3e} of K0; slip work {slip:.1} J");
        assert!(worst < 1e-6, "{name}: balance gap {worst:e}");
        assert!(slip < 0.0, "{name}: the tyres' slip did work {slip} J");
    }
}

/// A wheel that spins out of control stops the run, naming it (docs/model.md §12): the
/// lone 8345R, its rear tyres of μ = 0.1, its governor asking 6 m/s from 3 m/s. The start
/// holds (each rear tyre passes 2.2 kN of its 3.9 kN grip, the rest of the torque going
/// into rolling resistance), then the governor asks more, the tyres saturate, and the
/// rear wheels spin up past |κ| = 5.
#[test]
fn a_wheel_spinning_out_of_control_stops_the_run_naming_it() {
    let tractor = presets::jd_8345r()
        .build(Steering::Constant { angle: 0.0 }, 6.0)
        .with_tyres(|w| {
            let mut t = linear(200e3, 400e3, 0.5);
            if let (TyreLaw::Linear(l), true) = (&mut t.law, w.driven) {
                (l.mu_x, l.mu_y) = (0.1, 0.1);
            }
            Some(t)
        });
    let mut t = train(vec![tractor], World::default(), Method::Rk4);
    let c = Controller {
        h_min: 1e-9,
        h_max: 1.0,
    };
    let mut error = None;
    for i in 1..=20_000 {
        if let Err(e) = t.step(0.005, &Tolerance::default(), &c) {
            error = Some(e);
            break;
        }
        t.set_time(i as f64 * 0.005);
    }
    let e = error.expect("the wheels spin out");
    println!("{e}");
    match &e {
        DynamicsError::SpinOut { wheel, kappa, .. } => {
            assert!(wheel == "21" || wheel == "22", "{e}");
            assert!(kappa.abs() > tyre::SPIN_OUT);
        }
        other => panic!("not a spin-out: {other}"),
    }
}

/// A train let go onto undeformed tyres (`equilibrium = false`, the paper's start-up) on
/// slipping tyres, coasting: nothing is carried at the start, so the rolling start is
/// taken as it is; the front wheels lift off as the train drops (docs/model.md §8) and
/// the run goes on, its energy balance closed: 5.6·10⁻⁷ of K0 at 2 ms through the drop,
/// whose tyre forces max(0, ·) are not smooth (tolerance 10⁻⁵). With the drive on, the governor's torque meets tyres that
/// carry nothing yet, and the rear wheels spin out within 0.1 s: docs/model.md §12.
#[test]
fn a_train_let_go_onto_slipping_tyres_drops_and_runs_on() {
    let units: Vec<UnitModel> = presets::paper_train(HARMONIC, 3.0, 0)
        .into_iter()
        .map(|u| u.with_tyres(|_| Some(linear(300e3, 500e3, 0.5))))
        .collect();
    let forces = ForceSwitches {
        drive: false,
        ..ForceSwitches::default()
    };
    let start = Start {
        equilibrium: false,
        ..START
    };
    let y = start_states(&units, &start, &forces).expect("start");
    let mut t = Train::new(units, forces, y, Method::Rk4, 0.0).expect("train");
    let rows = run(&mut t, 0.002, 3.0);
    let lifted = rows
        .iter()
        .any(|r| r[0].wheels.iter().any(|w| w.load == 0.0));
    assert!(lifted, "no wheel lifted off");
    let energy = |r: &[UnitSample]| r.iter().map(|u| u.energy() - u.work.total()).sum::<f64>();
    let k0: f64 = rows[0].iter().map(|u| u.kinetic).sum();
    let gap = (energy(rows.last().unwrap()) - energy(&rows[0])).abs() / k0;
    assert!(gap < 1e-5, "balance gap {gap:e}");
}
