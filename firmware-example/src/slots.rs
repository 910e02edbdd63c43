//! Two table slots in flash, the validation an uplinked image passes before it may fly, and the
//! commit that makes it survive resets and power cuts.
//!
//! A slot is two 128 KiB flash sectors ([`SLOTS`]): the image from the slot's start, the record
//! ([`trailer`]) in its last 32 bytes. [`Slots`] owns the [`Flash`] and the
//! [`AnyPolicy`] decoded from the active slot — a static (format version 2) or a time-sliced
//! (version 3) table — which it reads in place (no table is ever copied to RAM). Boot selection is
//! [`Slots::boot`] (module [`boot`](crate::boot)).
//!
//! # An uplink, step by step
//! 1. [`Slots::receive`] erases the **inactive** slot's sectors, the trailer's sector first (the
//!    active slot is never erased or programmed);
//! 2. [`Receiver::write`] programs each packet, word by word, and keeps a CRC of the bytes as
//!    received;
//! 3. [`Receiver::finish`] writes the record's `len`, `crc`, `seq` and `written` words, validates
//!    the image as it sits in flash ([`Validation`]: size, CRC, signature, version, check, mission,
//!    sequence; under a [`KeyPolicy::Signed`] the stages after the signature read the envelope's
//!    inner table, in place, and the record's `seq` is the envelope's signed sequence),
//!    writes `validated`, and then the `confirmed` word: **the commit point**. Only then does the
//!    active policy switch.
//!
//! A power cut before the commit leaves the old slot the newest committed one, so it boots; after
//! it, the new one boots. A rejected image stops at `written` and never boots.
//!
//! A new validation stage goes into [`Receiver::finish`]'s list, between `written` and
//! `validated`, with its own [`Validation`] and [`Rejection`] variants, as the signature did
//! ([`Validation::Signature`], [`Rejection::Signature`]).
//!
//! # Soundness
//! `AnyPolicy<'static>` borrows the active slot's bytes in the flash (either version: a static
//! table's entries, a time-sliced table's block starts, changes and block data are all slices of
//! the image, read in place). This is sound because (1) the [`Flash`] contract keeps a read slice
//! at its address, unchanged, while the flash lives and that range is not erased or programmed;
//! (2) only the inactive slot is ever erased or programmed; (3) the `AnyPolicy` is private and lent
//! out only for the length of a `&self` borrow (as `&AnyPolicy<'s>`, the lifetime shortened to the
//! borrow, so neither it nor a clone of it outlives the borrow), every write needs `&mut Slots`, and
//! [`Slots::into_flash`] drops the policy before handing the flash back.

use core::fmt;

use policy_runtime::envelope::{is_envelope, Envelope};
use policy_runtime::{AnyPolicy, TableError, FORMAT_VERSION, MAGIC, SLICED_FORMAT_VERSION};

use crate::flash::{Flash, FlashError, ERASED_WORD, WORD};
use crate::signature::{self, check_sequence, KeyPolicy, SignatureError};
use crate::trailer::{self, Record, State, TRAILER_LEN};

/// CRC-32/ISO-HDLC, the table format's CRC (`policy-runtime/table-format.md`), computed bit by
/// bit: no 1 KiB lookup table in flash. Also the record's `crc`.
pub static CRC32: crc::Crc<u32, crc::NoTable> = crc::Crc::<u32, crc::NoTable>::new(&crc::CRC_32_ISO_HDLC);

/// One slot's place in the flash.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// Name in the log.
    pub name: char,
    /// Its sectors, in address order.
    pub sectors: [usize; 2],
    /// Offset of its first byte.
    pub offset: usize,
    /// Bytes, trailer included.
    pub len: usize,
}

impl Region {
    /// Bytes an image may have: the slot minus the trailer.
    pub const fn capacity(&self) -> usize {
        self.len - TRAILER_LEN
    }

    /// Offset of the trailer.
    pub const fn trailer_offset(&self) -> usize {
        self.offset + self.capacity()
    }
}

