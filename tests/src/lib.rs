//! Host <-> runtime cross-checks live in tests/. This library is their one shared fixture: the default
//! scenario planned and compiled by the real pipeline, so every suite checks the same table and none
//! keeps its own copy of how it is built. (policy-runtime's own tests cannot use it: the runtime must
//! not depend on the planner, so they build their small tables by hand.)

use planner_host::compile::{compile, CompiledTable};
use planner_host::pipeline::{Plan, Progress};
use planner_host::scenario::{Mode, Objective, Scenario};
use std::sync::OnceLock;

/// Plans the default scenario in `mode` for `objective` and compiles it, afresh on every call (for the
/// tests that compare two independent runs).
pub fn compile_default(mode: Mode, objective: Objective) -> (Plan, CompiledTable) {
    let plan =
        Plan::run(&Scenario::default_scenario(), mode, objective, Progress::Hidden).expect("default scenario plans");
    let table = compile(&plan).expect("default plan compiles");
    (plan, table)
}

/// The default scenario's plan and table in `mode`, with the scenario's own objective, built once per
/// test binary and shared by its tests.
pub fn default_compiled(mode: Mode) -> &'static (Plan, CompiledTable) {
    static PLANS: [OnceLock<(Plan, CompiledTable)>; 2] = [OnceLock::new(), OnceLock::new()];
    let slot = match mode {
        Mode::TwoD => &PLANS[0],
        Mode::ThreeD => &PLANS[1],
    };
    slot.get_or_init(|| compile_default(mode, Scenario::default_scenario().solver.objective))
}
