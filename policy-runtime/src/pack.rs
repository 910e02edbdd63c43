//! Bit packing of the table's entries (one alphabet index per state, `b` bits each) and of the
//! time-sliced table's timeline keys and values, as LSB-first bit streams.
//!
//! Entry `i` occupies stream bits `[i·b, (i+1)·b)`, where stream bit `n` is
//! `(byte[n / 8] >> (n % 8)) & 1`, and the entry's own bit `j` is stream bit `i·b + j` (so the
//! entry's least significant bit comes first). An entry (`b ≤ 8`) spans at most two bytes, a
//! timeline key (`b ≤ 32`) at most five; a lookup loads those bytes, shifts and masks. The stream is
//! `ceil(count·b / 8)` bytes; unused high bits of the last byte are zero, so every table has exactly
//! one encoding.
//!
//! Why pack at all: the default scenario has 21·21·11·9 = 43 659 states; 6-bit entries take
//! 32 745 bytes of flash instead of 43 659.

use crate::error::TableError;
use crate::limits::MAX_BITS_PER_ENTRY;

/// Smallest `b ≥ 1` with `2^b ≥ alphabet_len`: the canonical entry width of a table (and the width
/// of a time-sliced table's timeline keys and values). O(1), one leading-zero count: the time-sliced
/// lookup derives its key width with it on every call.
pub const fn bits_for(alphabet_len: usize) -> u8 {
    if alphabet_len <= 2 {
        1
    } else {
        // 2^b ≥ n ⇔ b ≥ the bit length of n − 1.
        usize::BITS.wrapping_sub(alphabet_len.wrapping_sub(1).leading_zeros()) as u8
    }
}

/// Widest field of a bit stream: a time-sliced table's timeline key is up to 32 bits
/// ([`bits_for`]`(block_states · slices)`, both `u16`).
pub const MAX_PACKED_BITS: u8 = 32;

/// Bytes needed for `count` fields of `bits` bits, `ceil(count·bits / 8)`; `None` if `bits` is not
/// in 1..=[`MAX_PACKED_BITS`] or the size overflows `usize`.
pub const fn packed_bits_len(count: usize, bits: u8) -> Option<usize> {
    if bits == 0 || bits > MAX_PACKED_BITS {
        return None;
    }
    match count.checked_mul(bits as usize) {
        Some(total_bits) => Some(total_bits.div_ceil(8)),
        None => None,
    }
}

/// Bytes needed for `states` entries of `bits` bits, `ceil(states·bits / 8)`; `None` if `bits` is
/// not in 1..=8 or the size overflows `usize`.
pub const fn packed_len(states: usize, bits: u8) -> Option<usize> {
    if bits > MAX_BITS_PER_ENTRY {
        return None;
    }
    packed_bits_len(states, bits)
}

/// Whether the unused high bits of the last byte of a stream of `count` fields of `bits` bits are
/// zero (the canonical form; `packed` is the stream, already of its exact length).
pub(crate) fn padding_is_zero(packed: &[u8], count: usize, bits: u8) -> bool {
    // (count·bits) mod 8, computed without overflow.
    let used_bits = (count % 8).wrapping_mul(usize::from(bits)) % 8;
    used_bits == 0 || packed.last().copied().unwrap_or(0) >> used_bits == 0
}