/// Slot A (sectors 5–6, 256 KiB at `0x20000`) and slot B (sectors 7–8, 256 KiB at `0x60000`).
pub const SLOTS: [Region; 2] = [
    Region { name: 'A', sectors: [5, 6], offset: 0x2_0000, len: 256 << 10 },
    Region { name: 'B', sectors: [7, 8], offset: 0x6_0000, len: 256 << 10 },
];

/// The validation stages, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    /// The image fits the slot and is long enough to carry a CRC.
    Size,
    /// The bytes in flash have the CRC of the bytes received (the record's `crc`), and the table's
    /// own CRC-32 over all but its last 4 bytes equals those 4 bytes: checked before a single
    /// field is parsed.
    Crc,
    /// The key policy ([`signature::accept`]): with keys configured, an envelope whose Ed25519
    /// signature verifies with one of them, and whose signed sequence is the record's; without, a
    /// raw table. The stages after it read the envelope's inner table.
    Signature,
    /// The magic is `"AERO"` and the format version is one this runtime reads: 2 (a static
    /// table) or 3 (a time-sliced table).
    Version,
    /// The runtime's own load ([`AnyPolicy::from_bytes`]): postcard decode, nothing after the CRC,
    /// and `Table::check` (geometry, goal, wind threshold, alphabet, commands, bit width, entries,
    /// padding) or, for a time-sliced table, `SlicedTable::check` (the same header rules, the
    /// horizon, the blocks, their changes and data, the goal in every slice).
    Check,
    /// The table is for this mission: same grid centre, cell count and size, and goal as the
    /// active table (the layers may differ: a 2D table may replace a 3D one).
    Mission,
    /// The sequence number is above the active table's.
    Sequence,
}

impl Validation {
    /// Lower-case name for the log.
    pub fn name(self) -> &'static str {
        match self {
            Validation::Size => "size",
            Validation::Crc => "crc",
            Validation::Signature => "signature",
            Validation::Version => "version",
            Validation::Check => "check",
            Validation::Mission => "mission",
            Validation::Sequence => "sequence",
        }
    }
}

/// Why an image was rejected (or could not be written).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rejection {
    /// More bytes arrived than the slot holds.
    TooLarge {
        /// Bytes received.
        received: usize,
        /// Slot capacity.
        capacity: usize,
    },
    /// Fewer bytes than a CRC.
    TooShort {
        /// Bytes received.
        received: usize,
    },
    /// A CRC does not match: the table's own, or the flash contents against the bytes received.
    Crc {
        /// The CRC the image (or the record) carries.
        stored: u32,
        /// The CRC computed over the bytes.
        computed: u32,
    },
    /// The runtime refused the image ([`AnyPolicy::from_bytes`]).
    Table(TableError),
    /// A valid table for another grid or goal.
    Mission,
    /// The sequence number is not above the active table's.
    Sequence {
        /// The new image's.
        new: u32,
        /// The active table's.
        active: u32,
    },
    /// The key policy refused the image ([`signature::accept`]), or a signed table's sequence is
    /// not above the active one's ([`SignatureError::Rollback`], stage [`Validation::Sequence`]).
    Signature(SignatureError),
    /// A committed signed table whose record names another sequence than its envelope signs.
    RecordSequence {
        /// The record's `seq`.
        record: u32,
        /// The envelope's signed sequence.
        signed: u32,
    },
    /// The flash failed (on the host simulator: the power was cut).
    Flash(FlashError),
}

impl Rejection {
    /// The stage that rejected the image (`None` for a flash failure).
    pub fn stage(&self) -> Option<Validation> {
        Some(match self {
            Rejection::TooLarge { .. } | Rejection::TooShort { .. } => Validation::Size,
            Rejection::Crc { .. } => Validation::Crc,
            Rejection::Table(TableError::BadMagic | TableError::BadVersion(_)) => Validation::Version,
            Rejection::Table(_) => Validation::Check,
            Rejection::Mission => Validation::Mission,
            Rejection::Sequence { .. } | Rejection::Signature(SignatureError::Rollback { .. }) => Validation::Sequence,
            Rejection::Signature(_) | Rejection::RecordSequence { .. } => Validation::Signature,
            Rejection::Flash(_) => return None,
        })
    }
}

