//! The host's flash simulator: [`SECTOR_SIZES`] of NOR flash that can lose power in the middle of
//! any erase or program.
//!
//! Arm a cut with [`SimFlash::cut_at`]: the `k`-th erase or program from then on (counting from 0)
//! is interrupted as [`Partial`] says, and every operation after it, reads included, fails with
//! [`FlashError::PowerLost`] until [`SimFlash::reboot`]. What an interrupted operation leaves:
//! - a word program: a subset of the bits it was clearing is cleared ([`Partial::Nothing`]: none,
//!   [`Partial::Done`]: all, [`Partial::Bits`]: a seeded pseudo-random subset);
//! - a sector erase: nothing, everything, or a seeded pseudo-random prefix erased and the rest of
//!   the sector with a pseudo-random subset of its bits set (an erase sets bits; an interrupted one
//!   leaves cells anywhere in between).
//!
//! Host-only test equipment (it allocates its 1 MiB); the flight code never links it.

extern crate alloc;

use alloc::boxed::Box;
use alloc::vec;

use super::{check_range, check_word, sector_range, Flash, FlashError, ERASED, FLASH_BYTES, SECTOR_SIZES};

/// What an interrupted operation leaves behind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Partial {
    /// The operation had not started: nothing changed.
    Nothing,
    /// The operation completed, then the power failed.
    Done,
    /// A pseudo-random part of the operation happened, drawn from this seed.
    Bits(u64),
}

/// A simulated flash of [`FLASH_BYTES`] with [`SECTOR_SIZES`].
#[derive(Clone)]
pub struct SimFlash {
    mem: Box<[u8]>,
    /// Erases and programs since the cut was armed (or since creation).
    ops: u64,
    cut: Option<(u64, Partial)>,
    powered: bool,
}

impl core::fmt::Debug for SimFlash {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        // Not the megabyte of contents.
        f.debug_struct("SimFlash")
            .field("ops", &self.ops)
            .field("cut", &self.cut)
            .field("powered", &self.powered)
            .finish()
    }
}

impl Default for SimFlash {
    fn default() -> Self {
        Self::new()
    }
}

/// SplitMix64: one seeded pseudo-random word.
fn mix(seed: u64) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SimFlash {
    /// A fully erased flash, powered, no cut armed.
    pub fn new() -> Self {
        SimFlash { mem: vec![ERASED; FLASH_BYTES].into_boxed_slice(), ops: 0, cut: None, powered: true }
    }

    /// A flash holding `bytes` (zero-filled or truncated to [`FLASH_BYTES`]): e.g. the mps2's code
    /// memory as QEMU powers it on, all zeros.
    pub fn from_bytes(bytes: &[u8]) -> Self {
        let mut mem = vec![0u8; FLASH_BYTES].into_boxed_slice();
        for (dst, src) in mem.iter_mut().zip(bytes) {
            *dst = *src;
        }
        SimFlash { mem, ops: 0, cut: None, powered: true }
    }

    /// Erases and programs counted since creation or the last [`SimFlash::cut_at`].
    pub fn ops(&self) -> u64 {
        self.ops
    }

    /// Arms a power cut at the `k`-th erase or program from now (0 = the next one).
    pub fn cut_at(&mut self, k: u64, partial: Partial) {
        self.ops = 0;
        self.cut = Some((k, partial));
    }

    /// Whether the power is on.
    pub fn powered(&self) -> bool {
        self.powered
    }

    /// Power back on: operations work again, no cut armed. The contents are what the cut left.
    pub fn reboot(&mut self) {
        self.powered = true;
        self.cut = None;
    }

    /// The whole memory (for tests that compare contents).
    pub fn bytes(&self) -> &[u8] {
        &self.mem
    }

    /// Counts an operation; `Some(partial)` if the power fails during it.
    fn step(&mut self) -> Result<Option<Partial>, FlashError> {
        if !self.powered {
            return Err(FlashError::PowerLost);
        }
        let k = self.ops;
        self.ops += 1;
        match self.cut {
            Some((at, partial)) if at == k => {
                self.powered = false;
                Ok(Some(partial))
            }
            _ => Ok(None),
        }
    }
}

