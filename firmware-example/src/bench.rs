//! The bench: the flight computer's boot–replay–reset loop on the host, over a
//! [`SimFlash`](crate::flash::sim::SimFlash), with the same slot and replay code as the target.
//!
//! On the target `board` does this across real resets, keeping the [`Resume`] in RAM that
//! survives them; here a reset hands the flash (which keeps its contents) to the next boot. The
//! QEMU test uses it to predict which slot each boot picks.

use core::fmt::Write;

use crate::boot::BootError;
use crate::flash::Flash;
use crate::record::Source;
use crate::replay::{replay, write_boot, End, ReplayError, Resume, Summary};
use crate::slots::Slots;

/// Why a bench flight stopped.
#[derive(Debug)]
pub enum BenchError<E> {
    /// No table to boot.
    Boot(BootError),
    /// The replay failed.
    Replay(ReplayError<E>),
}

/// A bench flight's result: the counts and the flash, or the flash and why it stopped.
pub type Flown<F, E> = Result<(Summary, F), (F, BenchError<E>)>;

/// Boots on `flash`, replays the flight `source()` gives (a fresh source after every reset, as
/// the target re-opens its flight file), and boots again after every reset, until the flight
/// ends. Returns the counts and the flash as the flight left it.
pub fn fly<F: Flash, S: Source, W: Write>(
    mut flash: F,
    factory: &[u8],
    mut source: impl FnMut() -> S,
    out: &mut W,
) -> Flown<F, S::Error> {
    let mut resume = Resume::default();
    loop {
        let (mut slots, report) = match Slots::boot(flash, factory) {
            Ok(booted) => booted,
            Err((flash, e)) => return Err((flash, BenchError::Boot(e))),
        };
        if write_boot(out, &slots, &report).is_err() {
            return Err((slots.into_flash(), BenchError::Replay(ReplayError::Output)));
        }
        match replay(&mut slots, &mut source(), out, resume) {
            Ok(End::Finished(summary)) => return Ok((summary, slots.into_flash())),
            Ok(End::Reset(next)) => resume = next,
            Err(e) => return Err((slots.into_flash(), BenchError::Replay(e))),
        }
        flash = slots.into_flash();
    }
}
