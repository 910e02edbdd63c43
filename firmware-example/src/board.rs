//! The flight computer itself: QEMU's `mps2-an386` (Cortex-M4F) with semihosting.
//!
//! - Console: semihosting stdout, written a whole line at a time.
//! - Flight: the file named by the first program argument (semihosting `SYS_GET_CMDLINE`, set with
//!   QEMU's `-semihosting-config …,arg=firmware,arg=FILE`), read record by record; without an
//!   argument, the embedded [`flight`](crate::flight).
//! - Flash: [`CodeFlash`], the [`Flash`] over the mps2 code memory (1 MiB from address 0, the
//!   STM32F407 sector layout; sectors 0–4, the code, write-protected). Slots A and B are the
//!   regions `SLOT_A` and `SLOT_B` of `memory.x`, which no section of the ELF occupies: QEMU
//!   re-copies the ELF's load segments at every system reset, so a slot in the image would be
//!   restored to its flashed contents by each reset. The factory table lives in `.rodata` and is
//!   installed into slot A by the first boot ([`boot`](crate::boot)).
//! - Resets: a flight's reset record saves the replay position in the reset log (below) and
//!   requests a system reset (`SYSRESETREQ`); the next boot finds the log and continues the replay.
//!   The log is 64 bytes at the top of RAM (`NOINIT` in `memory.x`), outside every section, so
//!   neither the reset handler (which initialises `.data` and `.bss`) nor QEMU's reset (which
//!   re-copies the ELF's load segments) touches it; QEMU keeps RAM across a system
//!   reset. A magic and a CRC tell a log from power-on garbage.
//! - Exit: semihosting `exit` with 0 after the replay, 1 if the flight could not be replayed (no
//!   valid table at boot, a bad flight file), 2 for a bad argument, 101 on a panic, 3 on a
//!   HardFault, 4 on any other unexpected exception: QEMU always ends, never hangs.
//!
//! Test hooks: the argument `--panic` panics and `--fault` executes an undefined instruction, so
//! the host test can show that both end QEMU with a non-zero code.

use core::ffi::CStr;
use core::fmt::{self, Write};
use core::panic::PanicInfo;

use cortex_m_rt::{exception, ExceptionFrame};
use semihosting::fs::File;
use semihosting::io::Write as _;
use semihosting::process;

use crate::boot::BootError;
use crate::flash::{check_range, check_word, sector_range, Flash, FlashError, CODE_BYTES, FIRST_DATA_SECTOR};
use crate::flight::Embedded;
use crate::record::{ByteSource, RecordReader};
use crate::replay::{replay, write_boot, End, ReplayError, Resume, Summary};
use crate::slots::{Slots, CRC32, SLOTS};

extern "C" {
    // cortex-m-rt's link.x: the stack grows down from `_stack_start` (the top of RAM) toward
    // `_stack_end` (the end of the statics).
    static _stack_start: u32;
    static _stack_end: u32;
    // memory.x: the slot regions and the reset log.
    static __slot_a_start: u8;
    static __slot_b_start: u8;
    static mut __reset_log: [u32; LOG_WORDS];
}

/// Exit code when the flight could not be replayed.
pub const EXIT_FAILED: i32 = 1;
/// Exit code for a bad argument.
pub const EXIT_USAGE: i32 = 2;
/// Exit code after a HardFault.
pub const EXIT_HARDFAULT: i32 = 3;
/// Exit code after another unexpected exception.
pub const EXIT_EXCEPTION: i32 = 4;
/// Exit code after a panic (as a Rust test harness uses).
pub const EXIT_PANIC: i32 = 101;

/// Longest argument line (program name and flight file path).
const PATH_LEN: usize = 256;

/// Semihosting stdout, flushed a line at a time (each semihosting call is a trap to the host).
pub struct Console {
    buf: [u8; 160],
    len: usize,
}

impl Console {
    /// An empty console line.
    pub const fn new() -> Self {
        Console { buf: [0; 160], len: 0 }
    }

