//! Two table slots, active and inactive, and the validation an uplinked image passes before it
//! may fly.
//!
//! A slot is a [`Bank`]: a region of (flash) memory that can be erased and programmed and then
//! read in place. [`Slots`] owns both banks and the [`Policy`] decoded from the active one. An
//! uplink is programmed into the inactive bank through a [`Receiver`]; [`Receiver::finish`] runs
//! the [`Validation`] stages on the bytes as they sit in the bank and, only if all pass, swaps the
//! roles of the banks. On any rejection the active bank and its `Policy` are untouched, so the
//! table in use keeps serving decisions, and the rejected bytes wait in the inactive bank to be
//! erased by the next uplink.
//!
//! No table is ever copied to RAM: the `Policy` borrows the active bank, as it would borrow an
//! `include_bytes!` image.
//!
//! # Soundness
//! `Policy<'static>` borrows the active bank, and the inactive bank is written through a raw
//! pointer. This is sound because (1) a [`Bank`] is made from a `&'static mut [u8]`, so nothing
//! else can reach its memory; (2) only the inactive bank is ever erased or programmed; (3) the
//! `Policy` is private and lent out only for the length of a `&self` borrow, so no reference into
//! a bank outlives the call that made it, and every write needs `&mut Slots`.

use core::fmt;
use core::ptr::NonNull;

use policy_runtime::{Policy, TableError, FORMAT_VERSION, MAGIC};

/// The slots' names, by bank index.
pub const SLOT_NAMES: [char; 2] = ['A', 'B'];

/// The value of erased NOR flash.
pub const ERASED: u8 = 0xFF;

/// CRC-32/ISO-HDLC, the table format's CRC (`policy-runtime/table-format.md`), computed bit by
/// bit: the pre-check before decoding needs no 1 KiB lookup table in flash.
static CRC32: crc::Crc<u32, crc::NoTable> = crc::Crc::<u32, crc::NoTable>::new(&crc::CRC_32_ISO_HDLC);

/// One table slot: a memory region that is erased, programmed, then read in place.
#[derive(Debug)]
pub struct Bank {
    base: NonNull<u8>,
    capacity: usize,
}

impl Bank {
    /// A bank over `mem`, which it owns for the rest of the program.
    pub fn new(mem: &'static mut [u8]) -> Bank {
        let capacity = mem.len();
        Bank { base: NonNull::from(mem).cast::<u8>(), capacity }
    }

    /// Bytes the bank holds.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Sets every byte to [`ERASED`] (a sector erase on real flash).
    fn erase(&mut self) {
        // SAFETY: `base..base + capacity` is the `&'static mut [u8]` this bank was made from; the
        // bank is only erased while it is inactive, when no reference into it exists (module doc).
        unsafe { core::ptr::write_bytes(self.base.as_ptr(), ERASED, self.capacity) }
    }

    /// Programs `data` at `offset`; `false` (and nothing written) if it does not fit.
    fn program(&mut self, offset: usize, data: &[u8]) -> bool {
        match offset.checked_add(data.len()) {
            Some(end) if end <= self.capacity => {
                // SAFETY: `offset + data.len() ≤ capacity`, so the destination lies in the bank's
                // own memory, which no reference points into while it is inactive; `data` is
                // elsewhere (a RAM packet buffer), so the regions do not overlap.
                unsafe { core::ptr::copy_nonoverlapping(data.as_ptr(), self.base.as_ptr().add(offset), data.len()) };
                true
            }
            _ => false,
        }
    }

    /// The first `len` bytes (at most the capacity).
    ///
    /// # Safety
    /// The bank must not be erased or programmed while the returned slice is alive.
    unsafe fn image(&self, len: usize) -> &'static [u8] {
        // SAFETY: in bounds (clamped to the capacity) of memory owned for `'static`; the caller
        // promises no writes while the slice lives.
        unsafe { core::slice::from_raw_parts(self.base.as_ptr(), len.min(self.capacity)) }
    }
}

/// The validation stages, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    /// The image fits the bank and is long enough to carry a CRC.
    Size,
    /// The CRC-32 over all but the last 4 bytes equals those 4 bytes (little-endian): checked
    /// before a single field is parsed.
    Crc,
    /// The magic is `"AERO"` and the format version is the one this runtime reads.
    Version,
    /// The runtime's own load: postcard decode, nothing after the CRC, and `Table::check`
    /// (geometry, goal, wind threshold, alphabet, commands, bit width, entries, padding).
    Check,
    /// The table is for this mission: same grid centre, cell count and size, and goal as the
    /// active table (the layers may differ: a 2D table may replace a 3D one).
    Mission,
}