// SAFETY: `mem` is a boxed slice allocated once and never reallocated, so a slice `read` returns
// keeps its address when the `SimFlash` moves, until it is dropped; its bytes change only in
// `erase` and `program`.
unsafe impl Flash for SimFlash {
    fn erase(&mut self, index: usize) -> Result<(), FlashError> {
        let range = sector_range(index).ok_or(FlashError::NoSector(index))?;
        debug_assert_eq!(range.len(), SECTOR_SIZES[index] as usize);
        let partial = self.step()?;
        let sector = &mut self.mem[range];
        match partial {
            None | Some(Partial::Done) => sector.fill(ERASED),
            Some(Partial::Nothing) => {}
            Some(Partial::Bits(seed)) => {
                let erased = (mix(seed) % (sector.len() as u64 + 1)) as usize;
                let (done, rest) = sector.split_at_mut(erased);
                done.fill(ERASED);
                for (i, b) in rest.iter_mut().enumerate() {
                    *b |= mix(seed ^ (i as u64).wrapping_mul(0x100_0000_01B3)) as u8;
                }
            }
        }
        if partial.is_some() {
            return Err(FlashError::PowerLost);
        }
        Ok(())
    }

    fn program(&mut self, offset: usize, value: u32) -> Result<(), FlashError> {
        check_word(offset)?;
        let partial = self.step()?;
        let word = &mut self.mem[offset..offset + 4];
        let old = u32::from_le_bytes([word[0], word[1], word[2], word[3]]);
        let clearing = old & !value;
        let cleared = match partial {
            None | Some(Partial::Done) => clearing,
            Some(Partial::Nothing) => 0,
            Some(Partial::Bits(seed)) => clearing & mix(seed) as u32,
        };
        word.copy_from_slice(&(old & !cleared).to_le_bytes());
        if partial.is_some() {
            return Err(FlashError::PowerLost);
        }
        Ok(())
    }

    fn read(&self, offset: usize, len: usize) -> Result<&[u8], FlashError> {
        if !self.powered {
            return Err(FlashError::PowerLost);
        }
        check_range(offset, len)?;
        Ok(&self.mem[offset..offset + len])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn programming_only_clears_bits_and_an_erase_sets_them() {
        let mut f = SimFlash::new();
        f.program(0x2_0000, 0x1234_5678).unwrap();
        f.program(0x2_0000, 0xFFFF_00FF).unwrap();
        assert_eq!(f.read_word(0x2_0000), Ok(0x1234_0078));
        assert_eq!(f.program(0x2_0002, 0), Err(FlashError::Unaligned(0x2_0002)));
        f.erase(5).unwrap();
        assert_eq!(f.read_word(0x2_0000), Ok(u32::MAX));
        assert_eq!(f.ops(), 3);
        assert_eq!(f.erase(12), Err(FlashError::NoSector(12)));
    }

    #[test]
    fn a_cut_leaves_a_partial_word_and_stops_everything_until_reboot() {
        let mut f = SimFlash::new();
        f.cut_at(1, Partial::Bits(7));
        f.program(0, 0xFFFF_FF00).unwrap();
        assert_eq!(f.program(4, 0x0000_0000), Err(FlashError::PowerLost));
        assert!(!f.powered());
        assert_eq!(f.read(0, 4), Err(FlashError::PowerLost));
        assert_eq!(f.erase(0), Err(FlashError::PowerLost));
        f.reboot();
        assert_eq!(f.read_word(0), Ok(0xFFFF_FF00));
        let w = f.read_word(4).unwrap();
        assert!(w != 0 && w != u32::MAX, "{w:#x}: a partial word is neither old nor new");
        f.program(4, 0).unwrap();
        assert_eq!(f.read_word(4), Ok(0));
    }

    #[test]
    fn an_interrupted_erase_leaves_the_sector_in_between() {
        let mut f = SimFlash::new();
        f.program(0x4000, 0).unwrap();
        f.program(0x7FFC, 0).unwrap();
        f.cut_at(0, Partial::Bits(3));
        assert_eq!(f.erase(1), Err(FlashError::PowerLost));
        f.reboot();
        let s = f.read(0x4000, 0x4000).unwrap();
        let erased = s.iter().take_while(|&&b| b == ERASED).count();
        assert!(erased < s.len(), "the seed leaves part of the sector unerased");
        assert_ne!(s[s.len() - 4..], [0; 4], "bits are set in the unerased part too");
    }
}
