//! The project's own canonical text of a settings value, hashed by the [fingerprint](super::fingerprint)
//! in place of any crate's output format (a `toml` or `serde_json` release that re-formats a float or
//! re-orders keys must not change a single fingerprint). Specified in `policy-runtime/table-format.md`
//! ("The input fingerprint").
//!
//! The value is walked through its `serde::Serialize` form (the same field names as the scenario file,
//! so a field added to the scenario is hashed without anyone listing it a second time) and written as
//! one line per leaf, `path=value\n`, the lines sorted by `path` as UTF-8 bytes:
//!
//! * `path`: the keys from the root joined by `.`, a sequence element as `[i]` (decimal), e.g.
//!   `grid.nx`, `start[0].cell[1]`;
//! * `value`: `b:true` / `b:false`; an integer of any width as `i:` and its decimal value (`i:21`,
//!   `i:-3`); a float as `f:` and the 16 lower-case hex digits of its IEEE-754 binary64 bits (an `f32`
//!   widened to `f64` first; `f:4014000000000000` is 5.0); a string (and an enum variant, by its name)
//!   as `s:`, its length in UTF-8 bytes in decimal, `:`, then the bytes (`s:2:3d`), so a string may hold
//!   any character, `=` and newlines included, without ambiguity; `null` for a unit or an absent
//!   optional value; `[]` for an empty sequence and `{}` for a struct with no field written.
//!
//! Maps are not part of the encoding (the scenario has none): a value containing one is an error, not
//! a silent guess at an order.

use serde::ser::{self, Impossible, Serialize};
use std::fmt;

/// Why a value has no canonical text: it contains a map, or its `Serialize` impl failed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CanonicalError {
    /// serde's message (its error channel carries text only).
    pub message: String,
}

impl fmt::Display for CanonicalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "no canonical encoding: {}", self.message)
    }
}

impl std::error::Error for CanonicalError {}

impl ser::Error for CanonicalError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        CanonicalError { message: msg.to_string() }
    }
}

/// The canonical text of `value` (see the module doc).
pub fn canonical_text<T: Serialize + ?Sized>(value: &T) -> Result<String, CanonicalError> {
    let mut lines = Vec::new();
    value.serialize(Leaf { lines: &mut lines, path: String::new() })?;
    lines.sort_by(|a: &(String, String), b| a.0.as_bytes().cmp(b.0.as_bytes()));
    Ok(lines.iter().map(|(path, value)| format!("{path}={value}\n")).collect())
}

/// Serializes one value found at `path`, pushing `(path, value)` for every leaf below it.
struct Leaf<'a> {
    lines: &'a mut Vec<(String, String)>,
    path: String,
}

fn child(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

impl<'a> Leaf<'a> {
    fn push(self, value: String) -> Result<(), CanonicalError> {
        self.lines.push((self.path, value));
        Ok(())
    }

    fn int(self, v: i128) -> Result<(), CanonicalError> {
        self.push(format!("i:{v}"))
    }

    fn compound(self, key: Option<&str>) -> Compound<'a> {
        let path = match key {
            Some(k) => child(&self.path, k),
            None => self.path,
        };
        Compound { lines: self.lines, path, written: 0 }
    }
}

/// A sequence or struct being written: its elements go to `path[i]` or `path.key`.
struct Compound<'a> {
    lines: &'a mut Vec<(String, String)>,
    path: String,
    written: usize,
}

impl Compound<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, path: String, value: &T) -> Result<(), CanonicalError> {
        self.written += 1;
        value.serialize(Leaf { lines: self.lines, path })
    }

    fn next_index<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), CanonicalError> {
        let path = format!("{}[{}]", self.path, self.written);
        self.element(path, value)
    }

    fn field<T: Serialize + ?Sized>(&mut self, key: &str, value: &T) -> Result<(), CanonicalError> {
        let path = child(&self.path, key);
        self.element(path, value)
    }

    fn finish(self, empty: &str) -> Result<(), CanonicalError> {
        if self.written == 0 {
            self.lines.push((self.path, empty.to_string()));
        }
        Ok(())
    }
}

/// Every integer width up to 64 bits (and `i128`) is written by [`Leaf::int`], the same way.
macro_rules! int_methods {
    ($($method:ident: $ty:ty),+ $(,)?) => {$(
        fn $method(self, v: $ty) -> Result<(), CanonicalError> {
            self.int(v.into())
        }
    )+};
}

