//! Time-sliced (format version 3) tables in the slots: validated by the same stages, flown with the
//! frame's time, booted again; and the replay's frame lines for them.

use super::tests::{crc32_of, table_bytes, uplink};
use super::*;
use crate::flash::sim::SimFlash;
use crate::record::{uplink_record_header, Frame, RecordReader, HEADER};
use crate::replay::{replay, write_boot, End, Resume};
use policy_runtime::{Command, DecideError, Observation, Policy, Position, SlicedTable};

/// 1999-05-04T00:00:00Z, UTC seconds (`date -u -d 1999-05-04T00:00:00Z +%s`): slice 0 starts here.
pub(super) const EPOCH_UNIX_S: i64 = 925_776_000;
/// One-hour slices.
pub(super) const BIN_S: u32 = 3600;

/// A time-sliced table for the mission of [`table_bytes`]`(nx, goal, action)` (its header, grid,
/// goal, calm threshold and alphabet, read back with the runtime's decoder), written from
/// `policy-runtime/table-format.md` "Version 3" and encoded by the runtime's encoder: two slices of
/// [`BIN_S`] from [`EPOCH_UNIX_S`], one block of all `nx·9` states. Slice 0 is the static table's
/// policy (sector 4 of every cell but the goal flies `action`): the block's base, palette `[0, 1]`
/// and the static table's 1-bit entries as its palette indices. Slice 1 is station keeping
/// everywhere: one timeline entry (key `position·2 + 1`, value 0) for every state whose slice-0 index
/// is 1.
pub(super) fn sliced_table_bytes(nx: u16, goal: (u16, u16), action: u8) -> Vec<u8> {
    let static_image = table_bytes(nx, goal, action);
    let policy = Policy::from_bytes(&static_image).unwrap();
    let t = policy.table();
    let states = policy.state_count();
    let mut data = vec![2, 0, 1];
    data.extend_from_slice(t.entries);
    let flying: Vec<u32> = (0..states).filter(|&s| policy.entry(s).unwrap() == 1).map(|s| s as u32).collect();
    let blocks: Vec<u8> = [(0u32, 0u32), (data.len() as u32, flying.len() as u32)]
        .iter()
        .flat_map(|(offset, first)| offset.to_le_bytes().into_iter().chain(first.to_le_bytes()))
        .collect();
    let (key_bits, value_bits) = (policy_runtime::bits_for(states * 2), policy_runtime::bits_for(t.alphabet.len()));
    let mut keys = vec![0u8; policy_runtime::packed_bits_len(flying.len(), key_bits).unwrap()];
    policy_runtime::pack_bits(flying.iter().map(|p| p * 2 + 1), key_bits, &mut keys).unwrap();
    let mut values = vec![0u8; policy_runtime::packed_bits_len(flying.len(), value_bits).unwrap()];
    policy_runtime::pack_bits(flying.iter().map(|_| 0), value_bits, &mut values).unwrap();
    let table = SlicedTable {
        magic: MAGIC,
        version: SLICED_FORMAT_VERSION,
        fingerprint: t.fingerprint,
        grid: t.grid,
        goal: t.goal,
        min_wind_mps: t.min_wind_mps,
        alphabet: t.alphabet.clone(),
        epoch_unix_s: EPOCH_UNIX_S,
        bin_s: BIN_S,
        slices: 2,
        block_states: states as u16,
        blocks: &blocks,
        data: &data,
        keys: &keys,
        values: &values,
    };
    assert_eq!((table.key_bits(), table.value_bits()), (key_bits, value_bits), "the widths the spec derives");
    let mut buf = vec![0u8; table.encoded_len()];
    let n = table.encode(&mut buf).unwrap().len();
    buf.truncate(n);
    buf
}

/// The image with its last four bytes set to the CRC-32 of the rest (so only a later stage can
/// catch a change).
fn crc_fixed(mut image: Vec<u8>) -> Vec<u8> {
    let n = image.len() - 4;
    let crc = crc32_of(&image[..n]);
    image[n..].copy_from_slice(&crc.to_le_bytes());
    image
}

/// Cell (0, 0) of the two-cell grid (10 km west of the centre), at its layer, with a 3 m/s wind
/// toward the south: sector 4, state 4.
fn west_cell_obs() -> Observation {
    Observation {
        position: Position::Local { east_m: -10_000.0, north_m: 0.0 },
        alt_m: 19_400.0,
        wind_east_mps: 0.0,
        wind_north_mps: -3.0,
    }
}

