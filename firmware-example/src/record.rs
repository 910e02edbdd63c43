//! The flight file: sensor frames and uplinked table images, in the order they happen.
//!
//! The host test writes it, the firmware reads it through semihosting, so the format is binary and
//! carries exact bits: the firmware decides on the very `f64` / `f32` values the host decides on,
//! and the cross-check can demand equal commands, not "close" ones. All numbers little-endian.
//!
//! ```text
//! file    = "AFLT" version:u8(=3) record*
//! record  = 'F' time_unix_s:i64 lat_deg:f64 lon_deg:f64 alt_m:f32 wind_east_mps:f32 wind_north_mps:f32   (37 bytes)
//!         | 'U' len:u32 image:[u8; len]                                                  (5 + len)
//!         | 'I' len:u32 cut:u32 image:[u8; len]                                          (9 + len)
//!         | 'R'                                                                          (1 byte)
//! ```
//!
//! `'I'` is an uplink interrupted by a board reset once `cut` of its bytes were programmed (the
//! rest of the image is lost); `'R'` resets the board (`SYSRESETREQ`) between events. After either,
//! the firmware boots again and continues with the next record. Version 1 had only `'F'` and `'U'`;
//! version 2's frames had no time (the reader takes version 3 only: a frame must say when it was
//! taken, since a time-sliced table decides with it).
//!
//! A frame is one GNSS fix — its time (UTC, whole seconds since 1970-01-01, two's complement, as
//! the time-sliced table's epoch), latitude, longitude and altitude above sea level — and the wind
//! measured on board as `(east, north)` m/s, the way the air moves (docs/architecture.md §2). A
//! static table ignores the time; a time-sliced one picks its slice with it
//! ([`AnyPolicy::decide_at`](policy_runtime::AnyPolicy::decide_at)). An uplink record carries the
//! table image exactly as the radio delivered it, damage included: the firmware must find out on
//! its own whether it is good. The file ends after a complete record; anything else is an error.

use core::fmt;

use policy_runtime::{Observation, Position};

/// First four bytes of a flight file.
pub const MAGIC: [u8; 4] = *b"AFLT";
/// Format version, the byte after [`MAGIC`].
pub const VERSION: u8 = 3;
/// The file header: [`MAGIC`] then [`VERSION`].
pub const HEADER: [u8; 5] = [MAGIC[0], MAGIC[1], MAGIC[2], MAGIC[3], VERSION];
/// Tag of a frame record.
pub const TAG_FRAME: u8 = b'F';
/// Tag of an uplink record.
pub const TAG_UPLINK: u8 = b'U';
/// Tag of an uplink cut by a reset.
pub const TAG_INTERRUPTED: u8 = b'I';
/// Tag of a board reset.
pub const TAG_RESET: u8 = b'R';
/// Bytes of a frame record after its tag.
pub const FRAME_LEN: usize = 36;

/// One sensor frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// GNSS time of the fix, UTC seconds since 1970-01-01.
    pub time_unix_s: i64,
    /// GNSS latitude, degrees north.
    pub lat_deg: f64,
    /// GNSS longitude, degrees east.
    pub lon_deg: f64,
    /// GNSS altitude, metres above sea level.
    pub alt_m: f32,
    /// Measured wind toward east, m/s.
    pub wind_east_mps: f32,
    /// Measured wind toward north, m/s.
    pub wind_north_mps: f32,
}

impl Frame {
    /// The runtime's observation for this frame (a lat/lon position).
    pub fn observation(&self) -> Observation {
        Observation {
            position: Position::LatLon { lat_deg: self.lat_deg, lon_deg: self.lon_deg },
            alt_m: self.alt_m,
            wind_east_mps: self.wind_east_mps,
            wind_north_mps: self.wind_north_mps,
        }
    }

    /// The whole record: tag and the 36 payload bytes.
    pub fn to_record(&self) -> [u8; 1 + FRAME_LEN] {
        let mut out = [0u8; 1 + FRAME_LEN];
        let parts: [&[u8]; 7] = [
            &[TAG_FRAME],
            &self.time_unix_s.to_le_bytes(),
            &self.lat_deg.to_le_bytes(),
            &self.lon_deg.to_le_bytes(),
            &self.alt_m.to_le_bytes(),
            &self.wind_east_mps.to_le_bytes(),
            &self.wind_north_mps.to_le_bytes(),
        ];
        let mut at = 0;
        for part in parts {
            for (dst, src) in out.iter_mut().skip(at).zip(part) {
                *dst = *src;
            }
            at += part.len();
        }
        out
    }

