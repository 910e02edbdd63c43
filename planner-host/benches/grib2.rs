//! Reading the real GFS sample (369 KB GRIB2, 27 messages) and building the default grid's wind from it
//! (`scenarios/gfs-plains-2011-10-11-00z.toml`: 21 × 21 cells × 11 layers): scan, select, decode gh on
//! 9 levels and u, v on 3, bilinear and height interpolation, uncertain wind per cell. Target ≤ 0.2 s.

use criterion::{criterion_group, criterion_main, Criterion};
use planner_host::grid::Geometry;
use planner_host::scenario::{Mode, Scenario};
use planner_host::wind::WindModel;
use std::path::Path;

fn gfs_wind(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/gfs-plains-2011-10-11-00z.toml");
    let scenario = Scenario::from_file(Path::new(path)).expect("GFS scenario");
    let geometry = Geometry::new(&scenario, Mode::ThreeD);
    let mut group = c.benchmark_group("grib2");
    group.sample_size(10);
    group.bench_function("gfs_sample_to_default_grid_wind", |b| {
        b.iter(|| WindModel::build(&scenario, &geometry).expect("GFS wind"));
    });
    group.finish();
}

criterion_group!(benches, gfs_wind);
criterion_main!(benches);
