//! Any bytes as the header of a NetCDF classic file (`CDF` 1, 2 or 5): `classic_data_end`, the
//! project's own header walk that refuses truncated files before libnetcdf reads them, gives the end
//! of the data or one error line; never a panic (overflow checks are on). It reads only the header, so
//! bytes appended after an accepted header do not change its answer.
//!
//! libnetcdf's own parser (C, not this project's code) is not fuzzed: this target needs the `netcdf`
//! feature only because the module links it.
#![no_main]

use libfuzzer_sys::fuzz_target;
use planner_host::wind::netcdf::classic_data_end;

fuzz_target!(|data: &[u8]| {
    match classic_data_end(data) {
        Ok(end) => {
            let mut longer = data.to_vec();
            longer.extend_from_slice(&[0xA5; 16]);
            assert_eq!(classic_data_end(&longer), Ok(end), "the answer depends on bytes after the header");
        }
        Err(e) => assert!(!e.contains('\n'), "one line: {e}"),
    }
});
