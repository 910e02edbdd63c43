//! Boot selection: which slot flies after a reset or a power cut.
//!
//! Every boot inspects both slots. A slot is a candidate only if its record is complete
//! ([`State::Confirmed`]: the commit word is written) and its image validates again in place (the
//! record's length and CRC, then [`validate`](crate::slots::validate): the table's CRC, version
//! and the runtime's full `AnyPolicy::from_bytes`, a static or a time-sliced table). The candidate with the highest sequence number
//! boots (a tie, which the uplink never makes, goes to slot A); if it is the only one, it boots;
//! if there is none, boot fails with a typed [`BootError`], never falling back to a half-written
//! table.
//!
//! **The factory table.** The firmware carries the default table in its code region and installs
//! it into slot A, through the same erase–program–record–validate–commit path as an uplink, with
//! sequence 0, when no slot has ever been committed: neither slot's commit word holds
//! [`CONFIRMED`](crate::trailer::CONFIRMED). That is the first boot of a freshly programmed unit
//! (real flash comes erased, `0xFF`; QEMU's mps2 code memory comes up zeroed, `0x00`: neither is a
//! commit), or a boot after a power cut during that install, which then starts over. Once a table
//! has been committed, one of the two slots always holds a commit (the active slot is never erased),
//! so a unit whose committed tables have all gone bad gets [`BootError::NoValidTable`], not the
//! factory table. The slots are never part of the ELF image: QEMU re-copies an image's load
//! segments into the code memory at every system reset, which would undo every uplink.

use core::fmt;

use crate::flash::{Flash, FlashError};
use crate::signature::KeyPolicy;
use crate::slots::{
    check_committed, commit, detach, erase_slot, read_record, reopen_verified, Rejection, Slots, Trust, Writer, SLOTS,
};
use crate::trailer::State;

/// One slot as the boot found it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlotStatus {
    /// No complete record: erased, never written, or an uplink cut or rejected before its commit.
    /// The state its record got to.
    Uncommitted(State),
    /// The record is complete but the image does not validate.
    Rejected(Rejection),
    /// Complete and valid.
    Valid {
        /// Sequence number.
        seq: u32,
        /// The table's CRC-32.
        crc: u32,
    },
}

impl fmt::Display for SlotStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SlotStatus::Uncommitted(state) => write!(f, "uncommitted ({})", state.name()),
            SlotStatus::Rejected(r) => write!(f, "rejected at {r}"),
            SlotStatus::Valid { seq, crc } => write!(f, "standby, sequence {seq}, table crc={crc:#010x}"),
        }
    }
}

/// What the boot found and did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BootReport {
    /// Both slots as found (slot A after the install, if there was one).
    pub slots: [SlotStatus; 2],
    /// Whether the factory table was installed into slot A.
    pub factory_installed: bool,
}

/// Why the flight computer has no table to fly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BootError {
    /// A table was committed before, but no slot holds a valid one now.
    NoValidTable([SlotStatus; 2]),
    /// Installing the factory table failed (a bad factory image, or the flash).
    Factory(Rejection),
    /// The flash could not be read.
    Flash(FlashError),
}

impl fmt::Display for BootError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BootError::NoValidTable([a, b]) => write!(f, "no valid table: slot A {a}; slot B {b}"),
            BootError::Factory(r) => write!(f, "factory table not installed: {r}"),
            BootError::Flash(e) => write!(f, "flash: {e}"),
        }
    }
}

/// Slot `slot` as found, and whether its commit word is written.
fn inspect<F: Flash>(flash: &F, slot: usize, trust: Trust<'_>) -> Result<(SlotStatus, bool), FlashError> {
    let (record, committed) = read_record(flash, slot)?;
    if record.state != State::Confirmed {
        return Ok((SlotStatus::Uncommitted(record.state), committed));
    }
    match check_committed(flash, slot, &record, trust) {
        Ok(policy) => Ok((SlotStatus::Valid { seq: record.seq, crc: policy.crc32() }, committed)),
        Err(Rejection::Flash(e)) => Err(e),
        Err(r) => Ok((SlotStatus::Rejected(r), committed)),
    }
}

/// The slot to boot: the valid one with the highest sequence number (slot A on a tie).
pub fn select(slots: &[SlotStatus; 2]) -> Option<usize> {
    let seq = |i: usize| match slots[i] {
        SlotStatus::Valid { seq, .. } => Some(seq),
        _ => None,
    };
    match (seq(0), seq(1)) {
        (Some(a), Some(b)) => Some(if b > a { 1 } else { 0 }),
        (Some(_), None) => Some(0),
        (None, Some(_)) => Some(1),
        (None, None) => None,
    }
}

/// Installs `factory` into slot A with sequence 0.
fn install_factory<F: Flash>(flash: &mut F, trust: Trust<'_>) -> Result<(), Rejection> {
    let factory = trust.factory;
    erase_slot(flash, 0)?;
    let mut writer = Writer::new(SLOTS[0]);
    writer.write(flash, factory);
    let flushed = writer.flush(flash)?;
    commit(flash, 0, flushed, 0, trust, |_| Ok(())).map(|_| ())
}

impl<F: Flash> Slots<F> {
    /// Boots with no key configured: raw tables fly ([`Slots::boot_with`], [`KeyPolicy::Unsigned`]).
    #[allow(clippy::result_large_err)]
    pub fn boot(flash: F, factory: &[u8]) -> Result<(Slots<F>, BootReport), (F, BootError)> {
        Slots::boot_with(flash, factory, KeyPolicy::Unsigned)
    }

