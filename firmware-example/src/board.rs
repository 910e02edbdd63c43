//! The flight computer itself: QEMU's `mps2-an386` (Cortex-M4F) with semihosting.
//!
//! - Console: semihosting stdout, written a whole line at a time.
//! - Flight: the file named by the first program argument (semihosting `SYS_GET_CMDLINE`, set with
//!   QEMU's `-semihosting-config …,arg=firmware,arg=FILE`), read record by record; without an
//!   argument, the embedded [`flight`](crate::flight).
//! - Slots: bank A and bank B are the linker regions `BANK_A` and `BANK_B` of `memory.x`. Bank A is
//!   programmed with the default table when the image is loaded (the `.incbin` below puts the
//!   committed table into section `.bank_a`); bank B is erased at boot.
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

use crate::flight::Embedded;
use crate::record::{ByteSource, RecordReader};
use crate::replay::{replay, write_boot, ReplayError, Summary};
use crate::slots::{Bank, Rejection, Slots};

// Bank A's factory contents: the committed default table, assembled into `.bank_a`, which
// `memory.x` places at the start of the BANK_A region. No Rust object owns these bytes (they are
// reached only through the linker symbols below), so programming the bank later is sound.
core::arch::global_asm!(
    ".pushsection .bank_a, \"a\", %progbits",
    concat!(".incbin \"", env!("CARGO_MANIFEST_DIR"), "/tables/default-3d.bin\""),
    ".popsection",
);

extern "C" {
    // cortex-m-rt's link.x: the stack grows down from `_stack_start` (the top of RAM) toward
    // `_stack_end` (the end of the statics).
    static _stack_start: u32;
    static _stack_end: u32;
    static __bank_a_start: u8;
    static __bank_a_end: u8;
    static __bank_b_start: u8;
    static __bank_b_end: u8;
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

/// The bank between two linker symbols, owned from here on.
///
/// # Safety
/// Call at most once per region: the bank takes ownership of the memory.
unsafe fn bank(start: *const u8, end: *const u8) -> Bank {
    let len = (end as usize).saturating_sub(start as usize);
    // SAFETY: `start..end` is a region of memory.x that no Rust object and no other code uses, and
    // the caller makes this the only reference to it.
    Bank::new(unsafe { core::slice::from_raw_parts_mut(start as *mut u8, len) })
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

/// Boots on bank A (not inlined, so only the booted slots stay on the stack).
#[inline(never)]
fn boot() -> Result<Slots, Rejection> {
    // SAFETY: each region is turned into a bank exactly once, here, and `boot` runs once.
    let (bank_a, bank_b) = unsafe {
        (
            bank(&raw const __bank_a_start, &raw const __bank_a_end),
            bank(&raw const __bank_b_start, &raw const __bank_b_end),
        )
    };
    Slots::boot(bank_a, crate::DEFAULT_TABLE.len(), bank_b)
}

/// Boots, replays the flight and exits.
pub fn run() -> ! {
    let mut out = Console::new();
    let mut path = [0u8; PATH_LEN + 1];
    let Ok(has_path) = read_args(&mut path) else {
        let _ = writeln!(out, "usage: firmware-example [FLIGHT_FILE | --panic | --fault]");
        process::exit(EXIT_USAGE)
    };
    let mut slots = match boot() {
        Ok(slots) => slots,
        Err(e) => {
            let _ = writeln!(out, "boot: no valid table in slot A ({e})");
            process::exit(EXIT_FAILED)
        }
    };
    let _ = write_boot(&mut out, &slots);
    let code = match CStr::from_bytes_until_nul(&path) {
        Ok(path) if has_path => replay_file(&mut slots, path, &mut out),
        _ => {
            let _ = writeln!(out, "flight: embedded ({} steps)", crate::flight::DEFAULT_FLIGHT.len());
            report(replay(&mut slots, &mut Embedded::default_flight(), &mut out), &mut out)
        }
    };
    let (peak, size) = stack_peak();
    let _ = writeln!(out, "stack: peak {peak} of {size} bytes");
    process::exit(code)
}

/// The exit code of a replay, and its error line if it failed.
fn report<E: fmt::Display>(result: Result<Summary, ReplayError<E>>, out: &mut Console) -> i32 {
    match result {
        Ok(_) => 0,
        Err(e) => {
            let _ = writeln!(out, "replay failed: {e}");
            EXIT_FAILED
        }
    }
}

/// Replays the flight file at `path`; returns the exit code.
fn replay_file(slots: &mut Slots, path: &CStr, out: &mut Console) -> i32 {
    let shown = path.to_str().unwrap_or("?");
    let file = match File::open(path) {
        Ok(f) => f,
        Err(e) => {
            let _ = writeln!(out, "flight: cannot open {shown}: {e}");
            return EXIT_USAGE;
        }
    };
    let _ = writeln!(out, "flight: file {shown}");
    match RecordReader::new(HostFile(file)) {
        Ok(mut reader) => report(replay(slots, &mut reader, out), out),
        Err(e) => {
            let _ = writeln!(out, "flight: {shown}: {e}");
            EXIT_FAILED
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