/// Packs fields of `bits` bits (1..=[`MAX_PACKED_BITS`]) into `out`, LSB-first (see the module
/// doc), zeroing the padding.
///
/// Errors: [`TableError::BadBits`] if `bits` is out of range; [`TableError::EntryOutOfRange`] if a
/// value does not fit in `bits`; [`TableError::SizeMismatch`] unless `out.len()` is exactly
/// `packed_bits_len(number of values, bits)`. On error `out` holds unspecified bytes.
pub fn pack_bits(values: impl IntoIterator<Item = u32>, bits: u8, out: &mut [u8]) -> Result<(), TableError> {
    if bits == 0 || bits > MAX_PACKED_BITS {
        return Err(TableError::BadBits);
    }
    out.fill(0);
    let mut bit_pos: usize = 0;
    let mut count: usize = 0;
    for value in values {
        if u64::from(value) >> bits != 0 {
            return Err(TableError::EntryOutOfRange);
        }
        let byte = bit_pos / 8;
        // A field of ≤ 32 bits shifted by ≤ 7 spans at most 5 bytes.
        let shifted = u64::from(value) << (bit_pos % 8);
        for (i, b) in shifted.to_le_bytes().into_iter().enumerate().take(5) {
            if b != 0 {
                let at = byte.checked_add(i).ok_or(TableError::SizeMismatch)?;
                *out.get_mut(at).ok_or(TableError::SizeMismatch)? |= b;
            }
        }
        bit_pos = bit_pos.checked_add(usize::from(bits)).ok_or(TableError::SizeMismatch)?;
        count = count.saturating_add(1);
    }
    match packed_bits_len(count, bits) {
        Some(len) if len == out.len() => Ok(()),
        _ => Err(TableError::SizeMismatch),
    }
}

/// Packs alphabet indices into `out`, LSB-first (see the module doc), zeroing the padding:
/// [`pack_bits`] restricted to entry widths.
///
/// Errors: [`TableError::BadBits`] if `bits` is not in 1..=8; [`TableError::EntryOutOfRange`] if a
/// value does not fit in `bits`; [`TableError::SizeMismatch`] unless `out.len()` is exactly
/// `packed_len(number of values, bits)`. On error `out` holds unspecified bytes.
pub fn pack_entries(values: impl IntoIterator<Item = u8>, bits: u8, out: &mut [u8]) -> Result<(), TableError> {
    if bits > MAX_BITS_PER_ENTRY {
        return Err(TableError::BadBits);
    }
    pack_bits(values.into_iter().map(u32::from), bits, out)
}

/// Field `index` of a packed stream of `bits`-bit fields, or `None` if `bits` is not in
/// 1..=[`MAX_PACKED_BITS`] or the field's bits lie (even partly) beyond `packed`.
#[inline]
pub fn unpack_bits(packed: &[u8], bits: u8, index: usize) -> Option<u32> {
    if bits == 0 || bits > MAX_PACKED_BITS {
        return None;
    }
    let bit_pos = index.checked_mul(usize::from(bits))?;
    let last_bit = bit_pos.checked_add(usize::from(bits.saturating_sub(1)))?;
    let (first, shift) = (bit_pos / 8, bit_pos % 8);
    let mask = 1u64.checked_shl(u32::from(bits)).unwrap_or(0).wrapping_sub(1);
    // Fast path, one 8-byte load: a field of ≤ 32 bits shifted by ≤ 7 lies in the first 5 of them.
    if let Some(word) = packed.get(first..).and_then(|r| r.first_chunk::<8>()) {
        return Some(((u64::from_le_bytes(*word) >> shift) & mask) as u32);
    }
    // Near the end of the stream: only the bytes the field touches (1 to 5) are read, so a field
    // ending in the last byte is read without looking past it.
    let bytes = packed.get(first..=last_bit / 8)?;
    let mut word: u64 = 0;
    for (i, &b) in bytes.iter().enumerate() {
        word |= u64::from(b).checked_shl(8u32.saturating_mul(i as u32)).unwrap_or(0);
    }
    Some(((word >> shift) & mask) as u32)
}

