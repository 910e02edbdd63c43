//! Any text as a scenario file: parsed and validated, or one error line, never a panic or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;
use planner_host::scenario::Scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match Scenario::from_toml(text, "fuzz.toml") {
        Ok(scenario) => {
            // What validates must print and read back as the same scenario.
            let printed = scenario.to_toml().expect("a valid scenario prints");
            let again = Scenario::from_toml(&printed, "printed").expect("a printed scenario parses");
            assert_eq!(again, scenario);
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "one line: {e}"),
    }
});
