//! One Bellman backup (one value-iteration sweep: the cell values `W`, then `max_a Q(s, a)` for every
//! state) of the default static 3D MDP, its transition rows already built: `sweep/default_3d` is
//! [`Backup::new`], the fastest kernel this CPU has (the AVX-512 one where it can run, else the AVX2
//! one); `sweep/default_3d_avx2` the AVX2 kernel (on a CPU with AVX2, also where AVX-512 would run);
//! `sweep/default_3d_compact` the portable sweep on the compact copy of the rows, what a CPU without
//! AVX2 runs; `sweep/default_3d_direct` the same sweep on the MDP's own rows, as it ran before the
//! compact copy. They are timed in turn in one run, so they share the machine's load. Also the
//! machine's memory bandwidth, a streaming read of a buffer far larger than the caches
//! (`memory/stream_read_*`), so the sweep's bytes can be set against what the memory delivers. The bytes
//! a sweep moves are printed at the start ([`Backup::bytes_per_sweep`]).
//!
//! On a machine shared with other work the wall times above rise with its load, so the bench also
//! prints each kernel's CPU time per sweep on one thread (`cpu/…`: the thread's user + system time
//! from `/proc/thread-self/stat` over 200 sweeps), which counts only the time the sweep was on a core.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use planner_host::grid::Geometry;
use planner_host::mdp::Mdp;
use planner_host::scenario::{Mode, Objective, Scenario};
use planner_host::solve::Backup;
use planner_host::wind::WindModel;
use rayon::prelude::*;

fn sweep(c: &mut Criterion) {
    let scenario = Scenario::default_scenario();
    let geometry = Geometry::new(&scenario, Mode::ThreeD);
    let wind = WindModel::build(&scenario, &geometry).expect("default wind");
    let mdp = Mdp::build(&scenario, &geometry, &wind, Objective::Paper, None);
    let gamma = scenario.solver.paper.gamma;
    let mut backup = Backup::new(&mdp);
    let states = mdp.states();
    let (mut value, mut next, mut policy) = (vec![0.0; states], vec![0.0; states], vec![None; states]);
    // Values of 30 sweeps in, not the all-zero start: every future term then has its real operands.
    for _ in 0..30 {
        backup.sweep(gamma, &value, &mut next, &mut policy);
        std::mem::swap(&mut value, &mut next);
    }
    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("one-thread pool");
    let kernels = [
        Some(("default_3d", Backup::new(&mdp))),
        Backup::avx2(&mdp).map(|b| ("default_3d_avx2", b)),
        Some(("default_3d_compact", Backup::compact(&mdp))),
        Some(("default_3d_direct", Backup::direct(&mdp))),
    ];
    for (name, mut kernel) in kernels.into_iter().flatten() {
        let (mut next, mut policy) = (next.clone(), policy.clone());
        let ms = one_thread.install(|| -> Option<f64> {
            const SWEEPS: u32 = 200;
            let before = thread_cpu_s();
            for _ in 0..SWEEPS {
                kernel.sweep(gamma, &value, &mut next, &mut policy);
            }
            Some((thread_cpu_s()? - before?) * 1e3 / f64::from(SWEEPS))
        });
        match ms {
            Some(ms) => eprintln!("cpu/{name}: {ms:.2} ms CPU time per sweep on one thread"),
            None => eprintln!("cpu/{name}: skipped: no /proc/thread-self/stat"),
        }
    }
    let bytes = backup.bytes_per_sweep();
    let kernel = backup.kernel_name();
    eprintln!("sweep/default_3d: {states} states, {kernel}, {bytes} bytes read and written per sweep");
    let mut group = c.benchmark_group("sweep");
    group.throughput(Throughput::Bytes(bytes as u64));
    group.bench_function("default_3d", |b| b.iter(|| backup.sweep(gamma, &value, &mut next, &mut policy)));
    if let Some(mut avx2) = Backup::avx2(&mdp) {
        group.bench_function("default_3d_avx2", |b| b.iter(|| avx2.sweep(gamma, &value, &mut next, &mut policy)));
    }
    let mut compact = Backup::compact(&mdp);
    let bytes = compact.bytes_per_sweep();
    eprintln!("sweep/default_3d_compact: {bytes} bytes read and written per sweep");
    group.throughput(Throughput::Bytes(bytes as u64));
    group.bench_function("default_3d_compact", |b| b.iter(|| compact.sweep(gamma, &value, &mut next, &mut policy)));
    let mut direct = Backup::direct(&mdp);
    let bytes = direct.bytes_per_sweep();
    eprintln!("sweep/default_3d_direct: {bytes} bytes read and written per sweep");
    group.throughput(Throughput::Bytes(bytes as u64));
    group.bench_function("default_3d_direct", |b| b.iter(|| direct.sweep(gamma, &value, &mut next, &mut policy)));
    group.finish();
}

/// User + system CPU time of the calling thread, seconds (fields 14 and 15 of `/proc/thread-self/stat`,
/// in clock ticks of 1/100 s: Linux's `USER_HZ`), or `None` where that file is not there.
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count fields after it.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i)?.parse::<u64>().ok();
    Some((ticks(11)? + ticks(12)?) as f64 / 100.0)
}

/// Sum of a 1 GiB buffer of `u64`, on one thread and on all (rayon, as the sweep runs): a read stream
/// over twice the 480 MiB last-level cache this VM reports, so it measures DRAM, not cache.
fn memory(c: &mut Criterion) {
    const BYTES: usize = 1 << 30;
    let buffer: Vec<u64> = (0..BYTES / 8).map(|i| i as u64).collect();
    let mut group = c.benchmark_group("memory");
    group.sample_size(10);
    group.throughput(Throughput::Bytes(BYTES as u64));
    group.bench_function("stream_read_1_thread", |b| {
        b.iter(|| buffer.iter().fold(0u64, |s, &x| s.wrapping_add(x)));
    });
    group.bench_function("stream_read_all_threads", |b| {
        b.iter(|| buffer.par_chunks(1 << 16).map(|c| c.iter().fold(0u64, |s, &x| s.wrapping_add(x))).sum::<u64>());
    });
    group.finish();
}

criterion_group!(benches, sweep, memory);
criterion_main!(benches);
