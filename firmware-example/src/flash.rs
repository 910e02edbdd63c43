//! NOR flash as the slot code sees it: sectors that erase to all `0xFF`, 32-bit words whose
//! programming can only clear bits, and reads in place.
//!
//! The part is an STM32F407-like 1 MiB flash with its real, uneven sector layout
//! ([`SECTOR_SIZES`]): four 16 KiB sectors, one 64 KiB and seven 128 KiB. Offsets are bytes from
//! the start of the flash (address `0x0000_0000` on the flight computer).
//!
//! | sectors | offset | size | use |
//! |---|---|---|---|
//! | 0–4 | `0x00000` | 128 KiB | vector table, code, constants (incl. the factory table) |
//! | 5–6 | `0x20000` | 256 KiB | table slot A |
//! | 7–8 | `0x60000` | 256 KiB | table slot B |
//! | 9–11 | `0xA0000` | 384 KiB | spare |
//!
//! The same [`Flash`] trait has two implementations: the flight computer's (`board`, over the
//! mps2-an386 code memory, with these semantics enforced in software) and the host's
//! [`sim::SimFlash`], which can cut the power in the middle of any operation.

#[cfg(not(target_os = "none"))]
pub mod sim;

/// Bytes in a flash word, the unit of programming.
pub const WORD: usize = 4;

/// The value of erased NOR flash, per byte.
pub const ERASED: u8 = 0xFF;

/// An erased word.
pub const ERASED_WORD: u32 = u32::MAX;

/// Sector sizes in bytes, in address order: the STM32F405/407 1 MiB layout.
pub const SECTOR_SIZES: [u32; 12] = [
    16 << 10,
    16 << 10,
    16 << 10,
    16 << 10,
    64 << 10,
    128 << 10,
    128 << 10,
    128 << 10,
    128 << 10,
    128 << 10,
    128 << 10,
    128 << 10,
];

/// The first sector outside the code region (sectors 0–4, 128 KiB), which the flight computer
/// write-protects (as the part's option bytes would).
pub const FIRST_DATA_SECTOR: usize = 5;

/// Bytes of the code region: everything below [`FIRST_DATA_SECTOR`].
pub const CODE_BYTES: usize = 128 << 10;

/// Bytes of flash: the sum of [`SECTOR_SIZES`] (1 MiB).
pub const FLASH_BYTES: usize = 1 << 20;

/// Offset of sector `index`, or `None` past the last one.
pub const fn sector_offset(index: usize) -> Option<usize> {
    if index > SECTOR_SIZES.len() {
        return None;
    }
    let mut at = 0;
    let mut i = 0;
    while i < index {
        at += SECTOR_SIZES[i] as usize;
        i += 1;
    }
    Some(at)
}

/// The byte range `start..end` of sector `index`.
pub fn sector_range(index: usize) -> Option<core::ops::Range<usize>> {
    let start = sector_offset(index)?;
    let len = *SECTOR_SIZES.get(index)? as usize;
    Some(start..start + len)
}

/// Why a flash operation failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlashError {
    /// No such sector.
    NoSector(usize),
    /// The offset (or range) lies outside the flash.
    OutOfRange(usize),
    /// A word program at an offset that is not a multiple of [`WORD`].
    Unaligned(usize),
    /// The power failed: the simulator refuses every operation until it is rebooted.
    PowerLost,
    /// The offset or sector lies in the write-protected code region (sectors 0–4).
    Protected(usize),
}

impl core::fmt::Display for FlashError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FlashError::NoSector(s) => write!(f, "no flash sector {s}"),
            FlashError::OutOfRange(at) => write!(f, "flash offset {at:#x} out of range"),
            FlashError::Unaligned(at) => write!(f, "word program at unaligned offset {at:#x}"),
            FlashError::PowerLost => f.write_str("power lost"),
            FlashError::Protected(at) => write!(f, "{at:#x} is in the write-protected code region"),
        }
    }
}

/// A NOR flash with [`SECTOR_SIZES`].
///
/// # Safety
/// The slot code keeps a [`Policy`](policy_runtime::Policy) that borrows the active slot's bytes
/// beyond the `&self` borrow [`Flash::read`] gives, so an implementation must guarantee: the slice
/// `read` returns stays at the same address, readable, for as long as the `Flash` value lives
/// (also when the value is moved), and its bytes change only through `erase` or `program` calls
/// on that range.
pub unsafe trait Flash {
    /// Sets every byte of sector `index` to [`ERASED`].
    fn erase(&mut self, index: usize) -> Result<(), FlashError>;

    /// Programs the word at `offset` (a multiple of [`WORD`]): it becomes `old & value`, little-endian
    /// (programming can only clear bits; only an erase sets them).
    fn program(&mut self, offset: usize, value: u32) -> Result<(), FlashError>;

    /// The `len` bytes at `offset`, in place.
    fn read(&self, offset: usize, len: usize) -> Result<&[u8], FlashError>;

    /// The word at `offset`, little-endian.
    fn read_word(&self, offset: usize) -> Result<u32, FlashError> {
        let bytes = self.read(offset, WORD)?;
        let word = bytes.first_chunk::<WORD>().ok_or(FlashError::OutOfRange(offset))?;
        Ok(u32::from_le_bytes(*word))
    }
}

/// Checks a word program's offset: aligned, in range.
pub fn check_word(offset: usize) -> Result<(), FlashError> {
    if !offset.is_multiple_of(WORD) {
        return Err(FlashError::Unaligned(offset));
    }
    if offset.checked_add(WORD).is_none_or(|end| end > FLASH_BYTES) {
        return Err(FlashError::OutOfRange(offset));
    }
    Ok(())
}

/// Checks a read's range.
pub fn check_range(offset: usize, len: usize) -> Result<(), FlashError> {
    match offset.checked_add(len) {
        Some(end) if end <= FLASH_BYTES => Ok(()),
        _ => Err(FlashError::OutOfRange(offset)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sector_layout_is_the_parts() {
        // STM32F405/407 reference manual (RM0090), table 5: sector 5 at 0x0802_0000, sector 7 at
        // 0x0806_0000, sector 9 at 0x080A_0000, sector 11 ends at 0x080F_FFFF.
        assert_eq!(sector_offset(5), Some(0x2_0000));
        assert_eq!(sector_offset(7), Some(0x6_0000));
        assert_eq!(sector_offset(9), Some(0xA_0000));
        assert_eq!(sector_offset(12), Some(FLASH_BYTES));
        assert_eq!(sector_offset(13), None);
        assert_eq!(sector_range(4), Some(0x1_0000..0x2_0000));
        assert_eq!(sector_range(12), None);
        assert_eq!(sector_offset(FIRST_DATA_SECTOR), Some(CODE_BYTES));
        assert_eq!(SECTOR_SIZES.iter().sum::<u32>() as usize, FLASH_BYTES);
        assert_eq!(check_word(2), Err(FlashError::Unaligned(2)));
        assert_eq!(check_word(FLASH_BYTES - 4), Ok(()));
        assert_eq!(check_word(FLASH_BYTES), Err(FlashError::OutOfRange(FLASH_BYTES)));
    }
}
