//! Any text as a University of Wyoming TEXT:LIST table: a station with rising levels and finite winds,
//! or one error line; never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use planner_host::wind::station_source::UtcTime;
use planner_host::wind::wyoming::list::{parse_list, ListStation};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Some(time) = UtcTime::from_parts(2010, 12, 9, 12, 0, 0) else { return };
    let station = ListStation { id: "72681", time, lat_deg: 43.57, lon_deg: -116.21 };
    match parse_list("fuzz.txt", text.to_string(), &station) {
        Ok(s) => {
            for station in &s.stations {
                assert!(station.levels.windows(2).all(|p| p[0].height_m < p[1].height_m));
                assert!(station.levels.iter().all(|l| l.wind_mps.x.is_finite() && l.wind_mps.y.is_finite()));
            }
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "one line: {e}"),
    }
});
