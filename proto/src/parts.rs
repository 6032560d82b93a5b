//! A unit's configuration in parts. A document larger than one part (a grid's samples
//! make it megabytes) travels as [`PART_BYTES`]-sized `ConfigurePart` messages ahead of
//! its `Configure`, which names their count, the document's length and its SHA-256
//! (docs/protocol.md, "Configure in parts"). Every part fits one batch of zenoh's
//! low-latency transport, which does not fragment; what a node keeps of the parts is
//! bounded by [`MAX_PARTS`] before any is checked.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Bytes of the document per part, and the largest document that travels inline.
pub const PART_BYTES: usize = 32 << 10;
/// The most parts a configuration may have: documents up to 128 MB.
pub const MAX_PARTS: u32 = 4096;

/// What `Configure` says of a document that travelled in parts.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Parts {
    pub count: u32,
    /// The document's length [bytes] and SHA-256.
    pub len: u64,
    pub sha256: [u8; 32],
}

/// Why the parts do not make the document.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PartsError {
    #[error("the configuration is {len} bytes, more than the {} that {MAX_PARTS} parts carry", MAX_PARTS as usize * PART_BYTES)]
    TooLarge { len: usize },
    #[error("a configuration in {count} parts: at most {MAX_PARTS}")]
    TooMany { count: u32 },
    #[error("part {part} of a configuration in {count} parts")]
    OutOfRange { part: u32, count: u32 },
    #[error("part {part} has {len} bytes, more than {PART_BYTES}")]
    PartTooLarge { part: u32, len: usize },
    #[error("part {part} says the configuration has {said} parts, the first said {count}")]
    Count { part: u32, said: u32, count: u32 },
    #[error("{missing} of the configuration's {count} parts did not arrive (the first missing: part {first})")]
    Missing {
        missing: u32,
        count: u32,
        first: u32,
    },
    #[error("the parts make {got} bytes, the configuration says {want}")]
    Length { got: u64, want: u64 },
    #[error("the parts do not have the configuration's SHA-256 (someone else publishes on this node's configure key?)")]
    Digest,
    #[error("the configuration in parts is not UTF-8")]
    NotText,
}

/// The SHA-256 of `bytes`.
fn sha256(bytes: &[u8]) -> [u8; 32] {
    Sha256::digest(bytes).into()
}

/// `doc` in parts, with what `Configure` says of them.
pub fn split(doc: &str) -> Result<(Parts, Vec<Vec<u8>>), PartsError> {
    let bytes = doc.as_bytes();
    let count = bytes.len().div_ceil(PART_BYTES).max(1);
    if count > MAX_PARTS as usize {
        return Err(PartsError::TooLarge { len: bytes.len() });
    }
    let parts = Parts {
        count: count as u32,
        len: bytes.len() as u64,
        sha256: sha256(bytes),
    };
    let chunks = bytes.chunks(PART_BYTES).map(<[u8]>::to_vec).collect();
    Ok((parts, chunks))
}

/// Collects a configuration's parts as they come: the first copy of each is kept.
#[derive(Debug, Default)]
pub struct Assembler {
    parts: Vec<Option<Vec<u8>>>,
}

impl Assembler {
    /// Take part `part` of `count`: a part out of range, too large, or of another count
    /// than the first part's is refused (and kept out).
    pub fn take(&mut self, part: u32, count: u32, bytes: Vec<u8>) -> Result<(), PartsError> {
        if count > MAX_PARTS {
            return Err(PartsError::TooMany { count });
        }
        if part >= count {
            return Err(PartsError::OutOfRange { part, count });
        }
        if bytes.len() > PART_BYTES {
            return Err(PartsError::PartTooLarge {
                part,
                len: bytes.len(),
            });
        }
        if self.parts.is_empty() {
            self.parts = vec![None; count as usize];
        } else if self.parts.len() != count as usize {
            return Err(PartsError::Count {
                part,
                said: count,
                count: self.parts.len() as u32,
            });
        }
        self.parts[part as usize].get_or_insert(bytes);
        Ok(())
    }

