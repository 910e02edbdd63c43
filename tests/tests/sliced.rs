//! Guards the time-sliced table (format version 3, docs/architecture.md §4) on the default grid:
//! the 24-slice stand-in made of real policies (`tests::stand_in_slices`: the default scenario solved
//! for winds interpolated between the IEM soundings and the HWM93 set of the same place and time)
//! compresses and its size is reported against the 192 KiB budget; for it, for the GFS stand-in and for 24 seeded random slices that share
//! nothing, policy-runtime's `decide_at` from the bytes equals the host's policy at EVERY (slice, state),
//! at the first, a middle and the last second of the bin; bin boundaries pick the later bin; times
//! outside the horizon are typed errors; every truncation and every bit flip of a sliced table is
//! rejected; each loader refuses the other's version and `AnyPolicy` reads both.
//!
//! `cargo test --release -p tests --test sliced -- --nocapture` prints the sizes and compression
//! ratios the README quotes; with `SLICED_TABLE_OUT=FILE` it also writes the default stand-in's image
//! there (for `policy-runtime/scripts/callgrind-decide.sh FILE`).

use planner_host::compile::sliced::{compile_sliced, compile_timed, CompiledSliced, TimeSlices};
use planner_host::compile::CompileError;
use planner_host::pipeline::{Plan, Progress};
use planner_host::scenario::{Mode, Scenario, TimeSpec};
use planner_host::timed_plan::TimedPlan;
use policy_runtime::{
    AnyPolicy, Command, DecideError, Observation, Policy, Position, SlicedPolicy, TableError, MDP_ACTIONS,
};
use rand::{Rng, SeedableRng};
use std::path::Path;
use std::sync::OnceLock;
use tests::{state_parts, wind_for};

/// The budget of the 24-slice default-grid table, bytes (192 KiB).
const BUDGET_BYTES: usize = 192 * 1024;

/// 1999-05-04 00:00 UTC, the default scenario's time (`date -u -d 1999-05-04T00:00:00Z +%s`).
const EPOCH_1999_S: i64 = 925_776_000;

/// 2011-10-11 00:00 UTC, the GFS scenario's valid time (`date -u -d 2011-10-11T00:00:00Z +%s`).
const EPOCH_2011_S: i64 = 1_318_291_200;

/// One-hour bins.
const BIN_S: u32 = 3600;

/// Slices of the stand-ins: a day of hourly bins.
const SLICES: usize = 24;

fn scenario(file: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(file);
    Scenario::from_file(&path).expect("scenario loads")
}

/// A plan, its per-bin policies and their compiled table.
type StandIn = (Plan, Vec<Vec<Option<u8>>>, CompiledSliced);

/// The default stand-in (IEM → HWM93, 1999-05-04 00Z), compiled without a size limit.
fn default_stand_in() -> &'static StandIn {
    static CELL: OnceLock<StandIn> = OnceLock::new();
    CELL.get_or_init(|| {
        let other = scenario("hwm93-plains-1999-05-04-00z.toml");
        let (plan, policies) = tests::stand_in_slices(&Scenario::default_scenario(), &other, Mode::ThreeD, SLICES);
        let slices = TimeSlices { epoch_unix_s: EPOCH_1999_S, bin_s: BIN_S, policies: &policies };
        let compiled = compile_sliced(&plan, &slices, None).expect("the stand-in compiles");
        (plan, policies, compiled)
    })
}

/// Percentage of the states whose action differs from the slice before, per slice 1.., and their mean.
fn change_rates(policies: &[Vec<Option<u8>>]) -> (Vec<f64>, f64) {
    let rates: Vec<f64> = policies
        .windows(2)
        .map(|w| 100.0 * w[0].iter().zip(&w[1]).filter(|(a, b)| a != b).count() as f64 / w[0].len() as f64)
        .collect();
    let mean = rates.iter().sum::<f64>() / rates.len() as f64;
    (rates, mean)
}

fn report(what: &str, c: &CompiledSliced) {
    eprintln!(
        "{what}: {} slices, {} bytes ({} raw entry bytes, ratio {:.2}), blocks of {} states, {} changes ({:.2} bytes a change), CRC-32 0x{:08x}",
        c.slices,
        c.bytes.len(),
        c.raw_entry_bytes,
        c.raw_entry_bytes as f64 / c.bytes.len() as f64,
        c.block_states,
        c.changes,
        c.bytes.len() as f64 / c.changes.max(1) as f64,
        c.crc32
    );
}