impl Validation {
    /// Lower-case name for the log.
    pub fn name(self) -> &'static str {
        match self {
            Validation::Size => "size",
            Validation::Crc => "crc",
            Validation::Version => "version",
            Validation::Check => "check",
            Validation::Mission => "mission",
        }
    }
}

/// Why an uplinked image was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rejection {
    /// More bytes arrived than the bank holds.
    TooLarge {
        /// Bytes received.
        received: usize,
        /// Bank capacity.
        capacity: usize,
    },
    /// Fewer bytes than a CRC.
    TooShort {
        /// Bytes received.
        received: usize,
    },
    /// The stored CRC does not match the data.
    Crc {
        /// CRC in the image's last four bytes.
        stored: u32,
        /// CRC computed over the rest.
        computed: u32,
    },
    /// The runtime refused the image ([`Policy::from_bytes`]).
    Table(TableError),
    /// A valid table for another grid or goal.
    Mission,
}

impl Rejection {
    /// The stage that rejected the image.
    pub fn stage(&self) -> Validation {
        match self {
            Rejection::TooLarge { .. } | Rejection::TooShort { .. } => Validation::Size,
            Rejection::Crc { .. } => Validation::Crc,
            Rejection::Table(TableError::BadMagic | TableError::BadVersion(_)) => Validation::Version,
            Rejection::Table(_) => Validation::Check,
            Rejection::Mission => Validation::Mission,
        }
    }
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.stage().name())?;
        match self {
            Rejection::TooLarge { received, capacity } => write!(f, "{received} bytes for a {capacity}-byte slot"),
            Rejection::TooShort { received } => write!(f, "only {received} bytes"),
            Rejection::Crc { stored, computed } => write!(f, "stored {stored:#010x}, computed {computed:#010x}"),
            Rejection::Table(e) => write!(f, "{e:?}"),
            Rejection::Mission => f.write_str("grid or goal differs from the active table"),
        }
    }
}

/// Runs the stages up to [`Validation::Check`] on an image; the mission check needs the active
/// table and is done by [`Receiver::finish`].
#[inline(always)]
pub fn validate(image: &[u8], capacity: usize) -> Result<Policy<'_>, Rejection> {
    let received = image.len();
    if received > capacity {
        return Err(Rejection::TooLarge { received, capacity });
    }
    let Some((data, stored)) = image.split_last_chunk::<4>() else {
        return Err(Rejection::TooShort { received });
    };
    let (stored, computed) = (u32::from_le_bytes(*stored), CRC32.checksum(data));
    if stored != computed {
        return Err(Rejection::Crc { stored, computed });
    }
    // The runtime checks magic and version first too; doing it here keeps the stage explicit.
    if image.get(..4) != Some(&MAGIC[..]) {
        return Err(Rejection::Table(TableError::BadMagic));
    }
    if let Some(&v) = image.get(4) {
        if v & 0x80 == 0 && u16::from(v) != FORMAT_VERSION {
            return Err(Rejection::Table(TableError::BadVersion(u16::from(v))));
        }
    }
    Policy::from_bytes(image).map_err(Rejection::Table)
}

/// The two slots and the policy of the active one.
#[derive(Debug)]
pub struct Slots {
    banks: [Bank; 2],
    active: usize,
    policy: Policy<'static>,
}

impl Slots {
    /// Boots on `bank_a`, whose first `image_len` bytes must be a valid table (the factory image);
    /// `bank_b` is erased and becomes the inactive slot.
    pub fn boot(bank_a: Bank, image_len: usize, mut bank_b: Bank) -> Result<Slots, Rejection> {
        bank_b.erase();
        if image_len > bank_a.capacity() {
            return Err(Rejection::TooLarge { received: image_len, capacity: bank_a.capacity() });
        }
        // SAFETY: bank A becomes the active bank and is never written while active (module doc).
        let image = unsafe { bank_a.image(image_len) };
        let policy = validate(image, bank_a.capacity())?;
        Ok(Slots { banks: [bank_a, bank_b], active: 0, policy })
    }

    /// The active table.
    pub fn policy(&self) -> &Policy<'_> {
        &self.policy
    }

    /// Name of the active slot.
    pub fn active_slot(&self) -> char {
        SLOT_NAMES[self.active]
    }

    /// Name of the inactive slot, where the next uplink goes.
    pub fn inactive_slot(&self) -> char {
        SLOT_NAMES[1 - self.active]
    }

    /// Starts receiving an uplink: erases the inactive bank.
    pub fn receive(&mut self) -> Receiver<'_> {
        let inactive = 1 - self.active;
        self.banks[inactive].erase();
        Receiver { slots: self, len: 0, overflow: false }
    }
}

