//! Any text as a University of Wyoming CSV reply: a station with rising levels and finite winds, or one
//! error line; never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use planner_host::wind::wyoming::{list_times, parse_csv};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let times = list_times("fuzz.csv", text).unwrap_or_default();
    for time in times.into_iter().map(Some).chain([None]) {
        match parse_csv("fuzz.csv", text.to_string(), "KBOI", time) {
            Ok(s) => {
                for station in &s.stations {
                    assert!(station.levels.windows(2).all(|p| p[0].height_m < p[1].height_m));
                    assert!(station.levels.iter().all(|l| l.wind_mps.x.is_finite() && l.wind_mps.y.is_finite()));
                }
            }
            Err(e) => assert!(!e.to_string().contains('\n'), "one line: {e}"),
        }
    }
});