    /// Writes the buffered bytes to the host.
    pub fn flush(&mut self) {
        if let Ok(mut out) = semihosting::io::stdout() {
            let _ = out.write_all(self.buf.get(..self.len).unwrap_or(&[]));
        }
        self.len = 0;
    }
}

impl Default for Console {
    fn default() -> Self {
        Self::new()
    }
}

impl Write for Console {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        for &b in s.as_bytes() {
            if self.len == self.buf.len() {
                self.flush();
            }
            if let Some(slot) = self.buf.get_mut(self.len) {
                *slot = b;
                self.len += 1;
            }
            if b == b'\n' {
                self.flush();
            }
        }
        Ok(())
    }
}

/// A semihosting file as a [`ByteSource`].
struct HostFile(File);

impl ByteSource for HostFile {
    type Error = semihosting::io::Error;
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        semihosting::io::Read::read(&mut self.0, buf)
    }
}

/// The flight computer's flash: the mps2-an386 code memory from address 0, with NOR semantics
/// (an erase writes `0xFF`, a program ANDs) done by the CPU, since on the AN386 it is SSRAM.
/// Sectors 0–4 (the code) are refused, as write protection would.
pub struct CodeFlash(());

impl CodeFlash {
    /// The flash, owned from here on.
    ///
    /// # Safety
    /// Call at most once: the value owns `CODE_BYTES..FLASH_BYTES` of the code memory, which no
    /// section of the image occupies (`memory.x`).
    unsafe fn take() -> CodeFlash {
        CodeFlash(())
    }
}

/// The address of flash offset `offset`, refused in the code region.
fn data_address(offset: usize) -> Result<usize, FlashError> {
    if offset < CODE_BYTES {
        return Err(FlashError::Protected(offset));
    }
    Ok(offset)
}

// SAFETY: the memory at `CODE_BYTES..FLASH_BYTES` is mapped RAM for the life of the program, at a
// fixed address, used by nothing but this value (`take`); only `erase` and `program` write it.
unsafe impl Flash for CodeFlash {
    fn erase(&mut self, index: usize) -> Result<(), FlashError> {
        let range = sector_range(index).ok_or(FlashError::NoSector(index))?;
        if index < FIRST_DATA_SECTOR {
            return Err(FlashError::Protected(range.start));
        }
        for at in range.step_by(4) {
            // SAFETY: an aligned word of the data sectors, owned by this value (see `take`); no
            // reference into an erased sector is alive (the slots never erase the active slot).
            unsafe { core::ptr::write_volatile(at as *mut u32, u32::MAX) };
        }
        Ok(())
    }

    fn program(&mut self, offset: usize, value: u32) -> Result<(), FlashError> {
        check_word(offset)?;
        let at = data_address(offset)? as *mut u32;
        // SAFETY: an aligned, in-range word of the data sectors owned by this value.
        unsafe { core::ptr::write_volatile(at, core::ptr::read_volatile(at) & value) };
        Ok(())
    }

    fn read(&self, offset: usize, len: usize) -> Result<&[u8], FlashError> {
        check_range(offset, len)?;
        let at = data_address(offset)? as *const u8;
        // SAFETY: `offset..offset + len` is in the data sectors (checked), non-null, mapped for
        // the program's life, and changes only through `&mut self`.
        Ok(unsafe { core::slice::from_raw_parts(at, len) })
    }
}

/// Words of the reset log.
const LOG_WORDS: usize = 16;
/// The reset log's magic, `"RLOG"`.
const LOG_MAGIC: u32 = u32::from_le_bytes(*b"RLOG");

/// The resume point packed as the log's words: magic, events, the nine counts, then the CRC-32 of
/// the words before it.
fn log_words(r: &Resume) -> [u32; LOG_WORDS] {
    let s = &r.summary;
    let mut w = [0u32; LOG_WORDS];
    let fields = [
        LOG_MAGIC,
        r.events,
        s.frames,
        s.commands,
        s.errors,
        s.uplinks,
        s.accepted,
        s.rejected,
        s.interrupted,
        s.resets,
    ];
    for (dst, src) in w.iter_mut().zip(fields) {
        *dst = src;
    }
    w[fields.len()] = log_crc(&w[..fields.len()]);
    w
}

