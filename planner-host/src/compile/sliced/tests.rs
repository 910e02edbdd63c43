//! Unit tests of the time-sliced encoder on the small scenario of `compile/tests.rs` (7 × 7 cells, 3
//! layers): every (slice, state) reads back, only changed (state, slice) pairs are stored, random
//! slices still encode, and impossible inputs are refused with their own error.

use super::*;
use crate::pipeline::Progress;
use crate::scenario::{Mode, Objective};
use policy_runtime::{DecideError, MDP_ACTIONS};
use rand::{Rng, SeedableRng};

fn small_plan() -> Plan {
    let mut s = crate::test_support::small(7, 3, [3, 3], [1, 5]);
    s.solver.samples = 40;
    s.validate().unwrap();
    Plan::run(&s, Mode::ThreeD, Objective::Paper, Progress::Hidden).unwrap()
}

/// Seeded random actions outside the goal (`None` at the goal), like a policy that shares nothing.
fn random_policy(plan: &Plan, rng: &mut rand_chacha::ChaCha8Rng) -> Vec<Option<u8>> {
    plan.solution.policy.iter().map(|a| a.map(|_| rng.random_range(0..MDP_ACTIONS))).collect()
}

fn read_back(compiled: &CompiledSliced, policies: &[Vec<Option<u8>>]) {
    let p = SlicedPolicy::from_bytes(&compiled.bytes).unwrap();
    assert_eq!(usize::from(p.slice_count()), policies.len());
    for (slice, policy) in policies.iter().enumerate() {
        for (state, action) in policy.iter().enumerate() {
            let e = p.entry_at(slice as u16, state).unwrap();
            let c = p.table().alphabet[usize::from(e)];
            assert_eq!(c.action, action.unwrap_or(policy_runtime::NO_ACTION), "slice {slice} state {state}");
        }
    }
    let states = policies[0].len();
    assert_eq!(p.entry_at(policies.len() as u16, 0), Err(DecideError::IndexOutOfRange));
    assert_eq!(p.entry_at(0, states), Err(DecideError::IndexOutOfRange));
}

#[test]
fn slices_read_back_and_only_changes_are_stored() {
    let plan = small_plan();
    let base = plan.solution.policy.clone();
    // Slice 1 changes one state (state 9: cell (1, 0), layer 0, sector 0); slice 2 repeats slice 1.
    let mut changed = base.clone();
    changed[9] = Some((base[9].unwrap() + 1) % MDP_ACTIONS);
    let policies = vec![base.clone(), changed.clone(), changed.clone()];
    let slices = TimeSlices { epoch_unix_s: 925_776_000, bin_s: 3600, policies: &policies };
    let compiled = compile_sliced(&plan, &slices, None).unwrap();
    read_back(&compiled, &policies);
    // One change: state 9 at slice 1 (slice 2 repeats slice 1, so stores nothing).
    assert_eq!(compiled.changes, 1);
    let t = SlicedPolicy::from_bytes(&compiled.bytes).unwrap();
    let t = t.table();
    let (position, block) = (9 % usize::from(t.block_states), 9 / usize::from(t.block_states));
    assert_eq!(t.entry_count(), Some(1));
    let expected_index = t.alphabet.iter().position(|c| Some(c.action) == changed[9]).unwrap() as u8;
    assert_eq!(t.timeline_entry(0), Some(((position * 3 + 1) as u32, expected_index)));
    // Every block's base is its slice 0; the block of state 9 holds the one entry.
    let blocks = compiled.states.div_ceil(usize::from(t.block_states));
    let first_entry = |b: usize| u32::from_le_bytes(t.blocks[b * 8 + 4..b * 8 + 8].try_into().unwrap());
    assert!((0..=blocks).all(|b| first_entry(b) == u32::from(b > block)));
    assert_eq!(compiled, compile_sliced(&plan, &slices, None).unwrap(), "deterministic");
    let p = SlicedPolicy::from_bytes(&compiled.bytes).unwrap();
    assert_eq!(p.table().fingerprint, Header::of(&plan).unwrap().fingerprint);
    assert_eq!((p.table().epoch_unix_s, p.table().bin_s), (925_776_000, 3600));
}

#[test]
fn random_slices_that_share_nothing_still_encode() {
    let plan = small_plan();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
    let policies: Vec<_> = (0..24).map(|_| random_policy(&plan, &mut rng)).collect();
    let slices = TimeSlices { epoch_unix_s: 0, bin_s: 1800, policies: &policies };
    let compiled = compile_sliced(&plan, &slices, None).unwrap();
    read_back(&compiled, &policies);
    assert_eq!(compiled.alphabet_len, 46);
    // Random actions of 45 repeat with probability 1/45: about 44/45 of the non-goal (state, slice ≥ 1)
    // pairs are stored.
    let moving = plan.solution.policy.iter().filter(|a| a.is_some()).count();
    let expected = moving as f64 * 23.0 * 44.0 / 45.0;
    assert!(
        (compiled.changes as f64 - expected).abs() < 0.02 * expected,
        "{} changes, ~{expected:.0}",
        compiled.changes
    );
    // A limit below the size is refused with the size; at the size it passes.
    let size = compiled.bytes.len();
    let e = compile_sliced(&plan, &slices, Some(size - 1)).unwrap_err();
    assert_eq!(e, CompileError::TooLarge { bytes: size, limit: size - 1 });
    assert!(e.to_string().contains(&format!("{size} bytes")), "{e}");
    assert_eq!(compile_sliced(&plan, &slices, Some(size)).unwrap().bytes, compiled.bytes);
}

#[test]
fn impossible_slices_are_refused() {
    let plan = small_plan();
    let base = plan.solution.policy.clone();
    let ok = |p: &[Vec<Option<u8>>], epoch: i64, bin: u32| {
        compile_sliced(&plan, &TimeSlices { epoch_unix_s: epoch, bin_s: bin, policies: p }, None)
    };
    assert_eq!(ok(&[], 0, 60).unwrap_err(), CompileError::NoSlices);
    let one = vec![base.clone()];
    assert!(matches!(ok(&one, 0, 0), Err(CompileError::Horizon { bin_s: 0, .. })));
    assert!(matches!(ok(&one, i64::MAX - 10, 60), Err(CompileError::Horizon { .. })));
    assert!(ok(&one, i64::MAX - 60, 60).is_ok(), "the horizon may end at i64::MAX");
    let mut short = base.clone();
    short.pop();
    let e = ok(&[base.clone(), short], 0, 60).unwrap_err();
    assert_eq!(
        e,
        CompileError::InSlice {
            slice: 1,
            source: Box::new(CompileError::PolicyLength { expected: base.len(), found: base.len() - 1 })
        }
    );
    let many = vec![Vec::new(); 65_536];
    assert_eq!(ok(&many, 0, 1).unwrap_err(), CompileError::TooManySlices(65_536));
}
