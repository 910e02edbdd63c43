/* Memory map of the flight computer (QEMU mps2-an386: code memory at 0x0, SRAM at 0x20000000),
 * laid out as a 128 KiB-flash Cortex-M4F with 16 KiB of RAM.
 *
 *   FLASH   48 KiB  0x00000  vector table, code, constants (incl. the ground copy of the uplink)
 *   BANK_A  40 KiB  0x0C000  table slot A: programmed with the default 3D table with the image
 *   BANK_B  40 KiB  0x16000  table slot B: erased at boot, receives the first uplink
 *
 * The slots are 40 KiB because the default 3D table (format version 2, nine observations a cell:
 * eight wind sectors and calm) is 33 657 bytes, more than 32 KiB; code and constants (about 39 KB)
 * fit 48 KiB.
 *   RAM     16 KiB           statics and the stack
 *
 * FLASH + BANK_A is the 88 KiB image budget (code and the default table); BANK_B is the reserved
 * uplink slot, not part of the image. The linker fails if code and constants outgrow FLASH or
 * statics outgrow RAM. On the AN386 the code memory is SSRAM, so programming a bank is a store;
 * see src/slots.rs. */
MEMORY
{
  FLASH  : ORIGIN = 0x00000000, LENGTH = 48K
  BANK_A : ORIGIN = 0x0000C000, LENGTH = 40K
  BANK_B : ORIGIN = 0x00016000, LENGTH = 40K
  RAM    : ORIGIN = 0x20000000, LENGTH = 16K
}

__bank_a_start = ORIGIN(BANK_A);
__bank_a_end = ORIGIN(BANK_A) + LENGTH(BANK_A);
__bank_b_start = ORIGIN(BANK_B);
__bank_b_end = ORIGIN(BANK_B) + LENGTH(BANK_B);

SECTIONS
{
  /* The factory table, from the `.incbin` in src/board.rs. */
  .bank_a ORIGIN(BANK_A) :
  {
    KEEP(*(.bank_a));
  } > BANK_A
}
INSERT AFTER .rodata;