    /// Decodes the 36 payload bytes of a frame record.
    pub fn from_payload(b: &[u8; FRAME_LEN]) -> Frame {
        let (time, rest) = split::<8>(b);
        let (lat, rest) = split::<8>(rest);
        let (lon, rest) = split::<8>(rest);
        let (alt, rest) = split::<4>(rest);
        let (east, rest) = split::<4>(rest);
        let (north, _) = split::<4>(rest);
        Frame {
            time_unix_s: i64::from_le_bytes(time),
            lat_deg: f64::from_le_bytes(lat),
            lon_deg: f64::from_le_bytes(lon),
            alt_m: f32::from_le_bytes(alt),
            wind_east_mps: f32::from_le_bytes(east),
            wind_north_mps: f32::from_le_bytes(north),
        }
    }
}

/// The first `N` bytes of `b` (zero-padded if shorter) and the rest.
fn split<const N: usize>(b: &[u8]) -> ([u8; N], &[u8]) {
    let mut head = [0u8; N];
    for (dst, src) in head.iter_mut().zip(b) {
        *dst = *src;
    }
    (head, b.get(N..).unwrap_or(&[]))
}

/// The 5 bytes that start an uplink record of `len` image bytes; the image follows.
pub fn uplink_record_header(len: u32) -> [u8; 5] {
    let l = len.to_le_bytes();
    [TAG_UPLINK, l[0], l[1], l[2], l[3]]
}

/// The 9 bytes that start an uplink record of `len` image bytes during which the board resets
/// once `cut` bytes are programmed; the image follows.
pub fn interrupted_record_header(len: u32, cut: u32) -> [u8; 9] {
    let (l, c) = (len.to_le_bytes(), cut.to_le_bytes());
    [TAG_INTERRUPTED, l[0], l[1], l[2], l[3], c[0], c[1], c[2], c[3]]
}

/// One event of a flight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// A sensor frame: decide a command.
    Frame(Frame),
    /// A table image of `len` bytes arrives over the uplink; its bytes follow through
    /// [`Source::payload`].
    Uplink {
        /// Bytes the link delivers.
        len: u32,
        /// What happened on the link, for the log ("" when unknown, as for a file).
        note: &'static str,
        /// The board resets once this many bytes are programmed (`None`: no reset).
        reset_after: Option<u32>,
    },
    /// The board resets (`SYSRESETREQ`).
    Reset,
}

/// Where a flight's events come from: the embedded flight or a flight file.
pub trait Source {
    /// Read error.
    type Error: fmt::Debug;
    /// The next event, or `None` at the end of the flight. Unread payload of a previous uplink is
    /// skipped.
    fn next_event(&mut self) -> Result<Option<Event>, Self::Error>;
    /// Fills `buf` with the next payload bytes of the current uplink; returns how many (0 once the
    /// payload is exhausted).
    fn payload(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error>;
}

/// A byte stream (a semihosting file on the target, a slice on the host).
pub trait ByteSource {
    /// Read error.
    type Error: fmt::Debug;
    /// Reads up to `buf.len()` bytes; 0 means the end of the stream.
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error>;
}

impl ByteSource for &[u8] {
    type Error = core::convert::Infallible;
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        let n = buf.len().min(self.len());
        let (head, rest) = self.split_at(n);
        for (dst, src) in buf.iter_mut().zip(head) {
            *dst = *src;
        }
        *self = rest;
        Ok(n)
    }
}

/// Why a flight file could not be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReadError<E> {
    /// The underlying stream failed.
    Io(E),
    /// The file does not start with [`HEADER`].
    BadHeader,
    /// A record starts with an unknown tag.
    BadTag(u8),
    /// The file ends inside a record.
    Truncated,
}

impl<E: fmt::Display> fmt::Display for ReadError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::Io(e) => write!(f, "read error: {e}"),
            ReadError::BadHeader => f.write_str("not a flight file (bad header)"),
            ReadError::BadTag(t) => write!(f, "unknown record tag {t:#04x}"),
            ReadError::Truncated => f.write_str("file ends inside a record"),
        }
    }
}

