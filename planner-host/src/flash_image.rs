//! Flash images: a table (or signed envelope) and its committed slot record, laid out as the flight
//! computer's flash holds them in one slot, written as Intel HEX (I32HEX) for a programmer
//! (`planner-host flash-image`; README, "The flight computer").
//!
//! The slot addresses and size are the firmware's ([`firmware_example::slots::SLOTS`]) and the
//! record is its encoder's ([`firmware_example::trailer::encode`], committed state): the image at
//! the slot's start, the 32-byte record in the slot's last 32 bytes. Before anything is written, the
//! image is laid into the firmware's flash simulator and booted by the firmware's own
//! [`Slots::boot_with`]: a file that would not fly is refused.

use firmware_example::flash::sim::SimFlash;
use firmware_example::signature::KeyPolicy;
use firmware_example::slots::{image_sequence, Region, Slots, CRC32, SLOTS};
use firmware_example::trailer::{encode, State, TRAILER_LEN};

/// Bytes per HEX data record.
pub const RECORD_DATA_BYTES: usize = 16;

/// Why no flash image was made.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum FlashImageError {
    /// `--base` is not where a slot starts.
    #[error("--base {base:#x} is not a slot start (slot A {a:#x}, slot B {b:#x})", a = SLOTS[0].offset, b = SLOTS[1].offset)]
    NotASlot {
        /// The address given.
        base: u64,
    },
    /// The image and its record do not fit a slot.
    #[error("{len} bytes do not fit a slot: at most {capacity} (the {slot} bytes of a slot minus its {TRAILER_LEN}-byte record)", slot = SLOTS[0].len)]
    TooLarge {
        /// Image bytes.
        len: usize,
        /// Slot capacity.
        capacity: usize,
    },
    /// The firmware's boot refused the laid-out slot.
    #[error("the flight computer would not boot it: {0}")]
    WouldNotBoot(String),
}

/// One slot's contents: the image at `region.offset`, the committed record at its trailer.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SlotImage<'a> {
    /// The slot.
    pub region: Region,
    /// The table or envelope, as uplinked.
    pub image: &'a [u8],
    /// The record's sequence: the envelope's signed one, or `raw_sequence` for a raw table.
    pub sequence: u32,
    /// The committed record's 32 bytes.
    pub record: [u8; TRAILER_LEN],
}

/// Lays `image` into the slot starting at `base`, with a committed record, and checks that the
/// firmware boots it under `keys` (and flies this slot).
pub fn slot_image<'a>(
    image: &'a [u8],
    base: u64,
    raw_sequence: u32,
    keys: KeyPolicy<'static>,
) -> Result<SlotImage<'a>, FlashImageError> {
    let region = *SLOTS.iter().find(|r| r.offset as u64 == base).ok_or(FlashImageError::NotASlot { base })?;
    if image.len() > region.capacity() {
        return Err(FlashImageError::TooLarge { len: image.len(), capacity: region.capacity() });
    }
    let sequence = image_sequence(image, raw_sequence);
    let len = image.len() as u32; // at most a slot's capacity
    let record = encode(sequence, len, CRC32.checksum(image), State::Confirmed);
    let slot = SlotImage { region, image, sequence, record };
    let (slots, _) = Slots::boot_with(SimFlash::from_bytes(&slot.flash_bytes()), &[], keys)
        .map_err(|(_, e)| FlashImageError::WouldNotBoot(e.to_string()))?;
    if slots.active_slot() != region.name {
        return Err(FlashImageError::WouldNotBoot(format!("slot {} boots instead", slots.active_slot())));
    }
    Ok(slot)
}

impl SlotImage<'_> {
    /// The whole flash as a blank unit holds it after programming this slot (the rest erased).
    pub fn flash_bytes(&self) -> Vec<u8> {
        let mut mem = vec![0xFF; firmware_example::flash::FLASH_BYTES];
        mem[self.region.offset..][..self.image.len()].copy_from_slice(self.image);
        mem[self.region.trailer_offset()..][..TRAILER_LEN].copy_from_slice(&self.record);
        mem
    }

    /// The Intel HEX text: an extended linear address record before each 64 KiB page used, data
    /// records of [`RECORD_DATA_BYTES`] for the image and the record (nothing for the erased bytes
    /// between), the end-of-file record.
    pub fn to_ihex(&self) -> Result<String, ihex::WriterError> {
        let mut records = Vec::new();
        let mut page = None;
        for (start, bytes) in [(self.region.offset, self.image), (self.region.trailer_offset(), &self.record[..])] {
            for (i, chunk) in bytes.chunks(RECORD_DATA_BYTES).enumerate() {
                let address = start + i * RECORD_DATA_BYTES; // 16-aligned: never crosses a page
                let upper = (address >> 16) as u16;
                if page != Some(upper) {
                    records.push(ihex::Record::ExtendedLinearAddress(upper));
                    page = Some(upper);
                }
                records.push(ihex::Record::Data { offset: address as u16, value: chunk.to_vec() });
            }
        }
        records.push(ihex::Record::EndOfFile);
        ihex::create_object_file_representation(&records)
    }
}
