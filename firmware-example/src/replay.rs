//! The flight replay: every frame decided by the active table, every uplink received into the
//! inactive slot and validated, one log line each.
//!
//! # Output (one line per event; the host test parses these exactly)
//! ```text
//! boot: factory table installed in slot A, sequence 0
//! boot: slot A active, sequence 0, table crc=0x1a2b3c4d grid 21x21x11, 43659 states; slot B uncommitted (no record)
//! frame 0: slot=A obs=1 cmd action=12 thr=0.707,0.707,0.000,0.000 ballonet=Hold
//! frame 1: slot=A obs=calm cmd action=17 thr=0.000,1.000,0.000,0.000 ballonet=Hold
//! frame 2: slot=A error OutsideGrid
//! uplink 1: 2027 bytes -> slot B: accepted, sequence 1, table crc=0x5e6f7a8b grid 21x21x1; active slot B
//! uplink 2: 2027 bytes (one byte flipped in transit) -> slot A: rejected at crc: stored 0x5e6f7a8b, computed 0x0badc0de; active slot B crc=0x5e6f7a8b keeps serving
//! uplink 3: 2027 bytes -> slot A: reset after 1024 bytes
//! reset 1: SYSRESETREQ
//! boot: slot B active, sequence 1, table crc=0x5e6f7a8b grid 21x21x1, 3969 states; slot A uncommitted (no record)
//! resume: after reset 1, at event 16
//! uplink 4: 9120 bytes -> slot A: accepted, sequence 2, table crc=0x0c1d2e3f grid 21x21x1, 6 slices of 3600 s from t=925776000; active slot A
//! frame 13: slot=A t=925779600 slice=1 obs=3 cmd action=17 thr=0.000,1.000,0.000,0.000 ballonet=Hold
//! frame 14: slot=A t=925775999 error BeforeEpoch
//! frame 15: slot=A t=925797600 error AfterHorizon
//! frame 16: slot=A t=925783200 slice=2 error OutsideGrid
//! end: 17 frames (11 commands, 6 errors), 4 uplinks (2 accepted, 1 rejected, 1 cut by a reset), 1 resets
//! ```
//! - `frame N` counts frames from 0; `slot` is the slot whose table decided.
//! - `t`, only when a time-sliced (format version 3) table decides: the frame's GNSS time (UTC
//!   seconds since 1970-01-01), then `slice=k`, the table's slice for that time, when it lies in the
//!   horizon (`BeforeEpoch` before the epoch, `AfterHorizon` at or after its end are the runtime's
//!   errors, logged like the others). A static table ignores the time, and its frame lines have no
//!   `t` (they are those of a flight file without times).
//! - `obs`: the observation the runtime quantised the measured wind to, its sector `0`–`7` or `calm`
//!   (slower than the table's threshold; the table has a command for it like for any sector).
//! - `cmd`: the [`Command`]'s MDP action index (255 = station keeping), the four throttles
//!   `north,east,south,west` with three decimals, and the ballonet command's name.
//! - `error`: the runtime's [`DecideError`](policy_runtime::DecideError) variant (outside the grid or
//!   band, not finite, and for a time-sliced table outside its horizon); the flight software's
//!   fallback is its own business, not the table's.
//! - `uplink K` counts uplinks from 1, with the bytes the link delivered and the target slot; an
//!   accepted one gets the next sequence number. A time-sliced table's `boot` and `accepted` lines
//!   add its time axis after the grid (`, S slices of B s from t=EPOCH`, what
//!   [`write_time_axis`] writes); a static table's lines are unchanged.
//! - `reset N`: the flight reset the board (between events, or during an uplink after the bytes
//!   shown); the board boots again (the `boot` lines) and continues at the next event (`resume`),
//!   the counts carried across the reset.

use core::fmt::{self, Write};

use policy_runtime::{AnyPolicy, Command, CALM};

use crate::boot::BootReport;
use crate::flash::Flash;
use crate::record::{Event, Source};
use crate::slots::Slots;

/// Bytes per uplink packet: the radio hands the flight software one packet at a time and each is
/// programmed into the inactive slot before the next arrives. This is the only uplink buffer.
pub const PACKET_LEN: usize = 64;

