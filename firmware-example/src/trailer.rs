//! The slot record: an MCUboot-style trailer in the last [`TRAILER_LEN`] bytes of each slot, one
//! field per flash word, so that every change is one word program and no change needs an erase.
//!
//! | offset in trailer | field | written | value |
//! |---|---|---|---|
//! | 0  | `len`       | 1st | image length, bytes |
//! | 4  | `crc`       | 2nd | CRC-32/ISO-HDLC of the `len` image bytes as received |
//! | 8  | `seq`       | 3rd | sequence number: the factory table is 0, each activated uplink one more |
//! | 12 | `written`   | 4th | [`WRITTEN`]: the three fields above are complete |
//! | 16 | `validated` | 5th | [`VALIDATED`]: the image passed every validation stage in place |
//! | 20 | `confirmed` | 6th | [`CONFIRMED`]: **the commit point**; the slot may boot |
//! | 24, 28 | reserved | — | erased (`0xFFFFFFFF`) |
//!
//! All words little-endian. Before the record is written the whole slot (image and trailer) is
//! erased, so each word goes from `0xFFFFFFFF` to its value in one program. Power can fail during
//! any program; a half-programmed word holds its target value with only some of the bits that had
//! to clear cleared, so it never equals the target. Because the words are written in the order
//! above, a `confirmed` word equal to [`CONFIRMED`] proves the five writes before it completed:
//! that one word program is the commit. A slot boots only if its record is complete
//! ([`State::Confirmed`]) *and* its image validates again (CRC and the runtime's full check).

use crate::flash::{ERASED_WORD, WORD};

/// Bytes of the trailer at the end of a slot: eight words.
pub const TRAILER_LEN: usize = 8 * WORD;

/// Offset of the `len` word in the trailer.
pub const LEN_AT: usize = 0;
/// Offset of the `crc` word.
pub const CRC_AT: usize = 4;
/// Offset of the `seq` word.
pub const SEQ_AT: usize = 8;
/// Offset of the `written` state word.
pub const WRITTEN_AT: usize = 12;
/// Offset of the `validated` state word.
pub const VALIDATED_AT: usize = 16;
/// Offset of the `confirmed` state word: the commit point.
pub const CONFIRMED_AT: usize = 20;

/// The `written` word's value, `"WRIT"` in ASCII.
pub const WRITTEN: u32 = u32::from_le_bytes(*b"WRIT");
/// The `validated` word's value, `"VALD"`.
pub const VALIDATED: u32 = u32::from_le_bytes(*b"VALD");
/// The `confirmed` word's value, `"CONF"`.
pub const CONFIRMED: u32 = u32::from_le_bytes(*b"CONF");

/// How far a record got.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum State {
    /// No state word holds its value (an erased slot, or one whose record was cut short).
    None,
    /// `len`, `crc` and `seq` are complete.
    Written,
    /// The image was validated in place.
    Validated,
    /// Committed: the slot may boot.
    Confirmed,
}

impl State {
    /// Lower-case name for the log.
    pub fn name(self) -> &'static str {
        match self {
            State::None => "no record",
            State::Written => "written",
            State::Validated => "validated",
            State::Confirmed => "confirmed",
        }
    }
}

/// A decoded trailer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Record {
    /// Image length, bytes.
    pub len: u32,
    /// CRC-32 of the image.
    pub crc: u32,
    /// Sequence number.
    pub seq: u32,
    /// How far the record got: the last state word in the chain written → validated → confirmed
    /// that holds its value with all the earlier ones holding theirs.
    pub state: State,
}

/// The trailer bytes of a record in `state` (later state words and the reserved ones erased), as
/// the firmware leaves them in flash: for the host to build slot images.
pub fn encode(seq: u32, len: u32, crc: u32, state: State) -> [u8; TRAILER_LEN] {
    let mut words = [ERASED_WORD; TRAILER_LEN / WORD];
    if state >= State::Written {
        words[LEN_AT / WORD] = len;
        words[CRC_AT / WORD] = crc;
        words[SEQ_AT / WORD] = seq;
        words[WRITTEN_AT / WORD] = WRITTEN;
    }
    if state >= State::Validated {
        words[VALIDATED_AT / WORD] = VALIDATED;
    }
    if state >= State::Confirmed {
        words[CONFIRMED_AT / WORD] = CONFIRMED;
    }
    let mut out = [0u8; TRAILER_LEN];
    for (chunk, word) in out.chunks_exact_mut(WORD).zip(words) {
        chunk.copy_from_slice(&word.to_le_bytes());
    }
    out
}

/// Decodes trailer bytes.
pub fn decode(bytes: &[u8; TRAILER_LEN]) -> Record {
    let word = |at: usize| {
        let mut w = [0u8; WORD];
        if let Some(b) = bytes.get(at..at + WORD) {
            w.copy_from_slice(b);
        }
        u32::from_le_bytes(w)
    };
    let chain = [
        (WRITTEN_AT, WRITTEN, State::Written),
        (VALIDATED_AT, VALIDATED, State::Validated),
        (CONFIRMED_AT, CONFIRMED, State::Confirmed),
    ];
    let mut state = State::None;
    for (at, value, reached) in chain {
        if word(at) != value {
            break;
        }
        state = reached;
    }
    Record { len: word(LEN_AT), crc: word(CRC_AT), seq: word(SEQ_AT), state }
}

/// Whether the commit word holds [`CONFIRMED`] (whatever the rest says): a table was committed to
/// this slot and the slot has not been erased since.
pub fn committed(bytes: &[u8; TRAILER_LEN]) -> bool {
    bytes.get(CONFIRMED_AT..CONFIRMED_AT + WORD) == Some(&CONFIRMED.to_le_bytes()[..])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_is_the_documented_one() {
        let t = encode(7, 2248, 0xDEAD_BEEF, State::Confirmed);
        // Hand-written bytes: 2248 = 0x08C8, "WRIT", "VALD", "CONF", two erased words.
        let want: [u8; 32] = [
            0xC8, 0x08, 0, 0, 0xEF, 0xBE, 0xAD, 0xDE, 7, 0, 0, 0, b'W', b'R', b'I', b'T', b'V', b'A', b'L', b'D', b'C',
            b'O', b'N', b'F', 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF,
        ];
        assert_eq!(t, want);
        assert_eq!(decode(&t), Record { len: 2248, crc: 0xDEAD_BEEF, seq: 7, state: State::Confirmed });
        assert!(committed(&t));
        let w = encode(7, 2248, 1, State::Written);
        assert_eq!(&w[16..], &[0xFF; 16]);
        assert_eq!(decode(&w).state, State::Written);
        assert_eq!(decode(&[0xFF; 32]).state, State::None);
        assert_eq!(decode(&[0; 32]).state, State::None);
    }

    #[test]
    fn a_state_word_counts_only_after_the_earlier_ones() {
        let mut t = encode(1, 100, 2, State::Confirmed);
        t[VALIDATED_AT] ^= 0x01; // a half-programmed `validated` word: one bit not yet cleared
        assert_eq!(decode(&t).state, State::Written);
        assert!(committed(&t), "the commit word alone is not a bootable record");
        let mut t = encode(1, 100, 2, State::Confirmed);
        t[CONFIRMED_AT + 3] |= 0x80;
        assert_eq!((decode(&t).state, committed(&t)), (State::Validated, false));
    }
}
