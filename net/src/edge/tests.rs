//! Round trips through the wire forms are bit-exact, -0.0 and subnormals included.

use crate::{UnitConfig, Wire};
use dynamics::{
    ErrorSum, HitchLoad, HitchMotion, MemberState, Powers, TractionSample, TyreSample, UnitSample,
    WheelSample,
};
use nalgebra::{Matrix3, Vector3};

/// Awkward floats: signed zero, subnormals, extremes, values with no short decimal form.
const AWKWARD: [f64; 10] = [
    -0.0,
    5e-324,
    -2.225_073_858_507_201e-308,
    f64::MIN_POSITIVE,
    1e300,
    -f64::MAX,
    1.0 / 3.0,
    0.1 + 0.2,
    -55308.919417756304,
    std::f64::consts::PI,
];

fn awkward(i: usize) -> f64 {
    AWKWARD[i % AWKWARD.len()]
}

fn vector(i: usize) -> Vector3<f64> {
    Vector3::new(awkward(i), awkward(i + 1), awkward(i + 2))
}

fn sample(hitch: bool) -> UnitSample {
    UnitSample {
        t: awkward(0),
        position: vector(1),
        angles: vector(2),
        roll: awkward(3),
        pitch: awkward(4),
        velocity: vector(5),
        velocity_body: vector(6),
        omega_body: vector(7),
        wheels: (0..4)
            .map(|i| WheelSample {
                speed: awkward(i),
                load: awkward(i + 3),
                angle: awkward(i + 7),
                tyre: (!hitch).then(|| TyreSample {
                    kappa: awkward(i + 1),
                    alpha: awkward(i + 2),
                    fx: awkward(i + 4),
                    fy: awkward(i + 5),
                }),
            })
            .collect(),
        hitch_force: hitch.then(|| vector(8)),
        steer: (!hitch).then(|| awkward(9)),
        drive_force: awkward(1),
        kinetic: awkward(2),
        potential: awkward(5),
        spring: awkward(6),
        powers: Powers::from_slice(&AWKWARD[..Powers::COUNT]),
        work: Powers::from_slice(&AWKWARD[AWKWARD.len() - Powers::COUNT..]),
        crab: (!hitch).then(|| awkward(3)),
        traction: (!hitch).then(|| TractionSample {
            slip: awkward(4),
            efficiency: awkward(8),
        }),
    }
}

/// The value back from the wire (wrapped in a message by `wrap`, taken out by `take`),
/// and its wire form encoded again to the same bytes.
fn through_wire<T: Wire + std::fmt::Debug>(
    value: &T,
    wrap: impl Fn(T::Form) -> proto::Body,
    take: impl Fn(proto::Body) -> Option<T::Form>,
) -> T {
    let env = |b| proto::Envelope::new(proto::RunId(1), proto::Sender::Unit(1), 3, b);
    let sent = proto::encode(&env(wrap(value.to_wire())));
    let got = take(proto::decode(&sent).unwrap().body).expect("the body sent");
    let back = T::from_wire(got).unwrap();
    assert_eq!(proto::encode(&env(wrap(back.to_wire()))), sent);
    assert_eq!(format!("{back:?}"), format!("{value:?}"));
    back
}

#[test]
fn samples_round_trip_bit_exact() {
    for hitch in [false, true] {
        let s = sample(hitch);
        let back = through_wire(
            &s,
            |f| proto::Body::Sample(Box::new(f)),
            |b| match b {
                proto::Body::Sample(f) => Some(*f),
                _ => None,
            },
        );
        assert_eq!(
            back.powers.to_array().map(f64::to_bits),
            s.powers.to_array().map(f64::to_bits)
        );
    }
}

#[test]
fn hitch_data_and_error_sums_round_trip_bit_exact() {
    let stage = proto::Stage::new(proto::Evaluation::Step, proto::Phase::Stage(2));
    let motion = HitchMotion {
        position: vector(0),
        velocity: vector(3),
    };
    through_wire(
        &motion,
        |m| proto::Body::Forward {
            stage,
            accel: None,
            motion: Some(m),
        },
        |b| match b {
            proto::Body::Forward { motion, .. } => motion,
            _ => None,
        },
    );
    let load = HitchLoad {
        f0: vector(4),
        k: Matrix3::from_fn(|i, j| awkward(3 * i + j)),
    };
    let back = through_wire(
        &load,
        |load| proto::Body::Backward { stage, load },
        |b| match b {
            proto::Body::Backward { load, .. } => Some(load),
            _ => None,
        },
    );
    assert_eq!(back.k[(0, 1)].to_bits(), awkward(1).to_bits());
    let error = ErrorSum {
        sum_sq: 5e-324,
        n: 12,
    };
    through_wire(
        &error,
        |e| proto::Body::Done { error: Some(e) },
        |b| match b {
            proto::Body::Done { error } => error,
            _ => None,
        },
    );
}

