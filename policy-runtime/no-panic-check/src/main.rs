//! See `Cargo.toml`: links only if no panic is reachable from the calls below.
#![no_std]
#![no_main]

use core::hint::black_box;
use policy_runtime::envelope::{header, is_envelope, key_id, Envelope};
use policy_runtime::{
    bits_for, block_bits, full_block_len, pack_bits, pack_entries, packed_bits_len, packed_len, sector_of, unpack_bits,
    unpack_entry, AnyPolicy,
    Command, Observation, Policy, Position, SlicedPolicy,
};

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    extern "C" {
        fn PANIC_IS_REACHABLE() -> !;
    }
    // SAFETY: never called if the check passes; if a panic path survives, linking fails.
    #[allow(unsafe_code)]
    unsafe {
        PANIC_IS_REACHABLE()
    }
}

static IMAGE: [u8; 1024] = [0; 1024];

#[no_mangle]
pub extern "C" fn _start() -> ! {
    let mut sum = 0u32;
    let len = black_box(IMAGE.len());
    let image = black_box(IMAGE.get(..len).unwrap_or(&[]));
    let obs = black_box(Observation {
        position: black_box(Position::LatLon { lat_deg: 1.0, lon_deg: 2.0 }),
        alt_m: 3.0,
        wind_east_mps: 4.0,
        wind_north_mps: 5.0,
    });
    let local = black_box(Observation { position: black_box(Position::Local { east_m: 1.0, north_m: 2.0 }), ..obs });
    if let Ok(p) = Policy::from_bytes(image) {
        for o in [&obs, &local] {
            if let Ok(c) = p.decide(o) {
                sum = sum.wrapping_add(u32::from(c.action));
            }
            if let Ok(q) = p.quantise(o) {
                sum = sum.wrapping_add(q.state as u32);
            }
        }
        let at = p.command_at(black_box(1), black_box(2), black_box(3), black_box(4));
        sum = sum.wrapping_add(at.map_or(0, |c| u32::from(c.action)));
        sum = sum.wrapping_add(p.entry(black_box(7)).map_or(0, u32::from));
        sum = sum.wrapping_add(p.crc32() ^ p.state_count() as u32);
        sum = sum.wrapping_add(u32::from(p.is_goal(black_box(1), black_box(1))));
        sum = sum.wrapping_add(u32::from(p.goal_command().action));
        let t = black_box(p.table());
        sum = sum.wrapping_add(u32::from(t.check().is_ok()));
        sum = sum.wrapping_add(t.encoded_len_bound() as u32);
        sum = sum.wrapping_add(t.encoded_len() as u32);
        let g = t.grid;
        let (e, n) = g.project(black_box(1.0), black_box(2.0));
        sum = sum.wrapping_add(g.cell_of(e, n).map_or(0, |(a, b)| u32::from(a ^ b)));
        sum = sum.wrapping_add(g.layer_of(black_box(5.0)).map_or(0, u32::from));
        let (ce, cn) = g.cell_centre_m(black_box(1), black_box(2));
        sum = sum.wrapping_add((ce + cn + g.layer_alt_m(black_box(3))) as u32);
        let (lat, lon) = g.cell_centre_latlon(black_box(1), black_box(2));
        let (ulat, ulon) = g.unproject(black_box(1.0), black_box(2.0));
        sum = sum.wrapping_add((lat + lon + ulat + ulon) as u32);
        sum = sum.wrapping_add(g.state_index(black_box(1), black_box(2), black_box(3), 4) as u32);
        sum = sum.wrapping_add(g.checked_state_count().unwrap_or(0) as u32);
        sum = sum.wrapping_add(u32::from(g.check().is_ok()));
    }
    if let Ok(e) = Envelope::parse(image) {
        sum = sum.wrapping_add(e.sequence ^ e.table.len() as u32 ^ e.signed.len() as u32);
        sum = sum.wrapping_add(u32::from(e.signature[63] ^ e.key_id[7]));
    }
    sum = sum.wrapping_add(u32::from(is_envelope(image)));
    let key = black_box([3u8; 32]);
    let h = header(&key_id(&key), black_box(9), black_box(100));
    sum = sum.wrapping_add(h.map_or(0, |h| u32::from(h[21])));
    // The time-sliced table (format version 3) and the loader of either version.
    if let Ok(p) = SlicedPolicy::from_bytes(image) {
        let t = black_box(black_box(5i64).wrapping_mul(1_000_000_007));
        for o in [&obs, &local] {
            if let Ok(c) = p.decide_at(t, o) {
                sum = sum.wrapping_add(u32::from(c.action));
            }
            if let Ok(q) = p.quantise(o) {
                sum = sum.wrapping_add(q.state as u32);
            }
        }
        sum = sum.wrapping_add(p.slice_at(t).map_or(0, u32::from));
        sum = sum.wrapping_add(p.entry_at(black_box(2), black_box(7)).map_or(0, u32::from));
        let at = p.command_at(black_box(2), black_box(1), black_box(2), black_box(3), black_box(4));
        sum = sum.wrapping_add(at.map_or(0, |c| u32::from(c.action)));
        sum = sum.wrapping_add(p.crc32() ^ p.state_count() as u32 ^ u32::from(p.slice_count()));
        sum = sum.wrapping_add(u32::from(p.goal_command().action));
        let t = black_box(p.table());
        sum = sum.wrapping_add(u32::from(t.check().is_ok()));
        sum = sum.wrapping_add(t.encoded_len() as u32 ^ t.blocks().unwrap_or(0) as u32);
        sum = sum.wrapping_add(t.entry(black_box(1), black_box(9)).map_or(0, u32::from));
        sum = sum.wrapping_add(t.entry_count().unwrap_or(0) as u32 ^ u32::from(t.key_bits() ^ t.value_bits()));
        sum = sum.wrapping_add(t.timeline_entry(black_box(3)).map_or(0, |(k, v)| k ^ u32::from(v)));
        sum = sum.wrapping_add(t.horizon_end_unix_s().unwrap_or(0) as u32);
    }
    if let Ok(p) = AnyPolicy::from_bytes(image) {
        let t = black_box(7i64);
        sum = sum.wrapping_add(p.decide_at(t, &obs).map_or(0, |c| u32::from(c.action)) ^ p.crc32());
        sum = sum.wrapping_add(p.quantise(&local).map_or(0, |q| q.state as u32) ^ p.state_count() as u32);
        sum = sum.wrapping_add(u32::from(p.grid().nx ^ p.goal().0));
        sum = sum.wrapping_add(p.sliced().map_or(0, |s| s.slice_at(t).map_or(1, u32::from)));
    }
    if let Ok(p) = Policy::from_bytes(image) {
        sum = sum.wrapping_add(p.decide_at(black_box(3), &local).map_or(0, |c| u32::from(c.action)));
    }
    sum = sum.wrapping_add(u32::from(block_bits(black_box(5))));
    sum = sum.wrapping_add(full_block_len(black_box(36), black_box(3)) as u32);
    let c = black_box(Command::from_action(black_box(7)));
    sum = sum.wrapping_add(u32::from(c.is_some_and(|c| c.check().is_ok())));
    let mut out = [0u8; 16];
    let n = black_box(5usize);
    let r = pack_entries((0..n).map(|i| i as u8), black_box(3), &mut out);
    sum = sum.wrapping_add(u32::from(r.is_ok()));
    sum = sum.wrapping_add(unpack_entry(&out, black_box(3), black_box(5)).map_or(0, u32::from));
    let r = pack_bits((0..n).map(|i| i as u32 * 1000), black_box(20), &mut out);
    sum = sum.wrapping_add(u32::from(r.is_ok()) ^ unpack_bits(&out, black_box(20), black_box(2)).unwrap_or(0));
    sum = sum.wrapping_add(packed_bits_len(black_box(100), black_box(27)).unwrap_or(0) as u32);
    sum = sum.wrapping_add(sector_of(black_box(1.0), black_box(-1.0)).map_or(9, u32::from));
    sum = sum.wrapping_add(packed_len(black_box(100), black_box(3)).unwrap_or(0) as u32);
    sum = sum.wrapping_add(u32::from(bits_for(black_box(46))));
    black_box(sum);
    loop {
        core::hint::spin_loop();
    }
}
