//! The Cortex-M4F flight computer (run it with `cargo fw`); the logic is in the library.
#![cfg_attr(target_os = "none", no_std, no_main)]

#[cfg(target_os = "none")]
#[cortex_m_rt::entry]
fn main() -> ! {
    firmware_example::board::run()
}

/// On the host this binary is inert: the flight computer is the `thumbv7em-none-eabihf` build.
#[cfg(not(target_os = "none"))]
fn main() {
    eprintln!("firmware-example runs on the Cortex-M4F: `cargo fw` builds it and runs it in QEMU");
    std::process::exit(2);
}
