//! Puts `memory.x` where the linker finds it and, for the flight computer only, links with
//! cortex-m-rt's `link.x`. The host build (`cargo test --workspace`) gets no linker script.

use std::{env, fs, path::PathBuf};

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=memory-verify-bench.x");
    if env::var("CARGO_CFG_TARGET_OS").as_deref() != Ok("none") {
        return;
    }
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    // The signature bench (feature `verify-bench`, src/bin/verify_bench.rs) links with a larger code
    // region than the flight image's (memory-verify-bench.x); the flight build keeps memory.x.
    let map = if env::var_os("CARGO_FEATURE_VERIFY_BENCH").is_some() { "memory-verify-bench.x" } else { "memory.x" };
    fs::copy(map, out.join("memory.x")).expect("copy the memory map to OUT_DIR");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
}
