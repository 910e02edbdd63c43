//! Any text as a soundings CSV: stations with increasing, finite levels, or one error line naming the
//! file and line; never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use planner_host::wind::Soundings;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match Soundings::parse("fuzz.csv", text.to_string(), &[]) {
        Ok(soundings) => {
            for station in &soundings.stations {
                assert!(!station.levels.is_empty());
                for pair in station.levels.windows(2) {
                    assert!(pair[0].height_m < pair[1].height_m, "heights increase");
                }
                for level in &station.levels {
                    assert!(level.wind_mps.x.is_finite() && level.wind_mps.y.is_finite());
                }
            }
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "one line: {e}"),
    }
});
