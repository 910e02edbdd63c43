//! The flight embedded in the image, replayed when no flight file is given (`cargo fw`).
//!
//! The story: the aerostat leaves start point SP2 (cell 5,4) at the station altitude, 19 400 m,
//! on the default 3D table, and drifts north-east along the planner's most likely path toward the
//! goal cell (10,10). Then the ballonet fan is reported faulty and the ground re-plans in 2D
//! (altitude hold) and uplinks the default scenario's 2D table ([`UPLINK_TABLE`]). The first
//! transfer arrives intact and is activated; a commanded reset follows, after which the board boots
//! on the 2D table, the newest committed one; the operators resend it twice more, and the link
//! flips one byte of the second copy and drops out halfway through the third: both are rejected
//! and the 2D table keeps flying. The winds are the planner's gridded mean winds at those cells
//! and layers (`planner-host wind`); two frames are deliberately outside the envelope (a layer
//! the 2D table does not cover, a fix outside the grid), and the last is a calm, too weak to have a
//! direction, which the table answers with the command of its calm observation.
//!
//! The ground copy of the uplink lives in flash; the "radio" ([`Embedded`]) hands it over in
//! packets and applies the link damage, as a real link would, before the firmware sees a byte.

use core::convert::Infallible;

use crate::record::{Event, Frame, Source};
use crate::UPLINK_TABLE;

/// What the link does to an uplinked image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Link {
    /// Delivered as sent.
    Intact,
    /// Byte `offset` arrives XOR `mask`.
    Flip {
        /// Position of the damaged byte.
        offset: usize,
        /// Bits flipped.
        mask: u8,
    },
    /// Only the first `len` bytes arrive.
    Cut {
        /// Bytes delivered.
        len: usize,
    },
}

impl Link {
    fn note(self) -> &'static str {
        match self {
            Link::Intact => "",
            Link::Flip { .. } => "one byte flipped in transit",
            Link::Cut { .. } => "link lost mid-transfer",
        }
    }
}

/// One step of the embedded flight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// A sensor frame.
    Frame(Frame),
    /// The ground station sends its table image over a link that does this to it.
    Uplink(Link),
    /// The board resets (`SYSRESETREQ`), as after a watchdog or a commanded reset.
    Reset,
}

/// Launch of the embedded flight, UTC seconds since 1970-01-01: 1999-05-04T00:00:00Z, the time of
/// the default scenario's soundings. The static tables it flies ignore the time; the frames carry it
/// as a GNSS receiver would.
pub const LAUNCH_UNIX_S: i64 = 925_776_000;

/// A frame `minutes` after [`LAUNCH_UNIX_S`].
const fn frame(minutes: i64, lat_deg: f64, lon_deg: f64, alt_m: f32, wind_east_mps: f32, wind_north_mps: f32) -> Step {
    let time_unix_s = LAUNCH_UNIX_S + 60 * minutes;
    Step::Frame(Frame { time_unix_s, lat_deg, lon_deg, alt_m, wind_east_mps, wind_north_mps })
}

/// The embedded flight (see the module doc).
pub const DEFAULT_FLIGHT: &[Step] = &[
    // SP2 and the most likely path north-east, station altitude, 3D table (slot A).
    frame(0, 34.49973, -97.39239, 19_400.0, 1.80, 2.91),
    frame(20, 34.67959, -97.17118, 19_400.0, 1.75, 2.92),
    frame(40, 34.85945, -96.94997, 19_400.0, 1.69, 2.92),
    frame(60, 35.03932, -96.72877, 19_360.0, 1.63, 2.93),
    frame(80, 35.03932, -96.72877, 19_000.0, 1.34, 2.95),
    // The 2D re-plan goes up, and the 3D table hands over to it.
    Step::Uplink(Link::Intact),
    frame(100, 35.21918, -96.50756, 19_400.0, 1.56, 2.93),
    frame(120, 35.21918, -96.50756, 19_000.0, 1.19, 2.93),
    // A commanded reset: the board boots again on the newest committed table, the 2D one in slot B.
    Step::Reset,
    // A resend with a flipped byte in the packed entries, then one cut off halfway.
    Step::Uplink(Link::Flip { offset: 1500, mask: 0x10 }),
    frame(140, 35.39905, -96.50756, 19_420.0, 1.49, 2.92),
    Step::Uplink(Link::Cut { len: 1024 }),
    frame(160, 35.39905, -96.50756, 19_380.0, 1.49, 2.92),
    // East of the goal, in the goal cell (station keeping), a GNSS glitch far outside the grid,
    // and east of the goal again in a calm too weak to have a direction (the calm observation).
    frame(180, 35.57891, -96.06514, 19_400.0, 1.43, 2.92),
    frame(200, 35.60000, -96.30000, 19_400.0, 1.42, 2.92),
    frame(220, 38.20000, -96.30000, 19_400.0, 1.42, 2.92),
    frame(240, 35.57891, -96.06514, 19_400.0, 0.20, 0.10),
];

/// The embedded flight as a [`Source`]: frames as they are, uplinks streamed from the ground copy
/// through the link.
#[derive(Debug)]
pub struct Embedded<'a> {
    steps: &'a [Step],
    ground: &'a [u8],
    next: usize,
    /// The uplink in progress: link, bytes delivered so far, bytes the link delivers in all.
    transfer: Option<(Link, usize, usize)>,
}

