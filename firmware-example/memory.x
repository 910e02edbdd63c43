/* Memory map of the flight computer: an STM32F407-like part, 1 MiB of flash in its real sectors
 * (4 x 16 KiB, 1 x 64 KiB, 7 x 128 KiB) and 128 KiB of SRAM, laid over QEMU's mps2-an386 (4 MiB of
 * code memory at 0x0, SRAM at 0x20000000).
 *
 *   FLASH   128 KiB  0x00000  sectors 0-4: vector table, code, constants (incl. the factory 3D table
 *                             and the ground copy of the 2D uplink); write-protected
 *   SLOT_A  256 KiB  0x20000  sectors 5-6: table slot A (image from the start, record in the last 32 B)
 *   SLOT_B  256 KiB  0x60000  sectors 7-8: table slot B
 *   SPARE   384 KiB  0xA0000  sectors 9-11: unused
 *   RAM     128 KiB - 64 B    statics (none) and the stack
 *   NOINIT  64 B   0x2001FFC0 the reset log: the replay position kept across a system reset
 *
 * A slot is 256 KiB so that a time-sliced table of up to 192 KiB plus its 32-byte record fits one,
 * with room to spare; the 3D table flown today is 33 657 bytes.
 *
 * No section is placed in SLOT_A, SLOT_B or NOINIT: QEMU re-copies every ELF load
 * segment at each system reset, so anything there would be reset to its flashed contents. The
 * slots hold what the firmware programmed into them (src/board.rs, src/boot.rs), and must match
 * SLOTS in src/slots.rs (checked at boot). The linker fails if code and constants outgrow FLASH or
 * statics outgrow RAM. */
MEMORY
{
  FLASH  : ORIGIN = 0x00000000, LENGTH = 128K
  SLOT_A : ORIGIN = 0x00020000, LENGTH = 256K
  SLOT_B : ORIGIN = 0x00060000, LENGTH = 256K
  SPARE  : ORIGIN = 0x000A0000, LENGTH = 384K
  RAM    : ORIGIN = 0x20000000, LENGTH = 128K - 64
  NOINIT : ORIGIN = 0x2001FFC0, LENGTH = 64
}

__slot_a_start = ORIGIN(SLOT_A);
__slot_b_start = ORIGIN(SLOT_B);
__reset_log = ORIGIN(NOINIT);
ASSERT(ORIGIN(NOINIT) == ORIGIN(RAM) + LENGTH(RAM), "NOINIT must follow RAM");
