//! The fingerprint stored in a table: SHA-256 of the planner's inputs, so a flight log (which records
//! the table's fingerprint) names the exact scenario, wind data and settings the policy was solved for.
//!
//! # The hashed byte sequence (version 1)
//! Five fields, each written as its length in bytes (`u64`, little-endian) followed by the bytes, so no
//! two different inputs can produce the same sequence (no field can run into the next):
//!
//! 1. the domain tag [`FINGERPRINT_TAG`] (`aerostat-policy-fingerprint/v1`),
//! 2. the effective scenario as TOML ([`Scenario::to_toml`]: the file's settings after overrides such
//!    as `--umax`, without comments or formatting, so re-formatting a file does not change it),
//! 3. the mode, `2d` or `3d` (the spelling of `--mode`),
//! 4. the objective, `paper` or `time` (the spelling of `--objective`),
//! 5. the exact text of the soundings CSV the wind model was built from (the file's bytes, or the
//!    embedded copy for `builtin:` soundings).
//!
//! What is deliberately **not** hashed: file paths (the scenario's folder, where the CSV lives), the
//! machine, the time, and the program version. The same inputs give the same fingerprint anywhere; a
//! change of the planner's code that changes the policy shows in the table's CRC, not here.

use crate::scenario::{Mode, Objective, Scenario};
use sha2::{Digest, Sha256};

/// Domain tag hashed first; bump its version if the sequence above ever changes.
pub const FINGERPRINT_TAG: &str = "aerostat-policy-fingerprint/v1";

/// The spelling of a mode in the fingerprint (and on the command line).
pub fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::TwoD => "2d",
        Mode::ThreeD => "3d",
    }
}

/// The spelling of an objective in the fingerprint (and on the command line).
pub fn objective_name(objective: Objective) -> &'static str {
    match objective {
        Objective::Paper => "paper",
        Objective::Time => "time",
    }
}

/// SHA-256 over the length-prefixed sequence of the module doc, from the parts as given.
pub fn fingerprint_of(scenario_toml: &str, mode: Mode, objective: Objective, soundings_csv: &str) -> [u8; 32] {
    let mut hash = Sha256::new();
    for field in [FINGERPRINT_TAG, scenario_toml, mode_name(mode), objective_name(objective), soundings_csv] {
        hash.update((field.len() as u64).to_le_bytes());
        hash.update(field.as_bytes());
    }
    hash.finalize().into()
}

/// The fingerprint of `scenario` (its effective TOML) solved in `mode` for `objective` with the wind
/// of `soundings_csv`; `None` if the scenario cannot be written as TOML (never for a validated one).
pub fn fingerprint(scenario: &Scenario, mode: Mode, objective: Objective, soundings_csv: &str) -> Option<[u8; 32]> {
    let toml = scenario.to_toml();
    (!toml.is_empty()).then(|| fingerprint_of(&toml, mode, objective, soundings_csv))
}

/// Lower-case hexadecimal of a fingerprint (64 characters).
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_value_of_the_byte_sequence() {
        // The sequence for empty parts, hashed independently: tag length 30, the tag, then four zero lengths.
        let mut expected = Vec::new();
        expected.extend_from_slice(&30u64.to_le_bytes());
        expected.extend_from_slice(FINGERPRINT_TAG.as_bytes());
        expected.extend_from_slice(&0u64.to_le_bytes());
        expected.extend_from_slice(&2u64.to_le_bytes());
        expected.extend_from_slice(b"2d");
        expected.extend_from_slice(&5u64.to_le_bytes());
        expected.extend_from_slice(b"paper");
        expected.extend_from_slice(&0u64.to_le_bytes());
        let direct: [u8; 32] = Sha256::digest(&expected).into();
        assert_eq!(fingerprint_of("", Mode::TwoD, Objective::Paper, ""), direct);
        assert_eq!(FINGERPRINT_TAG.len(), 30);
    }

    #[test]
    fn every_input_changes_it_and_fields_cannot_run_together() {
        let base = fingerprint_of("a", Mode::ThreeD, Objective::Paper, "csv");
        assert_ne!(base, fingerprint_of("b", Mode::ThreeD, Objective::Paper, "csv"));
        assert_ne!(base, fingerprint_of("a", Mode::TwoD, Objective::Paper, "csv"));
        assert_ne!(base, fingerprint_of("a", Mode::ThreeD, Objective::Time, "csv"));
        assert_ne!(base, fingerprint_of("a", Mode::ThreeD, Objective::Paper, "csv\n"));
        // Moving bytes between the scenario and the soundings changes the hash (length prefixes).
        assert_ne!(
            fingerprint_of("ab", Mode::TwoD, Objective::Paper, "c"),
            fingerprint_of("a", Mode::TwoD, Objective::Paper, "bc")
        );
        assert_eq!(base, fingerprint_of("a", Mode::ThreeD, Objective::Paper, "csv"));
    }

    #[test]
    fn scenario_overrides_change_it_but_not_the_folder() {
        let scenario = Scenario::default_scenario();
        let csv = "station,lat_deg\n";
        let a = fingerprint(&scenario, Mode::ThreeD, Objective::Paper, csv).unwrap();
        let mut moved = scenario.clone();
        moved.base_dir = Some("/somewhere/else".into());
        assert_eq!(a, fingerprint(&moved, Mode::ThreeD, Objective::Paper, csv).unwrap());
        let mut faster = scenario.clone();
        faster.set_umax(6.0).unwrap();
        assert_ne!(a, fingerprint(&faster, Mode::ThreeD, Objective::Paper, csv).unwrap());
        assert_eq!(hex(&[0x00, 0xab, 0x10]), "00ab10");
    }
}