/// Counts of a finished replay.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Summary {
    /// Frames replayed.
    pub frames: u32,
    /// Frames that gave a command.
    pub commands: u32,
    /// Frames that gave an error.
    pub errors: u32,
    /// Uplinks received.
    pub uplinks: u32,
    /// Uplinks activated.
    pub accepted: u32,
    /// Uplinks rejected.
    pub rejected: u32,
    /// Uplinks cut short by a board reset.
    pub interrupted: u32,
    /// Board resets.
    pub resets: u32,
}

/// Why a replay stopped early.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplayError<E> {
    /// The flight source failed (a bad or truncated flight file).
    Source(E),
    /// The console failed.
    Output,
}

impl<E: fmt::Display> fmt::Display for ReplayError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReplayError::Source(e) => write!(f, "flight source: {e}"),
            ReplayError::Output => f.write_str("console write failed"),
        }
    }
}

impl<E> From<fmt::Error> for ReplayError<E> {
    fn from(_: fmt::Error) -> Self {
        ReplayError::Output
    }
}

/// Writes the observation part of a frame line: `obs=0 `…`obs=7 ` or `obs=calm `.
pub fn write_observation<W: Write>(out: &mut W, observation: u8) -> fmt::Result {
    if observation == CALM {
        out.write_str("obs=calm ")
    } else {
        write!(out, "obs={observation} ")
    }
}

/// Writes the command part of a frame line: `cmd action=… thr=n,e,s,w ballonet=…`.
pub fn write_command<W: Write>(out: &mut W, c: &Command) -> fmt::Result {
    write!(out, "cmd action={} thr=", c.action)?;
    for (i, t) in c.throttle.iter().enumerate() {
        if i > 0 {
            out.write_char(',')?;
        }
        write_unit(out, *t)?;
    }
    write!(out, " ballonet={:?}", c.ballonet)
}

/// Writes a throttle in [0, 1] with three decimals, rounded half up (`0.707` for 1/√2).
///
/// Integer formatting instead of `{:.3}`: core's float formatting (Grisu with a Dragon fallback
/// and their tables) would be about a third of the code in the image. A checked table's throttles
/// are finite and in [0, 1]; anything else prints as `nan`.
pub fn write_unit<W: Write>(out: &mut W, t: f32) -> fmt::Result {
    if !(0.0..=1.0).contains(&t) {
        return out.write_str("nan");
    }
    // t·1000 + 0.5 lies in [0.5, 1000.5], so the conversion neither saturates nor wraps.
    let milli = (t * 1000.0 + 0.5) as u32;
    write!(out, "{}.{:03}", milli / 1000, milli % 1000)
}

/// The time axis of a time-sliced table, `, S slices of B s from t=EPOCH` (its slice count, bin
/// length in seconds and epoch in UTC seconds since 1970-01-01); nothing for a static table.
pub fn write_time_axis<W: Write>(out: &mut W, policy: &AnyPolicy<'_>) -> fmt::Result {
    match policy.sliced() {
        Some(p) => {
            write!(out, ", {} slices of {} s from t={}", p.slice_count(), p.table().bin_s, p.table().epoch_unix_s)
        }
        None => Ok(()),
    }
}

/// The boot lines: the factory install if there was one, then the slot that flies and the other.
pub fn write_boot<F: Flash, W: Write>(out: &mut W, slots: &Slots<F>, report: &BootReport) -> fmt::Result {
    if report.factory_installed {
        writeln!(out, "boot: factory table installed in slot A, sequence 0")?;
    }
    let p = slots.policy();
    let g = p.grid();
    write!(
        out,
        "boot: slot {} active, sequence {}, table crc={:#010x} grid {}x{}x{}, {} states",
        slots.active_slot(),
        slots.sequence(),
        p.crc32(),
        g.nx,
        g.ny,
        g.nz,
        p.state_count(),
    )?;
    write_time_axis(out, p)?;
    writeln!(out, "; slot {} {}", slots.inactive_slot(), report.slots[1 - slots.active()])
}

/// Where a replay continues after a reset: the events already replayed and the counts so far. The
/// board keeps it across the reset (`board`'s reset log).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Resume {
    /// Events consumed, the one that reset the board included.
    pub events: u32,
    /// The counts so far.
    pub summary: Summary,
}

/// How a replay ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The flight is over.
    Finished(Summary),
    /// The flight asked for a board reset; continue from here after it.
    Reset(Resume),
}

