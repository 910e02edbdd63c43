//! Serde adapters for the floating-point fields of the wire structs.
//!
//! On the wire a float is exactly what postcard writes for `f32` / `f64`: its IEEE 754 bits,
//! little-endian (4 or 8 bytes). Serialization uses `serialize_f32` / `serialize_f64` unchanged.
//! Deserialization from a binary format (postcard) reads the same bytes as a `[u8; 4]` / `[u8; 8]`
//! tuple instead of through `deserialize_f32`: postcard 1.2 implements the latter with
//! `copy_from_slice` on a slice whose length the optimiser cannot see, which leaves a (never taken)
//! panic branch in the flight image. Byte by byte, the decoder has no panic path at all, which
//! `no-panic-check/` verifies at link time. Human-readable formats (JSON dumps on the host) still
//! get plain numbers.

use serde::{Deserialize, Deserializer, Serializer};

/// `f32` as 4 little-endian bytes.
pub(crate) mod f32_le {
    use super::*;

    pub(crate) fn serialize<S: Serializer>(v: &f32, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f32(*v)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
        if d.is_human_readable() {
            f32::deserialize(d)
        } else {
            <[u8; 4]>::deserialize(d).map(f32::from_le_bytes)
        }
    }
}

/// `f64` as 8 little-endian bytes.
pub(crate) mod f64_le {
    use super::*;

    pub(crate) fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(*v)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        if d.is_human_readable() {
            f64::deserialize(d)
        } else {
            <[u8; 8]>::deserialize(d).map(f64::from_le_bytes)
        }
    }
}

/// `[f32; 4]` as four times 4 little-endian bytes (no length prefix, like any array).
pub(crate) mod f32x4_le {
    use super::*;
    use serde::Serialize;

    pub(crate) fn serialize<S: Serializer>(v: &[f32; 4], s: S) -> Result<S::Ok, S::Error> {
        v.serialize(s)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 4], D::Error> {
        if d.is_human_readable() {
            <[f32; 4]>::deserialize(d)
        } else {
            <[[u8; 4]; 4]>::deserialize(d).map(|b| b.map(f32::from_le_bytes))
        }
    }
}

/// `i64` as 8 little-endian bytes (two's complement), not postcard's zigzag varint: a fixed-width
/// field an independent decoder reads without a varint routine.
pub(crate) mod i64_le {
    use super::*;
    use serde::Serialize;

    pub(crate) fn serialize<S: Serializer>(v: &i64, s: S) -> Result<S::Ok, S::Error> {
        if s.is_human_readable() {
            s.serialize_i64(*v)
        } else {
            v.to_le_bytes().serialize(s)
        }
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<i64, D::Error> {
        if d.is_human_readable() {
            i64::deserialize(d)
        } else {
            <[u8; 8]>::deserialize(d).map(i64::from_le_bytes)
        }
    }
}