impl From<FlashError> for Rejection {
    fn from(e: FlashError) -> Self {
        Rejection::Flash(e)
    }
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.stage() {
            Some(stage) => write!(f, "{}: ", stage.name())?,
            None => f.write_str("flash: ")?,
        }
        match self {
            Rejection::TooLarge { received, capacity } => write!(f, "{received} bytes for a {capacity}-byte slot"),
            Rejection::TooShort { received } => write!(f, "only {received} bytes"),
            Rejection::Crc { stored, computed } => write!(f, "stored {stored:#010x}, computed {computed:#010x}"),
            Rejection::Table(e) => write!(f, "{e:?}"),
            Rejection::Mission => f.write_str("grid or goal differs from the active table"),
            Rejection::Sequence { new, active } => write!(f, "sequence {new} is not above the active {active}"),
            Rejection::Signature(e) => write!(f, "{e}"),
            Rejection::RecordSequence { record, signed } => {
                write!(f, "the record says sequence {record}, the envelope signs {signed}")
            }
            Rejection::Flash(e) => write!(f, "{e}"),
        }
    }
}

/// Runs the stages up to [`Validation::Check`] on an image of either format version; the mission
/// and sequence checks need the active table and are done by [`Receiver::finish`].
#[inline(never)]
pub fn validate(image: &[u8], capacity: usize) -> Result<AnyPolicy<'_>, Rejection> {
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
    // A one-byte version varint (high bit clear) is read here; a longer one is the runtime's.
    if let Some(&v) = image.get(4) {
        let version = u16::from(v);
        if v & 0x80 == 0 && version != FORMAT_VERSION && version != SLICED_FORMAT_VERSION {
            return Err(Rejection::Table(TableError::BadVersion(version)));
        }
    }
    AnyPolicy::from_bytes(image).map_err(Rejection::Table)
}

/// The record of slot `slot` and whether its commit word is set.
pub fn read_record<F: Flash>(flash: &F, slot: usize) -> Result<(Record, bool), FlashError> {
    let region = SLOTS.get(slot).ok_or(FlashError::NoSector(slot))?;
    let bytes = flash.read(region.trailer_offset(), TRAILER_LEN)?;
    let bytes = bytes.first_chunk::<TRAILER_LEN>().ok_or(FlashError::OutOfRange(region.trailer_offset()))?;
    Ok((trailer::decode(bytes), trailer::committed(bytes)))
}

/// Which images a slot may hold: the key policy, and the firmware's own factory table, which is
/// trusted as a raw table at sequence 0 whatever the keys (it is part of the firmware image).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Trust<'a> {
    /// The keys uplinks must be signed with, or none.
    pub keys: KeyPolicy<'a>,
    /// The factory table ([`Slots::boot`]'s), or empty.
    pub factory: &'a [u8],
}

/// The sequence number an image carries: a well-formed envelope's signed one, else `fallback`
/// (a raw table's, given by the uplink). Not yet verified: [`check_committed`] does that.
pub fn image_sequence(image: &[u8], fallback: u32) -> u32 {
    match Envelope::parse(image) {
        Ok(envelope) => envelope.sequence,
        Err(_) => fallback,
    }
}

/// The table bytes an image may fly under `trust` ([`Validation::Signature`]): a raw table under
/// no key or the factory table at sequence 0, else the inner table of an envelope that verifies
/// and signs the record's sequence.
fn trusted_table<'i>(image: &'i [u8], record: &Record, trust: Trust<'_>) -> Result<&'i [u8], Rejection> {
    let factory = record.seq == 0 && !is_envelope(image) && image == trust.factory;
    if factory {
        return Ok(image);
    }
    match signature::accept(image, trust.keys).map_err(Rejection::Signature)? {
        signature::Accepted::Unsigned(table) => Ok(table),
        signature::Accepted::Signed(v) if v.sequence == record.seq => Ok(v.table),
        signature::Accepted::Signed(v) => Err(Rejection::RecordSequence { record: record.seq, signed: v.sequence }),
    }
}

