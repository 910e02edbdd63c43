//! Puts `memory.x` where the linker finds it and, for the flight computer only, links with
//! cortex-m-rt's `link.x`. The host build (`cargo test --workspace`) gets no linker script.

use std::{env, fs, path::PathBuf};

/// The uplink key: `FIRMWARE_UPLINK_KEY` names a public key file as `planner-host keygen` writes it
/// (`KEY.pub`: 64 hex digits and a newline). `$OUT_DIR/uplink_key.rs` gets it as the firmware's
/// `UPLINK_KEYS` (empty without the variable: raw tables, as before).
fn uplink_key(out: &std::path::Path) {
    println!("cargo:rerun-if-env-changed=FIRMWARE_UPLINK_KEY");
    let keys = match env::var_os("FIRMWARE_UPLINK_KEY") {
        None => String::new(),
        Some(path) => {
            let path = PathBuf::from(path);
            println!("cargo:rerun-if-changed={}", path.display());
            let text =
                fs::read_to_string(&path).unwrap_or_else(|e| panic!("FIRMWARE_UPLINK_KEY: {}: {e}", path.display()));
            let hex = text.strip_suffix('\n').unwrap_or(&text);
            let bytes: Option<Vec<u8>> = (hex.len() == 64 && hex.is_ascii())
                .then(|| (0..32).map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).ok()).collect())
                .flatten();
            let bytes = bytes.unwrap_or_else(|| {
                panic!("FIRMWARE_UPLINK_KEY: {}: not a public key file (64 hex digits and a newline)", path.display())
            });
            format!("crate::signature::PublicKey::new({bytes:?})")
        }
    };
    let code = format!("/// The public keys uplinks must be signed with (build.rs, `FIRMWARE_UPLINK_KEY`).\npub const UPLINK_KEYS: &[crate::signature::PublicKey] = &[{keys}];\n");
    fs::write(out.join("uplink_key.rs"), code).expect("write uplink_key.rs to OUT_DIR");
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    uplink_key(&out);
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=memory-verify-bench.x");
    if env::var("CARGO_CFG_TARGET_OS").as_deref() != Ok("none") {
        return;
    }
    // The signature bench (feature `verify-bench`, src/bin/verify_bench.rs) links with a larger code
    // region than the flight image's (memory-verify-bench.x); the flight build keeps memory.x.
    let map = if env::var_os("CARGO_FEATURE_VERIFY_BENCH").is_some() { "memory-verify-bench.x" } else { "memory.x" };
    fs::copy(map, out.join("memory.x")).expect("copy the memory map to OUT_DIR");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
}
