//! The signed envelope: a table image wrapped with a key id, a sequence number and an Ed25519
//! signature (`signed-envelope.md` beside this crate is the byte-level spec).
//!
//! This module only **parses** (and, for the host, lays out the header): it does no cryptography, so
//! the runtime stays free of a crypto dependency. The flight software checks the signature over
//! [`Envelope::signed`] with its own Ed25519 verifier and then loads [`Envelope::table`] with
//! [`Policy::from_bytes`](crate::Policy::from_bytes). Host and firmware share this one definition of
//! the layout.
//!
//! Layout (every integer little-endian, fixed width; no postcard, so a reader needs no varint code):
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 4 | [`ENVELOPE_MAGIC`] `"AESG"` |
//! | 4 | 2 | [`ENVELOPE_VERSION`] (u16) |
//! | 6 | 8 | key id: [`key_id`] of the signer's public key |
//! | 14 | 4 | sequence number (u32) |
//! | 18 | 4 | table length `n` (u32) |
//! | 22 | n | the table image, as [`Policy::from_bytes`](crate::Policy::from_bytes) reads it |
//! | 22 + n | 64 | Ed25519 signature (RFC 8032 `R ‖ S`) over bytes `0 .. 22 + n` |

use core::fmt::{self, Display, Formatter};

use crate::limits::MAX_IMAGE_BYTES;

/// First four bytes of a signed envelope (`"AESG"`, "aerostat signed"). A raw table starts with
/// [`MAGIC`](crate::MAGIC) `"AERO"` instead, so the first four bytes tell the two apart.
pub const ENVELOPE_MAGIC: [u8; 4] = *b"AESG";

/// Envelope format version, right after [`ENVELOPE_MAGIC`]; a reader rejects every other version.
pub const ENVELOPE_VERSION: u16 = 1;

/// Bytes of the header before the table: magic, version, key id, sequence, table length.
pub const ENVELOPE_HEADER_LEN: usize = 4 + 2 + KEY_ID_LEN + 4 + 4;

/// Bytes of an Ed25519 signature (RFC 8032: the point `R` and the scalar `S`, 32 bytes each).
pub const SIGNATURE_LEN: usize = 64;

/// Bytes of an Ed25519 public key (RFC 8032 encoding of the point `A`).
pub const PUBLIC_KEY_LEN: usize = 32;

/// Bytes of a key id.
pub const KEY_ID_LEN: usize = 8;

/// Envelope bytes besides the table: the header and the signature.
pub const ENVELOPE_OVERHEAD: usize = ENVELOPE_HEADER_LEN + SIGNATURE_LEN;

/// The key id of an Ed25519 public key: its first [`KEY_ID_LEN`] bytes. An encoded public key is the
/// y coordinate of a point chosen by a hash of the secret, so its first 8 bytes name it among a few
/// keys; the id only selects which configured key to try, and is never a security check (a wrong or
/// forged id just fails the signature).
pub fn key_id(public_key: &[u8; PUBLIC_KEY_LEN]) -> [u8; KEY_ID_LEN] {
    let mut id = [0u8; KEY_ID_LEN];
    for (d, s) in id.iter_mut().zip(public_key) {
        *d = *s;
    }
    id
}

/// Whether `image` begins with [`ENVELOPE_MAGIC`] (it is meant to be an envelope, not a raw table).
pub fn is_envelope(image: &[u8]) -> bool {
    image.first_chunk::<4>() == Some(&ENVELOPE_MAGIC)
}

/// A parsed envelope, borrowing the image (no copy). Parsing checks the layout only: the signature
/// is **not** verified here.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Envelope<'a> {
    /// The signer's key id ([`key_id`] of its public key).
    pub key_id: [u8; KEY_ID_LEN],
    /// The sequence number the signer gave this table; the flight computer accepts only a number
    /// above that of its active table (anti-rollback).
    pub sequence: u32,
    /// The table image (magic `"AERO"` … CRC-32), not yet validated.
    pub table: &'a [u8],
    /// The bytes the signature covers: the header and the table, `image[..22 + n]`.
    pub signed: &'a [u8],
    /// The Ed25519 signature, the last [`SIGNATURE_LEN`] bytes.
    pub signature: &'a [u8; SIGNATURE_LEN],
}