/// Re-validates a committed slot's image in place: the record's length and CRC, the key policy
/// ([`Validation::Signature`]), then every stage up to [`Validation::Check`] on the table it
/// yields (an envelope's inner table, decoded in place). The policy borrows the flash.
pub fn check_committed<'f, F: Flash>(
    flash: &'f F,
    slot: usize,
    record: &Record,
    trust: Trust<'_>,
) -> Result<AnyPolicy<'f>, Rejection> {
    let (image, capacity) = recorded_image(flash, slot, record)?;
    validate(trusted_table(image, record, trust)?, capacity)
}

/// Slot `slot`'s image as its record gives it, after the record's length and CRC checks, and the
/// slot's capacity.
fn recorded_image<'f, F: Flash>(flash: &'f F, slot: usize, record: &Record) -> Result<(&'f [u8], usize), Rejection> {
    let region = SLOTS.get(slot).ok_or(FlashError::NoSector(slot))?;
    let len = record.len as usize;
    if len > region.capacity() {
        return Err(Rejection::TooLarge { received: len, capacity: region.capacity() });
    }
    let image = flash.read(region.offset, len)?;
    let computed = CRC32.checksum(image);
    if computed != record.crc {
        return Err(Rejection::Crc { stored: record.crc, computed });
    }
    Ok((image, region.capacity()))
}

/// [`check_committed`] without the key policy, for a slot it has just accepted (in [`commit`] before
/// the commit point, at boot in the slot selection): the record's length and CRC, then every stage
/// up to [`Validation::Check`] on the table the image holds (an envelope's inner table, its signature
/// not verified again). Sound because the CRC is that of the very bytes `check_committed` accepted
/// under the key policy, and since then only the trailer's words were programmed (in `commit`) or
/// nothing was (at boot). An Ed25519 verification costs about 5 million instructions for the default
/// 3D table (README, "Signed tables"); an uplink and a boot now pay it once per slot, not twice.
pub(crate) fn reopen_verified<'f, F: Flash>(
    flash: &'f F,
    slot: usize,
    record: &Record,
) -> Result<AnyPolicy<'f>, Rejection> {
    let (image, capacity) = recorded_image(flash, slot, record)?;
    let table = if is_envelope(image) {
        Envelope::parse(image).map_err(|e| Rejection::Signature(SignatureError::Envelope(e)))?.table
    } else {
        image
    };
    validate(table, capacity)
}

/// Erases slot `slot`, the sector holding its trailer first (so its record is gone before its
/// image is).
pub fn erase_slot<F: Flash>(flash: &mut F, slot: usize) -> Result<(), FlashError> {
    let region = SLOTS.get(slot).ok_or(FlashError::NoSector(slot))?;
    for &sector in region.sectors.iter().rev() {
        flash.erase(sector)?;
    }
    Ok(())
}

/// Streams an image into an erased slot word by word, with a CRC of the bytes as given.
#[derive(Clone)]
pub struct Writer {
    region: Region,
    len: usize,
    /// Bytes of a word not yet programmed (the packets need not be word-sized).
    carry: [u8; WORD],
    carry_len: usize,
    digest: crc::Digest<'static, u32, crc::NoTable>,
    /// The first flash failure; nothing is programmed after it.
    error: Option<FlashError>,
}

impl fmt::Debug for Writer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Writer").field("slot", &self.region.name).field("len", &self.len).finish_non_exhaustive()
    }
}

impl Writer {
    /// A writer at the start of `region` (which must be erased).
    pub fn new(region: Region) -> Writer {
        Writer { region, len: 0, carry: [0xFF; WORD], carry_len: 0, digest: CRC32.digest(), error: None }
    }

