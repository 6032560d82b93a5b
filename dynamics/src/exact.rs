//! Serde forms of `f64` values that restore them bit for bit in any format: each float
//! is written as its IEEE-754 bits, a `u64`. State that a run is resumed from needs
//! this in JSON twice over: JSON has no NaN or infinity, and serde_json's default
//! parser is not correctly rounded (about one random float in five that it prints
//! reads back one ulp off), so a checkpoint written as plain numbers would not resume
//! to the same run.
//!
//! On a field of type `f64`, or any nesting of `Option`, `Vec` and pairs around it:
//!
//! ```
//! #[derive(serde::Serialize, serde::Deserialize)]
//! struct State {
//!     #[serde(with = "dynamics::exact")]
//!     series: Vec<Option<(f64, f64)>>,
//! }
//! ```

use serde::de::{Deserialize, Deserializer};
use serde::ser::{Serialize, Serializer};

/// A value made of `f64`s that serialises them as their bits.
pub trait Bits: Sized {
    fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error>;
    fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error>;
}

/// `#[serde(with = "dynamics::exact")]`: write.
pub fn serialize<T: Bits, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
    v.ser(s)
}

/// `#[serde(with = "dynamics::exact")]`: read.
pub fn deserialize<'de, T: Bits, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
    T::de(d)
}

/// Serialises the value it borrows in its bit form.
struct Ser<'a, T>(&'a T);

impl<T: Bits> Serialize for Ser<'_, T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.ser(s)
    }
}

/// Deserialises a value from its bit form.
struct De<T>(T);

impl<'de, T: Bits> Deserialize<'de> for De<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        T::de(d).map(De)
    }
}

impl Bits for f64 {
    fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u64(self.to_bits())
    }
    fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        u64::deserialize(d).map(f64::from_bits)
    }
}

impl<T: Bits> Bits for Option<T> {
    fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Some(v) => s.serialize_some(&Ser(v)),
            None => s.serialize_none(),
        }
    }
    fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(Option::<De<T>>::deserialize(d)?.map(|v| v.0))
    }
}

impl<T: Bits> Bits for Vec<T> {
    fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.iter().map(Ser))
    }
    fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(Vec::<De<T>>::deserialize(d)?
            .into_iter()
            .map(|v| v.0)
            .collect())
    }
}

impl<A: Bits, B: Bits> Bits for (A, B) {
    fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (Ser(&self.0), Ser(&self.1)).serialize(s)
    }
    fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (a, b) = <(De<A>, De<B>)>::deserialize(d)?;
        Ok((a.0, b.0))
    }
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    #[derive(Serialize, Deserialize, Debug)]
    struct State {
        #[serde(with = "super")]
        x: f64,
        #[serde(with = "super")]
        v: Vec<Option<(f64, f64)>>,
    }

    #[test]
    fn every_float_reads_back_to_its_bits() {
        // 0.18290401506901022 is printed by serde_json as itself but read back as
        // 0.18290401506901025 by its default parser; NaN and ±∞ have no JSON number.
        let awkward = [
            0.18290401506901022,
            -1.81996730402717e-179,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            f64::MIN_POSITIVE / 3.0,
            f64::MAX,
        ];
        let state = State {
            x: awkward[0],
            v: awkward
                .iter()
                .map(|&a| Some((a, -a)))
                .chain([None])
                .collect(),
        };
        let text = serde_json::to_string(&state).unwrap();
        let back: State = serde_json::from_str(&text).unwrap();
        let bits = |s: &State| {
            let pairs =
                s.v.iter()
                    .map(|p| p.map(|(a, b)| (a.to_bits(), b.to_bits())));
            (s.x.to_bits(), pairs.collect::<Vec<_>>())
        };
        assert_eq!(bits(&back), bits(&state), "{text}");
        assert_eq!(back.v.len(), awkward.len() + 1);
    }
}