/// Why an image is not a well-formed envelope.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum EnvelopeError {
    /// Shorter than a header and a signature, or than the header's table length says.
    Truncated,
    /// The first four bytes are not [`ENVELOPE_MAGIC`].
    BadMagic,
    /// The envelope version is not [`ENVELOPE_VERSION`]; carries the version found.
    BadVersion(u16),
    /// The table length is above [`MAX_IMAGE_BYTES`](crate::MAX_IMAGE_BYTES).
    TooLarge,
    /// Bytes follow the signature.
    TrailingBytes,
}

impl Display for EnvelopeError {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self {
            Self::Truncated => f.write_str("signed envelope is truncated"),
            Self::BadMagic => f.write_str("not a signed envelope (bad magic)"),
            Self::BadVersion(v) => {
                write!(f, "signed envelope version {v}, this runtime reads version {ENVELOPE_VERSION}")
            }
            Self::TooLarge => f.write_str("signed envelope's table is larger than the format's 64 MiB maximum"),
            Self::TrailingBytes => f.write_str("bytes follow the envelope's signature"),
        }
    }
}

impl core::error::Error for EnvelopeError {}

/// The header of an envelope for a table of `table_len` bytes: what the host writes before the table
/// (and then signs, with the table). [`EnvelopeError::TooLarge`] above
/// [`MAX_IMAGE_BYTES`](crate::MAX_IMAGE_BYTES).
pub fn header(
    key_id: &[u8; KEY_ID_LEN],
    sequence: u32,
    table_len: usize,
) -> Result<[u8; ENVELOPE_HEADER_LEN], EnvelopeError> {
    let len = match u32::try_from(table_len) {
        Ok(len) if table_len <= MAX_IMAGE_BYTES => len,
        _ => return Err(EnvelopeError::TooLarge),
    };
    let mut out = [0u8; ENVELOPE_HEADER_LEN];
    let parts: [&[u8]; 5] =
        [&ENVELOPE_MAGIC, &ENVELOPE_VERSION.to_le_bytes(), key_id, &sequence.to_le_bytes(), &len.to_le_bytes()];
    for (d, s) in out.iter_mut().zip(parts.into_iter().flatten()) {
        *d = *s;
    }
    Ok(out)
}