    /// Bytes given so far.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no byte was given.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Programs `data` after the previous bytes. Bytes beyond the slot's capacity are counted and
    /// CRC'd, not written.
    pub fn write<F: Flash>(&mut self, flash: &mut F, data: &[u8]) {
        self.digest.update(data);
        for &b in data {
            if let Some(c) = self.carry.get_mut(self.carry_len) {
                *c = b;
            }
            self.carry_len += 1;
            self.len = self.len.saturating_add(1);
            if self.carry_len == WORD {
                self.program_carry(flash);
            }
        }
    }

    /// Programs the carried bytes (the rest of the word stays erased) as the word they end in.
    fn program_carry<F: Flash>(&mut self, flash: &mut F) {
        let start = (self.len - 1) / WORD * WORD;
        if self.error.is_none() && start + WORD <= self.region.capacity() {
            let word = u32::from_le_bytes(self.carry);
            if word != ERASED_WORD {
                if let Err(e) = flash.program(self.region.offset + start, word) {
                    self.error = Some(e);
                }
            }
        }
        self.carry = [0xFF; WORD];
        self.carry_len = 0;
    }

    /// Programs the last partial word; the image's length and CRC, or the first flash failure.
    pub fn flush<F: Flash>(mut self, flash: &mut F) -> Result<(usize, u32), Rejection> {
        if self.carry_len > 0 {
            self.program_carry(flash);
        }
        if let Some(e) = self.error {
            return Err(Rejection::Flash(e));
        }
        if self.len > self.region.capacity() {
            return Err(Rejection::TooLarge { received: self.len, capacity: self.region.capacity() });
        }
        Ok((self.len, self.digest.finalize()))
    }
}

/// Programs one record word of `slot` at trailer offset `at`.
fn program_field<F: Flash>(flash: &mut F, slot: usize, at: usize, value: u32) -> Result<(), FlashError> {
    let region = SLOTS.get(slot).ok_or(FlashError::NoSector(slot))?;
    flash.program(region.trailer_offset() + at, value)
}

/// Writes the record of a flushed image, runs `stages` on the image in flash, and commits:
/// `len`, `crc`, `seq`, `written`; every stage of [`check_committed`] (the signature under `trust`
/// included) and `stages`; `validated`; `confirmed`. Returns the committed policy, borrowed from the
/// flash, read again after the commit point ([`reopen_verified`]: the signature is not verified a
/// second time).
pub fn commit<'f, F: Flash>(
    flash: &'f mut F,
    slot: usize,
    (len, crc): (usize, u32),
    seq: u32,
    trust: Trust<'_>,
    stages: impl FnOnce(&AnyPolicy<'_>) -> Result<(), Rejection>,
) -> Result<AnyPolicy<'f>, Rejection> {
    let len_word =
        u32::try_from(len).map_err(|_| Rejection::TooLarge { received: len, capacity: u32::MAX as usize })?;
    for (at, value) in [(trailer::LEN_AT, len_word), (trailer::CRC_AT, crc), (trailer::SEQ_AT, seq)] {
        program_field(flash, slot, at, value)?;
    }
    program_field(flash, slot, trailer::WRITTEN_AT, trailer::WRITTEN)?;
    {
        let record = Record { len: len_word, crc, seq, state: State::Written };
        let candidate = check_committed(&*flash, slot, &record, trust)?;
        stages(&candidate)?;
    }
    program_field(flash, slot, trailer::VALIDATED_AT, trailer::VALIDATED)?;
    // The commit point: one word program.
    program_field(flash, slot, trailer::CONFIRMED_AT, trailer::CONFIRMED)?;
    let record = Record { len: len_word, crc, seq, state: State::Confirmed };
    reopen_verified(&*flash, slot, &record)
}