    /// Boots (module doc): picks the slot to fly, installing `factory` first if no table was ever
    /// committed. Every slot is checked under `keys` (a signed slot's signature is verified again,
    /// so a slot altered in flash does not fly; the factory table is trusted as it is), and the
    /// uplinks are checked under them afterwards. On failure the flash is handed back with the
    /// error.
    #[allow(clippy::result_large_err)]
    pub fn boot_with(
        mut flash: F,
        factory: &[u8],
        keys: KeyPolicy<'static>,
    ) -> Result<(Slots<F>, BootReport), (F, BootError)> {
        let trust = Trust { keys, factory };
        let found = [inspect(&flash, 0, trust), inspect(&flash, 1, trust)];
        let [Ok((a, a_committed)), Ok((b, b_committed))] = found else {
            let e = found.iter().find_map(|r| r.err()).unwrap_or(FlashError::PowerLost);
            return Err((flash, BootError::Flash(e)));
        };
        let mut report = BootReport { slots: [a, b], factory_installed: false };
        if select(&report.slots).is_none() {
            if a_committed || b_committed {
                return Err((flash, BootError::NoValidTable(report.slots)));
            }
            if let Err(r) = install_factory(&mut flash, trust) {
                return Err((flash, BootError::Factory(r)));
            }
            report.factory_installed = true;
            match inspect(&flash, 0, trust) {
                Ok((status, _)) => report.slots[0] = status,
                Err(e) => return Err((flash, BootError::Flash(e))),
            }
        }
        let Some(active) = select(&report.slots) else {
            return Err((flash, BootError::NoValidTable(report.slots)));
        };
        let record = match read_record(&flash, active) {
            Ok((record, _)) => record,
            Err(e) => return Err((flash, BootError::Flash(e))),
        };
        // `inspect` has checked this slot under the key policy, and nothing was written since.
        let policy = match reopen_verified(&flash, active, &record) {
            // SAFETY: `active` is never written while active (slots module doc, "Soundness").
            Ok(policy) => unsafe { detach(policy) },
            Err(r) => return Err((flash, BootError::NoValidTable(report.slots).or_flash(r))),
        };
        Ok((Slots { policy, flash, active, seq: record.seq, keys }, report))
    }
}

impl BootError {
    /// `Flash` for a flash failure, else `self`.
    fn or_flash(self, r: Rejection) -> BootError {
        match r {
            Rejection::Flash(e) => BootError::Flash(e),
            _ => self,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flash::sim::SimFlash;
    use crate::trailer::{encode, TRAILER_LEN};

    const TABLE_3D: &[u8] = include_bytes!("../tables/default-3d.bin");
    const TABLE_2D: &[u8] = include_bytes!("../tables/default-2d.bin");

    /// A flash image built on the host: `slots[i]` = (image, seq, state) with the encoder's record.
    fn image(slots: [(&[u8], u32, State); 2]) -> SimFlash {
        let mut mem = vec![0xFFu8; crate::flash::FLASH_BYTES];
        for (region, (bytes, seq, state)) in SLOTS.iter().zip(slots) {
            mem[region.offset..region.offset + bytes.len()].copy_from_slice(bytes);
            let crc = policy_runtime::crc32(bytes);
            let t = region.trailer_offset();
            mem[t..t + TRAILER_LEN].copy_from_slice(&encode(seq, bytes.len() as u32, crc, state));
        }
        SimFlash::from_bytes(&mem)
    }

    fn booted(flash: SimFlash) -> (char, u32, BootReport) {
        let (slots, report) = Slots::boot(flash, TABLE_3D).unwrap();
        (slots.active_slot(), slots.sequence(), report)
    }

    #[test]
    fn the_highest_committed_sequence_flies() {
        let (slot, seq, report) = booted(image([(TABLE_2D, 5, State::Confirmed), (TABLE_3D, 4, State::Confirmed)]));
        assert_eq!((slot, seq, report.factory_installed), ('A', 5, false));
        assert!(matches!(report.slots[1], SlotStatus::Valid { seq: 4, .. }));
        let (slot, seq, _) = booted(image([(TABLE_2D, 5, State::Confirmed), (TABLE_3D, 6, State::Confirmed)]));
        assert_eq!((slot, seq), ('B', 6));
    }

    #[test]
    fn an_uncommitted_or_damaged_newer_slot_is_passed_over() {
        // A newer record that stopped at `validated` does not fly.
        let (slot, seq, report) = booted(image([(TABLE_2D, 5, State::Confirmed), (TABLE_3D, 6, State::Validated)]));
        assert_eq!((slot, seq, report.slots[1]), ('A', 5, SlotStatus::Uncommitted(State::Validated)));
        // A newer committed record whose image has a flipped bit does not fly either.
        let flash = image([(TABLE_2D, 5, State::Confirmed), (TABLE_3D, 6, State::Confirmed)]);
        let mut mem = flash.bytes().to_vec();
        mem[SLOTS[1].offset + 200] ^= 0x08;
        let (slot, seq, report) = booted(SimFlash::from_bytes(&mem));
        assert_eq!((slot, seq), ('A', 5));
        assert!(matches!(report.slots[1], SlotStatus::Rejected(Rejection::Crc { .. })), "{}", report.slots[1]);
    }

    #[test]
    fn a_blank_unit_installs_the_factory_table_once() {
        for blank in [SimFlash::new(), SimFlash::from_bytes(&[])] {
            let (slots, report) = Slots::boot(blank, TABLE_3D).unwrap();
            assert!(report.factory_installed);
            assert_eq!((slots.active_slot(), slots.sequence()), ('A', 0));
            let (_, again) = Slots::boot(slots.into_flash(), TABLE_3D).unwrap();
            assert!(!again.factory_installed);
        }
    }
}
