//! The one codec: a 4-byte header (magic "AT" and the protocol version, little endian)
//! followed by the envelope in bincode 2's standard configuration. Swapping the
//! serialisation means changing this file only.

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

/// Encode an envelope (its version field goes into the header).
pub fn encode(msg: &Envelope) -> Vec<u8> {
    let mut out = Vec::with_capacity(128);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&msg.version.to_le_bytes());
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
    if msg.version != version {
        return Err(DecodeError::Malformed(
            "header and envelope versions differ".into(),
        ));
    }
    Ok(msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::message::*;
    use dynamics::{HitchLoad, HitchMotion};
    use nalgebra::{Matrix3, Vector3};

    /// A full configuration: the paper's seeder and tractor models travel intact.
    fn configure() -> Configure {
        let steering = dynamics::Steering::Harmonic {
            amplitude: 0.1,
            omega: 0.5,
            phase: 0.0,
            offset: 0.0,
        };
        let units = dynamics::presets::paper_train(steering, 3.0, 0);
        Configure {
            node: 7,
            index: 0,
            units: 3,
            name: "tractor".into(),
            unit: units[0].clone(),
            forces: dynamics::ForceSwitches::default(),
            method: dynamics::Method::Dopri5,
            tolerance: dynamics::Tolerance::default(),
            state: vec![0.1, 1.0 / 3.0, -7.0],
            t0: 0.0,
            deadlines: Deadlines {
                neighbour_ms: 1,
                command_ms: 2,
            },
        }
    }

    #[test]
    fn every_unit_model_round_trips() {
        let steering = dynamics::Steering::Table {
            points: vec![[0.0, 0.0], [1.0, 0.2]],
        };
        for unit in dynamics::presets::paper_train(steering, 3.0, 1) {
            let mut c = configure();
            c.unit = unit;
            let m = Envelope::new(
                RunId(1),
                Sender::Coordinator,
                0,
                0,
                Body::Configure(Box::new(c)),
            );
            assert_eq!(decode(&encode(&m)).unwrap(), m);
        }
    }

    fn sample_messages() -> Vec<Envelope> {
        let run = RunId(0x1234_5678_9abc_def0);
        let motion = HitchMotion {
            position: Vector3::new(1.0 / 3.0, -2.5e-17, 1e300),
            velocity: Vector3::new(f64::MIN_POSITIVE, 3.0, -0.0),
        };
        let load = HitchLoad {
            f0: Vector3::new(
                -55308.919417756304,
                142.55127146854144,
                std::f64::consts::PI,
            ),
            k: Matrix3::new(1.0, 2.0, 3.0, 2.0, 5.0, 6.0, 3.0, 6.0, 9.0) * (1.0 / 7.0),
        };
        vec![
            Envelope::new(
                run,
                Sender::Unit(1),
                42,
                3,
                Body::Forward {
                    accel: Some([0.1, 0.2, 1.0 / 9.0]),
                    motion: Some(motion),
                },
            ),
            Envelope::new(run, Sender::Unit(2), 42, 2, Body::Backward { load }),
            Envelope::new(
                run,
                Sender::Coordinator,
                7,
                0,
                Body::Step { t: 0.07, h: 0.01 },
            ),
            Envelope::new(run, Sender::Free(99), 0, 0, Body::Ready),
            Envelope::new(
                run,
                Sender::Coordinator,
                0,
                0,
                Body::Configure(Box::new(configure())),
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
        other[2] = 9;
        assert_eq!(decode(&other), Err(DecodeError::Version(9)));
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
}