/// An uplink being programmed into the inactive slot.
#[derive(Debug)]
pub struct Receiver<'s> {
    slots: &'s mut Slots,
    len: usize,
    overflow: bool,
}

impl Receiver<'_> {
    /// Programs the next received packet after the previous ones. Bytes beyond the bank's capacity
    /// are counted, not written, and make [`Receiver::finish`] reject the image.
    pub fn write(&mut self, packet: &[u8]) {
        let inactive = 1 - self.slots.active;
        if !self.overflow && !self.slots.banks[inactive].program(self.len, packet) {
            self.overflow = true;
        }
        self.len = self.len.saturating_add(packet.len());
    }

    /// Bytes received so far.
    pub fn received(&self) -> usize {
        self.len
    }

    /// Validates the image in the inactive slot and, if it passes every stage, activates it: the
    /// slot that was active becomes the inactive one. Returns the new table's CRC-32; on
    /// rejection nothing changes.
    pub fn finish(self) -> Result<u32, Rejection> {
        let slots = self.slots;
        let inactive = 1 - slots.active;
        let bank = &slots.banks[inactive];
        if self.overflow {
            return Err(Rejection::TooLarge { received: self.len, capacity: bank.capacity() });
        }
        // SAFETY: the inactive bank is not written again until the next `receive`, which needs
        // `&mut Slots`; if the image is activated it is the active bank from here on and never
        // written while active; if not, `candidate` is dropped before this function returns.
        let image = unsafe { bank.image(self.len) };
        let candidate = validate(image, bank.capacity())?;
        let (new, old) = (candidate.table(), slots.policy.table());
        let same_mission = new.grid.center_lat_deg == old.grid.center_lat_deg
            && new.grid.center_lon_deg == old.grid.center_lon_deg
            && (new.grid.nx, new.grid.ny) == (old.grid.nx, old.grid.ny)
            && new.grid.cell_m == old.grid.cell_m
            && new.goal == old.goal;
        if !same_mission {
            return Err(Rejection::Mission);
        }
        let crc = candidate.crc32();
        slots.policy = candidate;
        slots.active = inactive;
        Ok(crc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use policy_runtime::{heapless, Ballonet, Command, Grid, Table, SECTORS};

    fn bank(capacity: usize) -> Bank {
        Bank::new(Box::leak(vec![0u8; capacity].into_boxed_slice()))
    }

    fn table_bytes(nx: u16, goal: (u16, u16), action: u8) -> Vec<u8> {
        let grid = Grid {
            center_lat_deg: 35.6,
            center_lon_deg: -96.3,
            nx,
            ny: 1,
            nz: 1,
            cell_m: 20_000.0,
            lowest_layer_alt_m: 19_400.0,
            layer_spacing_m: 200.0,
            sectors: SECTORS,
        };
        let mut alphabet = heapless::Vec::new();
        alphabet.push(Command::STATION_KEEPING).unwrap();
        alphabet.push(Command::from_action(action).unwrap()).unwrap();
        // Sector 4 of every cell (state ix·9 + 4) → the action, except at the goal: station keeping
        // there; one bit per state, 9 states a cell.
        let states = usize::from(nx) * usize::from(policy_runtime::OBSERVATIONS);
        let mut entries = vec![0u8; states.div_ceil(8)];
        for ix in (0..usize::from(nx)).filter(|&ix| ix != usize::from(goal.0)) {
            let state = ix * usize::from(policy_runtime::OBSERVATIONS) + 4;
            entries[state / 8] |= 1 << (state % 8);
        }
        let table = Table {
            magic: MAGIC,
            version: FORMAT_VERSION,
            fingerprint: [7; 32],
            grid,
            goal,
            min_wind_mps: 0.5,
            alphabet,
            bits_per_entry: 1,
            entries: &entries,
        };
        let mut buf = vec![0u8; table.encoded_len_bound()];
        let n = table.encode(&mut buf).unwrap().len();
        buf.truncate(n);
        buf
    }

    fn boot(factory: &[u8]) -> Slots {
        let mut a = bank(512);
        assert!(a.program(0, factory));
        Slots::boot(a, factory.len(), bank(512)).unwrap()
    }

    fn uplink(slots: &mut Slots, image: &[u8], packet: usize) -> Result<u32, Rejection> {
        let mut rx = slots.receive();
        for chunk in image.chunks(packet) {
            rx.write(chunk);
        }
        assert_eq!(rx.received(), image.len());
        rx.finish()
    }

    fn action_now(slots: &Slots) -> u8 {
        slots.policy().command_at(0, 0, 0, 4).unwrap().action
    }

    #[test]
    fn valid_uplink_is_activated_and_the_slots_swap() {
        let mut slots = boot(&table_bytes(2, (1, 0), 7));
        assert_eq!((slots.active_slot(), slots.inactive_slot()), ('A', 'B'));
        assert_eq!(action_now(&slots), 7);
        let new = table_bytes(2, (1, 0), 12);
        let crc = uplink(&mut slots, &new, 64).unwrap();
        assert_eq!(crc, slots.policy().crc32());
        assert_eq!((slots.active_slot(), action_now(&slots)), ('B', 12));
        // The next uplink goes to A, the old active bank.
        let crc = uplink(&mut slots, &table_bytes(2, (1, 0), 22), 7).unwrap();
        assert_eq!((slots.active_slot(), action_now(&slots), slots.policy().crc32()), ('A', 22, crc));
    }

    #[test]
    fn damaged_uplinks_are_rejected_and_the_active_table_keeps_serving() {
        let mut slots = boot(&table_bytes(2, (1, 0), 7));
        uplink(&mut slots, &table_bytes(2, (1, 0), 12), 64).unwrap();
        let active_crc = slots.policy().crc32();
        let good = table_bytes(2, (1, 0), 17);
        for i in 0..good.len() {
            let mut bad = good.clone();
            bad[i] ^= 0x04;
            let r = uplink(&mut slots, &bad, 64).unwrap_err();
            assert_eq!(r.stage(), Validation::Crc, "byte {i}: {r}");
            assert_eq!((slots.active_slot(), slots.policy().crc32(), action_now(&slots)), ('B', active_crc, 12));
        }
        for len in 0..good.len() {
            let r = uplink(&mut slots, &good[..len], 64).unwrap_err();
            let stage = if len < 4 { Validation::Size } else { Validation::Crc };
            assert_eq!(r.stage(), stage, "length {len}: {r}");
            assert_eq!((slots.active_slot(), slots.policy().crc32()), ('B', active_crc));
        }
        let too_large = vec![0u8; 600];
        assert_eq!(uplink(&mut slots, &too_large, 64), Err(Rejection::TooLarge { received: 600, capacity: 512 }));
        // Another mission's grid or goal, though a valid table, is refused.
        assert_eq!(uplink(&mut slots, &table_bytes(3, (1, 0), 12), 64), Err(Rejection::Mission));
        assert_eq!(uplink(&mut slots, &table_bytes(2, (0, 0), 12), 64), Err(Rejection::Mission));
        assert_eq!((slots.active_slot(), slots.policy().crc32()), ('B', active_crc));
        // And a good one still goes through afterwards.
        uplink(&mut slots, &good, 64).unwrap();
        assert_eq!((slots.active_slot(), action_now(&slots)), ('A', 17));
    }

    #[test]
    fn version_and_runtime_checks_run_after_a_good_crc() {
        let mut slots = boot(&table_bytes(2, (1, 0), 7));
        let crc_fixed = |mut image: Vec<u8>| {
            let n = image.len() - 4;
            let crc = CRC32.checksum(&image[..n]);
            image[n..].copy_from_slice(&crc.to_le_bytes());
            image
        };
        let mut v1 = table_bytes(2, (1, 0), 12);
        assert_eq!(v1[4], 2);
        v1[4] = 1; // the layout without the calm observation
        let r = uplink(&mut slots, &crc_fixed(v1), 64).unwrap_err();
        assert_eq!((r, r.stage()), (Rejection::Table(TableError::BadVersion(1)), Validation::Version));
        let mut magic = table_bytes(2, (1, 0), 12);
        magic[0] = b'X';
        assert_eq!(uplink(&mut slots, &crc_fixed(magic), 64), Err(Rejection::Table(TableError::BadMagic)));
        // A non-canonical bit width passes the CRC (re-computed) but not Table::check. The tail of
        // the image is bits_per_entry, the entries' length varint, 3 entry bytes (18 states), the CRC.
        let mut bits = table_bytes(2, (1, 0), 12);
        let at = bits.len() - 4 - 3 - 1 - 1;
        assert_eq!(bits[at], 1);
        bits[at] = 2;
        let r = uplink(&mut slots, &crc_fixed(bits), 64).unwrap_err();
        assert_eq!(r.stage(), Validation::Check, "{r}");
        assert_eq!(slots.active_slot(), 'A');
        assert_eq!(Ballonet::Hold, slots.policy().command_at(0, 0, 0, 0).unwrap().ballonet);
    }

    #[test]
    fn boot_rejects_a_bad_factory_image() {
        let mut image = table_bytes(1, (0, 0), 7);
        let last = image.len() - 1;
        image[last] ^= 1;
        let mut a = bank(512);
        assert!(a.program(0, &image));
        assert_eq!(Slots::boot(a, image.len(), bank(512)).unwrap_err().stage(), Validation::Crc);
    }
}