/// Extends a policy's borrow of the flash to `'static`.
///
/// # Safety
/// The policy must only be used while the flash it borrows lives and the slot it reads is neither
/// erased nor programmed (module doc, "Soundness").
pub(crate) unsafe fn detach(policy: AnyPolicy<'_>) -> AnyPolicy<'static> {
    // SAFETY: same type but for the lifetime; the caller upholds the borrow's rules by hand.
    unsafe { core::mem::transmute::<AnyPolicy<'_>, AnyPolicy<'static>>(policy) }
}

/// The two slots and the policy of the active one.
#[derive(Debug)]
pub struct Slots<F: Flash> {
    // Declared before `flash`, so it is dropped first.
    pub(crate) policy: AnyPolicy<'static>,
    pub(crate) flash: F,
    pub(crate) active: usize,
    pub(crate) seq: u32,
    pub(crate) keys: KeyPolicy<'static>,
}

impl<F: Flash> Slots<F> {
    /// The active table, static or time-sliced ([`AnyPolicy::decide_at`] decides with the time).
    pub fn policy(&self) -> &AnyPolicy<'_> {
        &self.policy
    }

    /// Index of the active slot in [`SLOTS`].
    pub fn active(&self) -> usize {
        self.active
    }

    /// Name of the active slot.
    pub fn active_slot(&self) -> char {
        SLOTS[self.active].name
    }

    /// Name of the inactive slot, where the next uplink goes.
    pub fn inactive_slot(&self) -> char {
        SLOTS[1 - self.active].name
    }

    /// The active table's sequence number.
    pub fn sequence(&self) -> u32 {
        self.seq
    }

    /// The key policy uplinks are checked against.
    pub fn keys(&self) -> KeyPolicy<'static> {
        self.keys
    }

    /// The sequence number the next raw uplink gets (saturating: at `u32::MAX` every uplink is
    /// rejected at [`Validation::Sequence`]); a signed table brings its own.
    pub fn next_sequence(&self) -> u32 {
        self.seq.saturating_add(1)
    }

    /// The flash, read-only.
    pub fn flash(&self) -> &F {
        &self.flash
    }

    /// Gives the flash back (to reboot a simulator).
    pub fn into_flash(self) -> F {
        let Slots { policy, flash, .. } = self;
        drop(policy);
        flash
    }

    /// Starts receiving an uplink: erases the inactive slot (a failure is reported by
    /// [`Receiver::finish`]).
    pub fn receive(&mut self) -> Receiver<'_, F> {
        let inactive = 1 - self.active;
        let erased = erase_slot(&mut self.flash, inactive);
        let mut writer = Writer::new(SLOTS[inactive]);
        writer.error = erased.err();
        Receiver { slots: self, writer }
    }
}

/// What [`Receiver::finish`] activated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Accepted {
    /// The table's CRC-32.
    pub crc: u32,
    /// Its sequence number.
    pub seq: u32,
}

/// An uplink being programmed into the inactive slot.
#[derive(Debug)]
pub struct Receiver<'s, F: Flash> {
    slots: &'s mut Slots<F>,
    writer: Writer,
}

