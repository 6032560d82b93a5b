//! The machines of docs/model.md §7 and the trains built from them. Values marked (a)
//! there are assumptions.

use crate::chain::Train;
use crate::forces::ForceSwitches;
use crate::ground::World;
use crate::solve::{start_states, start_states_in, Method, Start};
use crate::tyre::{LinearTyre, SlipTyre, TyreLaw};
use crate::unit::{
    ArticulatedSpec, DraftSpec, DriveSpec, Driven, HalfFrameSpec, Steering, TractorSpec,
    TrailerSpec, TyreSpec, UnitModel, UnitSpec,
};

/// Tyre of the given values, I_t = I_w / 2.
const fn tyre(radius: f64, stiffness: f64, damping: f64, f: f64, iw: f64) -> TyreSpec {
    TyreSpec {
        radius,
        stiffness,
        damping,
        rolling_resistance: f,
        axial_inertia: iw,
        transverse_inertia: None,
    }
}

/// The presets a scenario may name (`preset = "…"`).
pub const NAMES: [&str; 4] = ["jd-8345r", "jd-9r", "jd-1910", "jd-1840"];

/// A preset by name, with its kind.
pub fn spec(name: &str) -> Option<UnitSpec> {
    match name {
        "jd-8345r" => Some(UnitSpec::Tractor(jd_8345r())),
        "jd-9r" => Some(UnitSpec::Articulated(jd_9r())),
        "jd-1910" => Some(UnitSpec::Trailer(jd_1910())),
        "jd-1840" => Some(UnitSpec::Trailer(jd_1840())),
        _ => None,
    }
}

/// John Deere 8345R. Mass assumed from the sibling 8245R (Deere OMAR276030);
/// inertia, geometry, tyres and governor assumed (a); 257 kW (345 hp).
pub fn jd_8345r() -> TractorSpec {
    TractorSpec {
        mass: 13_500.0,
        inertia: [12_000.0, 35_000.0, 35_000.0],
        wheelbase: 3.05,
        cm_ahead_of_rear_axle: 1.24,
        cm_height: 1.25,
        track: 1.93,
        hitch_behind_rear_axle: 1.2,
        hitch_height: 0.5,
        front_tyre: tyre(0.80, 600e3, 4e3, 0.08, 40.0),
        rear_tyre: tyre(1.00, 800e3, 4e3, 0.08, 120.0),
        drive: DriveSpec {
            max_power: 257e3,
            max_torque: 100e3,
            kp: 2e4,
            ki: 5e3,
        },
        driven: None,
    }
}

/// A John Deere 9R class articulated four-wheel-drive tractor (9R 540), both axles
/// driven. 540 hp (403 kW) rated engine power, as the model's name says; the class's
/// 42° articulation and 17 t working weight of its 9300 predecessor (Farmers Weekly,
/// 13 August 1999) bound the guesses. Everything else assumed (a): masses, inertias,
/// geometry, governor; each tyre stands for a dual pair (800/70R38, r0 ≈ 1.04 m).
pub fn jd_9r() -> ArticulatedSpec {
    ArticulatedSpec {
        wheelbase: 3.86,
        hinge_ahead_of_rear_axle: 1.93,
        track: 3.05,
        hitch_behind_rear_axle: 1.5,
        hitch_height: 0.5,
        rear_frame: HalfFrameSpec {
            mass: 10_000.0,
            inertia: [8_000.0, 10_000.0, 10_000.0],
            cm_toward_hinge: 1.0,
            cm_height: 1.3,
        },
        front_frame: HalfFrameSpec {
            mass: 12_000.0,
            inertia: [9_000.0, 12_000.0, 12_000.0],
            cm_toward_hinge: 0.6,
            cm_height: 1.4,
        },
        front_tyre: tyre(1.04, 1600e3, 8e3, 0.08, 250.0),
        rear_tyre: tyre(1.04, 1600e3, 8e3, 0.08, 250.0),
        drive: DriveSpec {
            max_power: 403e3,
            max_torque: 200e3,
            kp: 3e4,
            ki: 8e3,
        },
        driven: Driven::Both,
    }
}

/// John Deere 1910 air cart, 350 bu, loaded (Deere OMA98462: 15 604 kg loaded,
/// 4536 kg empty); inertia, geometry and tyres (30.5L-32) assumed (a).
pub fn jd_1910() -> TrailerSpec {
    TrailerSpec {
        mass: 15_604.0,
        inertia: [30_000.0, 60_000.0, 60_000.0],
        hitch_to_axle: 4.5,
        cm_ahead_of_axle: 0.3,
        cm_height: 2.0,
        wheel_y: vec![1.5, -1.5],
        tyre: tyre(0.83, 1000e3, 6e3, 0.08, 90.0),
        rear_hitch_behind_axle: Some(1.5),
        rear_hitch_height: Some(0.6),
        draft: None,
    }
}