/// Entry `index` of a packed stream of `bits`-bit entries, or `None` if `bits` is not in 1..=8 or
/// the entry's bits lie (even partly) beyond `packed`: [`unpack_bits`] restricted to entry widths.
#[inline]
pub fn unpack_entry(packed: &[u8], bits: u8, index: usize) -> Option<u8> {
    if bits > MAX_BITS_PER_ENTRY {
        return None;
    }
    unpack_bits(packed, bits, index).map(|v| v as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_for_is_the_smallest_width() {
        let expected = [(0, 1), (1, 1), (2, 1), (3, 2), (4, 2), (5, 3), (8, 3), (9, 4)];
        for (len, bits) in expected {
            assert_eq!(bits_for(len), bits, "len {len}");
        }
        assert_eq!(bits_for(45), 6);
        assert_eq!(bits_for(46), 6);
        assert_eq!(bits_for(64), 6);
        assert_eq!(bits_for(65), 7);
        assert_eq!(bits_for(256), 8);
    }

    #[test]
    fn packed_len_rounds_up_and_rejects_bad_widths() {
        assert_eq!(packed_len(8, 1), Some(1));
        assert_eq!(packed_len(9, 1), Some(2));
        assert_eq!(packed_len(3, 6), Some(3));
        assert_eq!(packed_len(38_808, 6), Some(29_106));
        assert_eq!(packed_len(0, 5), Some(0));
        assert_eq!(packed_len(8, 0), None);
        assert_eq!(packed_len(8, 9), None);
        assert_eq!(packed_len(usize::MAX, 2), None);
    }

    #[test]
    fn spec_example_b6() {
        let mut out = [0xAAu8; 3];
        pack_entries([5u8, 33, 2], 6, &mut out).unwrap();
        assert_eq!(out, [0x45, 0x28, 0x00]);
        assert_eq!(unpack_entry(&out, 6, 0), Some(5));
        assert_eq!(unpack_entry(&out, 6, 1), Some(33));
        assert_eq!(unpack_entry(&out, 6, 2), Some(2));
        // Entry 3 would need bits 18..24, which exist (byte 2), entry 4 would not.
        assert_eq!(unpack_entry(&out, 6, 3), Some(0));
        assert_eq!(unpack_entry(&out, 6, 4), None);
    }

    #[test]
    fn round_trip_every_width() {
        for bits in 1..=8u8 {
            for count in [1usize, 7, 8, 9, 63, 64, 65, 1000] {
                let max = (1u16 << bits) - 1;
                let values: Vec<u8> = (0..count).map(|i| ((i as u16 * 37 + 11) % (max + 1)) as u8).collect();
                let len = packed_len(count, bits).unwrap();
                let mut out = vec![0xFFu8; len];
                pack_entries(values.iter().copied(), bits, &mut out).unwrap();
                for (i, v) in values.iter().enumerate() {
                    assert_eq!(unpack_entry(&out, bits, i), Some(*v), "bits {bits} i {i}");
                }
                // Padding is zero.
                let used = count * usize::from(bits) % 8;
                if used != 0 {
                    assert_eq!(out[len - 1] >> used, 0);
                }
                // The largest value fits, one more bit does not.
                let mut one = vec![0u8; packed_len(1, bits).unwrap()];
                pack_entries([max as u8], bits, &mut one).unwrap();
                assert_eq!(unpack_entry(&one, bits, 0), Some(max as u8));
                if bits < 8 {
                    assert_eq!(pack_entries([(max + 1) as u8], bits, &mut one), Err(TableError::EntryOutOfRange));
                }
            }
        }
    }

    #[test]
    fn wide_fields_up_to_32_bits() {
        // 7-bit keys 5, 106, 107, 61, 62 (the version 3 worked example of table-format.md).
        let mut out = [0xFFu8; 5];
        pack_bits([5u32, 106, 107, 61, 62], 7, &mut out).unwrap();
        assert_eq!(out, [0x05, 0xF5, 0xBA, 0xE7, 0x03]);
        assert_eq!((0..5).map(|i| unpack_bits(&out, 7, i).unwrap()).collect::<Vec<_>>(), [5, 106, 107, 61, 62]);
        // A 30-bit field at bit 30 spans five bytes (bits 30..60: bytes 3..=7).
        let mut five = [0u8; 8];
        pack_bits([0, 0x3FFF_FFFF], 30, &mut five).unwrap();
        assert_eq!(five, [0x00, 0x00, 0x00, 0xC0, 0xFF, 0xFF, 0xFF, 0x0F]);
        assert_eq!(unpack_bits(&five, 30, 1), Some(0x3FFF_FFFF));
        assert_eq!(unpack_bits(&five[..7], 30, 1), None);
        let mut two = [0u8; 8];
        pack_bits([0xDEAD_BEEF, u32::MAX], 32, &mut two).unwrap();
        assert_eq!(two, [0xEF, 0xBE, 0xAD, 0xDE, 0xFF, 0xFF, 0xFF, 0xFF]);
        assert_eq!(pack_bits([1u32, 2, 3], 32, &mut [0u8; 11]), Err(TableError::SizeMismatch));
        let mut shifted = [0u8; 5];
        pack_bits([0x2u32, 0x1, 0x1], 12, &mut shifted).unwrap();
        assert_eq!(shifted, [0x02, 0x10, 0x00, 0x01, 0x00]);
        assert_eq!(unpack_bits(&shifted, 12, 1), Some(1));
        assert_eq!(unpack_bits(&shifted, 12, 2), Some(1));
        assert_eq!(unpack_bits(&shifted, 12, 3), None);
        for bits in [9u8, 13, 24, 31, 32] {
            let max = if bits == 32 { u32::MAX } else { (1u32 << bits) - 1 };
            let values: Vec<u32> = (0..100u32).map(|i| i.wrapping_mul(2_654_435_761) & max).collect();
            let mut out = vec![0u8; packed_bits_len(values.len(), bits).unwrap()];
            pack_bits(values.iter().copied(), bits, &mut out).unwrap();
            for (i, v) in values.iter().enumerate() {
                assert_eq!(unpack_bits(&out, bits, i), Some(*v), "bits {bits} i {i}");
            }
            assert!(padding_is_zero(&out, values.len(), bits));
            if bits < 32 {
                assert_eq!(pack_bits([max + 1], bits, &mut out[..4]), Err(TableError::EntryOutOfRange));
            }
        }
        assert_eq!(packed_bits_len(3, 32), Some(12));
        assert_eq!(packed_bits_len(3, 33), None);
        assert_eq!(unpack_bits(&[0xFF; 8], 33, 0), None);
        assert_eq!(pack_bits([1u32], 33, &mut [0u8; 5]), Err(TableError::BadBits));
        // Entries stay at most 8 bits.
        assert_eq!(pack_entries([1u8], 9, &mut [0u8; 2]), Err(TableError::BadBits));
        assert_eq!(unpack_entry(&[0xFF; 2], 9, 0), None);
    }

    #[test]
    fn pack_rejects_wrong_lengths_and_widths() {
        let mut short = [0u8; 1];
        assert_eq!(pack_entries([1u8; 9], 1, &mut short), Err(TableError::SizeMismatch));
        let mut long = [0u8; 3];
        assert_eq!(pack_entries([1u8; 9], 1, &mut long), Err(TableError::SizeMismatch));
        let mut ok = [0u8; 2];
        assert_eq!(pack_entries([1u8; 9], 1, &mut ok), Ok(()));
        assert_eq!(ok, [0xFF, 0x01]);
        assert_eq!(pack_entries([0u8], 0, &mut ok), Err(TableError::BadBits));
        assert_eq!(pack_entries([0u8], 9, &mut ok), Err(TableError::BadBits));
        assert_eq!(pack_entries([], 3, &mut []), Ok(()));
    }

    #[test]
    fn unpack_rejects_bad_widths_and_huge_indices() {
        let data = [0xFFu8; 4];
        assert_eq!(unpack_entry(&data, 0, 0), None);
        assert_eq!(unpack_entry(&data, 9, 0), None);
        assert_eq!(unpack_entry(&data, 8, usize::MAX), None);
        assert_eq!(unpack_entry(&data, 1, usize::MAX), None);
        assert_eq!(unpack_entry(&[], 1, 0), None);
    }
}
