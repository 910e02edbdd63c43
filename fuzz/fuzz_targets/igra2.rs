//! Any text as an IGRA2 file (raw and derived): its times listed and each chosen, or one error line;
//! never a panic. A parsed station's levels rise strictly and its winds are finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use planner_host::wind::igra2::{list_times, parse, Igra2Kind};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    for kind in [Igra2Kind::Data, Igra2Kind::Derived { lat_deg: 71.3, lon_deg: -156.8 }] {
        let times = match list_times("fuzz.txt", text, kind) {
            Ok(times) => times,
            Err(e) => {
                assert!(!e.to_string().contains('\n'), "one line: {e}");
                continue;
            }
        };
        for time in times.into_iter().map(Some).chain([None]) {
            match parse("fuzz.txt", text.to_string(), kind, time) {
                Ok(s) => {
                    for station in &s.stations {
                        assert!(station.levels.windows(2).all(|p| p[0].height_m < p[1].height_m));
                        assert!(station.levels.iter().all(|l| l.wind_mps.x.is_finite() && l.wind_mps.y.is_finite()));
                    }
                }
                Err(e) => assert!(!e.to_string().contains('\n'), "one line: {e}"),
            }
        }
    }
});