/// CRC-32 of log words.
fn log_crc(words: &[u32]) -> u32 {
    let mut digest = CRC32.digest();
    for w in words {
        digest.update(&w.to_le_bytes());
    }
    digest.finalize()
}

/// Reads and clears the reset log: the resume point a reset left, or the start of the flight.
fn take_reset_log() -> Resume {
    let log = &raw mut __reset_log;
    let mut w = [0u32; LOG_WORDS];
    for (i, word) in w.iter_mut().enumerate() {
        // SAFETY: the log is 16 words of RAM that nothing else uses (memory.x); read as words.
        *word = unsafe { core::ptr::read_volatile(log.cast::<u32>().add(i)) };
    }
    // SAFETY: as above; clearing the magic means a later power-on-like reset starts afresh.
    unsafe { core::ptr::write_volatile(log.cast::<u32>(), 0) };
    let n = 10;
    if w[0] != LOG_MAGIC || w[n] != log_crc(&w[..n]) {
        return Resume::default();
    }
    let summary = Summary {
        frames: w[2],
        commands: w[3],
        errors: w[4],
        uplinks: w[5],
        accepted: w[6],
        rejected: w[7],
        interrupted: w[8],
        resets: w[9],
    };
    Resume { events: w[1], summary }
}

/// Saves `resume` in the reset log and resets the board.
fn reset(resume: &Resume) -> ! {
    let log = &raw mut __reset_log;
    for (i, word) in log_words(resume).into_iter().enumerate() {
        // SAFETY: the log's RAM words (see `take_reset_log`).
        unsafe { core::ptr::write_volatile(log.cast::<u32>().add(i), word) };
    }
    cortex_m::peripheral::SCB::sys_reset()
}

/// Peak stack use so far and the stack's size, in bytes: cortex-m-rt's `paint-stack` filled the
/// stack with [`STACK_PAINT_VALUE`](cortex_m_rt::STACK_PAINT_VALUE) at reset, so the lowest word no
/// longer holding it is the deepest the stack has been.
pub fn stack_peak() -> (usize, usize) {
    let (bottom, top) = (&raw const _stack_end, &raw const _stack_start);
    let size = (top as usize).saturating_sub(bottom as usize);
    let words = size / 4;
    let mut untouched = 0;
    while untouched < words {
        // SAFETY: `bottom + untouched` lies in the stack region `_stack_end.._stack_start` of RAM,
        // which is always mapped and readable; a volatile read of a word there has no effect.
        let word = unsafe { core::ptr::read_volatile(bottom.add(untouched)) };
        if word != cortex_m_rt::STACK_PAINT_VALUE {
            break;
        }
        untouched += 1;
    }
    (size - untouched * 4, size)
}

/// Reads the program arguments: runs the `--panic` and `--fault` hooks, and copies the flight
/// file's path, NUL-terminated, into `path`. Returns whether there is one. Not inlined, so the
/// argument buffer is off the stack before the replay starts.
#[inline(never)]
fn read_args(path: &mut [u8; PATH_LEN + 1]) -> Result<bool, ()> {
    let Ok(args) = semihosting::experimental::env::args::<PATH_LEN>() else { return Ok(false) };
    let mut found = false;
    for arg in args.into_iter().skip(1) {
        match arg {
            Ok("--panic") => panic!("panic requested by --panic"),
            Ok("--fault") => cortex_m::asm::udf(),
            Ok(p) if !p.is_empty() && !found => {
                let dst = path.get_mut(..p.len()).ok_or(())?;
                dst.copy_from_slice(p.as_bytes());
                found = true;
            }
            _ => return Err(()),
        }
    }
    Ok(found)
}