/// Reads a flight file record by record, without buffering more than one frame.
#[derive(Debug)]
pub struct RecordReader<S> {
    src: S,
    /// Payload bytes of the current uplink not yet read.
    pending: u32,
}

impl<S: ByteSource> RecordReader<S> {
    /// Checks the header and returns a reader positioned at the first record.
    pub fn new(mut src: S) -> Result<Self, ReadError<S::Error>> {
        let mut header = [0u8; HEADER.len()];
        let n = read_full(&mut src, &mut header)?;
        if n != header.len() || header != HEADER {
            return Err(ReadError::BadHeader);
        }
        Ok(RecordReader { src, pending: 0 })
    }
}

/// Reads until `buf` is full or the stream ends; returns the bytes read.
fn read_full<S: ByteSource>(src: &mut S, buf: &mut [u8]) -> Result<usize, ReadError<S::Error>> {
    let mut filled = 0;
    while let Some(rest) = buf.get_mut(filled..) {
        if rest.is_empty() {
            break;
        }
        let n = src.read(rest).map_err(ReadError::Io)?;
        if n == 0 {
            break;
        }
        filled += n;
    }
    Ok(filled)
}

/// Reads exactly `buf.len()` bytes, or fails with [`ReadError::Truncated`].
fn read_exact<S: ByteSource>(src: &mut S, buf: &mut [u8]) -> Result<(), ReadError<S::Error>> {
    if read_full(src, buf)? == buf.len() {
        Ok(())
    } else {
        Err(ReadError::Truncated)
    }
}

impl<S: ByteSource> Source for RecordReader<S> {
    type Error = ReadError<S::Error>;

    fn next_event(&mut self) -> Result<Option<Event>, Self::Error> {
        let mut skip = [0u8; 64];
        while self.pending > 0 {
            let n = self.payload(&mut skip)?;
            if n == 0 {
                return Err(ReadError::Truncated);
            }
        }
        let mut tag = [0u8; 1];
        if read_full(&mut self.src, &mut tag)? == 0 {
            return Ok(None);
        }
        match tag[0] {
            TAG_FRAME => {
                let mut payload = [0u8; FRAME_LEN];
                read_exact(&mut self.src, &mut payload)?;
                Ok(Some(Event::Frame(Frame::from_payload(&payload))))
            }
            TAG_UPLINK => {
                let mut len = [0u8; 4];
                read_exact(&mut self.src, &mut len)?;
                self.pending = u32::from_le_bytes(len);
                Ok(Some(Event::Uplink { len: self.pending, note: "", reset_after: None }))
            }
            TAG_INTERRUPTED => {
                let (mut len, mut cut) = ([0u8; 4], [0u8; 4]);
                read_exact(&mut self.src, &mut len)?;
                read_exact(&mut self.src, &mut cut)?;
                self.pending = u32::from_le_bytes(len);
                let reset_after = Some(u32::from_le_bytes(cut));
                Ok(Some(Event::Uplink { len: self.pending, note: "", reset_after }))
            }
            TAG_RESET => Ok(Some(Event::Reset)),
            other => Err(ReadError::BadTag(other)),
        }
    }

