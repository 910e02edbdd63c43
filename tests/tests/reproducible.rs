//! Guards reproducibility: the same scenario compiles to byte-identical tables in two runs —
//! two independent plans of the default scenario in 2D, and in 3D one plan built on a single thread
//! against one on the default thread pool (the solver and the Monte Carlo transitions promise results
//! independent of the thread count). The fingerprint is a pure function of the inputs, and mode and
//! objective are part of it.

use planner_host::compile::fingerprint::fingerprint;
use planner_host::compile::CompiledTable;
use planner_host::scenario::{Mode, Objective};

fn compile_default(mode: Mode, objective: Objective) -> CompiledTable {
    let (plan, table) = tests::compile_default(mode, objective);
    let expected = fingerprint(&plan.scenario, mode, objective, plan.wind.source.fingerprint_bytes()).unwrap();
    assert_eq!(table.fingerprint, expected);
    table
}

#[test]
fn two_runs_in_2d_give_identical_bytes() {
    let a = compile_default(Mode::TwoD, Objective::Paper);
    let b = compile_default(Mode::TwoD, Objective::Paper);
    assert_eq!(a.bytes, b.bytes);
    assert_eq!(a, b);
    let time = compile_default(Mode::TwoD, Objective::Time);
    assert_ne!(a.fingerprint, time.fingerprint);
}

#[test]
fn one_thread_and_many_threads_in_3d_give_identical_bytes() {
    let single = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let a = single.install(|| compile_default(Mode::ThreeD, Objective::Paper));
    let many = rayon::ThreadPoolBuilder::new().num_threads(4).build().unwrap();
    let b = many.install(|| compile_default(Mode::ThreeD, Objective::Paper));
    assert_eq!(a.bytes.len(), b.bytes.len());
    assert!(a.bytes == b.bytes, "3D tables differ between 1 and 4 threads");
    assert_eq!(a, b);
    let two_d = compile_default(Mode::TwoD, Objective::Paper);
    assert_ne!(a.fingerprint, two_d.fingerprint);
}