#[test]
fn a_time_sliced_uplink_is_accepted_decides_with_the_time_and_boots_again() {
    let mut slots = Slots::boot(SimFlash::new(), &table_bytes(2, (1, 0), 7)).unwrap().0;
    let image = sliced_table_bytes(2, (1, 0), 12);
    let accepted = uplink(&mut slots, &image, 64).unwrap();
    assert_eq!((accepted.seq, accepted.crc), (1, crc32_of(&image[..image.len() - 4])));
    assert_eq!(slots.active_slot(), 'B');
    let fly = |slots: &Slots<SimFlash>, t: i64| slots.policy().decide_at(t, &west_cell_obs()).map(|c| c.action);
    let check = |slots: &Slots<SimFlash>| {
        assert_eq!(slots.policy().sliced().map(|p| p.slice_count()), Some(2));
        let bin = i64::from(BIN_S);
        // Slice 0: the static policy's action 12; slice 1, from exactly one bin on: station keeping.
        assert_eq!(fly(slots, EPOCH_UNIX_S), Ok(12));
        assert_eq!(fly(slots, EPOCH_UNIX_S + bin - 1), Ok(12));
        assert_eq!(fly(slots, EPOCH_UNIX_S + bin), Ok(Command::STATION_KEEPING.action));
        assert_eq!(fly(slots, EPOCH_UNIX_S + 2 * bin - 1), Ok(Command::STATION_KEEPING.action));
        for (t, e) in [
            (EPOCH_UNIX_S - 1, DecideError::BeforeEpoch),
            (i64::MIN, DecideError::BeforeEpoch),
            (EPOCH_UNIX_S + 2 * bin, DecideError::AfterHorizon),
            (i64::MAX, DecideError::AfterHorizon),
        ] {
            assert_eq!(fly(slots, t), Err(e), "t = {t}");
        }
    };
    check(&slots);
    // Read in place from slot B, and flown again after a reboot.
    assert_eq!(slots.flash().read(SLOTS[1].offset, image.len()).unwrap(), &image[..]);
    let mut slots = Slots::boot(slots.into_flash(), &table_bytes(2, (1, 0), 7)).unwrap().0;
    assert_eq!((slots.active_slot(), slots.sequence(), slots.policy().crc32()), ('B', 1, accepted.crc));
    check(&slots);
    // A static table replaces it (same mission): the time is ignored again.
    uplink(&mut slots, &table_bytes(2, (1, 0), 22), 64).unwrap();
    assert!(slots.policy().sliced().is_none());
    assert_eq!((slots.active_slot(), fly(&slots, i64::MIN)), ('A', Ok(22)));
}

#[test]
fn a_time_sliced_image_passes_the_same_stages_as_a_static_one() {
    let mut slots = Slots::boot(SimFlash::new(), &table_bytes(2, (1, 0), 7)).unwrap().0;
    let good = sliced_table_bytes(2, (1, 0), 12);
    assert_eq!(good[4], 3, "the version byte");
    let mut flipped = good.clone();
    flipped[40] ^= 0x01;
    assert_eq!(uplink(&mut slots, &flipped, 64).unwrap_err().stage(), Some(Validation::Crc));
    let mut v4 = good.clone();
    v4[4] = 4;
    let r = uplink(&mut slots, &crc_fixed(v4), 64).unwrap_err();
    assert_eq!((r, r.stage()), (Rejection::Table(TableError::BadVersion(4)), Some(Validation::Version)));
    // Slice 1's palette names command 1 instead of 0: the goal cell would not station-keep in that
    // slice, a rule of SlicedTable::check (the CRC recomputed, so only the check can see it). The
    // image ends with slice 1's block data `01 00`, then the CRC.
    let mut goal = good.clone();
    let at = goal.len() - 4 - 1;
    assert_eq!(goal[at - 1..at + 1], [1, 0]);
    goal[at] = 1;
    let r = uplink(&mut slots, &crc_fixed(goal), 64).unwrap_err();
    assert_eq!(r.stage(), Some(Validation::Check), "{r}");
    // Another mission's grid or goal.
    assert_eq!(uplink(&mut slots, &sliced_table_bytes(3, (1, 0), 12), 64), Err(Rejection::Mission));
    assert_eq!(uplink(&mut slots, &sliced_table_bytes(2, (0, 0), 12), 64), Err(Rejection::Mission));
    assert_eq!((slots.active_slot(), slots.sequence()), ('A', 0));
    assert!(slots.policy().sliced().is_none());
    // Taller than the slot: rejected at the size stage before a byte is parsed.
    let mut oversize = good.clone();
    oversize.resize(SLOTS[0].capacity() + 1, 0);
    let capacity = SLOTS[0].capacity();
    assert_eq!(uplink(&mut slots, &oversize, 64), Err(Rejection::TooLarge { received: capacity + 1, capacity }));
    uplink(&mut slots, &good, 64).unwrap();
    assert_eq!(slots.active_slot(), 'B');
}

