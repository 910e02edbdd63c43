//! Reading a large GRIB2 file takes memory for the forecast used, not for the file: a file of 200
//! copies of the GFS sample (each copy with its own run year, so each is a separate forecast) is read
//! with every allocation counted (this test binary's own global allocator).

use planner_host::grid::Geometry;
use planner_host::scenario::{Mode, Scenario};
use planner_host::wind::WindModel;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size(), Ordering::SeqCst) + layout.size();
        PEAK.fetch_max(live, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::SeqCst);
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

const GFS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/gfs-2011-10-08-00z-f072-2p5deg-strat.grib2");
const GFS_SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/gfs-plains-2011-10-11-00z.toml");

const COPIES: u16 = 200;

#[test]
fn memory_follows_the_forecast_used_not_the_file() {
    let sample = std::fs::read(GFS).unwrap();
    // Section 1 starts right after the 16 bytes of section 0; its year is octets 13–14 (big-endian).
    let mut big = Vec::with_capacity(sample.len() * usize::from(COPIES));
    for copy in 0..COPIES {
        let mut offset = 0;
        let start = big.len();
        big.extend_from_slice(&sample);
        while offset < sample.len() {
            let length = u64::from_be_bytes(sample[offset + 8..offset + 16].try_into().unwrap()) as usize;
            // Copy 0 keeps 2011; the others are runs of 2012, 2013, … on the same day.
            let year = (2011 + copy).to_be_bytes();
            big[start + offset + 16 + 12..start + offset + 16 + 14].copy_from_slice(&year);
            offset += length;
        }
    }
    let dir = std::env::temp_dir().join(format!("aerostat-grib2-memory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("gfs-200-copies.grib2");
    std::fs::write(&file, &big).unwrap();
    let file_bytes = big.len();
    drop(big);
    drop(sample);
    let text = std::fs::read_to_string(GFS_SCENARIO).unwrap().replace(
        "soundings = \"../planner-host/data/gfs-2011-10-08-00z-f072-2p5deg-strat.grib2\"",
        &format!("soundings = {:?}", file.display().to_string()),
    );
    // The last copy's valid time: run 2210-10-08 00 UTC + 72 h.
    let text = text.replace("time = \"2011-10-11T00:00:00Z\"", "time = \"2210-10-11T00:00:00Z\"");
    let scenario = Scenario::from_toml(&text, "memory.toml").unwrap();
    let geometry = Geometry::new(&scenario, Mode::ThreeD);

    let before = LIVE.load(Ordering::SeqCst);
    PEAK.store(before, Ordering::SeqCst);
    let model = WindModel::build(&scenario, &geometry).unwrap();
    let peak = PEAK.load(Ordering::SeqCst) - before;
    let planner_host::wind::WindSource::Forecast(f) = &model.source else { panic!("a gridded source") };
    assert_eq!(f.reference_time.as_deref(), Some("2210-10-08T00:00:00Z"));
    assert_eq!(file_bytes, 369_061 * usize::from(COPIES));
    // The index of 5 400 messages, the 15 fields decoded (gh on 9 levels, u and v on 3; 144 × 73 f32
    // each) with their messages, and the wind model: about 2 MB, whatever the number of copies.
    assert!(peak < 4_000_000, "peak {peak} bytes for a file of {file_bytes} bytes");
    std::fs::remove_dir_all(&dir).ok();
}