/// Replays `source` on `slots` from `resume` (the default: the start), writing one line per event
/// and, at the end of the flight, the `end` line to `out`.
pub fn replay<F: Flash, S: Source, W: Write>(
    slots: &mut Slots<F>,
    source: &mut S,
    out: &mut W,
    resume: Resume,
) -> Result<End, ReplayError<S::Error>> {
    let mut sum = resume.summary;
    let mut events = 0u32;
    while events < resume.events {
        if source.next_event().map_err(ReplayError::Source)?.is_none() {
            break;
        }
        events += 1;
    }
    if resume.events > 0 {
        writeln!(out, "resume: after reset {}, at event {}", sum.resets, events)?;
    }
    let mut packet = [0u8; PACKET_LEN];
    while let Some(event) = source.next_event().map_err(ReplayError::Source)? {
        events += 1;
        match event {
            Event::Frame(frame) => {
                write!(out, "frame {}: slot={} ", sum.frames, slots.active_slot())?;
                let policy = slots.policy();
                if let Some(sliced) = policy.sliced() {
                    write!(out, "t={} ", frame.time_unix_s)?;
                    if let Ok(slice) = sliced.slice_at(frame.time_unix_s) {
                        write!(out, "slice={slice} ")?;
                    }
                }
                let observation = frame.observation();
                match policy.decide_at(frame.time_unix_s, &observation) {
                    Ok(command) => {
                        // decide_at() succeeded, so quantise() does (the same steps).
                        if let Ok(q) = policy.quantise(&observation) {
                            write_observation(out, q.observation)?;
                        }
                        write_command(out, &command)?;
                        sum.commands += 1;
                    }
                    Err(e) => {
                        write!(out, "error {e:?}")?;
                        sum.errors += 1;
                    }
                }
                writeln!(out)?;
                sum.frames += 1;
            }
            Event::Uplink { len, note, reset_after } => {
                sum.uplinks += 1;
                write!(out, "uplink {}: {len} bytes", sum.uplinks)?;
                if !note.is_empty() {
                    write!(out, " ({note})")?;
                }
                write!(out, " -> slot {}: ", slots.inactive_slot())?;
                let sequence = slots.next_sequence();
                let mut rx = slots.receive();
                loop {
                    if let Some(cut) = reset_after {
                        if rx.received() >= cut as usize {
                            break;
                        }
                    }
                    let n = source.payload(&mut packet).map_err(ReplayError::Source)?;
                    let Some(received) = packet.get(..n).filter(|p| !p.is_empty()) else { break };
                    rx.write(received);
                }
                if reset_after.is_some() {
                    writeln!(out, "reset after {} bytes", rx.received())?;
                    sum.interrupted += 1;
                    return Ok(reset(out, events, sum)?);
                }
                match rx.finish(sequence) {
                    Ok(accepted) => {
                        let g = slots.policy().grid();
                        write!(
                            out,
                            "accepted, sequence {}, table crc={:#010x} grid {}x{}x{}",
                            accepted.seq, accepted.crc, g.nx, g.ny, g.nz
                        )?;
                        write_time_axis(out, slots.policy())?;
                        writeln!(out, "; active slot {}", slots.active_slot())?;
                        sum.accepted += 1;
                    }
                    Err(rejection) => {
                        writeln!(
                            out,
                            "rejected at {rejection}; active slot {} crc={:#010x} keeps serving",
                            slots.active_slot(),
                            slots.policy().crc32()
                        )?;
                        sum.rejected += 1;
                    }
                }
            }
            Event::Reset => return Ok(reset(out, events, sum)?),
        }
    }
    writeln!(
        out,
        "end: {} frames ({} commands, {} errors), {} uplinks ({} accepted, {} rejected, {} cut by a reset), {} resets",
        sum.frames, sum.commands, sum.errors, sum.uplinks, sum.accepted, sum.rejected, sum.interrupted, sum.resets
    )?;
    Ok(End::Finished(sum))
}

/// Logs a reset and says where to continue.
fn reset<W: Write>(out: &mut W, events: u32, mut summary: Summary) -> Result<End, fmt::Error> {
    summary.resets += 1;
    writeln!(out, "reset {}: SYSRESETREQ", summary.resets)?;
    Ok(End::Reset(Resume { events, summary }))
}
