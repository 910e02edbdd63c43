//! The methods compared in the evaluation (paper §5.3.1) and what each needs to fly.
//!
//! | method | plan | who decides |
//! |---|---|---|
//! | `3d-mdp` | 3D MDP, objective `paper` (Eq. 16–22) | policy-runtime, from the compiled table |
//! | `3d-mdp-time` | 3D MDP, objective `time` (expected hours) | policy-runtime, from the compiled table |
//! | `2d-mdp` | the same MDP as `3d-mdp` at the station altitude only (objective `paper`) | policy-runtime |
//! | `greedy` | none | the host, from the forecast mean wind ([`Greedy`](super::greedy::Greedy)) |
//!
//! The greedy baseline's rule is in [`greedy`](super::greedy).

use super::simulate::World;
use crate::grid::Geometry;
use crate::pipeline::{Plan, Progress};
use crate::scenario::{Mode, Objective, Scenario};
use crate::wind::{SoundingError, WindModel};
use policy_runtime::TableError;
use thiserror::Error;

crate::names::named_enum! {
    /// A method of the evaluation; [`Method::ALL`] is the report order.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum Method {
        /// The 3D MDP with the paper's reward.
        Mdp3d = "3d-mdp",
        /// The 3D MDP with the expected-time reward.
        Mdp3dTime = "3d-mdp-time",
        /// The paper's MDP at the station altitude only.
        Mdp2d = "2d-mdp",
        /// Nearest-to-goal after one step, no look-ahead.
        Greedy = "greedy",
    }
}

impl Method {
    /// The MDP a method flies, or `None` for the greedy baseline.
    pub fn plan(self) -> Option<(Mode, Objective)> {
        match self {
            Method::Mdp3d => Some((Mode::ThreeD, Objective::Paper)),
            Method::Mdp3dTime => Some((Mode::ThreeD, Objective::Time)),
            Method::Mdp2d => Some((Mode::TwoD, Objective::Paper)),
            Method::Greedy => None,
        }
    }
}

/// Errors preparing or flying the methods. Causes are kept typed as the `source()` (the compiler's
/// [`CompileError`](crate::compile::CompileError), policy-runtime's [`TableError`]), not as text.
#[derive(Debug, Error)]
pub enum AnalysisError {
    /// The soundings could not be used.
    #[error(transparent)]
    Sounding(#[from] SoundingError),
    /// A plan could not be made.
    #[error(transparent)]
    Plan(#[from] crate::pipeline::PlanError),
    /// The policy could not be compiled.
    #[error("compiling the {method} policy")]
    Compile {
        /// Method.
        method: Method,
        /// Why.
        #[source]
        source: crate::compile::CompileError,
    },
    /// `--fly-in`: the truth scenario does not fit the planning one.
    #[error("{0}")]
    FlyIn(String),
    /// The firmware's slots refused a re-planned table.
    #[error("re-planning: uplink {k} was rejected by the firmware slots: {why}")]
    Uplink {
        /// Uplink number (0: the factory table at boot).
        k: usize,
        /// The firmware's reason.
        why: String,
    },
    /// The compiled table was rejected by the flight runtime.
    #[error("the {method} table was rejected by policy-runtime")]
    Table {
        /// Method.
        method: Method,
        /// Why.
        #[source]
        source: TableError,
    },
}

/// A method ready to fly.
pub struct Prepared {
    /// Which method.
    pub method: Method,
    /// Its solved plan and compiled table, for an MDP method; `None` for the greedy baseline. One
    /// `Option` for both, so a method cannot have a plan without its table or the reverse.
    pub mdp: Option<Solved>,
}

/// An MDP method's plan and the table compiled from it.
pub struct Solved {
    /// The solved plan.
    pub plan: Plan,
    /// The compiled table bytes.
    pub table: Vec<u8>,
}

/// The world and the methods of an evaluation.
pub struct Setup {
    /// The scenario.
    pub scenario: Scenario,
    /// The world's 3D geometry.
    pub geometry: Geometry,
    /// The world's wind.
    pub wind: WindModel,
    /// The methods, in the order asked for.
    pub methods: Vec<Prepared>,
}

/// Compiles a plan's policy into table bytes with the project's compiler.
pub fn compile_table(plan: &Plan, method: Method) -> Result<Vec<u8>, AnalysisError> {
    crate::compile::compile(plan).map(|t| t.bytes).map_err(|source| AnalysisError::Compile { method, source })
}

impl Setup {
    /// Builds the world (3D geometry and wind) and solves and compiles every MDP method.
    pub fn new(scenario: &Scenario, methods: &[Method]) -> Result<Setup, AnalysisError> {
        let geometry = Geometry::new(scenario, Mode::ThreeD);
        // Refuse an impossible grid before the world's wind is built: all the plans, their tables and
        // their arrival-time DPs are alive at once (each plan checks its own part again).
        let plans: Vec<(Mode, Objective)> = methods.iter().filter_map(|m| m.plan()).collect();
        crate::memory::check_evaluate(scenario, &plans, crate::memory::machine_bytes())
            .map_err(crate::pipeline::PlanError::from)?;
        let wind = WindModel::build(scenario, &geometry)?;
        let mut prepared = Vec::new();
        for &method in methods {
            let mdp = match method.plan() {
                Some((mode, objective)) => {
                    let plan = Plan::run(scenario, mode, objective, Progress::Hidden)?;
                    let table = compile_table(&plan, method)?;
                    Some(Solved { plan, table })
                }
                None => None,
            };
            prepared.push(Prepared { method, mdp });
        }
        Ok(Setup { scenario: scenario.clone(), geometry, wind, methods: prepared })
    }

    /// The world the flights move through.
    pub fn world(&self) -> World<'_> {
        World::new(&self.scenario, &self.geometry, &self.wind)
    }
}
