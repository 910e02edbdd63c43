//! Any bytes as a GRIB2 file: its inventory listed, or one error line naming the fault; never a panic
//! or a hang. (The reader takes a path, so each input is written to one scratch file.)
#![no_main]

use libfuzzer_sys::fuzz_target;
use planner_host::wind::grib2::Inventory;
use std::sync::OnceLock;

fn scratch() -> &'static std::path::Path {
    static PATH: OnceLock<std::path::PathBuf> = OnceLock::new();
    PATH.get_or_init(|| std::env::temp_dir().join(format!("aerostat-fuzz-grib2-{}.grib2", std::process::id())))
}

fuzz_target!(|data: &[u8]| {
    std::fs::write(scratch(), data).expect("scratch file");
    match Inventory::scan(scratch()) {
        Ok(inventory) => {
            let _ = inventory.summary();
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "one line: {e}"),
    }
});