    /// The document, if every part of `parts` came and they have its length and digest.
    pub fn finish(&self, parts: &Parts) -> Result<String, PartsError> {
        if parts.count > MAX_PARTS {
            return Err(PartsError::TooMany { count: parts.count });
        }
        let missing: Vec<u32> = (0..parts.count)
            .filter(|&k| self.parts.get(k as usize).is_none_or(Option::is_none))
            .collect();
        if let Some(&first) = missing.first() {
            return Err(PartsError::Missing {
                missing: missing.len() as u32,
                count: parts.count,
                first,
            });
        }
        if self.parts.len() != parts.count as usize {
            return Err(PartsError::Count {
                part: 0,
                said: parts.count,
                count: self.parts.len() as u32,
            });
        }
        let got: u64 = self.parts.iter().flatten().map(|p| p.len() as u64).sum();
        if got != parts.len {
            return Err(PartsError::Length {
                got,
                want: parts.len,
            });
        }
        let doc: Vec<u8> = self.parts.iter().flatten().flatten().copied().collect();
        if sha256(&doc) != parts.sha256 {
            return Err(PartsError::Digest);
        }
        String::from_utf8(doc).map_err(|_| PartsError::NotText)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(len: usize) -> String {
        (0..len)
            .map(|k| char::from(b'a' + (k % 26) as u8))
            .collect()
    }

    #[test]
    fn a_document_comes_back_from_its_parts_in_any_order_and_with_duplicates() {
        let d = doc(3 * PART_BYTES + 17);
        let (parts, chunks) = split(&d).unwrap();
        assert_eq!(parts.count, 4);
        assert!(chunks.iter().all(|c| c.len() <= PART_BYTES));
        let mut a = Assembler::default();
        for k in [3, 1, 1, 0, 2] {
            a.take(k, 4, chunks[k as usize].clone()).unwrap();
        }
        assert_eq!(a.finish(&parts).unwrap(), d);
    }

    #[test]
    fn a_missing_or_forged_part_is_named() {
        let d = doc(2 * PART_BYTES + 1);
        let (parts, chunks) = split(&d).unwrap();
        let mut a = Assembler::default();
        a.take(0, 3, chunks[0].clone()).unwrap();
        a.take(2, 3, chunks[2].clone()).unwrap();
        assert_eq!(
            a.finish(&parts),
            Err(PartsError::Missing {
                missing: 1,
                count: 3,
                first: 1
            })
        );
        let mut forged = chunks[1].clone();
        forged[5] ^= 1;
        a.take(1, 3, forged).unwrap();
        assert_eq!(a.finish(&parts), Err(PartsError::Digest));
        // The first copy stays: the real part after a forged one does not mend it.
        a.take(1, 3, chunks[1].clone()).unwrap();
        assert_eq!(a.finish(&parts), Err(PartsError::Digest));
        let mut a = Assembler::default();
        a.take(0, 3, chunks[0].clone()).unwrap();
        assert!(matches!(
            a.take(1, 4, chunks[1].clone()),
            Err(PartsError::Count { .. })
        ));
        assert!(matches!(
            a.take(3, 3, Vec::new()),
            Err(PartsError::OutOfRange { .. })
        ));
        assert!(matches!(
            a.take(1, 3, vec![0; PART_BYTES + 1]),
            Err(PartsError::PartTooLarge { .. })
        ));
        assert!(matches!(
            a.take(0, MAX_PARTS + 1, Vec::new()),
            Err(PartsError::TooMany { .. })
        ));
    }

    #[test]
    fn a_document_too_large_for_its_parts_is_refused() {
        let d = doc(MAX_PARTS as usize * PART_BYTES + 1);
        assert!(matches!(split(&d), Err(PartsError::TooLarge { .. })));
        assert_eq!(
            split(&doc(MAX_PARTS as usize * PART_BYTES))
                .unwrap()
                .0
                .count,
            MAX_PARTS
        );
    }
}