#[test]
fn saved_states_round_trip_bit_exact() {
    for rate in [None, Some((0..9).map(awkward).collect::<Vec<_>>())] {
        let saved = MemberState {
            state: (3..12).map(awkward).collect(),
            rate,
            t: awkward(5),
            memory: (13..27).map(awkward).collect(),
        };
        let back = through_wire(
            &saved,
            |f| proto::Body::Saved(Box::new(f)),
            |b| match b {
                proto::Body::Saved(f) => Some(*f),
                _ => None,
            },
        );
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.state), bits(&saved.state));
        assert_eq!(
            back.rate.as_deref().map(bits),
            saved.rate.as_deref().map(bits)
        );
    }
}

/// Every f64 of a TOML value, as bits, in document order.
fn float_bits(v: &toml::Value, out: &mut Vec<u64>) {
    match v {
        toml::Value::Float(x) => out.push(x.to_bits()),
        toml::Value::Array(a) => a.iter().for_each(|x| float_bits(x, out)),
        toml::Value::Table(t) => t.values().for_each(|x| float_bits(x, out)),
        _ => {}
    }
}

/// Replace every f64 of a TOML value by an awkward one.
fn make_awkward(v: &mut toml::Value, next: &mut usize) {
    match v {
        toml::Value::Float(x) => {
            *x = awkward(*next);
            *next += 1;
        }
        toml::Value::Array(a) => a.iter_mut().for_each(|x| make_awkward(x, next)),
        toml::Value::Table(t) => t.iter_mut().for_each(|(_, x)| make_awkward(x, next)),
        _ => {}
    }
}

fn configs() -> Vec<UnitConfig> {
    let harmonic = dynamics::Steering::Harmonic {
        amplitude: 0.1,
        omega: 0.5,
        phase: 0.0,
        offset: 0.0,
    };
    let table = dynamics::Steering::Table {
        points: vec![[0.0, 0.0], [1.0, 0.2]],
    };
    let mut units = dynamics::presets::paper_train(harmonic, 3.0, 2);
    units.extend(dynamics::presets::paper_train(table, 3.0, 0));
    units
        .into_iter()
        .map(|unit| UnitConfig {
            method: dynamics::Method::Dopri5,
            tolerance: dynamics::Tolerance::default(),
            forces: dynamics::ForceSwitches::CONSERVATIVE,
            unit,
            coupling: dynamics::MemberCoupling::Exact,
            world: dynamics::World::default(),
        })
        .collect()
}

#[test]
fn unit_configurations_round_trip_bit_exact() {
    for config in configs() {
        let mut value = toml::Value::try_from(&config).unwrap();
        let mut next = 0;
        make_awkward(&mut value, &mut next);
        assert!(next > 20, "only {next} floats in the model");
        let config: UnitConfig = value.clone().try_into().unwrap();
        let text = config.to_document().unwrap();
        let back = UnitConfig::from_document(&text).unwrap();
        assert_eq!(back, config);
        let (mut sent, mut got) = (Vec::new(), Vec::new());
        float_bits(&value, &mut sent);
        float_bits(&toml::Value::try_from(&back).unwrap(), &mut got);
        assert_eq!(got, sent);
    }
}

#[test]
fn a_mismatched_configuration_is_a_named_error() {
    let text = configs()[0].to_document().unwrap();
    // A renamed field, at the top and deep in the model, is named in the error.
    for (from, to) in [("method =", "way ="), ("rtol =", "rtolerance =")] {
        let bad = text.replacen(from, to, 1);
        let e = UnitConfig::from_document(&bad).unwrap_err().to_string();
        assert!(e.contains(to.trim_end_matches(" =")), "{e}");
    }
    // So is a missing one.
    let e = UnitConfig::from_document(&text.replacen("method =", "# method =", 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("method"), "{e}");
    assert!(UnitConfig::from_document("not toml at all [").is_err());
    assert!(UnitConfig::from_document("").is_err());
}