/// `decide_at` of every (slice, state), from the bytes, at the first, a middle and the last second of
/// the slice's bin, by local metres and by latitude/longitude, against the host's command.
fn every_slice_and_state_agrees(bytes: &[u8], policies: &[Vec<Option<u8>>], epoch_s: i64) {
    let policy = SlicedPolicy::from_bytes(bytes).expect("the sliced table loads");
    let any = AnyPolicy::from_bytes(bytes).expect("AnyPolicy loads it");
    let grid = policy.table().grid;
    let (east_per_deg, north_per_deg) = grid.metres_per_deg();
    let mut disagreements = 0usize;
    for (k, slice) in policies.iter().enumerate() {
        let bin_start = epoch_s + k as i64 * i64::from(BIN_S);
        let times = [bin_start, bin_start + i64::from(BIN_S / 2), bin_start + i64::from(BIN_S) - 1];
        for (s, action) in slice.iter().enumerate() {
            let expected = action.map_or(Command::STATION_KEEPING, |a| Command::from_action(a).unwrap());
            let (ix, iy, iz, o) = state_parts(&grid, s);
            let (east_m, north_m) = grid.cell_centre_m(ix, iy);
            let lat_deg = grid.center_lat_deg + f64::from(north_m) / f64::from(north_per_deg);
            let lon_deg = grid.center_lon_deg + f64::from(east_m) / f64::from(east_per_deg);
            let (wind_east_mps, wind_north_mps) = wind_for(o, s);
            for position in [Position::Local { east_m, north_m }, Position::LatLon { lat_deg, lon_deg }] {
                let obs = Observation { position, alt_m: grid.layer_alt_m(iz), wind_east_mps, wind_north_mps };
                let t = times[s % 3];
                if policy.decide_at(t, &obs) != Ok(expected) || any.decide_at(t, &obs) != Ok(expected) {
                    disagreements += 1;
                }
            }
        }
    }
    assert_eq!(disagreements, 0, "(slice, state, position) triples that disagree");
}

/// The stand-in's size is reported, not asserted against the budget: its slices change 14 % of the
/// states an hour on average (printed), too many for 192 KiB (README, "Time-sliced tables"). What is
/// asserted: it compresses (smaller than the raw entries), every (slice, state) reads back, and the
/// budget as a limit is enforced with the size in the error.
#[test]
fn default_stand_in_compresses_and_every_slice_agrees() {
    let (plan, policies, compiled) = default_stand_in();
    report("default stand-in (IEM → HWM93)", compiled);
    // `policy-runtime/scripts/callgrind-decide.sh` measures `decide_at` on this image.
    if let Some(path) = std::env::var_os("SLICED_TABLE_OUT") {
        std::fs::write(&path, &compiled.bytes).expect("SLICED_TABLE_OUT is writable");
    }
    let (rates, mean) = change_rates(policies);
    eprintln!("  states changed from the slice before, %: {rates:.1?}, mean {mean:.1}");
    // Real policies do change between the slices (else the stand-in proves nothing).
    assert!(policies.windows(2).all(|w| w[0] != w[1]));
    assert!(compiled.bytes.len() < compiled.raw_entry_bytes, "{} bytes", compiled.bytes.len());
    every_slice_and_state_agrees(&compiled.bytes, policies, EPOCH_1999_S);
    let slices = TimeSlices { epoch_unix_s: EPOCH_1999_S, bin_s: BIN_S, policies };
    match compile_sliced(plan, &slices, Some(BUDGET_BYTES)) {
        Ok(c) => assert!(c.bytes.len() <= BUDGET_BYTES),
        Err(e) => assert_eq!(e, CompileError::TooLarge { bytes: compiled.bytes.len(), limit: BUDGET_BYTES }),
    }
}