/// The replay's lines for a time-sliced table, written out by hand from the replay's format (module
/// doc of `replay`): `t=` and `slice=` only while it flies, the horizon errors typed.
#[test]
fn frame_lines_of_a_time_sliced_table_carry_the_time_and_slice() {
    let factory = table_bytes(2, (1, 0), 7);
    let (mut slots, report) = Slots::boot(SimFlash::new(), &factory).unwrap();
    let image = sliced_table_bytes(2, (1, 0), 12);
    let bin = i64::from(BIN_S);
    // lon −96.41° is about 9.9 km west of the centre: cell (0, 0).
    let west = |time_unix_s| Frame {
        time_unix_s,
        lat_deg: 35.6,
        lon_deg: -96.41,
        alt_m: 19_400.0,
        wind_east_mps: 0.0,
        wind_north_mps: -3.0,
    };
    let mut file = HEADER.to_vec();
    file.extend_from_slice(&west(EPOCH_UNIX_S - 1).to_record());
    file.extend_from_slice(&uplink_record_header(image.len() as u32));
    file.extend_from_slice(&image);
    for t in [EPOCH_UNIX_S, EPOCH_UNIX_S + bin - 1, EPOCH_UNIX_S + bin, EPOCH_UNIX_S - 1, EPOCH_UNIX_S + 2 * bin] {
        file.extend_from_slice(&west(t).to_record());
    }
    file.extend_from_slice(&Frame { alt_m: 25_000.0, ..west(EPOCH_UNIX_S + bin) }.to_record());
    let mut log = String::new();
    write_boot(&mut log, &slots, &report).unwrap();
    let end = replay(&mut slots, &mut RecordReader::new(&file[..]).unwrap(), &mut log, Resume::default()).unwrap();
    assert!(matches!(end, End::Finished(_)));
    let crc = crc32_of(&image[..image.len() - 4]);
    let n = image.len();
    let want = format!(
        "boot: factory table installed in slot A, sequence 0\n\
         boot: slot A active, sequence 0, table crc={factory_crc:#010x} grid 2x1x1, 18 states; slot B uncommitted (no record)\n\
         frame 0: slot=A obs=4 cmd action=7 thr=1.000,0.000,0.000,0.000 ballonet=Hold\n\
         uplink 1: {n} bytes -> slot B: accepted, sequence 1, table crc={crc:#010x} grid 2x1x1, 2 slices of 3600 s from t=925776000; active slot B\n\
         frame 1: slot=B t=925776000 slice=0 obs=4 cmd action=12 thr=0.707,0.707,0.000,0.000 ballonet=Hold\n\
         frame 2: slot=B t=925779599 slice=0 obs=4 cmd action=12 thr=0.707,0.707,0.000,0.000 ballonet=Hold\n\
         frame 3: slot=B t=925779600 slice=1 obs=4 cmd action=255 thr=0.000,0.000,0.000,0.000 ballonet=Hold\n\
         frame 4: slot=B t=925775999 error BeforeEpoch\n\
         frame 5: slot=B t=925783200 error AfterHorizon\n\
         frame 6: slot=B t=925779600 slice=1 error OutsideBand\n\
         end: 7 frames (4 commands, 3 errors), 1 uplinks (1 accepted, 0 rejected, 0 cut by a reset), 0 resets\n",
        factory_crc = crc32_of(&factory[..factory.len() - 4]),
    );
    assert_eq!(log, want);
    // After a reset the boot line names the time axis too.
    let (slots, report) = Slots::boot(slots.into_flash(), &factory).unwrap();
    let mut line = String::new();
    write_boot(&mut line, &slots, &report).unwrap();
    assert_eq!(
        line,
        format!(
            "boot: slot B active, sequence 1, table crc={crc:#010x} grid 2x1x1, 18 states, 2 slices of 3600 s from t=925776000; \
             slot A standby, sequence 0, table crc={:#010x}\n",
            crc32_of(&factory[..factory.len() - 4])
        )
    );
}