impl<'a> Envelope<'a> {
    /// Parses `image` (checks, in order: long enough for a header and a signature, magic, version,
    /// table length within the maximum, the image exactly header + table + signature long).
    pub fn parse(image: &'a [u8]) -> Result<Envelope<'a>, EnvelopeError> {
        let Some((head, rest)) = image.split_first_chunk::<ENVELOPE_HEADER_LEN>() else {
            return Err(if is_envelope(image) || image.len() < 4 {
                EnvelopeError::Truncated
            } else {
                EnvelopeError::BadMagic
            });
        };
        let (magic, head) = split::<4>(head);
        if magic != ENVELOPE_MAGIC {
            return Err(EnvelopeError::BadMagic);
        }
        let (version, head) = split::<2>(head);
        let version = u16::from_le_bytes(version);
        if version != ENVELOPE_VERSION {
            return Err(EnvelopeError::BadVersion(version));
        }
        let (key_id, head) = split::<KEY_ID_LEN>(head);
        let (sequence, head) = split::<4>(head);
        let (len, _) = split::<4>(head);
        let len = u32::from_le_bytes(len) as usize;
        if len > MAX_IMAGE_BYTES {
            return Err(EnvelopeError::TooLarge);
        }
        let (table, tail) = rest.split_at_checked(len).ok_or(EnvelopeError::Truncated)?;
        let (signature, trailing) = tail.split_first_chunk::<SIGNATURE_LEN>().ok_or(EnvelopeError::Truncated)?;
        if !trailing.is_empty() {
            return Err(EnvelopeError::TrailingBytes);
        }
        let signed_len = ENVELOPE_HEADER_LEN.saturating_add(len);
        let signed = image.get(..signed_len).ok_or(EnvelopeError::Truncated)?;
        Ok(Envelope { key_id, sequence: u32::from_le_bytes(sequence), table, signed, signature })
    }
}

/// The first `N` bytes of `bytes` as an array and the rest (zeros past the end: every call above
/// stays within the fixed-size header).
fn split<const N: usize>(bytes: &[u8]) -> ([u8; N], &[u8]) {
    let mut out = [0u8; N];
    for (d, s) in out.iter_mut().zip(bytes) {
        *d = *s;
    }
    (out, bytes.get(N..).unwrap_or(&[]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(table: &[u8]) -> Vec<u8> {
        let mut v = header(&[1, 2, 3, 4, 5, 6, 7, 8], 0x0102_0304, table.len()).unwrap().to_vec();
        v.extend_from_slice(table);
        v.extend_from_slice(&[0xAB; SIGNATURE_LEN]);
        v
    }

    #[test]
    fn header_bytes_are_the_documented_layout() {
        // Written out by hand from the layout table of signed-envelope.md.
        let expected = [
            0x41, 0x45, 0x53, 0x47, // "AESG"
            0x01, 0x00, // version 1
            1, 2, 3, 4, 5, 6, 7, 8, // key id
            0x04, 0x03, 0x02, 0x01, // sequence 0x01020304
            0x03, 0x00, 0x00, 0x00, // table length 3
        ];
        assert_eq!(header(&[1, 2, 3, 4, 5, 6, 7, 8], 0x0102_0304, 3).unwrap(), expected);
    }

    #[test]
    fn parse_returns_the_parts() {
        let image = sample(b"xyz");
        let e = Envelope::parse(&image).unwrap();
        assert_eq!(e.key_id, [1, 2, 3, 4, 5, 6, 7, 8]);
        assert_eq!(e.sequence, 0x0102_0304);
        assert_eq!(e.table, b"xyz");
        assert_eq!(e.signed, &image[..25]);
        assert_eq!(e.signature, &[0xAB; 64]);
    }

    #[test]
    fn every_truncation_and_any_trailing_byte_is_refused() {
        let image = sample(b"xyz");
        for n in 0..image.len() {
            assert_eq!(Envelope::parse(&image[..n]), Err(EnvelopeError::Truncated), "cut to {n}");
        }
        let mut long = image.clone();
        long.push(0);
        assert_eq!(Envelope::parse(&long), Err(EnvelopeError::TrailingBytes));
    }

    #[test]
    fn magic_version_and_length_are_checked() {
        let mut image = sample(b"xyz");
        image[0] = b'X';
        assert_eq!(Envelope::parse(&image), Err(EnvelopeError::BadMagic));
        assert_eq!(Envelope::parse(b"AERO\x02"), Err(EnvelopeError::BadMagic));
        let mut image = sample(b"xyz");
        image[4] = 2;
        assert_eq!(Envelope::parse(&image), Err(EnvelopeError::BadVersion(2)));
        let mut image = sample(b"xyz");
        image[18..22].copy_from_slice(&u32::MAX.to_le_bytes());
        assert_eq!(Envelope::parse(&image), Err(EnvelopeError::TooLarge));
        assert_eq!(header(&[0; 8], 1, MAX_IMAGE_BYTES + 1), Err(EnvelopeError::TooLarge));
    }

    #[test]
    fn key_id_is_the_first_eight_bytes() {
        let mut key = [0u8; 32];
        key.iter_mut().enumerate().for_each(|(i, b)| *b = i as u8 + 10);
        assert_eq!(key_id(&key), [10, 11, 12, 13, 14, 15, 16, 17]);
    }
}