/// The real time-aware plans (`TimedPlan::run` → `compile_timed`, what `planner-host compile` writes for
/// a `[time]` scenario): the default scenario over 24 hourly bins from 2026-01-01 00Z (its CSV wind
/// has one, undated, valid time: every bin shares one MDP, so the slices differ only where the horizon
/// binds) and the IGRA2 Utqiagvik series (12 bins between two soundings, a different MDP in every
/// bin), and the GFS scenario in time (24 bins over the sample's one valid time). Printed: size, ratio,
/// change rates; asserted: every (slice, state) reads back, the same bytes twice, the first and last
/// slices really differ (the horizon binds), and with the planner's defaults (`beyond_horizon =
/// "fail"`, `hold_fraction = 0.02`) the 24-slice tables of the default and GFS scenarios fit the flight
/// computer's 192 KiB.
#[test]
fn real_time_aware_plans_compile_deterministically_and_every_slice_agrees() {
    let mut default = Scenario::default_scenario();
    // 2026-01-01T00:00:00Z = 1 767 225 600 s (`date -u -d 2026-01-01T00:00:00Z +%s`).
    let epoch_2026_s = 1_767_225_600;
    let time = TimeSpec {
        bin_h: 1.0,
        horizon_h: 24.0,
        epoch: Some("2026-01-01T00:00:00Z".into()),
        valid_times: vec![],
        ..Default::default()
    };
    default.time = Some(time);
    let igra = scenario("igra2-utqiagvik-2010-06-01.toml");
    // 2010-06-01T00:00:00Z (`date -u -d 2010-06-01T00:00:00Z +%s`).
    let epoch_2010_s = 1_275_350_400;
    let gfs = scenario("gfs-plains-2011-10-11-00z-time.toml");
    // 2011-10-11T00:00:00Z (`date -u -d 2011-10-11T00:00:00Z +%s`).
    let epoch_2011_s = 1_318_291_200;
    for (what, scenario, epoch_s, budget) in [
        ("default planned in time, 24 × 1 h", default, epoch_2026_s, Some(BUDGET_BYTES)),
        ("IGRA2 Utqiagvik, 12 × 1 h", igra, epoch_2010_s, None),
        ("GFS scenario planned in time, 24 × 1 h", gfs, epoch_2011_s, Some(BUDGET_BYTES)),
    ] {
        let plan = TimedPlan::run(&scenario, Mode::ThreeD, scenario.solver.objective, Progress::Hidden).unwrap();
        let compiled = compile_timed(&plan, budget).expect("the time-aware plan compiles within its budget");
        report(what, &compiled);
        let (rates, mean) = change_rates(&plan.policy.policy);
        eprintln!("  states changed from the slice before, %: {rates:.1?}, mean {mean:.1}");
        assert_eq!(compile_timed(&plan, None).unwrap().bytes, compiled.bytes, "same plan, same bytes");
        assert_eq!(SlicedPolicy::from_bytes(&compiled.bytes).unwrap().table().epoch_unix_s, epoch_s);
        let policies = &plan.policy.policy;
        assert_ne!(policies[0], policies[policies.len() - 1], "{what}: the slices are not all one policy");
        every_slice_and_state_agrees(&compiled.bytes, policies, epoch_s);
    }
}

#[test]
fn gfs_stand_in_every_slice_agrees() {
    let gfs = scenario("gfs-plains-2011-10-11-00z.toml");
    let (plan, policies) = tests::stand_in_slices(&gfs, &Scenario::default_scenario(), Mode::ThreeD, SLICES);
    let slices = TimeSlices { epoch_unix_s: EPOCH_2011_S, bin_s: BIN_S, policies: &policies };
    let compiled = compile_sliced(&plan, &slices, None).unwrap();
    report("GFS stand-in (GFS 2011-10-11 → IEM 1999-05-04)", &compiled);
    eprintln!("  states changed from the slice before: mean {:.1} %", change_rates(&policies).1);
    assert!(compiled.bytes.len() < compiled.raw_entry_bytes, "{} bytes", compiled.bytes.len());
    every_slice_and_state_agrees(&compiled.bytes, &policies, EPOCH_2011_S);
}

#[test]
fn random_slices_that_share_nothing_encode_and_agree() {
    let (plan, _, _) = default_stand_in();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2026);
    let policies: Vec<Vec<Option<u8>>> = (0..SLICES)
        .map(|_| plan.solution.policy.iter().map(|a| a.map(|_| rng.random_range(0..MDP_ACTIONS))).collect())
        .collect();
    let slices = TimeSlices { epoch_unix_s: EPOCH_1999_S, bin_s: BIN_S, policies: &policies };
    let compiled = compile_sliced(plan, &slices, None).unwrap();
    report("24 random slices", &compiled);
    every_slice_and_state_agrees(&compiled.bytes, &policies, EPOCH_1999_S);
    // Larger than the budget: with the budget as the limit the encoder refuses it and says so.
    assert!(compiled.bytes.len() > BUDGET_BYTES);
    let e = compile_sliced(plan, &slices, Some(BUDGET_BYTES)).unwrap_err();
    assert_eq!(e, CompileError::TooLarge { bytes: compiled.bytes.len(), limit: BUDGET_BYTES });
}

/// A small sliced table of the default 2D plan: three slices, the middle one with some states changed.
fn small_sliced() -> StandIn {
    let plan = Plan::run(
        &Scenario::default_scenario(),
        Mode::TwoD,
        Scenario::default_scenario().solver.objective,
        planner_host::pipeline::Progress::Hidden,
    )
    .unwrap();
    let base = plan.solution.policy.clone();
    let mut middle = base.clone();
    for s in (0..base.len()).step_by(97) {
        middle[s] = middle[s].map(|a| (a + 1) % MDP_ACTIONS);
    }
    let policies = vec![base.clone(), middle, base];
    let slices = TimeSlices { epoch_unix_s: EPOCH_1999_S, bin_s: BIN_S, policies: &policies };
    let compiled = compile_sliced(&plan, &slices, None).unwrap();
    (plan, policies, compiled)
}

