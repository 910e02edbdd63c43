//! Cost of [`signature::verify`](firmware_example::signature::verify) on the Cortex-M4F, under QEMU
//! with `-icount shift=0` (one instruction = 1 ns of virtual time): SysTick on the core clock
//! (25 MHz on mps2-an386, so one tick = 40 instructions) brackets one verification of the committed
//! signed test vector (`policy-runtime/tests/data/signed-envelope/signed.bin`, a 121-byte table) and
//! one SHA-512 of the 33 657-byte default 3D table (the part of verification that grows with the
//! table). A block of 4000 `nop`s calibrates the tick. The stack peak (cortex-m-rt paints it) is read
//! before and after. Build and run: see the README, "Signed tables". With the feature
//! `verify-bench-baseline` it only parses the envelope: the flash baseline.
#![cfg_attr(target_os = "none", no_std, no_main)]

#[cfg(target_os = "none")]
mod bench {
    use core::fmt::Write;
    use cortex_m::peripheral::{syst::SystClkSource, SYST};
    use firmware_example::board::{stack_peak, Console};

    const SIGNED: &[u8] = include_bytes!("../../../policy-runtime/tests/data/signed-envelope/signed.bin");
    /// RFC 8032 §7.1 TEST 1 public key, the vector's signer.
    #[cfg(not(feature = "verify-bench-baseline"))]
    const KEY: [u8; 32] = [
        0xd7, 0x5a, 0x98, 0x01, 0x82, 0xb1, 0x0a, 0xb7, 0xd5, 0x4b, 0xfe, 0xd3, 0xc9, 0x64, 0x07, 0x3a, 0x0e, 0xe1,
        0x72, 0xf3, 0xda, 0xa6, 0x23, 0x25, 0xaf, 0x02, 0x1a, 0x68, 0xf7, 0x07, 0x51, 0x1a,
    ];

    /// SysTick ticks elapsed between two readings of the down-counter (24 bits).
    fn ticks(start: u32, end: u32) -> u32 {
        start.wrapping_sub(end) & 0x00FF_FFFF
    }

    #[inline(never)]
    fn nops() {
        // SAFETY: 4000 `nop`s touch no memory or register.
        unsafe { core::arch::asm!(".rept 4000", "nop", ".endr", options(nomem, nostack)) }
    }

    #[inline(never)]
    fn work(image: &[u8]) -> bool {
        #[cfg(not(feature = "verify-bench-baseline"))]
        {
            let keys = [firmware_example::signature::PublicKey::new(KEY)];
            firmware_example::signature::verify(image, &keys).is_ok_and(|v| v.sequence == 7)
        }
        #[cfg(feature = "verify-bench-baseline")]
        {
            // The default table stays in the image, as in the measuring build (which hashes it).
            let table = core::hint::black_box(firmware_example::DEFAULT_TABLE);
            policy_runtime::envelope::Envelope::parse(image).is_ok_and(|e| e.sequence == 7 && table.len() > 1)
        }
    }

    #[cfg(not(feature = "verify-bench-baseline"))]
    #[inline(never)]
    fn hash(data: &[u8]) -> u8 {
        use sha2::{Digest, Sha512};
        Sha512::digest(data)[0]
    }

    pub fn run() -> ! {
        let mut out = Console::new();
        let Some(mut cp) = cortex_m::Peripherals::take() else { semihosting::process::exit(1) };
        cp.SYST.set_clock_source(SystClkSource::Core);
        cp.SYST.set_reload(0x00FF_FFFF);
        cp.SYST.clear_current();
        cp.SYST.enable_counter();
        let image = core::hint::black_box(SIGNED);
        let (stack_before, size) = stack_peak();
        let t0 = SYST::get_current();
        nops();
        let t1 = SYST::get_current();
        let ok = work(image);
        let t2 = SYST::get_current();
        let (stack_after, _) = stack_peak();
        let _ = writeln!(out, "calibration: 4000 nop = {} ticks", ticks(t0, t1));
        let _ = writeln!(out, "verify: {} bytes, ok={ok}, {} ticks", image.len(), ticks(t1, t2));
        #[cfg(not(feature = "verify-bench-baseline"))]
        {
            let table = core::hint::black_box(firmware_example::DEFAULT_TABLE);
            let t3 = SYST::get_current();
            let h = hash(table);
            let t4 = SYST::get_current();
            let _ = writeln!(out, "sha512: {} bytes, {} ticks (digest[0]={h:#04x})", table.len(), ticks(t3, t4));
        }
        let _ = writeln!(out, "stack: peak {stack_before} before, {stack_after} after, of {size} bytes");
        semihosting::process::exit(if ok { 0 } else { 1 })
    }
}

#[cfg(target_os = "none")]
#[cortex_m_rt::entry]
fn main() -> ! {
    bench::run()
}

/// On the host the bench is inert: it measures the Cortex-M4F.
#[cfg(not(target_os = "none"))]
fn main() {
    eprintln!("verify-bench runs on the Cortex-M4F (see the README, \"Signed tables\")");
    std::process::exit(2);
}