impl<F: Flash> Receiver<'_, F> {
    /// Programs the next received packet after the previous ones. Bytes beyond the slot's capacity
    /// are counted, not written, and make [`Receiver::finish`] reject the image.
    pub fn write(&mut self, packet: &[u8]) {
        self.writer.write(&mut self.slots.flash, packet);
    }

    /// Bytes received so far.
    pub fn received(&self) -> usize {
        self.writer.len()
    }

    /// Writes the record, validates the image in flash and, if it passes every stage, commits and
    /// activates it. On rejection the active slot and table are untouched. The record's sequence
    /// is a signed envelope's own (it must pass [`check_sequence`] against the active one), or
    /// `sequence` for a raw table (above the active one).
    pub fn finish(self, sequence: u32) -> Result<Accepted, Rejection> {
        let Receiver { slots, writer } = self;
        let target = 1 - slots.active;
        let flushed = writer.flush(&mut slots.flash)?;
        let sequence = image_sequence(slots.flash.read(SLOTS[target].offset, flushed.0)?, sequence);
        let (keys, signed) = (slots.keys, matches!(slots.keys, KeyPolicy::Signed(_)));
        let (active_seq, old_grid, old_goal) = (slots.seq, *slots.policy.grid(), slots.policy.goal());
        let stages = |candidate: &AnyPolicy<'_>| {
            let (new_grid, new_goal) = (candidate.grid(), candidate.goal());
            let same_mission = new_grid.center_lat_deg == old_grid.center_lat_deg
                && new_grid.center_lon_deg == old_grid.center_lon_deg
                && (new_grid.nx, new_grid.ny) == (old_grid.nx, old_grid.ny)
                && new_grid.cell_m == old_grid.cell_m
                && new_goal == old_goal;
            if !same_mission {
                return Err(Rejection::Mission);
            }
            if signed {
                return check_sequence(sequence, active_seq).map_err(Rejection::Signature);
            }
            if sequence <= active_seq {
                return Err(Rejection::Sequence { new: sequence, active: active_seq });
            }
            Ok(())
        };
        let trust = Trust { keys, factory: &[] };
        let policy = commit(&mut slots.flash, target, flushed, sequence, trust, stages)?;
        let crc = policy.crc32();
        // SAFETY: `target` is the active slot from here on, never written while active (module doc).
        let policy = unsafe { detach(policy) };
        slots.policy = policy;
        slots.active = target;
        slots.seq = sequence;
        Ok(Accepted { crc, seq: sequence })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flash::sim::SimFlash;
    use policy_runtime::{heapless, Ballonet, Command, Grid, Policy, Table, SECTORS};

    pub(super) fn table_bytes(nx: u16, goal: (u16, u16), action: u8) -> Vec<u8> {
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

    fn boot(factory: &[u8]) -> Slots<SimFlash> {
        Slots::boot(SimFlash::new(), factory).unwrap().0
    }

    pub(super) fn uplink(slots: &mut Slots<SimFlash>, image: &[u8], packet: usize) -> Result<Accepted, Rejection> {
        let seq = slots.next_sequence();
        let mut rx = slots.receive();
        for chunk in image.chunks(packet) {
            rx.write(chunk);
        }
        assert_eq!(rx.received(), image.len());
        rx.finish(seq)
    }

    /// The static table that flies.
    pub(super) fn static_policy<'s>(slots: &'s Slots<SimFlash>) -> &'s Policy<'s> {
        let AnyPolicy::Static(policy) = slots.policy() else { panic!("a time-sliced table flies") };
        policy
    }

    pub(super) fn action_now(slots: &Slots<SimFlash>) -> u8 {
        static_policy(slots).command_at(0, 0, 0, 4).unwrap().action
    }

    #[test]
    fn valid_uplink_is_activated_and_the_slots_swap() {
        let mut slots = boot(&table_bytes(2, (1, 0), 7));
        assert_eq!((slots.active_slot(), slots.inactive_slot(), slots.sequence()), ('A', 'B', 0));
        assert_eq!(action_now(&slots), 7);
        let new = table_bytes(2, (1, 0), 12);
        let accepted = uplink(&mut slots, &new, 64).unwrap();
        assert_eq!((accepted.crc, accepted.seq), (slots.policy().crc32(), 1));
        assert_eq!((slots.active_slot(), action_now(&slots)), ('B', 12));
        // The next uplink goes to A, the old active slot; packets of 7 bytes straddle words.
        let accepted = uplink(&mut slots, &table_bytes(2, (1, 0), 22), 7).unwrap();
        assert_eq!((slots.active_slot(), action_now(&slots), slots.policy().crc32()), ('A', 22, accepted.crc));
        assert_eq!(slots.sequence(), 2);
        // The record in flash, byte for byte: written by the firmware, encoded by the host encoder.
        let image = table_bytes(2, (1, 0), 22);
        let crc = crc32_of(&image);
        let (rec, committed) = read_record(slots.flash(), 0).unwrap();
        assert_eq!((rec, committed), (Record { len: image.len() as u32, crc, seq: 2, state: State::Confirmed }, true));
        let t = SLOTS[0].trailer_offset();
        let want = trailer::encode(2, image.len() as u32, crc, State::Confirmed);
        assert_eq!(slots.flash().read(t, TRAILER_LEN).unwrap(), &want[..]);
        assert_eq!(slots.flash().read(SLOTS[0].offset, image.len()).unwrap(), &image[..]);
    }

    /// CRC-32/ISO-HDLC by the textbook bitwise loop (reflected polynomial 0xEDB88320), written out
    /// independently of the `crc` crate the firmware uses.
    pub(super) fn crc32_of(data: &[u8]) -> u32 {
        let mut c = u32::MAX;
        for &b in data {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 { (c >> 1) ^ 0xEDB8_8320 } else { c >> 1 };
            }
        }
        !c
    }

    #[test]
    fn the_crc_is_the_standard_one() {
        // The CRC-32/ISO-HDLC check value of "123456789" (the catalogue of parametrised CRCs).
        assert_eq!((crc32_of(b"123456789"), CRC32.checksum(b"123456789")), (0xCBF4_3926, 0xCBF4_3926));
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
            assert_eq!(r.stage(), Some(Validation::Crc), "byte {i}: {r}");
            assert_eq!((slots.active_slot(), slots.policy().crc32(), action_now(&slots)), ('B', active_crc, 12));
            // The rejected image's record stops at `written`.
            assert_eq!(read_record(slots.flash(), 0).unwrap().0.state, State::Written);
        }
        for len in 0..good.len() {
            let r = uplink(&mut slots, &good[..len], 64).unwrap_err();
            let stage = if len < 4 { Validation::Size } else { Validation::Crc };
            assert_eq!(r.stage(), Some(stage), "length {len}: {r}");
            assert_eq!((slots.active_slot(), slots.policy().crc32()), ('B', active_crc));
        }
        let capacity = SLOTS[0].capacity();
        let too_large = vec![0u8; capacity + 1];
        assert_eq!(uplink(&mut slots, &too_large, 64), Err(Rejection::TooLarge { received: capacity + 1, capacity }));
        // Another mission's grid or goal, though a valid table, is refused.
        assert_eq!(uplink(&mut slots, &table_bytes(3, (1, 0), 12), 64), Err(Rejection::Mission));
        assert_eq!(uplink(&mut slots, &table_bytes(2, (0, 0), 12), 64), Err(Rejection::Mission));
        assert_eq!((slots.active_slot(), slots.policy().crc32()), ('B', active_crc));
        // A sequence number not above the active one is refused.
        let mut rx = slots.receive();
        rx.write(&good);
        assert_eq!(rx.finish(1), Err(Rejection::Sequence { new: 1, active: 1 }));
        // And a good one still goes through afterwards.
        uplink(&mut slots, &good, 64).unwrap();
        assert_eq!((slots.active_slot(), action_now(&slots)), ('A', 17));
    }

    #[test]
    fn version_and_runtime_checks_run_after_a_good_crc() {
        let mut slots = boot(&table_bytes(2, (1, 0), 7));
        let crc_fixed = |mut image: Vec<u8>| {
            let n = image.len() - 4;
            let crc = crc32_of(&image[..n]);
            image[n..].copy_from_slice(&crc.to_le_bytes());
            image
        };
        let mut v1 = table_bytes(2, (1, 0), 12);
        assert_eq!(v1[4], 2);
        v1[4] = 1; // the layout without the calm observation
        let r = uplink(&mut slots, &crc_fixed(v1), 64).unwrap_err();
        assert_eq!((r, r.stage()), (Rejection::Table(TableError::BadVersion(1)), Some(Validation::Version)));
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
        assert_eq!(r.stage(), Some(Validation::Check), "{r}");
        assert_eq!(slots.active_slot(), 'A');
        assert_eq!(Ballonet::Hold, static_policy(&slots).command_at(0, 0, 0, 0).unwrap().ballonet);
    }

    #[test]
    fn a_bad_factory_image_is_a_boot_error() {
        let mut image = table_bytes(1, (0, 0), 7);
        let last = image.len() - 1;
        image[last] ^= 1;
        let (_, e) = Slots::boot(SimFlash::new(), &image).unwrap_err();
        let crate::boot::BootError::Factory(r) = e else { panic!("{e:?}") };
        assert_eq!(r.stage(), Some(Validation::Crc));
    }
}

#[cfg(test)]
mod signed_tests;

#[cfg(test)]
mod sliced_tests;