/// John Deere 1840 air drill, 12.2 m; everything assumed (a).
pub fn jd_1840() -> TrailerSpec {
    TrailerSpec {
        mass: 9_000.0,
        inertia: [100_000.0, 20_000.0, 110_000.0],
        hitch_to_axle: 4.0,
        cm_ahead_of_axle: 0.5,
        cm_height: 0.9,
        wheel_y: vec![3.5, 1.2, -1.2, -3.5],
        tyre: tyre(0.50, 300e3, 3e3, 0.08, 10.0),
        rear_hitch_behind_axle: None,
        rear_hitch_height: None,
        draft: Some(DraftSpec {
            width: 12.2,
            a: 1500.0,
            b: 10.0,
            tool_ahead_of_axle: 1.5,
            tool_height: 0.0,
        }),
    }
}

/// The paper's train: 8345R → 1910 → 1840, with `extra` more seeders behind
/// (each given a rear hitch as the hopper's so that the chain continues).
pub fn paper_train(steering: Steering, speed: f64, extra: usize) -> Vec<UnitModel> {
    let tractor = jd_8345r();
    let mut units = vec![tractor.build(steering, speed)];
    let mut hitch = tractor.hitch_height;
    let mut specs = vec![jd_1910(), jd_1840()];
    for _ in 0..extra {
        specs.push(jd_1840());
    }
    let n = specs.len();
    for (i, mut s) in specs.into_iter().enumerate() {
        if i + 1 < n && s.rear_hitch_height.is_none() {
            s.rear_hitch_behind_axle = Some(1.0);
            s.rear_hitch_height = Some(0.6);
        }
        units.push(s.build(hitch, i + 1));
        hitch = s.rear_hitch_height.unwrap_or(hitch);
    }
    units
}

/// The articulated train: 9R → 1910 → 1840, the 9R's articulation θ(t) given by
/// `steering`.
pub fn articulated_train(steering: Steering, speed: f64) -> Vec<UnitModel> {
    let tractor = jd_9r();
    let (hopper, seeder) = (jd_1910(), jd_1840());
    let hopper_hitch = hopper.rear_hitch_height.expect("the hopper tows");
    vec![
        tractor.build(steering, speed),
        hopper.build(tractor.hitch_height, 1),
        seeder.build(hopper_hitch, 2),
    ]
}

/// The harmonic steering of the paper's check (docs/model.md §8):
/// ψ = 0.1 sin(0.5 t) rad.
pub const HARMONIC: Steering = Steering::Harmonic {
    amplitude: 0.1,
    omega: 0.5,
    phase: 0.0,
    offset: 0.0,
};

/// The paper's train (with `extra` more seeders) under [`HARMONIC`] steering at 3 m/s,
/// starting level on undeformed tyres at the origin, every force on: the reference run
/// of the benchmarks, the accuracy example and the physics tests.
pub fn harmonic_train(extra: usize, method: Method) -> Train {
    let units = paper_train(HARMONIC, 3.0, extra);
    let forces = ForceSwitches::default();
    let y = start_states(&units, &HARMONIC_START, &forces).expect("the paper's train starts");
    Train::new(units, forces, y, method, 0.0).expect("the paper's train is valid")
}

/// [`harmonic_train`] in `world`, started there on undeformed tyres (the ground bench).
pub fn harmonic_train_in(extra: usize, method: Method, world: World) -> Train {
    let units = paper_train(HARMONIC, 3.0, extra);
    let forces = ForceSwitches::default();
    let y = start_states_in(&units, &HARMONIC_START, &forces, &world)
        .expect("the paper's train starts");
    Train::new(units, forces, y, method, 0.0)
        .expect("the paper's train is valid")
        .in_world(world)
}

/// Where [`harmonic_train`] starts: level at the origin, 3 m/s along X, undeformed tyres.
const HARMONIC_START: Start = Start {
    x: 0.0,
    y: 0.0,
    heading: 0.0,
    speed: 3.0,
    equilibrium: false,
};

/// `units` with every tyre in slip contact by the rule of the shipped slip scenarios
/// (docs/model.md §12, all assumed (a)): linear, the cornering stiffness 6/rad and the
/// longitudinal stiffness 10 times the tyre's static load in the start `start` rolling,
/// μ = 0.8 and a relaxation length of 0.5 m.
pub fn on_slipping_tyres(
    units: Vec<UnitModel>,
    start: &Start,
    forces: &ForceSwitches,
) -> Vec<UnitModel> {
    let y = start_states(&units, start, forces).expect("the rolling train starts");
    let mut train = Train::new(units.clone(), *forces, y, Method::Rk4, 0.0).expect("a valid train");
    let samples = train.samples().expect("the start evaluates");
    units
        .into_iter()
        .zip(samples)
        .map(|(u, s)| {
            let mut loads = s.wheels.iter().map(|w| w.load);
            u.with_tyres(|_| {
                let load = loads.next().unwrap_or(0.0);
                Some(SlipTyre {
                    law: TyreLaw::Linear(LinearTyre {
                        longitudinal_stiffness: 10.0 * load,
                        cornering_stiffness: 6.0 * load,
                        mu_x: 0.8,
                        mu_y: 0.8,
                    }),
                    relaxation_length: 0.5,
                    size: None,
                })
            })
        })
        .collect()
}
