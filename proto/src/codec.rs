//! The one codec: a 4-byte header (magic "AT" and the protocol version, little endian)
//! followed by the envelope in bincode 2's standard configuration. The header is the only
//! place the version travels. Swapping the serialisation means changing this file only.

use crate::message::Envelope;
use crate::PROTOCOL_VERSION;

const MAGIC: [u8; 2] = *b"AT";
/// Largest message accepted; garbage cannot make the decoder allocate more.
pub const MAX_MESSAGE: usize = 1 << 20;

/// Why bytes are not a message of this protocol.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    #[error("not an agritrain message (bad magic)")]
    Foreign,
    #[error("protocol version {0}, expected {PROTOCOL_VERSION}")]
    Version(u16),
    #[error("malformed message: {0}")]
    Malformed(String),
}

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<MAX_MESSAGE>()
}

/// Encode an envelope of this protocol version.
pub fn encode(msg: &Envelope) -> Vec<u8> {
    let mut out = Vec::with_capacity(128);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
    bincode::serde::encode_into_std_write(msg, &mut out, config()).expect("encoding into memory");
    out
}

/// Decode bytes into an envelope of this protocol version.
pub fn decode(bytes: &[u8]) -> Result<Envelope, DecodeError> {
    if bytes.len() < 4 || bytes[..2] != MAGIC {
        return Err(DecodeError::Foreign);
    }
    let version = u16::from_le_bytes([bytes[2], bytes[3]]);
    if version != PROTOCOL_VERSION {
        return Err(DecodeError::Version(version));
    }
    if bytes.len() > MAX_MESSAGE {
        return Err(DecodeError::Malformed(format!(
            "{} bytes is too long",
            bytes.len()
        )));
    }
    let (msg, used): (Envelope, usize) = bincode::serde::decode_from_slice(&bytes[4..], config())
        .map_err(|e| DecodeError::Malformed(e.to_string()))?;
    if used != bytes.len() - 4 {
        return Err(DecodeError::Malformed(format!(
            "{} trailing bytes",
            bytes.len() - 4 - used
        )));
    }
    Ok(msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::*;

    /// A configuration: the unit travels as a document, the state as numbers.
    fn configure() -> Configure {
        Configure {
            node: 7,
            index: 0,
            units: 3,
            name: "tractor".into(),
            unit: "method = \"dopri5\"\n[unit.Tractor]\nmass = 1.0e4\n".into(),
            state: vec![0.1, 1.0 / 3.0, -7.0, -0.0, 5e-324],
            rate: Some(vec![f64::MAX, -1e-300, 0.0, 2.5, -0.0]),
            t0: 0.0,
            memory: vec![1e-3, 0.5, -0.0],
            parts: None,
            deadlines: Deadlines {
                neighbour_ms: 1,
                command_ms: 2,
            },
            proof: [0xa5; 32],
        }
    }

    fn sample() -> Sample {
        let wheel = |x: f64| WheelSample {
            speed: x,
            load: -x,
            angle: x / 3.0,
            tyre: (x > 1.0).then_some(TyreSample {
                kappa: 0.1 / x,
                alpha: -x * 1e-3,
                fx: 1e4 * x,
                fy: -0.0,
            }),
        };
        Sample {
            t: 0.07,
            position: [1.0 / 3.0, -2.5e-17, 1e300],
            angles: [f64::MIN_POSITIVE, -0.0, 2.2e-308 / 7.0],
            roll: 0.1,
            pitch: -0.2,
            velocity: [3.0, 0.0, -1e-9],
            velocity_body: [2.9, 0.1, 0.0],
            omega_body: [1e-3, -1e-4, 0.02],
            wheels: vec![wheel(4.3), wheel(-0.0), wheel(1e-310)],
            hitch_force: Some([-55308.919417756304, 142.55127146854144, 0.5]),
            steer: None,
            drive_force: 11000.25,
            kinetic: 1e6,
            potential: -3.0,
            spring: 0.0,
            powers: [1.0, -2.0, -3.0, -4.0, 0.5, -0.25],
            work: [10.0, -20.0, -30.0, -40.0, 5.0, -2.5],
            crab: Some(-1e-3),
            traction: Some(TractionSample {
                slip: 0.12,
                efficiency: 0.7,
            }),
        }
    }

    fn sample_messages() -> Vec<Envelope> {
        let run = RunId(0x1234_5678_9abc_def0);
        let motion = HitchMotion {
            position: [1.0 / 3.0, -2.5e-17, 1e300],
            velocity: [f64::MIN_POSITIVE, 3.0, -0.0],
        };
        let load = HitchLoad {
            f0: [
                -55308.919417756304,
                142.55127146854144,
                std::f64::consts::PI,
            ],
            k: [[1.0, 2.0, 3.0], [2.0, 5.0, 6.0], [3.0, 6.0, 9.0 / 7.0]],
        };
        let stage = |evaluation, phase| Stage { evaluation, phase };
        let unit = |i| Sender::Unit(i);
        let env = |sender, step, body| Envelope::new(run, sender, step, body);
        vec![
            env(
                unit(1),
                42,
                Body::Forward {
                    stage: stage(Evaluation::Step, Phase::Stage(3)),
                    accel: Some([0.1, 0.2, 1.0 / 9.0]),
                    motion: Some(motion),
                },
            ),
            env(
                unit(1),
                42,
                Body::Forward {
                    stage: stage(Evaluation::Observe, Phase::Closing),
                    accel: Some([-0.0, 5e-324, 1.0]),
                    motion: None,
                },
            ),
            env(
                unit(2),
                42,
                Body::Backward {
                    stage: stage(Evaluation::Step, Phase::Stage(0)),
                    load,
                },
            ),
            env(
                Sender::Coordinator,
                7,
                Body::Step {
                    t: 0.07,
                    h: 0.01,
                    steer: Some(0.1),
                },
            ),
            env(
                Sender::Coordinator,
                7,
                Body::Observe {
                    t: 0.07,
                    dense: true,
                    steer: None,
                },
            ),
            env(Sender::Coordinator, 7, Body::Commit { accept: false }),
            env(
                Sender::Coordinator,
                7,
                Body::Stop {
                    reason: "done".into(),
                },
            ),
            env(unit(0), 0, Body::Ready),
            env(unit(0), 3, Body::Done { error: None }),
            env(
                unit(2),
                3,
                Body::Done {
                    error: Some(ErrorSum {
                        sum_sq: 1e-20,
                        n: 17,
                    }),
                },
            ),
            env(unit(2), 3, Body::Sample(Box::new(sample()))),
            env(
                unit(2),
                3,
                Body::Failed {
                    reason: "singular".into(),
                    waiting_on: None,
                },
            ),
            env(
                Sender::Coordinator,
                0,
                Body::Configure(Box::new(configure())),
            ),
            env(
                Sender::Coordinator,
                0,
                Body::ConfigurePart {
                    node: 7,
                    part: 1,
                    count: 3,
                    bytes: b"[unit]".to_vec(),
                },
            ),
            env(
                Sender::Coordinator,
                0,
                Body::Configure(Box::new(Configure {
                    unit: String::new(),
                    parts: Some(crate::parts::Parts {
                        count: 3,
                        len: 70_000,
                        sha256: [0x5a; 32],
                    }),
                    ..configure()
                })),
            ),
            env(Sender::Coordinator, 40, Body::Snapshot),
            env(
                unit(1),
                40,
                Body::Saved(Box::new(Saved {
                    state: vec![1.0 / 3.0, -0.0, 1e-310],
                    rate: None,
                    t: 0.2,
                    memory: vec![],
                })),
            ),
            env(
                unit(0),
                41,
                Body::Track {
                    stage: Stage::new(Evaluation::Step, Phase::Stage(1)),
                    accel: Some([0.1, -0.2, 1.0 / 3.0]),
                    knots: vec![
                        Knot {
                            t: 2.0,
                            position: [1.0, 2.0, 0.5],
                            velocity: [3.0, 0.0, -0.0],
                            accel: [0.0, 1e-300, 7.0],
                        };
                        2
                    ],
                },
            ),
            env(
                Sender::Coordinator,
                0,
                Body::Claim {
                    node: 7,
                    index: 2,
                    nonce: [3; 16],
                },
            ),
            env(
                unit(2),
                0,
                Body::Claimed {
                    node: 7,
                    nonce: [9; 16],
                    proof: [0x5a; 32],
                },
            ),
            env(
                unit(2),
                0,
                Body::Refused {
                    node: 7,
                    reason: "serving run 00000000000000ab".into(),
                },
            ),
            env(
                unit(1),
                9,
                Body::Bye {
                    drops: vec![DropCount {
                        kind: "duplicate".into(),
                        count: 4,
                    }],
                },
            ),
        ]
    }

    #[test]
    fn round_trip_is_bit_exact() {
        for m in sample_messages() {
            let back = decode(&encode(&m)).unwrap();
            assert_eq!(back, m);
            // Bit-exact floats (PartialEq would accept -0.0 == 0.0).
            assert_eq!(format!("{back:?}"), format!("{m:?}"));
        }
    }

    #[test]
    fn garbage_foreign_and_other_versions_are_rejected() {
        let good = encode(&sample_messages()[0]);
        assert_eq!(decode(b"hello world"), Err(DecodeError::Foreign));
        assert_eq!(decode(&[]), Err(DecodeError::Foreign));
        let mut other = good.clone();
        other[2] = 99;
        assert_eq!(decode(&other), Err(DecodeError::Version(99)));
        let mut previous = good.clone();
        previous[2..4].copy_from_slice(&1u16.to_le_bytes());
        assert_eq!(decode(&previous), Err(DecodeError::Version(1)));
        assert!(matches!(
            decode(&good[..good.len() - 3]),
            Err(DecodeError::Malformed(_))
        ));
        let mut longer = good.clone();
        longer.push(0);
        assert!(matches!(decode(&longer), Err(DecodeError::Malformed(_))));
        // Random bytes after a valid header never panic.
        let mut x = 0x9e3779b97f4a7c15u64;
        for len in 0..400 {
            let mut b = b"AT".to_vec();
            b.extend_from_slice(&crate::PROTOCOL_VERSION.to_le_bytes());
            for _ in 0..len {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                b.push(x as u8);
            }
            let _ = decode(&b);
        }
    }

    #[test]
    fn every_truncation_of_every_message_is_an_error() {
        for m in sample_messages() {
            let bytes = encode(&m);
            for len in 0..bytes.len() {
                assert!(decode(&bytes[..len]).is_err(), "{} at {len}", m.body.kind());
            }
        }
    }
}