impl<'a> ser::Serializer for Leaf<'a> {
    type Ok = ();
    type Error = CanonicalError;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Impossible<(), CanonicalError>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    fn serialize_bool(self, v: bool) -> Result<(), CanonicalError> {
        self.push(format!("b:{v}"))
    }
    int_methods! {
        serialize_i8: i8,
        serialize_i16: i16,
        serialize_i32: i32,
        serialize_i64: i64,
        serialize_i128: i128,
        serialize_u8: u8,
        serialize_u16: u16,
        serialize_u32: u32,
        serialize_u64: u64,
    }
    fn serialize_u128(self, v: u128) -> Result<(), CanonicalError> {
        // Wider than any setting; written in the same decimal form.
        self.push(format!("i:{v}"))
    }
    fn serialize_f32(self, v: f32) -> Result<(), CanonicalError> {
        self.serialize_f64(v.into())
    }
    fn serialize_f64(self, v: f64) -> Result<(), CanonicalError> {
        self.push(format!("f:{:016x}", v.to_bits()))
    }
    fn serialize_char(self, v: char) -> Result<(), CanonicalError> {
        self.serialize_str(v.encode_utf8(&mut [0; 4]))
    }
    fn serialize_str(self, v: &str) -> Result<(), CanonicalError> {
        self.push(format!("s:{}:{v}", v.len()))
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<(), CanonicalError> {
        let mut seq = self.compound(None);
        for b in v {
            ser::SerializeSeq::serialize_element(&mut seq, b)?;
        }
        seq.finish("[]")
    }
    fn serialize_none(self) -> Result<(), CanonicalError> {
        self.push("null".into())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), CanonicalError> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), CanonicalError> {
        self.push("null".into())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), CanonicalError> {
        self.push("null".into())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, variant: &'static str) -> Result<(), CanonicalError> {
        self.serialize_str(variant)
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, value: &T) -> Result<(), CanonicalError> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<(), CanonicalError> {
        let path = child(&self.path, variant);
        value.serialize(Leaf { lines: self.lines, path })
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, CanonicalError> {
        Ok(self.compound(None))
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, CanonicalError> {
        Ok(self.compound(None))
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, CanonicalError> {
        Ok(self.compound(None))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, CanonicalError> {
        Ok(self.compound(Some(variant)))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, CanonicalError> {
        Err(ser::Error::custom(format!("{}: maps have no canonical order", self.path)))
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, CanonicalError> {
        Ok(self.compound(None))
    }
    fn serialize_struct_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, CanonicalError> {
        // The same compound as a tuple variant; its fields go to `path.variant.key`.
        self.serialize_tuple_variant(name, index, variant, len)
    }
}

/// The serde traits of a sequence-like compound (`method` takes the element) and of a struct-like one
/// (`method` takes a key and the value) are the same two lines each: generated once here.
macro_rules! compound_impls {
    ($($trait:ident :: $method:ident ($($key:ident)?) => $empty:literal;)+) => {$(
        impl ser::$trait for Compound<'_> {
            type Ok = ();
            type Error = CanonicalError;
            fn $method<T: Serialize + ?Sized>(&mut self, $($key: &'static str,)? value: &T) -> Result<(), CanonicalError> {
                compound_impls!(@write self, value $(, $key)?)
            }
            fn end(self) -> Result<(), CanonicalError> {
                self.finish($empty)
            }
        }
    )+};
    (@write $self:ident, $value:ident) => { $self.next_index($value) };
    (@write $self:ident, $value:ident, $key:ident) => { $self.field($key, $value) };
}

compound_impls! {
    SerializeSeq::serialize_element() => "[]";
    SerializeTuple::serialize_element() => "[]";
    SerializeTupleStruct::serialize_field() => "[]";
    SerializeTupleVariant::serialize_field() => "[]";
    SerializeStruct::serialize_field(key) => "{}";
    SerializeStructVariant::serialize_field(key) => "{}";
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;
    use std::collections::BTreeMap;

    #[derive(Serialize)]
    struct Inner {
        cell: [u16; 2],
        name: String,
    }

    #[derive(Serialize)]
    struct Example {
        umax_mps: f64,
        seed: u64,
        start: Vec<Inner>,
        stations: Vec<String>,
        on: bool,
        offset_m: i32,
        empty: Empty,
    }

    #[derive(Serialize)]
    struct Empty {}

    #[test]
    fn fixed_example_gives_the_documented_lines() {
        let value = Example {
            umax_mps: 5.0,
            seed: 1,
            start: vec![Inner { cell: [3, 15], name: "a=b\nc".into() }],
            stations: Vec::new(),
            on: true,
            offset_m: -2,
            empty: Empty {},
        };
        // Sorted by path bytes; 5.0 is 0x4014000000000000; the name's 5 bytes include `=` and a newline.
        let expected = "empty={}\n\
                        offset_m=i:-2\n\
                        on=b:true\n\
                        seed=i:1\n\
                        start[0].cell[0]=i:3\n\
                        start[0].cell[1]=i:15\n\
                        start[0].name=s:5:a=b\nc\n\
                        stations=[]\n\
                        umax_mps=f:4014000000000000\n";
        assert_eq!(canonical_text(&value).unwrap(), expected);
    }

    #[test]
    fn floats_are_exact_bits_and_distinct_from_integers() {
        assert_eq!(canonical_text(&0.1f64).unwrap(), "=f:3fb999999999999a\n");
        assert_eq!(canonical_text(&0.5f32).unwrap(), "=f:3fe0000000000000\n");
        assert_eq!(canonical_text(&-0.0f64).unwrap(), "=f:8000000000000000\n");
        assert_ne!(canonical_text(&5.0f64).unwrap(), canonical_text(&5u16).unwrap());
    }

    #[test]
    fn maps_are_refused() {
        let map: BTreeMap<String, u8> = [("k".to_string(), 1)].into();
        assert!(canonical_text(&map).unwrap_err().message.contains("maps have no canonical order"));
    }
}
