/* Memory map of the signature bench only (src/bin/verify_bench.rs, feature `verify-bench`; build.rs
 * picks this file instead of memory.x). The Ed25519 verifier and the 33 657-byte default table kept
 * in .rodata do not fit the flight image's 48 KiB code region, so the bench gets 256 KiB of code
 * memory (the AN386's code SSRAM is 4 MiB); the banks follow it. RAM is the flight image's 16 KiB,
 * so the stack peak it reports is the one the flight computer would see. */
MEMORY
{
  FLASH  : ORIGIN = 0x00000000, LENGTH = 256K
  BANK_A : ORIGIN = 0x00040000, LENGTH = 40K
  BANK_B : ORIGIN = 0x0004A000, LENGTH = 40K
  RAM    : ORIGIN = 0x20000000, LENGTH = 16K
}

__bank_a_start = ORIGIN(BANK_A);
__bank_a_end = ORIGIN(BANK_A) + LENGTH(BANK_A);
__bank_b_start = ORIGIN(BANK_B);
__bank_b_end = ORIGIN(BANK_B) + LENGTH(BANK_B);

SECTIONS
{
  .bank_a ORIGIN(BANK_A) :
  {
    KEEP(*(.bank_a));
  } > BANK_A
}
INSERT AFTER .rodata;