    fn payload(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        let want = buf.len().min(usize::try_from(self.pending).unwrap_or(usize::MAX));
        let Some(chunk) = buf.get_mut(..want) else { return Ok(0) };
        read_exact(&mut self.src, chunk)?;
        // `want ≤ pending`, so this neither underflows nor truncates.
        self.pending -= want as u32;
        Ok(want)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(i: u32) -> Frame {
        Frame {
            time_unix_s: i64::MIN + i64::from(i),
            lat_deg: 35.6 + f64::from(i) * 1e-3,
            lon_deg: -96.3 - f64::from(i) * 1e-3,
            alt_m: 19_400.0 + i as f32,
            wind_east_mps: -3.25,
            wind_north_mps: f32::NAN,
        }
    }

    #[test]
    fn frames_and_uplinks_round_trip() {
        let mut file = HEADER.to_vec();
        file.extend_from_slice(&frame(1).to_record());
        file.extend_from_slice(&uplink_record_header(3));
        file.extend_from_slice(&[7, 8, 9]);
        file.extend_from_slice(&uplink_record_header(2));
        file.extend_from_slice(&[1, 2]);
        file.extend_from_slice(&frame(2).to_record());
        file.push(TAG_RESET);
        file.extend_from_slice(&interrupted_record_header(3, 2));
        file.extend_from_slice(&[4, 5, 6]);
        let mut reader = RecordReader::new(&file[..]).unwrap();
        let Some(Event::Frame(f)) = reader.next_event().unwrap() else { panic!() };
        assert_eq!((f.time_unix_s, f.lat_deg), (i64::MIN + 1, frame(1).lat_deg));
        assert_eq!(f.wind_east_mps, -3.25);
        assert!(f.wind_north_mps.is_nan());
        assert_eq!(reader.next_event().unwrap(), Some(Event::Uplink { len: 3, note: "", reset_after: None }));
        let mut buf = [0u8; 2];
        assert_eq!(reader.payload(&mut buf).unwrap(), 2);
        assert_eq!(buf, [7, 8]);
        assert_eq!(reader.payload(&mut buf).unwrap(), 1);
        assert_eq!(reader.payload(&mut buf).unwrap(), 0);
        // The second uplink's payload is never read: next_event skips it.
        assert_eq!(reader.next_event().unwrap(), Some(Event::Uplink { len: 2, note: "", reset_after: None }));
        let Some(Event::Frame(f)) = reader.next_event().unwrap() else { panic!() };
        assert_eq!((f.time_unix_s, f.alt_m), (i64::MIN + 2, 19_402.0));
        assert_eq!(reader.next_event().unwrap(), Some(Event::Reset));
        assert_eq!(reader.next_event().unwrap(), Some(Event::Uplink { len: 3, note: "", reset_after: Some(2) }));
        assert_eq!(reader.payload(&mut buf).unwrap(), 2);
        assert_eq!(buf, [4, 5]);
        assert_eq!(reader.next_event().unwrap(), None);
    }

    #[test]
    fn a_frame_record_is_laid_out_as_documented() {
        let f = Frame {
            time_unix_s: 925_776_000, // 1999-05-04T00:00:00Z
            lat_deg: 35.6,
            lon_deg: -96.3,
            alt_m: 19_400.0,
            wind_east_mps: 0.0,
            wind_north_mps: -3.0,
        };
        let r = f.to_record();
        assert_eq!(r.len(), 37);
        // 'F', then 925 776 000 = 0x372E_3880 as 8 bytes little-endian, then 35.6 as an f64 (the
        // worked example of table-format.md has the same 8 bytes), the rest as documented.
        assert_eq!(r[..17], [b'F', 0x80, 0x38, 0x2E, 0x37, 0, 0, 0, 0, 0xCD, 0xCC, 0xCC, 0xCC, 0xCC, 0xCC, 0x41, 0x40]);
        assert_eq!(r[25..29], [0x00, 0x90, 0x97, 0x46]); // 19 400.0 as an f32
        assert_eq!(r[33..37], (-3.0f32).to_le_bytes());
        let payload: &[u8; FRAME_LEN] = r[1..].try_into().unwrap();
        assert_eq!(Frame::from_payload(payload), f);
    }

    #[test]
    fn bad_files_are_errors() {
        assert_eq!(RecordReader::new(&b"AFLT\x01"[..]).unwrap_err(), ReadError::BadHeader);
        // Version 2, whose frames had no time, is not read as version 3.
        assert_eq!(RecordReader::new(&b"AFLT\x02"[..]).unwrap_err(), ReadError::BadHeader);
        assert_eq!(RecordReader::new(&b"AFL"[..]).unwrap_err(), ReadError::BadHeader);
        let mut file = HEADER.to_vec();
        file.push(b'X');
        assert_eq!(RecordReader::new(&file[..]).unwrap().next_event(), Err(ReadError::BadTag(b'X')));
        let mut file = HEADER.to_vec();
        file.extend_from_slice(&frame(0).to_record()[..20]);
        assert_eq!(RecordReader::new(&file[..]).unwrap().next_event(), Err(ReadError::Truncated));
        let mut file = HEADER.to_vec();
        file.extend_from_slice(&uplink_record_header(10));
        file.extend_from_slice(&[0; 4]);
        let mut reader = RecordReader::new(&file[..]).unwrap();
        reader.next_event().unwrap();
        assert_eq!(reader.next_event(), Err(ReadError::Truncated));
    }
}
