//! The fingerprint stored in a table: SHA-256 of the planner's inputs, so a flight log (which records
//! the table's fingerprint) names the exact scenario, wind data and settings the policy was solved for.
//! The byte sequence is the project's own (specified with a worked example in
//! `policy-runtime/table-format.md`, "The input fingerprint"), never a crate's output format, so a
//! dependency upgrade cannot change a fingerprint.
//!
//! # The hashed byte sequence (version 2)
//! Five fields, each written as its length in bytes (`u64`, little-endian) followed by the bytes, so no
//! two different inputs can produce the same sequence (no field can run into the next):
//!
//! 1. the domain tag [`FINGERPRINT_TAG`] (`aerostat-policy-fingerprint/v2`),
//! 2. the effective scenario in the [canonical text](super::canonical) (the file's settings after
//!    overrides such as `--umax`; comments, formatting and key order of the file do not enter),
//! 3. the mode, `2d` or `3d` ([`Mode::name`], the spelling of `--mode`),
//! 4. the objective, `paper` or `time` ([`Objective::name`], the spelling of `--objective`),
//! 5. the exact bytes of the wind input the model was built from: the soundings CSV (the file's bytes,
//!    or the embedded copy for `builtin:` soundings), or, for a gridded forecast (`wind.format =
//!    "grib2"`), every GRIB message whose fields were decoded, concatenated in file order (the messages
//!    as stored, so a file holding other forecasts or variables too gives the same fingerprint as one
//!    holding just these).
//!
//! What is deliberately **not** hashed: file paths (the scenario's folder, where the CSV lives), the
//! machine, the time, and the program version. The same inputs give the same fingerprint anywhere; a
//! change of the planner's code that changes the policy shows in the table's CRC, not here.

use super::canonical::{canonical_text, CanonicalError};
use crate::scenario::{Mode, Objective, Scenario};
use sha2::{Digest, Sha256};

/// Domain tag hashed first; its version is bumped whenever the sequence above changes (v1 hashed the
/// scenario as written by the `toml` crate).
pub const FINGERPRINT_TAG: &str = "aerostat-policy-fingerprint/v2";

/// SHA-256 over the length-prefixed sequence of the module doc, from the parts as given
/// (`scenario_text` already in canonical form).
pub fn fingerprint_of(scenario_text: &str, mode: Mode, objective: Objective, wind_input: &[u8]) -> [u8; 32] {
    let mut hash = Sha256::new();
    let fields = [
        FINGERPRINT_TAG.as_bytes(),
        scenario_text.as_bytes(),
        mode.name().as_bytes(),
        objective.name().as_bytes(),
        wind_input,
    ];
    for field in fields {
        hash.update((field.len() as u64).to_le_bytes());
        hash.update(field);
    }
    hash.finalize().into()
}

/// The fingerprint of `scenario` (its canonical text) solved in `mode` for `objective` with the wind of
/// `wind_input` ([`crate::wind::WindSource::fingerprint_bytes`]). Fails only if the scenario's serde form held a map, which it does not.
pub fn fingerprint(
    scenario: &Scenario,
    mode: Mode,
    objective: Objective,
    wind_input: &[u8],
) -> Result<[u8; 32], CanonicalError> {
    Ok(fingerprint_of(&canonical_text(scenario)?, mode, objective, wind_input))
}

/// Lower-case hexadecimal of a fingerprint (64 characters).
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_value_of_a_fixed_small_input() {
        // The worked example of policy-runtime/table-format.md: scenario text "grid.nx=i:21\n", mode 2d,
        // objective paper, CSV "a,b\n". Its 94 bytes, hashed independently with
        //   printf '1e00000000000000%s0d00000000000000%s0200000000000000%s0500000000000000%s0400000000000000%s' \
        //     "$(printf 'aerostat-policy-fingerprint/v2' | xxd -p)" "$(printf 'grid.nx=i:21\n' | xxd -p)" \
        //     "$(printf 2d | xxd -p)" "$(printf paper | xxd -p)" "$(printf 'a,b\n' | xxd -p)" | xxd -r -p | sha256sum
        let expected = "b2c6f949d3677f84ec84b7216c4590816dd892dc9a23ad967686e8f50809e2d4";
        assert_eq!(hex(&fingerprint_of("grid.nx=i:21\n", Mode::TwoD, Objective::Paper, b"a,b\n")), expected);
        assert_eq!(FINGERPRINT_TAG.len(), 0x1e);
    }

    #[test]
    fn every_input_changes_it_and_fields_cannot_run_together() {
        let base = fingerprint_of("a", Mode::ThreeD, Objective::Paper, b"csv");
        assert_ne!(base, fingerprint_of("b", Mode::ThreeD, Objective::Paper, b"csv"));
        assert_ne!(base, fingerprint_of("a", Mode::TwoD, Objective::Paper, b"csv"));
        assert_ne!(base, fingerprint_of("a", Mode::ThreeD, Objective::Time, b"csv"));
        assert_ne!(base, fingerprint_of("a", Mode::ThreeD, Objective::Paper, b"csv\n"));
        // Moving bytes between the scenario and the soundings changes the hash (length prefixes).
        assert_ne!(
            fingerprint_of("ab", Mode::TwoD, Objective::Paper, b"c"),
            fingerprint_of("a", Mode::TwoD, Objective::Paper, b"bc")
        );
        assert_eq!(base, fingerprint_of("a", Mode::ThreeD, Objective::Paper, b"csv"));
    }

    #[test]
    fn scenario_overrides_change_it_but_not_the_folder() {
        let scenario = Scenario::default_scenario();
        let csv = b"station,lat_deg\n";
        let a = fingerprint(&scenario, Mode::ThreeD, Objective::Paper, csv).unwrap();
        let mut moved = scenario.clone();
        moved.base_dir = Some("/somewhere/else".into());
        assert_eq!(a, fingerprint(&moved, Mode::ThreeD, Objective::Paper, csv).unwrap());
        let mut faster = scenario.clone();
        faster.platform.umax_mps = 6.0;
        assert_ne!(a, fingerprint(&faster, Mode::ThreeD, Objective::Paper, csv).unwrap());
        assert_eq!(hex(&[0x00, 0xab, 0x10]), "00ab10");
    }

    const FIRST_LINES: [&str; 4] = [
        "evaluation.decision_period_s=f:4082c00000000000",
        "evaluation.mission_limit_h=f:403e000000000000",
        "evaluation.reach_deadline_h=f:4034000000000000",
        "evaluation.reach_probability=f:3fe0000000000000",
    ];

    #[test]
    fn the_default_scenario_text_is_the_documented_one() {
        // The first lines and the size of the default scenario's canonical text, as table-format.md
        // shows them; a field added to the scenario (or a changed default) changes this on purpose.
        let text = canonical_text(&Scenario::default_scenario()).unwrap();
        let first: Vec<&str> = text.lines().take(4).collect();
        assert_eq!(first, FIRST_LINES);
        assert_eq!(text.lines().count(), 61, "{text}");
        assert!(text.contains("platform.umax_mps=f:4014000000000000\n"), "{text}");
        assert!(text.contains("solver.objective=s:5:paper\n"), "{text}");
        // The calm threshold and the hop-time rule change the plan, so they are hashed.
        assert!(text.contains("platform.calm_wind_mps=f:3fe0000000000000\n"), "{text}");
        assert!(text.contains("solver.hop_time=s:13:mean-of-draws\n"), "{text}");
        assert!(!text.contains("base_dir"), "the folder is not a setting");
    }
}