impl<'a> Embedded<'a> {
    /// `steps` with uplinks of `ground`.
    pub fn new(steps: &'a [Step], ground: &'a [u8]) -> Self {
        Embedded { steps, ground, next: 0, transfer: None }
    }

    /// [`DEFAULT_FLIGHT`] with uplinks of [`UPLINK_TABLE`].
    pub fn default_flight() -> Embedded<'static> {
        Embedded::new(DEFAULT_FLIGHT, UPLINK_TABLE)
    }

    /// The bytes the link delivers for `link`: what the firmware should find in the slot.
    pub fn delivered_len(&self, link: Link) -> usize {
        match link {
            Link::Cut { len } => len.min(self.ground.len()),
            Link::Intact | Link::Flip { .. } => self.ground.len(),
        }
    }
}

impl Source for Embedded<'_> {
    type Error = Infallible;

    fn next_event(&mut self) -> Result<Option<Event>, Infallible> {
        self.transfer = None;
        let Some(step) = self.steps.get(self.next) else { return Ok(None) };
        self.next += 1;
        Ok(Some(match *step {
            Step::Frame(f) => Event::Frame(f),
            Step::Uplink(link) => {
                let len = self.delivered_len(link);
                self.transfer = Some((link, 0, len));
                Event::Uplink { len: u32::try_from(len).unwrap_or(u32::MAX), note: link.note(), reset_after: None }
            }
            Step::Reset => Event::Reset,
        }))
    }

    fn payload(&mut self, buf: &mut [u8]) -> Result<usize, Infallible> {
        let Some((link, sent, len)) = self.transfer.as_mut() else { return Ok(0) };
        let chunk = self.ground.get(*sent..*len).unwrap_or(&[]);
        let n = chunk.len().min(buf.len());
        for (i, (dst, src)) in buf.iter_mut().zip(chunk).enumerate() {
            *dst = match *link {
                Link::Flip { offset, mask } if *sent + i == offset => *src ^ mask,
                _ => *src,
            };
        }
        *sent += n;
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::fly;
    use crate::flash::sim::SimFlash;

    #[test]
    fn the_link_damages_exactly_what_it_says() {
        let ground: Vec<u8> = (0..200u8).collect();
        let steps = [
            Step::Uplink(Link::Intact),
            Step::Uplink(Link::Flip { offset: 70, mask: 0x81 }),
            Step::Uplink(Link::Cut { len: 90 }),
        ];
        let mut src = Embedded::new(&steps, &ground);
        let mut got = Vec::new();
        while let Some(Event::Uplink { len, .. }) = src.next_event().unwrap() {
            let mut bytes = Vec::new();
            let mut buf = [0u8; 64];
            loop {
                let n = src.payload(&mut buf).unwrap();
                if n == 0 {
                    break;
                }
                bytes.extend_from_slice(&buf[..n]);
            }
            assert_eq!(bytes.len(), len as usize);
            got.push(bytes);
        }
        assert_eq!(got[0], ground);
        let diff: Vec<usize> = (0..200).filter(|&i| got[1][i] != ground[i]).collect();
        assert_eq!((diff, got[1][70]), (vec![70], 70 ^ 0x81));
        assert_eq!(got[2], ground[..90]);
    }

    /// The whole embedded flight on the bench, from a QEMU-fresh (zeroed) flash: the factory table
    /// is installed, the 2D table activated and kept across the reset, the two damaged copies
    /// rejected while it keeps serving.
    #[test]
    fn default_flight_replays_on_the_bench() {
        let mut log = String::new();
        let flash = SimFlash::from_bytes(&[]);
        let Ok((sum, _)) = fly(flash, crate::DEFAULT_TABLE, Embedded::default_flight, &mut log) else {
            panic!("{log}")
        };
        assert_eq!((sum.frames, sum.uplinks, sum.accepted, sum.rejected, sum.resets), (13, 3, 1, 2, 1), "{log}");
        assert_eq!((sum.commands, sum.errors), (11, 2), "{log}");
        let boots: Vec<&str> = log.lines().filter(|l| l.starts_with("boot: slot")).collect();
        assert!(log.starts_with("boot: factory table installed in slot A, sequence 0\n"), "{log}");
        assert!(boots[0].starts_with("boot: slot A active, sequence 0,"), "{log}");
        assert!(boots[1].starts_with("boot: slot B active, sequence 1,"), "{log}");
        assert!(boots[1].ends_with("slot A standby, sequence 0, table crc=0xb22d42f4"), "{log}");
        let uplinks: Vec<&str> = log.lines().filter(|l| l.starts_with("uplink")).collect();
        assert!(uplinks[0].contains("-> slot B: accepted, sequence 1,"), "{log}");
        assert!(uplinks[1].contains("-> slot A: rejected at crc"), "{log}");
        assert!(uplinks[2].contains("-> slot A: rejected at crc"), "{log}");
        assert!(uplinks[2].contains("active slot B"), "{log}");
        assert!(log.contains("error OutsideGrid") && log.contains(" obs=calm cmd "), "{log}");
        assert!(log.contains("slot=B error OutsideBand"), "{log}");
    }
}
