//! Bit packing of the table's entries: one alphabet index per state, `b` bits each, as an
//! LSB-first bit stream.
//!
//! Entry `i` occupies stream bits `[i·b, (i+1)·b)`, where stream bit `n` is
//! `(byte[n / 8] >> (n % 8)) & 1`, and the entry's own bit `j` is stream bit `i·b + j` (so the
//! entry's least significant bit comes first). With `b ≤ 8` an entry spans at most two bytes, so a
//! lookup is one 16-bit load, a shift and a mask. The stream is `ceil(states·b / 8)` bytes; unused
//! high bits of the last byte are zero, so every table has exactly one encoding.
//!
//! Why pack at all: the default scenario has 21·21·11·9 = 43 659 states; 6-bit entries take
//! 32 745 bytes of flash instead of 43 659.

use crate::error::TableError;
use crate::limits::MAX_BITS_PER_ENTRY;

/// Smallest `b ≥ 1` with `2^b ≥ alphabet_len`: the canonical entry width of a table.
pub const fn bits_for(alphabet_len: usize) -> u8 {
    let mut bits = 1u8;
    while bits < usize::BITS as u8 && (1usize << bits) < alphabet_len {
        bits = bits.saturating_add(1);
    }
    bits
}

/// Bytes needed for `states` entries of `bits` bits, `ceil(states·bits / 8)`; `None` if `bits` is
/// not in 1..=8 or the size overflows `usize`.
pub const fn packed_len(states: usize, bits: u8) -> Option<usize> {
    if bits == 0 || bits > MAX_BITS_PER_ENTRY {
        return None;
    }
    match states.checked_mul(bits as usize) {
        Some(total_bits) => Some(total_bits.div_ceil(8)),
        None => None,
    }
}

/// Packs alphabet indices into `out`, LSB-first (see the module doc), zeroing the padding.
///
/// Errors: [`TableError::BadBits`] if `bits` is not in 1..=8; [`TableError::EntryOutOfRange`] if a
/// value does not fit in `bits`; [`TableError::SizeMismatch`] unless `out.len()` is exactly
/// `packed_len(number of values, bits)`. On error `out` holds unspecified bytes.
pub fn pack_entries(values: impl IntoIterator<Item = u8>, bits: u8, out: &mut [u8]) -> Result<(), TableError> {
    if bits == 0 || bits > MAX_BITS_PER_ENTRY {
        return Err(TableError::BadBits);
    }
    out.fill(0);
    let mut bit_pos: usize = 0;
    let mut count: usize = 0;
    for value in values {
        if u16::from(value) >> bits != 0 {
            return Err(TableError::EntryOutOfRange);
        }
        let byte = bit_pos / 8;
        let shifted = u16::from(value) << (bit_pos % 8);
        let [lo, hi] = shifted.to_le_bytes();
        *out.get_mut(byte).ok_or(TableError::SizeMismatch)? |= lo;
        if hi != 0 {
            let next = byte.checked_add(1).ok_or(TableError::SizeMismatch)?;
            *out.get_mut(next).ok_or(TableError::SizeMismatch)? |= hi;
        }
        bit_pos = bit_pos.checked_add(usize::from(bits)).ok_or(TableError::SizeMismatch)?;
        count = count.saturating_add(1);
    }
    match packed_len(count, bits) {
        Some(len) if len == out.len() => Ok(()),
        _ => Err(TableError::SizeMismatch),
    }
}

/// Entry `index` of a packed stream of `bits`-bit entries, or `None` if `bits` is not in 1..=8 or
/// the entry's bits lie (even partly) beyond `packed`.
#[inline]
pub fn unpack_entry(packed: &[u8], bits: u8, index: usize) -> Option<u8> {
    if bits == 0 || bits > MAX_BITS_PER_ENTRY {
        return None;
    }
    let bit_pos = index.checked_mul(usize::from(bits))?;
    let last_bit = bit_pos.checked_add(usize::from(bits.saturating_sub(1)))?;
    let byte = bit_pos / 8;
    let lo = *packed.get(byte)?;
    // The second byte is needed only when the entry crosses a byte boundary.
    let hi = if last_bit / 8 != byte { *packed.get(byte.checked_add(1)?)? } else { 0 };
    let word = u16::from_le_bytes([lo, hi]) >> (bit_pos % 8);
    let mask = (1u16 << bits).wrapping_sub(1);
    Some((word & mask) as u8)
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
