//! Scenario values that serde's defaults would read loosely: a cell `[ix, iy]` must have exactly two
//! elements (a fixed-size array silently drops extra ones, even of the wrong type), and a seed may be
//! any `u64` although TOML integers stop at `i64::MAX`.

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use std::fmt;
use std::marker::PhantomData;

/// A cell `[ix, iy]`: exactly two non-negative integers.
pub fn cell<'de, D: Deserializer<'de>>(deserializer: D) -> Result<[u16; 2], D::Error> {
    deserializer.deserialize_seq(Pair::<u16>("a cell [ix, iy] of exactly two non-negative integers", PhantomData))
}

/// A position `[lat_deg, lon_deg]`: exactly two numbers (the key is optional).
pub fn position<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Option<[f64; 2]>, D::Error> {
    deserializer
        .deserialize_seq(Pair::<f64>("a position [lat_deg, lon_deg] of exactly two numbers", PhantomData))
        .map(Some)
}

/// Exactly two elements of `T`; the text says what the pair is.
struct Pair<T>(&'static str, PhantomData<T>);

impl<'de, T: serde::Deserialize<'de> + Copy + Default> Visitor<'de> for Pair<T> {
    type Value = [T; 2];
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.0)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; 2], A::Error> {
        let mut cell = [T::default(); 2];
        for (i, c) in cell.iter_mut().enumerate() {
            *c = seq.next_element()?.ok_or_else(|| de::Error::invalid_length(i, &self))?;
        }
        // Read what follows as anything at all, only to count it.
        let mut extra = 0;
        while seq.next_element::<de::IgnoredAny>()?.is_some() {
            extra += 1;
        }
        if extra > 0 {
            return Err(de::Error::invalid_length(2 + extra, &self));
        }
        Ok(cell)
    }
}

/// The seed: a TOML integer (0 … 2⁶³ − 1) or a string of decimal digits (any `u64`); written back the
/// same way, so every seed round-trips through `planner-host scenario`.
pub mod seed {
    use super::*;

    pub fn serialize<S: serde::Serializer>(seed: &u64, serializer: S) -> Result<S::Ok, S::Error> {
        match i64::try_from(*seed) {
            Ok(small) => serializer.serialize_i64(small),
            Err(_) => serializer.serialize_str(&seed.to_string()),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<u64, D::Error> {
        struct Seed;
        impl Visitor<'_> for Seed {
            type Value = u64;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a seed: an integer 0 … 9223372036854775807, or larger ones as a string of digits")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<u64, E> {
                u64::try_from(v).map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<u64, E> {
                Ok(v)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<u64, E> {
                if v.is_empty() || !v.bytes().all(|b| b.is_ascii_digit()) {
                    return Err(E::invalid_value(de::Unexpected::Str(v), &self));
                }
                v.parse().map_err(|_| E::invalid_value(de::Unexpected::Str(v), &self))
            }
        }
        deserializer.deserialize_any(Seed)
    }
}
