//! The flight policy on an emulated Cortex-M4F flight computer: a flight replay and table uplinks
//! done the way flight software does them.
//!
//! The binary (`src/main.rs`, built with `cargo fw`) runs on QEMU's `mps2-an386` board (a Cortex-M4
//! with FPU). It boots on the default scenario's compiled 3D table, replays a flight — sensor
//! frames (GNSS latitude, longitude, altitude, the measured wind) and table uplinks — and prints one
//! line per event over semihosting, then exits with a semihosting exit code.
//!
//! # The parts
//! - [`record`]: the flight file format (binary, little-endian, exact bits), which the host test
//!   writes and the firmware reads through semihosting from a file given at run time.
//! - [`flight`]: the flight embedded in the image, replayed when no file is given (`cargo fw`), and
//!   the "ground station" copy of its uplink.
//! - [`slots`]: two table slots (flash banks A and B), the staged validation of an uplinked image
//!   in the inactive slot, and activation.
//! - [`signature`]: Ed25519 verification of a signed table envelope and the anti-rollback rule
//!   (a table's signed sequence number must be above the active one's).
//! - [`replay`]: the replay loop and the exact line format the host test parses.
//! - `board` (only for `target_os = "none"`): semihosting console, arguments, files and exit; the
//!   linker-defined banks; panic and fault handlers that always exit QEMU with a non-zero code.
//!
//! Everything but `board` is plain `no_std` code that builds and is unit-tested on the host.
//!
//! # Table slots
//! The memory map (`memory.x`): 48 KiB of flash for vectors, code and constants, then two 40 KiB
//! table banks (the default 3D table, nine observations a cell, is 33 657 bytes), and 16 KiB of RAM.
//! Bank A is programmed with the default 3D table when the image is flashed (the table is part of
//! the ELF, placed there by the linker), so code plus bank A is the 88 KiB image; bank B is the reserved uplink slot, erased at boot. At boot bank A is validated
//! and activated. An uplink is received in 64-byte packets and programmed into the **inactive**
//! bank, then validated in place ([`slots::Validation`]: size, CRC-32, magic and version, the
//! runtime's full [`Policy::from_bytes`](policy_runtime::Policy::from_bytes) check, and the
//! mission check) and only then activated; the bank that was active becomes the inactive one, the
//! target of the next uplink. A rejected image leaves the active table untouched: it keeps serving
//! decisions. RAM holds no table: no statics at all, only the stack (packet and line buffers).
//!
//! On QEMU's `mps2-an386` the code memory at address 0 is SSRAM, so "programming" a bank is a plain
//! store; on a microcontroller with real flash, [`slots::Bank`]'s `erase` and `program` become the
//! flash controller's sector-erase and word-program sequences, and nothing else changes.

#![cfg_attr(not(test), no_std)]
#![deny(missing_docs, unsafe_op_in_unsafe_fn)]
#![warn(clippy::undocumented_unsafe_blocks)]

#[cfg(target_os = "none")]
pub mod board;
pub mod flight;
pub mod record;
pub mod replay;
pub mod signature;
pub mod slots;

/// The default scenario's 3D table (`planner-host compile --mode 3d`), committed in `tables/`.
///
/// On the flight computer this image lives in bank A, placed there by the linker (`board`), not
/// in `.rodata`; this constant is for the host (tests) and for its length.
pub const DEFAULT_TABLE: &[u8] = include_bytes!("../tables/default-3d.bin");

/// The default scenario's 2D table (`planner-host compile --mode 2d`), committed in `tables/`: the
/// "new table" of the embedded flight's uplinks.
pub static UPLINK_TABLE: &[u8] = include_bytes!("../tables/default-2d.bin");