/// Boots (not inlined, so only the booted slots stay on the stack).
#[inline(never)]
fn boot(out: &mut Console) -> Result<Slots<CodeFlash>, BootError> {
    if (&raw const __slot_a_start as usize, &raw const __slot_b_start as usize) != (SLOTS[0].offset, SLOTS[1].offset) {
        let _ = writeln!(out, "boot: memory.x and slots::SLOTS disagree on the slot addresses");
        process::exit(EXIT_FAILED)
    }
    // SAFETY: `boot` runs once per reset, so the flash is taken once.
    let flash = unsafe { CodeFlash::take() };
    let (slots, report) = Slots::boot_with(flash, crate::DEFAULT_TABLE, crate::KEY_POLICY).map_err(|(_, e)| e)?;
    let _ = write_boot(out, &slots, &report);
    Ok(slots)
}

/// Boots, replays the flight (from where a reset left it) and exits, or resets when the flight
/// says so.
pub fn run() -> ! {
    let mut out = Console::new();
    let mut path = [0u8; PATH_LEN + 1];
    let Ok(has_path) = read_args(&mut path) else {
        let _ = writeln!(out, "usage: firmware-example [FLIGHT_FILE | --panic | --fault]");
        process::exit(EXIT_USAGE)
    };
    let resume = take_reset_log();
    let mut slots = match boot(&mut out) {
        Ok(slots) => slots,
        Err(e) => {
            let _ = writeln!(out, "boot: {e}");
            process::exit(EXIT_FAILED)
        }
    };
    let code = match CStr::from_bytes_until_nul(&path) {
        Ok(path) if has_path => replay_file(&mut slots, path, &mut out, resume),
        _ => {
            let _ = writeln!(out, "flight: embedded ({} steps)", crate::flight::DEFAULT_FLIGHT.len());
            report(replay(&mut slots, &mut Embedded::default_flight(), &mut out, resume), &mut out)
        }
    };
    let (peak, size) = stack_peak();
    let _ = writeln!(out, "stack: peak {peak} of {size} bytes");
    match code {
        Ok(code) => process::exit(code),
        Err(resume) => reset(&resume),
    }
}

/// The exit code of a replay (and its error line if it failed), or where to resume after the
/// reset it asked for.
fn report<E: fmt::Display>(result: Result<End, ReplayError<E>>, out: &mut Console) -> Result<i32, Resume> {
    match result {
        Ok(End::Finished(_)) => Ok(0),
        Ok(End::Reset(resume)) => Err(resume),
        Err(e) => {
            let _ = writeln!(out, "replay failed: {e}");
            Ok(EXIT_FAILED)
        }
    }
}

/// Replays the flight file at `path` from `resume`; returns what [`report`] does.
fn replay_file(slots: &mut Slots<CodeFlash>, path: &CStr, out: &mut Console, resume: Resume) -> Result<i32, Resume> {
    let shown = path.to_str().unwrap_or("?");
    let file = match File::open(path) {
        Ok(f) => f,
        Err(e) => {
            let _ = writeln!(out, "flight: cannot open {shown}: {e}");
            return Ok(EXIT_USAGE);
        }
    };
    let _ = writeln!(out, "flight: file {shown}");
    match RecordReader::new(HostFile(file)) {
        Ok(mut reader) => report(replay(slots, &mut reader, out, resume), out),
        Err(e) => {
            let _ = writeln!(out, "flight: {shown}: {e}");
            Ok(EXIT_FAILED)
        }
    }
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    let mut out = Console::new();
    let _ = writeln!(out, "panic: {info}");
    process::exit(EXIT_PANIC)
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    let mut out = Console::new();
    let _ = writeln!(out, "hardfault: pc={:#010x} lr={:#010x}", frame.pc(), frame.lr());
    process::exit(EXIT_HARDFAULT)
}

#[exception]
unsafe fn DefaultHandler(irqn: i16) -> ! {
    let mut out = Console::new();
    let _ = writeln!(out, "unexpected exception {irqn}");
    process::exit(EXIT_EXCEPTION)
}
