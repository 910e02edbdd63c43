//! The flight policy on an emulated Cortex-M4F flight computer: a flight replay and table uplinks
//! done the way flight software does them.
//!
//! The binary (`src/main.rs`, built with `cargo fw`) runs on QEMU's `mps2-an386` board (a Cortex-M4
//! with FPU). It boots on the newest committed table in flash (the first boot installs the default
//! scenario's compiled 3D table into slot A), replays a flight — sensor frames (GNSS latitude,
//! longitude, altitude, the measured wind), table uplinks and board resets — and prints one line per
//! event over semihosting, then exits with a semihosting exit code.
//!
//! # The parts
//! - [`flash`]: the [`Flash`](flash::Flash) trait (erase a sector to `0xFF`, program a word by AND,
//!   read in place) and the STM32F407 sector layout; [`flash::sim`] (host only) the power-cut
//!   simulator.
//! - [`trailer`]: the slot record at the end of each slot and its one-word commit; an encoder for
//!   the host.
//! - [`slots`]: the two slots in flash, the staged validation of an uplinked image in the inactive
//!   slot, and the commit.
//! - [`boot`]: which slot flies after a reset or power cut; the factory install.
//! - [`record`]: the flight file format (binary, little-endian, exact bits), which the host test
//!   writes and the firmware reads through semihosting from a file given at run time.
//! - [`flight`]: the flight embedded in the image, replayed when no file is given (`cargo fw`), and
//!   the "ground station" copy of its uplink.
//! - [`signature`]: Ed25519 verification of a signed table envelope and the anti-rollback rule
//!   (a table's signed sequence number must be above the active one's).
//! - [`replay`]: the replay loop and the exact line format the host test parses.
//! - [`bench`](mod@bench) (host only): the boot–replay–reset loop over the simulator.
//! - `board` (only for `target_os = "none"`): the flash over the mps2 code memory, the reset log,
//!   semihosting console, arguments, files and exit; panic and fault handlers that always exit QEMU
//!   with a non-zero code.
//!
//! Everything but `board` is plain `no_std` code that builds and is unit-tested on the host.
//!
//! # Table slots
//! The memory map (`memory.x`): 1 MiB of flash in the STM32F407's sectors — code and constants in
//! sectors 0–4 (128 KiB), slot A in sectors 5–6 (256 KiB at `0x20000`), slot B in 7–8 (256 KiB at
//! `0x60000`) — and 128 KiB of RAM whose last 64 bytes keep the reset log. An uplink is received in
//! 64-byte packets and programmed into the **inactive** slot, its record written, validated in place
//! ([`slots::Validation`]) and committed by one word program; only then does it fly. A power cut or
//! reset at any point keeps a valid table ([`boot`]). RAM holds no table: no statics at all, only the
//! stack (packet and line buffers).

#![cfg_attr(not(test), no_std)]
#![deny(missing_docs, unsafe_op_in_unsafe_fn)]
#![warn(clippy::undocumented_unsafe_blocks)]

#[cfg(not(target_os = "none"))]
pub mod bench;
#[cfg(target_os = "none")]
pub mod board;
pub mod boot;
pub mod flash;
pub mod flight;
pub mod record;
pub mod replay;
pub mod signature;
pub mod slots;
pub mod trailer;

/// The default scenario's 3D table (`planner-host compile --mode 3d`), committed in `tables/`.
///
/// The factory table: in the code region (`.rodata`), installed into slot A by the first boot
/// ([`boot`]).
pub const DEFAULT_TABLE: &[u8] = include_bytes!("../tables/default-3d.bin");

include!(concat!(env!("OUT_DIR"), "/uplink_key.rs"));

/// The key policy the flight computer boots with: [`KeyPolicy::Signed`](signature::KeyPolicy) by
/// the key built in with `FIRMWARE_UPLINK_KEY=path/KEY.pub` (README, "Signed tables"), else
/// unsigned.
pub const KEY_POLICY: signature::KeyPolicy<'static> = signature::KeyPolicy::from_keys(UPLINK_KEYS);

/// The default scenario's 2D table (`planner-host compile --mode 2d`), committed in `tables/`: the
/// "new table" of the embedded flight's uplinks.
pub static UPLINK_TABLE: &[u8] = include_bytes!("../tables/default-2d.bin");