#[test]
fn bin_boundaries_pick_the_later_bin_and_the_horizon_is_enforced() {
    let (plan, policies, compiled) = small_sliced();
    let policy = SlicedPolicy::from_bytes(&compiled.bytes).unwrap();
    let grid = policy.table().grid;
    // A state whose command differs between slice 0 and slice 1 (state 97·1 was changed).
    let s = (1..policies[0].len()).map(|i| i * 97).find(|&s| policies[0][s] != policies[1][s]).unwrap();
    let (ix, iy, iz, o) = state_parts(&grid, s);
    let (east_m, north_m) = grid.cell_centre_m(ix, iy);
    let (wind_east_mps, wind_north_mps) = wind_for(o, s);
    let obs = Observation {
        position: Position::Local { east_m, north_m },
        alt_m: grid.layer_alt_m(iz),
        wind_east_mps,
        wind_north_mps,
    };
    let command = |k: usize| Ok(policies[k][s].map_or(Command::STATION_KEEPING, |a| Command::from_action(a).unwrap()));
    let bin = i64::from(BIN_S);
    assert_eq!(policy.decide_at(EPOCH_1999_S, &obs), command(0));
    assert_eq!(policy.decide_at(EPOCH_1999_S + bin - 1, &obs), command(0));
    assert_eq!(policy.decide_at(EPOCH_1999_S + bin, &obs), command(1), "t = epoch + 1·bin is bin 1");
    assert_eq!(policy.decide_at(EPOCH_1999_S + 2 * bin - 1, &obs), command(1));
    assert_eq!(policy.decide_at(EPOCH_1999_S + 2 * bin, &obs), command(2), "t = epoch + 2·bin is bin 2");
    assert_eq!(policy.decide_at(EPOCH_1999_S + 3 * bin - 1, &obs), command(2));
    for (t, e) in [
        (EPOCH_1999_S - 1, DecideError::BeforeEpoch),
        (i64::MIN, DecideError::BeforeEpoch),
        (EPOCH_1999_S + 3 * bin, DecideError::AfterHorizon),
        (i64::MAX, DecideError::AfterHorizon),
    ] {
        assert_eq!(policy.decide_at(t, &obs), Err(e), "t = {t}");
        assert_eq!(policy.slice_at(t), Err(e), "t = {t}");
    }
    assert_eq!(policy.slice_at(EPOCH_1999_S + 2 * bin), Ok(2));
    // The time is checked before the observation: an out-of-horizon NaN observation is a time error.
    let nan = Observation { alt_m: f32::NAN, ..obs };
    assert_eq!(policy.decide_at(EPOCH_1999_S - 1, &nan), Err(DecideError::BeforeEpoch));
    assert_eq!(policy.decide_at(EPOCH_1999_S, &nan), Err(DecideError::NotFinite));
    drop(plan);
}

#[test]
fn every_truncation_and_bit_flip_is_rejected_and_versions_do_not_mix() {
    let (plan, _, compiled) = small_sliced();
    let bytes = &compiled.bytes;
    for len in 0..bytes.len() {
        assert!(SlicedPolicy::from_bytes(&bytes[..len]).is_err(), "cut to {len} bytes");
        assert!(AnyPolicy::from_bytes(&bytes[..len]).is_err(), "cut to {len} bytes");
    }
    let mut flipped = bytes.clone();
    for bit in 0..bytes.len() * 8 {
        flipped[bit / 8] ^= 1 << (bit % 8);
        assert!(SlicedPolicy::from_bytes(&flipped).is_err(), "bit {bit} flipped");
        flipped[bit / 8] ^= 1 << (bit % 8);
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert_eq!(SlicedPolicy::from_bytes(&longer).unwrap_err(), TableError::TrailingBytes);
    // The static loader refuses version 3, the sliced loader version 2; AnyPolicy reads both.
    let static_table = planner_host::compile::compile(&plan).unwrap();
    assert_eq!(Policy::from_bytes(bytes).unwrap_err(), TableError::BadVersion(3));
    assert_eq!(SlicedPolicy::from_bytes(&static_table.bytes).unwrap_err(), TableError::BadVersion(2));
    assert!(matches!(AnyPolicy::from_bytes(&static_table.bytes), Ok(AnyPolicy::Static(_))));
    assert!(matches!(AnyPolicy::from_bytes(bytes), Ok(AnyPolicy::Sliced(_))));
    eprintln!("small 2D sliced table: {} bytes, {} bit flips rejected", bytes.len(), bytes.len() * 8);
}
